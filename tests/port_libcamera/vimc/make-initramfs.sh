#!/bin/sh
# Builds the initramfs the vimc test boots: static busybox, the media
# modules vimc needs plus vimc.ko (insmod'ed in dependency order), the
# capture test with every shared library it and libcamera load (ldd
# closure, loader included), and libcamera's vimc IPA module, its
# signature, proxy worker and configuration file at the paths libcamera
# was built to look in. /init runs the test (no arguments: its defaults),
# prints its exit code on the serial console (PIRFNAV_VIMC_EXIT=N), then,
# if given, the app with APP_ARGS (PIRFNAV_VIMC_APP_EXIT=N), and powers the
# guest off.
#
#   make-initramfs.sh OUT.cpio.gz MODULES_DIR VIMC_KO TEST_BINARY [APP_BINARY [APP_ARGS...]]
#
# MODULES_DIR is lib/modules/<version>/kernel/drivers/media of the guest
# kernel (as extracted from Debian's linux-image package); VIMC_KO is the
# module build-vimc.sh built for that kernel.
set -eu
if [ $# -lt 4 ]; then
  echo "usage: $0 OUT.cpio.gz MODULES_DIR VIMC_KO TEST_BINARY [APP_BINARY [APP_ARGS...]]" >&2
  exit 2
fi
out=$1
modules=$2
vimc_ko=$3
binary=$4
shift 4
app=
if [ $# -gt 0 ]; then
  app=$1
  shift
fi
. "$(cd "$(dirname "$0")/../.." && pwd)/qemu_guest.sh"

busybox=/bin/busybox
if [ ! -x "$busybox" ]; then
  echo "make-initramfs: static busybox not found (apt-get install busybox-static)" >&2
  exit 1
fi

# libcamera's IPA directory (IPA modules, .sign files, proxy workers) and
# its data directory, as Debian's libcamera0.0.3 / libcamera-ipa install them.
libcamera_so=$(ldd "$binary" | sed -n 's/^[[:space:]]*libcamera\.so[^ ]* => \([^ ]*\) .*/\1/p')
if [ -z "$libcamera_so" ]; then
  echo "make-initramfs: $binary does not link libcamera" >&2
  exit 1
fi
ipa_dir=$(dirname "$(readlink -f "$libcamera_so")")/libcamera
ipa_data=/usr/share/libcamera/ipa/vimc
for f in "$ipa_dir/ipa_vimc.so" "$ipa_dir/ipa_vimc.so.sign" "$ipa_dir/vimc_ipa_proxy"; do
  if [ ! -e "$f" ]; then
    echo "make-initramfs: $f missing (apt-get install libcamera-ipa)" >&2
    exit 1
  fi
done

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/bin" "$root/dev" "$root/proc" "$root/sys" "$root/tmp" "$root/run" "$root/lib/modules"
cp "$busybox" "$root/bin/busybox"
cp "$binary" "$root/bin/capture-test"
[ -n "$app" ] && cp "$app" "$root/bin/app"

# Copies a file to the same path in the guest, following symlinks.
copy() {
  mkdir -p "$root$(dirname "$1")"
  cp -L "$1" "$root$1"
}
mkdir -p "$root$ipa_dir" "$root$ipa_data"
for f in ipa_vimc.so ipa_vimc.so.sign vimc_ipa_proxy; do copy "$ipa_dir/$f"; done
[ -d "$ipa_data" ] && cp "$ipa_data"/* "$root$ipa_data/"
# Every library the test, the IPA module and the proxy load, at the path
# the dynamic loader resolves it to (and the loader itself).
for elf in "$binary" $app "$ipa_dir/ipa_vimc.so" "$ipa_dir/vimc_ipa_proxy"; do
  ldd "$elf" | sed -n 's/.*=> \(\/[^ ]*\) .*/\1/p; s/^[[:space:]]*\(\/[^ ]*\) (.*/\1/p'
done | sort -u | while read -r lib; do copy "$lib"; done
# Dependency order (each module's "depends=" list comes before it).
order="mc videodev v4l2-tpg videobuf2-common videobuf2-memops videobuf2-v4l2
       videobuf2-vmalloc videobuf2-dma-contig"
# shellcheck disable=SC2086  # one word a module
guest_copy_modules "$modules" "$root/lib/modules" $order
cp "$vimc_ko" "$root/lib/modules/vimc.ko"
order="$order vimc"

# The app's arguments are baked into /init (word-split; no spaces in them).
cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sys /sys
/bin/busybox mount -t devtmpfs dev /dev
/bin/busybox mount -t tmpfs tmp /tmp
/bin/busybox mount -t tmpfs run /run
for m in $(echo $order); do
  /bin/busybox insmod /lib/modules/\$m.ko || echo "PIRFNAV_VIMC insmod \$m failed"
done
n=0
while [ ! -e /dev/media0 ] && [ \$n -lt 50 ]; do /bin/busybox sleep 0.1; n=\$((n + 1)); done
# No ld.so.cache in the guest: name the multiarch directory the libraries
# were copied to (the proxy worker inherits it).
# No udevd: libcamera enumerates through libudev, which (systemd 252)
# lists a device that has a node only once udev has "initialized" it, i.e.
# written its database entry. An entry per media / V4L2 node stands in.
/bin/busybox mkdir -p /run/udev/data
for d in /sys/bus/media/devices/* /sys/class/video4linux/*; do
  echo "I:1" > /run/udev/data/c\$(/bin/busybox cat \$d/dev)
done
[ "${PIRFNAV_VIMC_GUEST_DEBUG:-}" = 1 ] && { /bin/busybox ls -l /dev /sys/bus/media/devices /sys/class/video4linux; /bin/busybox dmesg | /bin/busybox grep -i -E 'vimc|media|taint'; }
export PATH=/bin HOME=/tmp LD_LIBRARY_PATH=$(dirname "$libcamera_so")
$(env | grep '^LIBCAMERA_' | sed 's/^/export /' || true)
/bin/capture-test
echo "PIRFNAV_VIMC_EXIT=\$?"
if [ -x /bin/app ]; then
  /bin/app $*
  echo "PIRFNAV_VIMC_APP_EXIT=\$?"
fi
/bin/busybox poweroff -f
INIT
chmod 755 "$root/init"
(cd "$root" && find . | "$busybox" cpio -o -H newc 2>/dev/null) | gzip -1 > "$out"
