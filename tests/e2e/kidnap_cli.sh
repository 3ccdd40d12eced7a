#!/usr/bin/env bash
# pirfnav-run over several sequences in one stream, the kidnapped robot of
# thesis 4.4 (docs/kidnapped.md):
#  - several FRAMES are numbered on continuously, a table gives the offsets,
#    per-sequence ground truth is shifted by them (and checked);
#  - --generated-start moves where the generated laps start; 0 is the
#    default sequence, byte for byte;
#  - a generated stream (a lap from place 0, then a later session from a
#    random place): no false closure across the jump, a right one soon;
#  - a map saved after sequence A, loaded for sequence B: the same decisions
#    as one run over A then B, and the refusals (nothing left, a map ending
#    inside a sequence, another config).
# The generated runs use the realtime profile and 1 lap (160 + 130 + 30
# frames of SIFT at 320x240): about 25 s on the 2-core VM, 40 s beside
# another test.  Usage: kidnap_cli.sh PATH/TO/pirfnav-run
set -u
run="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }
# decisions FILE: every column but the timing ones, by header name.
source "$(dirname "$0")/../csv_decisions.sh"
frames_of() { tail -n +2 "$1" | cut -d, -f1 | tr '\n' ' '; }
expect_exit() {  # CODE WHAT ARGS...
  local want=$1 what=$2 got=0
  shift 2
  "$run" "$@" --quiet >"$tmp/x.out" 2>"$tmp/x.err" || got=$?
  [ "$got" = "$want" ] || { cat "$tmp/x.err"; fail "$what: exit $got, expected $want"; }
  ok "$what: exit $want ($(head -1 "$tmp/x.err"))"
}

# ---- Several FRAMES (small random frames: quick, no closures expected) ----
mkdir "$tmp/a" "$tmp/b"
for i in 1 2 3 4 5; do
  { printf 'P5\n160 120\n255\n'; head -c 19200 /dev/urandom; } >"$tmp/a/f$i.pgm"
done
for i in 1 2 3; do
  { printf 'P5\n160 120\n255\n'; head -c 19200 /dev/urandom; } >"$tmp/b/f$i.pgm"
done
"$run" "$tmp/a" "$tmp/b" --quiet --out "$tmp/ab.csv" >"$tmp/ab.out" 2>"$tmp/e" ||
  { cat "$tmp/e"; fail "two FRAMES"; }
[ "$(frames_of "$tmp/ab.csv")" = "0 1 2 3 4 5 6 7 " ] || fail "frames not numbered on: $(frames_of "$tmp/ab.csv")"
grep -q "sequence 0: frames 0..4 (5) $tmp/a" "$tmp/ab.out" || { cat "$tmp/ab.out"; fail "offset table (a)"; }
grep -q "sequence 1: frames 5..7 (3) $tmp/b" "$tmp/ab.out" || fail "offset table (b)"
ok "two FRAMES: 8 frames numbered on, table of offsets"

printf '4,0\n' >"$tmp/gta.csv"
printf 'query,reference\n2,0\n' >"$tmp/gtb.csv"
"$run" "$tmp/a" "$tmp/b" --ground-truth "$tmp/gta.csv" --ground-truth "$tmp/gtb.csv" --quiet \
  >"$tmp/gt.out" 2>"$tmp/e" || { cat "$tmp/e"; fail "per-sequence ground truth"; }
grep -q "ground truth (tolerance 0): 2 queries" "$tmp/gt.out" || { cat "$tmp/gt.out"; fail "2 queries"; }
grep -q "^jump: sequence=1 frame=5 first_query=7 " "$tmp/gt.out" || fail "B's query 2 is not stream frame 7"
"$run" "$tmp/a" "$tmp/b" --ground-truth "$tmp/gta.csv" --ground-truth - --quiet >"$tmp/gt.out" 2>&1 ||
  fail "'-' for a sequence without ground truth"
