#!/usr/bin/env bash
# Resume through the CLI, each part in its own process:
#   pirfnav-run --range 0:K --save-map M   then   --load-map M --range K+1:
# must write the per-frame decisions (every CSV column but the times,
# tests/csv_decisions.sh)
# of one uninterrupted run. On the generated sequence, and on the real
# sample when DATA_DIR holds it (skipped with a message otherwise). Also
# the exit codes of refused maps.
#
# usage: resume_cli.sh PIRFNAV_RUN [DATA_DIR]
set -euo pipefail
run=$1
data=${2:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# decisions FILE: every column but the timing ones, by header name.
source "$(dirname "$0")/../csv_decisions.sh"

# Frames 0..END in one process vs 0..K then (map file) K+1..END in another.
# END short of the sequence's last frame keeps the three SIFT runs cheap
# (the library-level resume tests cover resume points across whole runs).
check_resume() {  # name K END [FRAMES]
  local name=$1 k=$2 end=$3
  shift 3
  "$run" "$@" --quiet --range "0:$end" --out "$tmp/$name-full.csv" > /dev/null
  "$run" "$@" --quiet --range "0:$k" --save-map "$tmp/$name.map" --out "$tmp/$name-a.csv" > /dev/null
  "$run" "$@" --quiet --load-map "$tmp/$name.map" --range "$((k + 1)):$end" \
    --out "$tmp/$name-b.csv" > /dev/null
  check_columns "$tmp/$name-full.csv"
  if ! diff <(decisions "$tmp/$name-full.csv") \
            <(decisions "$tmp/$name-a.csv"; decisions "$tmp/$name-b.csv") > "$tmp/diff"; then
    echo "FAIL: $name: resumed at $k differs from the uninterrupted run:" >&2
    head -20 "$tmp/diff" >&2
    exit 1
  fi
  local loops
  loops=$(decisions "$tmp/$name-full.csv" | cut -d, -f5 | grep -c loop_closure || true)
  if [ "$loops" -eq 0 ]; then
    echo "FAIL: $name: no loop closure in 0..$end: the resume would check nothing revisited" >&2
    exit 1
  fi
  echo "ok: $name resumed after frame $k: $(decisions "$tmp/$name-full.csv" | wc -l) frames," \
       "$loops loop closures, identical decisions"
}

expect_exit() {  # CODE WHAT ARGS...
  local want=$1 what=$2 got=0
  shift 2
  "$run" "$@" --quiet > /dev/null 2> "$tmp/err" || got=$?
  if [ "$got" != "$want" ]; then
    echo "FAIL: $what: exit $got, expected $want" >&2
    cat "$tmp/err" >&2
    exit 1
  fi
  echo "ok: $what: exit $want ($(head -1 "$tmp/err"))"
}

# Generated: lap 1 is 0..119, the detour 120..129, lap 2 from 130 (closures
# on both sides of the cut).
check_resume generated 129 169

# Refusals (on the generated map just saved; --range 0:0 keeps them quick).
map=$tmp/generated.map
expect_exit 4 "missing map" --load-map "$tmp/none.map" --range 200:200
expect_exit 4 "saved with another config" --load-map "$map" --range 200:200 --tau2 2.5
head -c 5000 "$map" > "$tmp/cut.map"
expect_exit 4 "truncated map" --load-map "$tmp/cut.map" --range 200:200
cp "$map" "$tmp/flip.map"
printf '\xff' | dd of="$tmp/flip.map" bs=1 seek=3000 conv=notrunc status=none
expect_exit 4 "corrupted map" --load-map "$tmp/flip.map" --range 200:200
expect_exit 2 "range inside the loaded map" --load-map "$map" --range 100:
expect_exit 2 "bad range" --range 9:3

frames=$data/rtabmap-samples/frames
if [ -n "$data" ] && [ -d "$frames" ]; then
  check_resume rtabmap 41 83 "$frames"
else
  echo "SKIPPED real sample: $frames not found (set PIRFNAV_DATA_DIR)"
fi
