#!/bin/sh
# Builds the initramfs the vivid test boots: static busybox, the media
# modules vivid needs (insmod'ed in dependency order), and the statically
# linked capture test, run by /init, which prints its exit code on the
# serial console and powers the guest off.
#
#   make-initramfs.sh OUT.cpio.gz MODULES_DIR TEST_BINARY [TEST_ARGS...]
#
# MODULES_DIR is lib/modules/<version>/kernel/drivers/media of the guest
# kernel (as extracted from Debian's linux-image package).
set -eu
if [ $# -lt 3 ]; then
  echo "usage: $0 OUT.cpio.gz MODULES_DIR TEST_BINARY [TEST_ARGS...]" >&2
  exit 2
fi
out=$1
modules=$2
binary=$3
shift 3
. "$(cd "$(dirname "$0")/../.." && pwd)/qemu_guest.sh"

busybox=$(command -v busybox || true)
if [ -z "$busybox" ] || ! file -L "$busybox" 2>/dev/null | grep -q 'statically linked'; then
  # `file` may be missing; fall back to the Debian busybox-static path.
  [ -x /bin/busybox ] && busybox=/bin/busybox
fi
if [ -z "$busybox" ] || [ ! -x "$busybox" ]; then
  echo "make-initramfs: static busybox not found (apt-get install busybox-static)" >&2
  exit 1
fi

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/bin" "$root/dev" "$root/proc" "$root/sys" "$root/lib/modules"
cp "$busybox" "$root/bin/busybox"
cp "$binary" "$root/bin/capture-test"

# Dependency order (each module's "depends=" list comes before it).
order="mc rc-core cec videodev v4l2-dv-timings v4l2-tpg videobuf2-common
       videobuf2-memops videobuf2-v4l2 videobuf2-vmalloc videobuf2-dma-contig
       vivid"
# shellcheck disable=SC2086  # one word a module
guest_copy_modules "$modules" "$root/lib/modules" $order

# Test arguments are baked into /init (word-split; no spaces in them).
cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sys /sys
/bin/busybox mount -t devtmpfs dev /dev
for m in $(echo $order); do
  # One vivid instance with a video capture node only (node_types bit 0):
  # /dev/video0, and nothing else to render.
  args=
  [ \$m = vivid ] && args="n_devs=1 node_types=0x1"
  /bin/busybox insmod /lib/modules/\$m.ko \$args || echo "PIRFNAV_VIVID insmod \$m failed"
done
n=0
while [ ! -e /dev/video0 ] && [ \$n -lt 50 ]; do /bin/busybox sleep 0.1; n=\$((n + 1)); done
/bin/capture-test /dev/video0 $*
echo "PIRFNAV_VIVID_EXIT=\$?"
/bin/busybox poweroff -f
INIT
chmod 755 "$root/init"
(cd "$root" && find . | "$busybox" cpio -o -H newc 2>/dev/null) | gzip -1 > "$out"
