#!/usr/bin/env bash
# pirfnav-run --write-generated DIR: the generated sequence as PGM files
# plus its ground truth, and the file port reading them back gives the same
# per-frame decisions as the generated source itself (all CSV columns but
# the timings).  Usage: test_write_generated.sh PATH/TO/pirfnav-run
set -u
run="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$run" --write-generated "$tmp/gen" --generated-laps 1 >"$tmp/o" 2>&1 || { cat "$tmp/o"; fail "write"; }
n=$(ls "$tmp/gen" | grep -c '\.pgm$')
[ "$n" -eq 130 ] || fail "expected 130 frames (1 lap + detour), got $n"
head -c 15 "$tmp/gen/0000.pgm" | head -2 | tr '\n' ' ' | grep -q "^P5 640 480 $" || fail "PGM header"
grep -q -i "generated" "$tmp/gen/ground_truth.csv" || fail "ground truth not labelled generated"
"$run" "$tmp/frames" --write-generated "$tmp/x" >"$tmp/o" 2>&1; [ $? -eq 2 ] || fail "FRAMES with --write-generated: exit code"

# Same frames both ways (first 30, realtime profile to keep it short).
common=(--profile realtime --range 0:29 --quiet)
"$run" --generated-laps 1 "${common[@]}" --out "$tmp/a.csv" >/dev/null 2>&1 || fail "generated run"
"$run" "$tmp/gen" "${common[@]}" --out "$tmp/b.csv" >/dev/null 2>&1 || fail "file run"
strip() { cut -d, -f1-19 "$1"; }  # frame .. m_best; the rest are times
[ "$(wc -l <"$tmp/a.csv")" -eq 31 ] || fail "expected 30 CSV lines"
diff <(strip "$tmp/a.csv") <(strip "$tmp/b.csv") >"$tmp/diff" || { head "$tmp/diff"; fail "file port differs from the generated source"; }
echo PASS
