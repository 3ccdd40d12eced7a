#!/usr/bin/env bash
# pirfnav-run at 1 and 2 threads (the two-stage pipeline: reading and SIFT
# of the next frame on a thread of their own, port/stage): the per-frame
# CSV must be the same in every column but the timing ones (selected by
# header name, tests/csv_decisions.sh), on the generated sequence and, when
# the data folder has it, on rtabmap-samples; and a run stopped with
# --range and resumed from its saved map at 2 threads must equal the
# one-thread run over all frames. Also: the thread count is printed.
# Usage: threads_cli.sh PATH/TO/pirfnav-run DATA_DIR
set -u
run="$1"
data="${2:-}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }
source "$(dirname "$0")/../csv_decisions.sh"

same_both_ways() {  # WHAT ARGS...
  local what=$1
  shift
  "$run" "$@" --threads 1 --out "$tmp/t1.csv" >"$tmp/t1.out" 2>"$tmp/t1.err" ||
    { cat "$tmp/t1.err"; fail "$what: --threads 1"; }
  "$run" "$@" --threads 2 --out "$tmp/t2.csv" >"$tmp/t2.out" 2>"$tmp/t2.err" ||
    { cat "$tmp/t2.err"; fail "$what: --threads 2"; }
  grep -q "^threads: 1 " "$tmp/t1.err" || fail "$what: thread count not printed"
  grep -q "^threads: 2 " "$tmp/t2.err" || fail "$what: thread count not printed"
  check_columns "$tmp/t1.csv"
  decisions "$tmp/t1.csv" >"$tmp/d1"
  decisions "$tmp/t2.csv" >"$tmp/d2"
  [ "$(wc -l <"$tmp/d1")" -gt 0 ] || fail "$what: no frames"
  cmp -s "$tmp/d1" "$tmp/d2" || { diff "$tmp/d1" "$tmp/d2" | head -5; fail "$what: decisions differ"; }
  ok "$what: $(wc -l <"$tmp/d1") frames, every decision column the same at 1 and 2 threads"
}

same_both_ways "generated sequence (realtime)" --profile realtime

# Resume at 2 threads: frames 0..119, save, load, the rest = one run at 1.
"$run" --profile realtime --threads 2 --range 0:119 --save-map "$tmp/m.pnav" \
  --out "$tmp/r1.csv" >/dev/null 2>"$tmp/r1.err" || { cat "$tmp/r1.err"; fail "first half"; }
"$run" --profile realtime --threads 2 --load-map "$tmp/m.pnav" --out "$tmp/r2.csv" \
  >/dev/null 2>"$tmp/r2.err" || { cat "$tmp/r2.err"; fail "resumed half"; }
{ decisions "$tmp/r1.csv"; decisions "$tmp/r2.csv"; } >"$tmp/dr"
cmp -s "$tmp/d1" "$tmp/dr" || { diff "$tmp/d1" "$tmp/dr" | head -5; fail "resume at 2 threads differs"; }
ok "resumed at 2 threads from a map saved at frame 119: the one-thread run's decisions"

if [ -n "$data" ] && [ -d "$data/rtabmap-samples/frames" ]; then
  same_both_ways "rtabmap-samples (thesis)" "$data/rtabmap-samples/frames"
  same_both_ways "rtabmap-samples (realtime)" "$data/rtabmap-samples/frames" --profile realtime
else
  echo "skip: rtabmap-samples not found under '$data' (set PIRFNAV_DATA_DIR)"
fi