grep -q "^jump: sequence=1 frame=5 first_query=-1 " "$tmp/gt.out" || fail "'-' still gave queries"
printf '7,5\n' >"$tmp/gt_stream.csv"  # one file: stream numbering, not shifted
"$run" "$tmp/a" "$tmp/b" --ground-truth "$tmp/gt_stream.csv" --quiet >"$tmp/gt.out" 2>&1 || fail "stream ground truth"
grep -q "^jump: sequence=1 frame=5 first_query=7 " "$tmp/gt.out" || fail "a single ground truth was shifted"
ok "ground truth: per sequence shifted by its offset, '-' for none, one file as stream numbering"
printf '3,0\n' >"$tmp/gt_long.csv"
expect_exit 3 "per-sequence ground truth beyond its sequence" \
  "$tmp/a" "$tmp/b" --ground-truth "$tmp/gta.csv" --ground-truth "$tmp/gt_long.csv"
expect_exit 2 "three ground truths for two sequences" "$tmp/a" "$tmp/b" \
  --ground-truth "$tmp/gta.csv" --ground-truth "$tmp/gta.csv" --ground-truth "$tmp/gta.csv"
expect_exit 2 "--right with several FRAMES" "$tmp/a" "$tmp/b" --right "$tmp/b"
expect_exit 2 "--generated-start with FRAMES" "$tmp/a" --generated-start 3

# A map after A, then B on it: frames go on after the map, as one run.
"$run" "$tmp/a" --quiet --save-map "$tmp/ma.map" >/dev/null 2>&1 || fail "save after A"
"$run" "$tmp/a" "$tmp/b" --quiet --load-map "$tmp/ma.map" --out "$tmp/b_on_a.csv" >"$tmp/s.out" 2>&1 ||
  { cat "$tmp/s.out"; fail "B on A's map"; }
grep -q "the run goes on with sequence 1 (frames 5..7)" "$tmp/s.out" || { cat "$tmp/s.out"; fail "session line"; }
check_columns "$tmp/ab.csv"
diff <(decisions "$tmp/ab.csv" | tail -3) <(decisions "$tmp/b_on_a.csv") >/dev/null ||
  fail "B on A's map differs from one run over A and B"
ok "files: map of A loaded for B: frames 5..7, decisions of one run"
"$run" "$tmp/a" "$tmp/b" --quiet --save-map "$tmp/mab.map" >/dev/null 2>&1 || fail "save after A B"
expect_exit 2 "map already holding every sequence" "$tmp/a" "$tmp/b" --load-map "$tmp/mab.map"
"$run" "$tmp/a" --quiet --range 0:2 --save-map "$tmp/m3.map" >/dev/null 2>&1 || fail "save inside A"
expect_exit 2 "map ending inside a sequence" "$tmp/a" "$tmp/b" --load-map "$tmp/m3.map"
"$run" "$tmp/a" "$tmp/b" --quiet --load-map "$tmp/m3.map" --range 3: >/dev/null 2>&1 ||
  fail "explicit --range resumes inside a sequence"
ok "resume inside a sequence with an explicit --range"

# ---- The generated start ---------------------------------------------------
"$run" --range 0:0 --quiet --write-generated-gt "$tmp/gt_default.csv" >/dev/null 2>&1 || fail "default gt"
"$run" --generated-start 0 --range 0:0 --quiet --write-generated-gt "$tmp/gt_0.csv" >/dev/null 2>&1 ||
  fail "--generated-start 0"
cmp -s "$tmp/gt_default.csv" "$tmp/gt_0.csv" || fail "--generated-start 0 changed the ground truth"
"$run" --generated-start 57 --range 0:0 --quiet --write-generated-gt "$tmp/gt_57.csv" >/dev/null 2>&1 ||
  fail "--generated-start 57"
