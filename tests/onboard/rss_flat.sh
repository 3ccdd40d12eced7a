#!/usr/bin/env bash
# Resident memory of pirfnav-onboard over a long generated run: VmRSS from
# /proc/PID/status after 1,000 frames and after FRAMES frames (and every
# STEP frames between, to show the curve), while the app runs.
#
#   rss_flat.sh APP [FRAMES [WIDTH HEIGHT [--PARAM VALUE ...]]]
#
# Arguments after the size go to the app (e.g. a small store with
# --forget_policy 2: the soak of issue 4, see docs/forgetting.md).
# PCT_LIMIT (e.g. 1) also fails the run if RSS grows by more than that
# percentage of the RSS at 1,000 frames; REQUIRE_ROOM=1 fails it if any
# new place was not stored (store_full in the summary).
#
# Defaults: 20,000 frames at 160x120 (generated:LAPS with enough laps);
# CTest (onboard.rss_flat) runs 2,000. Prints one "rss" line per sample and
# a result line, and fails if RSS grows by more than LIMIT_KB (default
# 4096) between frame 1,000 and the end. The core, descriptor buffer and
# frame buffers are all taken (and zero-filled, so resident) at start;
# what could still grow is the heap OpenCV's SIFT uses inside each call.
set -u
app=${1:?usage: rss_flat.sh APP [FRAMES [WIDTH HEIGHT]]}
frames=${2:-20000}
width=${3:-160}
height=${4:-120}
shift $(( $# < 4 ? $# : 4 ))
extra=("$@")
limit_kb=${LIMIT_KB:-4096}
pct_limit=${PCT_LIMIT:-}
require_room=${REQUIRE_ROOM:-0}
step=${STEP:-1000}
laps=$(( (frames + 119) / 120 + 10 ))  # more than enough: stopped by signal

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"; [ -n "${pid:-}" ] && kill "$pid" 2>/dev/null' EXIT
mkfifo "$tmp/out"
# No --max-frames: the app must still be running when the last sample is
# read (the reader trails the app by a pipe's worth of lines); it is
# stopped with SIGTERM after that sample, as a user would stop it.
"$app" --source "generated:$laps" --width "$width" --height "$height" \
       --health-seconds 0 "${extra[@]}" >"$tmp/out" 2>"$tmp/err" &
pid=$!
exec 3<"$tmp/out"

rss_kb() { awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null; }

echo "command: $app --source generated:$laps --width $width --height $height --health-seconds 0 ${extra[*]}  (SIGTERM after $frames frames)"
n=0
summary=""
rss_1000=""
rss_end=""
start=$SECONDS
while IFS= read -r line <&3; do
  case "$line" in
    *'"event":"memory"'*) echo "memory line: $line"; echo "rss at start (after init): $(rss_kb) kB" ;;
    *'"event":"new_place"'*|*'"event":"loop_closure"'*|*'"event":"bad_frame"'*)
      n=$((n + 1))
      if [ $((n % step)) -eq 0 ] || [ "$n" -eq 1000 ] || [ "$n" -eq "$frames" ]; then
        r=$(rss_kb)
        echo "rss frame=$n kB=$r elapsed_s=$((SECONDS - start))"
        [ "$n" -eq 1000 ] && rss_1000=$r
        if [ "$n" -eq "$frames" ]; then
          rss_end=$r
          kill -TERM "$pid"
        fi
      fi
      ;;
    *'"event":"summary"'*) echo "summary: $line"; summary=$line ;;
  esac
done
wait "$pid"; code=$?
pid=""
if [ "$code" -ne 0 ] || [ -z "$rss_1000" ] || [ -z "$rss_end" ]; then
  echo "FAIL: exit code $code, $n frames seen"; cat "$tmp/err"; exit 1
fi
growth=$((rss_end - rss_1000))
echo "result: VmRSS ${rss_1000} kB at 1000 frames, ${rss_end} kB at $frames frames, growth ${growth} kB (limit ${limit_kb} kB)"
[ "$growth" -le "$limit_kb" ] || { echo "FAIL: resident memory grew"; exit 1; }
if [ -n "$pct_limit" ]; then
  pct=$(awk -v g="$growth" -v r="$rss_1000" 'BEGIN { printf "%.3f", 100 * g / r }')
  echo "growth ${pct} % of the RSS at 1000 frames (limit ${pct_limit} %)"
  awk -v p="$pct" -v l="$pct_limit" 'BEGIN { exit !(p <= l) }' || { echo "FAIL: RSS grew by more than ${pct_limit} %"; exit 1; }
fi
if [ "$require_room" = 1 ]; then
  case "${summary:-}" in
    *'"store_full":0,'*) ;;
    *) echo "FAIL: new places were not stored (or no summary)"; exit 1 ;;
  esac
fi
echo PASS
