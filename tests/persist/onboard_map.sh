#!/usr/bin/env bash
# pirfnav-onboard with saved maps: periodic and final saves, loading (frame
# indices continue), a save on SIGTERM, refused maps (exit 4).
# usage: onboard_map.sh PIRFNAV_ONBOARD
set -euo pipefail
app=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
small=(--width 160 --height 120 --health-seconds 0)
fail() { echo "FAIL: $*" >&2; exit 1; }

"$app" --source generated:2 "${small[@]}" --max-frames 30 --save-map "$tmp/a.map" \
  --save-every 10 > "$tmp/a.jsonl"
saves=$(grep -c '"event":"map_saved"' "$tmp/a.jsonl" || true)
[ "$saves" = 4 ] || fail "expected 3 periodic saves and a final one, got $saves"
grep '"event":"map_saved"' "$tmp/a.jsonl" | tail -1 | grep -q '"frame":29' ||
  fail "final save should hold frames up to 29"
[ ! -e "$tmp/a.map.tmp" ] || fail "temp file left behind"
echo "ok: 4 saves (every 10 frames and at the end)"

"$app" --source generated:2 "${small[@]}" --max-frames 5 --load-map "$tmp/a.map" > "$tmp/b.jsonl"
grep '"event":"map_loaded"' "$tmp/b.jsonl" | grep -q '"last_frame":29' || fail "map_loaded line"
first=$(grep -E '"event":"(new_place|loop_closure|bad_frame)"' "$tmp/b.jsonl" | head -1)
echo "$first" | grep -q '"frame":30' || fail "frames should continue at 30: $first"
echo "ok: loaded, frames continue at 30"

"$app" --source generated:100 "${small[@]}" --save-map "$tmp/c.map" > "$tmp/c.jsonl" &
pid=$!
for _ in $(seq 1 200); do
  grep -q '"event":"new_place"' "$tmp/c.jsonl" 2> /dev/null && break
  sleep 0.1
done
kill -TERM "$pid"
rc=0
wait "$pid" || rc=$?
[ "$rc" = 0 ] || fail "exit $rc after SIGTERM"
grep -q '"event":"map_saved"' "$tmp/c.jsonl" || fail "no save on SIGTERM"
tail -1 "$tmp/c.jsonl" | grep -q '"reason":"signal"' || fail "summary reason"
"$app" --source generated:2 "${small[@]}" --max-frames 1 --load-map "$tmp/c.map" > /dev/null ||
  fail "the map saved on SIGTERM does not load"
echo "ok: saved on SIGTERM, and it loads"

expect_exit() {
  local want=$1 got=0
  shift
  "$app" "$@" > /dev/null 2> "$tmp/err" || got=$?
  [ "$got" = "$want" ] || { cat "$tmp/err" >&2; fail "$* exited $got, expected $want"; }
  echo "ok: exit $want: $(head -1 "$tmp/err")"
}
head -c 2000 "$tmp/a.map" > "$tmp/cut.map"
expect_exit 4 --source generated:2 "${small[@]}" --max-frames 1 --load-map "$tmp/cut.map"
expect_exit 4 --source generated:2 "${small[@]}" --max-frames 1 --load-map "$tmp/a.map" --tau2 2
expect_exit 2 --source generated:2 "${small[@]}" --save-every 5
