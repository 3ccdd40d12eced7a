#!/bin/sh
# CTest driver of the real-pipeline libcamera test: boots Debian's stock
# kernel under qemu-system-x86_64 (TCG, no KVM needed) with the vimc
# virtual media-controller camera (built by build-vimc.sh) and runs the
# capture test (vimc_capture.cc), with its libraries and libcamera's vimc
# IPA, as the guest's /init program (make-initramfs.sh).
#
#   run-vimc-test.sh CAPTURE_BINARY CACHE_DIR [TEST_ARGS...]
#
# Exit: 0 pass, 1 fail, 77 (skip) only when qemu-system-x86_64, static
# busybox, libcamera's vimc IPA (libcamera-ipa) or a tool the module build
# needs is missing.
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 CAPTURE_BINARY CACHE_DIR [TEST_ARGS...]" >&2
  exit 2
fi
binary=$1
cache=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)

if ! command -v qemu-system-x86_64 >/dev/null 2>&1; then
  echo "SKIP: qemu-system-x86_64 not installed (apt-get install qemu-system-x86)"
  exit 77
fi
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
  "$here/make-initramfs.sh" "$initrd" "$media" "$cache/vimc/vimc.ko" "$binary" "$@"
prepared=$(date +%s)

log="$cache/console.log"
echo "booting $(basename "$vmlinuz") with vimc (console log: $log)"
# -no-reboot: the guest's poweroff (or a panic) ends qemu. timeout guards
# a guest that hangs.
timeout 600 qemu-system-x86_64 -accel tcg -m 512 -smp 1 -nographic \
  -no-reboot -kernel "$vmlinuz" -initrd "$initrd" \
  -append "console=ttyS0 quiet panic=-1" </dev/null >"$log" 2>&1 || status=$?
end=$(date +%s)
# The guest's lines, without the serial console's carriage returns and
# escape sequences.
tr -d '\r' <"$log" | sed 's/\x1b\[[0-9;?]*[a-zA-Z]//g; s/\x1bc//g' | grep -vE '^\s*$' |
  grep -vE '^(SeaBIOS|iPXE|Press Ctrl-B|Booting|Machine UUID)' || true
echo "qemu exit $status; module + initramfs $((prepared - start)) s, guest $((end - prepared)) s"
code=$(tr -d '\r' <"$log" | sed -n 's/^PIRFNAV_VIMC_EXIT=\([0-9]*\)$/\1/p' | tail -n 1)
if [ -z "$code" ]; then
  echo "FAIL: the guest never reported the test's exit code"
  exit 1
fi
if [ "$code" != 0 ]; then
  # 77 included: in this guest vimc is always there, so "no camera" is a
  # broken setup, not a skip.
  echo "FAIL: capture test exited $code"
  exit 1
fi
echo "PASS"
