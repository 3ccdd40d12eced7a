#!/usr/bin/env bash
# pirfnav-run as a user meets it: help, exit codes, bad values named, bad
# frames skipped and counted without stopping the run, one CSV line per
# input frame.  Usage: test_cli.sh PATH/TO/pirfnav-run
set -u
run="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$run" --help >"$tmp/help" 2>&1; [ $? -eq 0 ] || fail "--help exit code"
grep -q -- "--tau2" "$tmp/help" || fail "--help does not list --tau2"
grep -q "exit codes" "$tmp/help" || fail "--help does not document exit codes"

"$run" --tau2 abc >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "bad number: exit code"
grep -q "config.tau2" "$tmp/o" || fail "bad number: field not named"
"$run" --window_max 1 >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "out of range: exit code"
grep -q "config.window_max" "$tmp/o" || fail "out of range: field not named"
"$run" --no_such_param 3 >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "unknown parameter: exit code"
"$run" "$tmp/missing-dir" >"$tmp/o" 2>&1; [ $? -eq 3 ] || fail "missing FRAMES: exit code"
printf 'tau2 = 2.5\nwindow_max 6\n' >"$tmp/bad.cfg"
"$run" --config "$tmp/bad.cfg" >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "bad config line: exit code"
grep -q "bad.cfg:2" "$tmp/o" || fail "bad config line: line not named"
printf '# comment\ntau2 = 2.5\n' >"$tmp/good.cfg"
"$run" --config "$tmp/good.cfg" --print-config >"$tmp/o" 2>&1 || fail "good config"
grep -q "^tau2=2.5$" "$tmp/o" || fail "config value not applied"

# Frames: textured PGMs (random bytes) with bad files among them.
mkdir "$tmp/frames"
for i in 1 2 3 5 6; do
  { printf 'P5\n160 120\n255\n'; head -c 19200 /dev/urandom; } >"$tmp/frames/f$i.pgm"
done
: >"$tmp/frames/f4.pgm"                                        # zero size
{ printf 'P5\n160 120\n255\n'; head -c 100 /dev/urandom; } >"$tmp/frames/f7.pgm"   # truncated
echo "not an image" >"$tmp/frames/f10.jpg"                     # wrong format
"$run" "$tmp/frames" --out "$tmp/d.csv" >"$tmp/o" 2>"$tmp/e"; code=$?
[ $code -eq 0 ] || { cat "$tmp/e"; fail "run with bad frames: exit code $code"; }
grep -q "5 processed, 3 skipped" "$tmp/o" || { cat "$tmp/o"; fail "skipped count"; }
grep -q "f4.pgm" "$tmp/e" || fail "zero-size file not named"
grep -q "f7.pgm" "$tmp/e" || fail "truncated file not named"
grep -q "f10.jpg" "$tmp/e" || fail "wrong-format file not named"
[ "$(wc -l <"$tmp/d.csv")" -eq 9 ] || fail "CSV must have a header + 8 lines"
head -1 "$tmp/d.csv" | grep -q "^frame,match,candidate,score," || fail "CSV header"
# Natural order: f10 is the last frame (index 7).
grep -q "^7,-1,-1,0.0000,skipped,decode_error" "$tmp/d.csv" || fail "f10 not frame 7"
# Every row, skipped ones included, has the header's columns.
awk -F, 'NR == 1 { n = NF } NF != n { bad = 1 } END { exit bad }' "$tmp/d.csv" ||
  fail "a CSV row has another column count than the header"
echo PASS
