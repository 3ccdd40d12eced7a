#!/usr/bin/env bash
# tools/eval-suite, which the README's results come from, on the generated
# sequence (written as files: the main job's input without any dataset):
# its table must parse, and its row must agree with pirfnav-run
# --ground-truth run directly with the same arguments (frames, precision,
# recall, TP, FP), as must the min and mean rows of a one-set table.
#   Usage: eval_suite.sh PATH/TO/pirfnav-run PATH/TO/tools/eval-suite
# Realtime profile only, to keep it near half a minute. Skipped (77)
# without python3, which eval-suite needs.
set -u
run="$1"
suite="$2"
fail() { echo "FAIL: $*"; exit 1; }
command -v python3 >/dev/null 2>&1 || { echo "SKIP: no python3 for tools/eval-suite"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$run" --write-generated "$tmp/gen" >"$tmp/o" 2>&1 || { cat "$tmp/o"; fail "write the generated sequence"; }
# NAME FRAMES_DIR GROUND_TRUTH NEAR_MISS EXCLUSION_WINDOW (the main job's 10)
echo "generated gen gen/ground_truth.csv - 10" >"$tmp/sets.txt"
python3 "$suite" "$tmp/sets.txt" --profile realtime --run "$run" --work "$tmp/work" \
  >"$tmp/table" 2>"$tmp/err" || { cat "$tmp/table" "$tmp/err"; fail "eval-suite exit status"; }
cat "$tmp/table"

"$run" "$tmp/gen" --ground-truth "$tmp/gen/ground_truth.csv" --tolerance 0 --profile realtime \
  --exclusion_window 10 --quiet --out "$tmp/direct.csv" >"$tmp/direct" 2>&1 ||
  { cat "$tmp/direct"; fail "direct pirfnav-run"; }
line=$(grep '^eval:' "$tmp/direct" | tail -1)
[ -n "$line" ] || fail "no eval: line from pirfnav-run"
echo "direct: $line"
key() { echo "$line" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
want_frames=$(key frames)
want_precision=$(printf '%.3f' "$(key precision)")
want_recall=$(printf '%.3f' "$(key recall)")
want_tp=$(key tp)
want_fp=$(key fp)
[ "$(key tp)" -gt 0 ] || fail "the direct run closed no loop: nothing to agree on"

# The table: a title, the header, a rule, one row per set, a rule, min, mean.
grep -qx "profile realtime, tolerance 0" "$tmp/table" || fail "no title line for the realtime profile"
header=$(sed -n 2p "$tmp/table" | tr -s ' ')
[ "$header" = "set frames precision recall R@P1 sweep PR-AUC TP FP wrong near miss ms/frame" ] ||
  fail "header changed: '$header'"
row() { awk -v name="$1" '$1 == name' "$tmp/table"; }
[ "$(row generated | wc -l)" -eq 1 ] || fail "not one row for the set"
set -- $(row generated)
[ $# -eq 10 ] || fail "the set's row has $# fields, not 10: $*"
[ "$2" = "$want_frames" ] || fail "frames: table $2, pirfnav-run $want_frames"
[ "$3" = "$want_precision" ] || fail "precision: table $3, pirfnav-run $want_precision"
[ "$4" = "$want_recall" ] || fail "recall: table $4, pirfnav-run $want_recall"
[ "$7" = "$want_tp" ] || fail "TP: table $7, pirfnav-run $want_tp"
[ "$8" = "$want_fp" ] || fail "FP: table $8, pirfnav-run $want_fp"
[ "$9" = "-" ] || fail "near misses: '$9' for a set without a loose ground truth"
set -- $(row min)
[ "$2 $3" = "$want_precision $want_recall" ] || fail "min row: $*"
set -- $(row mean)
[ "$3 $4" = "$want_precision $want_recall" ] || fail "mean row: $*"
echo PASS
