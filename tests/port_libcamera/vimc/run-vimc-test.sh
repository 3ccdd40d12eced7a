#!/bin/sh
# CTest driver of the real-pipeline libcamera test: boots Debian's stock
# kernel under qemu-system-x86_64 (TCG, no KVM needed) with the vimc
# virtual media-controller camera (built by build-vimc.sh) and runs the
# capture test (vimc_capture.cc), with its libraries and libcamera's vimc
# IPA, as the guest's /init program (make-initramfs.sh); then, if given,
# pirfnav-onboard on the same camera for APP_FRAMES frames (default 4;
# ~2.7 s a frame in the emulated guest): it must exit 0 after reporting a
# libcamera source with mapped camera buffers and processing every frame.
#
#   run-vimc-test.sh CAPTURE_BINARY CACHE_DIR [ONBOARD_BINARY [APP_FRAMES]]
#
# Exit: 0 pass, 1 fail, 77 (skip) only when qemu-system-x86_64, static
# busybox, libcamera's vimc IPA (libcamera-ipa) or a tool the module build
# needs is missing.
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 CAPTURE_BINARY CACHE_DIR [ONBOARD_BINARY [APP_FRAMES]]" >&2
  exit 2
fi
binary=$1
cache=$2
app=${3:-}
app_frames=${4:-4}
here=$(cd "$(dirname "$0")" && pwd)
. "$here/../../qemu_guest.sh"

guest_require_qemu
if [ ! -x /bin/busybox ]; then
  echo "SKIP: static busybox not installed (apt-get install busybox-static)"
  exit 77
fi
ipa=$(ls /usr/lib/*/libcamera/vimc_ipa_proxy 2>/dev/null | head -n 1)
if [ -z "$ipa" ]; then
  echo "SKIP: libcamera's vimc IPA not installed (apt-get install libcamera-ipa)"
  exit 77
fi

mkdir -p "$cache"
start=$(date +%s)
status=0
"$here/build-vimc.sh" "$cache" || status=$?
[ "$status" = 0 ] || exit "$status"
vmlinuz=$(ls "$cache"/kernel/boot/vmlinuz-* | head -n 1)
media=$(ls -d "$cache"/kernel/lib/modules/*/kernel/drivers/media | head -n 1)

initrd="$cache/initrd.gz"
# libcamera's own log: warnings and errors only (INFO names the version).
LIBCAMERA_LOG_LEVELS=${LIBCAMERA_LOG_LEVELS:-*:WARN} \
  "$here/make-initramfs.sh" "$initrd" "$media" "$cache/vimc/vimc.ko" "$binary" \
  ${app:+"$app" --source libcamera --max-frames "$app_frames"}
prepared=$(date +%s)

log="$cache/console.log"
echo "module + initramfs $((prepared - start)) s; booting $(basename "$vmlinuz") with vimc" \
     "(console log: $log)"
# In this guest vimc is always there: the test's 77 ("no camera") is a
# broken setup, a failure like any other non-zero exit.
guest_boot "$vmlinuz" "$initrd" "$log" VIMC
if [ -n "$app" ]; then
  guest_exit "$log" PIRFNAV_VIMC_APP_EXIT
  json=$(tr -d '\r' <"$log" | grep '^{"event":' || true)
  memory=$(echo "$json" | head -n 1)
  summary=$(echo "$json" | grep '"event":"summary"' || true)
  case $memory in
    *'"event":"memory"'*'"source":"libcamera"'*'"source_buffers":'[1-9]*'"camera_mapped":'[1-9]*) ;;
    *) echo "FAIL: pirfnav-onboard's first line is no memory line of a libcamera source" \
            "with its luma image and mapped buffers"; exit 1 ;;
  esac
  case $summary in
    *'"reason":"max_frames"'*'"processed":'"$app_frames,"*) ;;
    *) echo "FAIL: pirfnav-onboard's summary does not say $app_frames frames processed"; exit 1 ;;
  esac
  echo "pirfnav-onboard: $app_frames frames processed from libcamera (vimc)"
fi
echo "PASS"