grep -q "start_place=57" "$tmp/gt_57.csv" || fail "start not in the ground truth header"
cmp -s "$tmp/gt_default.csv" "$tmp/gt_57.csv" && fail "--generated-start 57 changed nothing"
"$run" --generated-laps 1 --write-generated "$tmp/g0" >/dev/null 2>&1 || fail "write default"
"$run" --generated-laps 1 --generated-start 57 --write-generated "$tmp/g57" >/dev/null 2>&1 || fail "write 57"
cmp -s "$tmp/g57/0000.pgm" "$tmp/g0/0057.pgm" || fail "start 57: frame 0 is not the default's frame 57"
cmp -s "$tmp/g57/0070.pgm" "$tmp/g0/0007.pgm" || fail "start 57: frame 70 is not the default's frame 7"
cmp -s "$tmp/g57/0000.pgm" "$tmp/g0/0000.pgm" && fail "start 57: frame 0 unchanged"
ok "--generated-start: 0 is the default byte for byte, 57 starts the lap at place 57"
expect_exit 2 "start outside the route" --generated-start 120
expect_exit 2 "start not a number" --generated-start 0,x

# ---- A kidnap on the generated route ---------------------------------------
common=(--profile realtime --generated-laps 1 --quiet)
"$run" "${common[@]}" --generated-start 0,random --range 0:159 --out "$tmp/k.csv" \
  >"$tmp/k.out" 2>"$tmp/e" || { cat "$tmp/e"; fail "kidnap run"; }
grep -q "sequence 0: frames 0..129 (130) GENERATED start_place=0 session=0" "$tmp/k.out" ||
  { cat "$tmp/k.out"; fail "table (generated 0)"; }
grep -Eq "sequence 1: frames 130..259 \(130\) GENERATED start_place=[0-9]+ \(random\) session=1" \
  "$tmp/k.out" || fail "table (generated 1)"
[ "$(tail -n +2 "$tmp/k.csv" | wc -l)" -eq 160 ] || fail "160 CSV lines expected"
[ "$(tail -n +2 "$tmp/k.csv" | cut -d, -f1 | tail -1)" = 159 ] || fail "last frame 159"
jump=$(grep "^jump: sequence=1 frame=130 " "$tmp/k.out") || { cat "$tmp/k.out"; fail "no jump line"; }
val() { echo "$jump" | tr ' ' '\n' | grep "^$1=" | cut -d= -f2; }
[ "$(val first_query)" = 130 ] || fail "the first frame after the jump has no reference: $jump"
[ "$(val window_fp)" = 0 ] || fail "false closure across the jump: $jump"
[ "$(val fp)" = 0 ] || fail "false closure after the jump: $jump"
[ "$(val first_right)" -ge 130 ] || fail "no right closure after the jump: $jump"
[ "$(val frames_to_right)" -le 10 ] || fail "first right closure later than 10 frames: $jump"
ok "kidnap to place $(grep -Eo 'start_place=[0-9]+ \(random\)' "$tmp/k.out" | cut -d= -f2 | cut -d' ' -f1):" \
   "no false closure, first right closure on frame $(val frames_to_right) after the jump"

# ---- Sessions: A's map, then B on it ----------------------------------------
"$run" "${common[@]}" --save-map "$tmp/a.map" --out "$tmp/a.csv" >/dev/null 2>&1 || fail "session A"
diff <(decisions "$tmp/a.csv") <(decisions "$tmp/k.csv" | head -130) >/dev/null ||
  fail "sequence A alone differs from the stream's first sequence"
"$run" "${common[@]}" --generated-start 0,random --load-map "$tmp/a.map" --range 130:159 \
  --out "$tmp/b.csv" >"$tmp/b.out" 2>"$tmp/e" || { cat "$tmp/e"; fail "session B on A's map"; }
diff <(decisions "$tmp/b.csv") <(decisions "$tmp/k.csv" | tail -30) >"$tmp/diff" ||
  { head "$tmp/diff"; fail "B on A's map differs from one run over A then B"; }
grep -q "^jump: sequence=1 frame=130 " "$tmp/b.out" || fail "session B: no jump line"
ok "generated: A saved, B loaded on it: frames 130..159, decisions of the one run"
expect_exit 2 "map ending inside the first sequence (2 laps each)" --profile realtime \
  --generated-start 0,random --load-map "$tmp/a.map"
expect_exit 4 "map saved with another config" --profile realtime --generated-laps 1 \
  --generated-start 0,random --load-map "$tmp/a.map" --tau2 2.5
echo PASS
