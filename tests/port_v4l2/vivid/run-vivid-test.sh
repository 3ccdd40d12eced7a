#!/bin/sh
# CTest driver of the real-kernel V4L2 test: boots Debian's stock kernel
# under qemu-system-x86_64 (TCG, no KVM needed) with the vivid virtual
# camera and runs the statically linked capture test as the guest's /init
# program (see make-initramfs.sh, vivid_capture.cc).
#
#   run-vivid-test.sh CAPTURE_BINARY CACHE_DIR [TEST_ARGS...]
#
# The kernel package is fetched with `apt-get download` on first use and
# cached (extracted) in CACHE_DIR, inside the build tree: nothing
# downloaded is committed. Set PIRFNAV_VIVID_KERNEL_DEB to a local
# linux-image-*-amd64 .deb to skip the download.
#
# Exit: 0 pass, 1 fail, 77 (skip) only when qemu-system-x86_64 is missing.
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 CAPTURE_BINARY CACHE_DIR [TEST_ARGS...]" >&2
  exit 2
fi
binary=$1
cache=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
. "$here/../../qemu_guest.sh"

guest_require_qemu

mkdir -p "$cache"
kernel_dir="$cache/kernel"
if [ ! -f "$kernel_dir/ok" ]; then
  rm -rf "$kernel_dir"
  mkdir -p "$kernel_dir"
  deb=${PIRFNAV_VIVID_KERNEL_DEB:-}
  if [ -z "$deb" ]; then
    # The metapackage names the current kernel image package.
    pkg=$(apt-cache depends linux-image-amd64 2>/dev/null |
          sed -n 's/^ *Depends: \(linux-image-[0-9][^ ]*-amd64\)$/\1/p' | head -n 1)
    if [ -z "$pkg" ]; then
      echo "FAIL: cannot resolve linux-image-amd64 (run apt-get update)" >&2
      exit 1
    fi
    echo "fetching $pkg"
    # apt's _apt user must be able to write where it downloads.
    dl=$(mktemp -d)
    chmod 777 "$dl"
    (cd "$dl" && apt-get download -q "$pkg") || {
      echo "FAIL: apt-get download $pkg failed" >&2
      rm -rf "$dl"
      exit 1
    }
    deb=$(ls "$dl"/*.deb)
  fi
  echo "extracting $(basename "$deb")"
  dpkg-deb --fsys-tarfile "$deb" |
    tar -x -C "$kernel_dir" --wildcards './boot/vmlinuz-*' \
        './lib/modules/*/kernel/drivers/media/*'
  [ -n "${dl:-}" ] && rm -rf "$dl"
  touch "$kernel_dir/ok"
fi
vmlinuz=$(ls "$kernel_dir"/boot/vmlinuz-* | head -n 1)
media=$(ls -d "$kernel_dir"/lib/modules/*/kernel/drivers/media | head -n 1)

initrd="$cache/initrd.gz"
"$here/make-initramfs.sh" "$initrd" "$media" "$binary" "$@"

log="$cache/console.log"
echo "booting $(basename "$vmlinuz") with vivid (console log: $log)"
guest_boot "$vmlinuz" "$initrd" "$log" VIVID
echo "PASS"
