#!/usr/bin/env bash
# pirfnav-places as a user meets it. Usage:
#   test_places_cli.sh PATH/TO/pirfnav-places            help, exit codes
#   test_places_cli.sh PATH/TO/pirfnav-places DATA_DIR   + the rtabmap sample
#                                                        (exit 77 = skipped)
set -u
run="$1"
data="${2:-}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

if [ -z "$data" ]; then
  "$run" --help >"$tmp/o" 2>&1; [ $? -eq 0 ] || fail "--help exit code"
  grep -q -- "--make-labels" "$tmp/o" || fail "--help does not list --make-labels"
  "$run" >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "no arguments: exit code"
  "$run" "$tmp" --train x --test y --step 1 >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "--step 1: exit code"
  "$run" "$tmp" --train x --test y --place_window 1 >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "bad parameter: exit code"
  grep -q "config.place_window" "$tmp/o" || fail "bad parameter: field not named"
  "$run" "$tmp" --train "$tmp/missing.csv" --test "$tmp/missing.csv" >"$tmp/o" 2>&1
  [ $? -eq 3 ] || fail "missing labels: exit code"
  printf '0,a\nnot a line\n' >"$tmp/bad.csv"
  "$run" "$tmp" --train "$tmp/bad.csv" --test "$tmp/bad.csv" >"$tmp/o" 2>&1
  [ $? -eq 3 ] || fail "bad labels: exit code"
  grep -q "bad.csv:2" "$tmp/o" || fail "bad labels: line not named"
  echo "ok"
  exit 0
fi

sample="$data/rtabmap-samples"
if [ ! -f "$sample/ground_truth.csv" ]; then
  echo "SKIP: $sample not found (set -DPIRFNAV_DATA_DIR)"
  exit 77
fi
"$run" --make-labels "$sample/ground_truth.csv" --out-dir "$tmp" >"$tmp/o" 2>&1 || fail "make-labels"
[ "$(grep -c '^[0-9]' "$tmp/train.csv")" -eq 40 ] || fail "40 training frames expected"
[ "$(grep -c '^[0-9]' "$tmp/test.csv")" -eq 44 ] || fail "44 test frames expected"
grep -q '^39,7$' "$tmp/train.csv" || fail "frame 39 should be place 7"
grep -q '^57,3$' "$tmp/test.csv" || fail "frame 57 should be place 3"
"$run" "$sample/frames" --train "$tmp/train.csv" --test "$tmp/test.csv" --timing-repeats 1 \
  >"$tmp/o" 2>&1 || { cat "$tmp/o"; fail "run on the sample"; }
cat "$tmp/o" | tail -7
[ "$(grep -c '^| 0\.' "$tmp/o")" -eq 4 ] || fail "table should have rows for R = 0, 0.25, 0.5, 0.75"
# A floor far above chance (1/8) and below what the defaults reach (README):
# more than half of the 44 test images right without reduction.
right=$(sed -n 's/^  single image: \([0-9]*\)\/44 correct.*/\1/p' "$tmp/o" | head -1)
[ -n "$right" ] && [ "$right" -gt 22 ] || fail "single-image accuracy at R = 0: $right/44"
echo "ok"
