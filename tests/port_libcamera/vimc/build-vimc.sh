#!/bin/sh
# Debian 12's kernel does not build vimc (CONFIG_VIDEO_VIMC is not set in
# linux-image-*-amd64's config, unlike vivid), so the test builds it: the
# driver's source from Debian's linux-source package, compiled as an
# out-of-tree module against Debian's linux-headers of the very kernel the
# guest boots (same version: vermagic and symbol CRCs match, the media core
# modules it needs are the stock ones). Unsigned, it loads with a taint
# ("module verification failed"), which an emulated machine without Secure
# Boot allows.
#
#   build-vimc.sh CACHE_DIR
#
# Leaves CACHE_DIR/kernel/boot/vmlinuz-*, CACHE_DIR/kernel/lib/modules/*/
# kernel/drivers/media and CACHE_DIR/vimc/vimc.ko, and CACHE_DIR/ok once
# done. The packages (image, headers, kbuild, source: ~225 MB) are fetched
# with `apt-get download` into CACHE_DIR/debs (nothing downloaded is
# committed; removed once unpacked), or taken from PIRFNAV_VIMC_DEBS, a
# directory that holds them.
#
# Exit: 0 done, 1 failure, 77 a tool the build needs is missing.
set -eu
if [ $# -ne 1 ]; then
  echo "usage: $0 CACHE_DIR" >&2
  exit 2
fi
cache=$1
[ -f "$cache/ok" ] && exit 0
for tool in make gcc xz dpkg-deb apt-get; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "SKIP: $tool not found (needed to build vimc.ko)"
    exit 77
  fi
done

# The metapackage names the current kernel image package; everything else
# is taken at that package's version.
image=$(apt-cache depends linux-image-amd64 2>/dev/null |
        sed -n 's/^ *Depends: \(linux-image-[0-9][^ ]*-amd64\)$/\1/p' | head -n 1)
if [ -z "$image" ]; then
  echo "FAIL: cannot resolve linux-image-amd64 (run apt-get update)" >&2
  exit 1
fi
abi=${image#linux-image-}
abi=${abi%-amd64}                                  # 6.1.0-58
version=$(apt-cache show --no-all-versions "$image" | sed -n 's/^Version: //p' | head -n 1)
series=$(echo "$abi" | cut -d. -f1-2)              # 6.1
pkgs="$image=$version linux-headers-$abi-amd64=$version linux-headers-$abi-common=$version
      linux-kbuild-$series=$version linux-source-$series=$version"

debs=${PIRFNAV_VIMC_DEBS:-$cache/debs}
mkdir -p "$debs"
for p in $pkgs; do
  name=${p%%=*}
  if ! ls "$debs/${name}_"*.deb >/dev/null 2>&1; then
    echo "fetching $p"
    # apt's _apt user must be able to write where it downloads.
    chmod 777 "$debs"
    (cd "$debs" && apt-get download -q "$p") || {
      echo "FAIL: apt-get download $p failed" >&2
      exit 1
    }
  fi
done
deb() { ls "$debs/${1}_"*.deb | head -n 1; }

rm -rf "$cache/kernel" "$cache/tree" "$cache/vimc"
mkdir -p "$cache/kernel" "$cache/tree"
echo "extracting $(basename "$(deb "$image")")"
dpkg-deb --fsys-tarfile "$(deb "$image")" |
  tar -x -C "$cache/kernel" --wildcards './boot/vmlinuz-*' './lib/modules/*/kernel/drivers/media/*'
# The headers and kbuild trees, unpacked side by side (their symlinks to
# each other are relative); the amd64 Makefile's absolute include of the
# common tree is pointed at the unpacked one.
for p in linux-headers-$abi-amd64 linux-headers-$abi-common linux-kbuild-$series; do
  dpkg-deb -x "$(deb "$p")" "$cache/tree"
done
headers=$cache/tree/usr/src/linux-headers-$abi-amd64
sed -i "s|^include /usr/src/|include $(cd "$cache/tree" && pwd)/usr/src/|" "$headers/Makefile"
echo "extracting drivers/media/test-drivers/vimc from linux-source-$series"
dpkg-deb --fsys-tarfile "$(deb "linux-source-$series")" |
  tar -xO "./usr/src/linux-source-$series.tar.xz" | xz -dc |
  tar -x -C "$cache/tree" --wildcards "linux-source-$series/drivers/media/test-drivers/vimc/*"
mv "$cache/tree/linux-source-$series/drivers/media/test-drivers/vimc" "$cache/vimc"
echo "building vimc.ko for $abi-amd64"
make -s -C "$headers" M="$(cd "$cache/vimc" && pwd)" CONFIG_VIDEO_VIMC=m modules
[ -f "$cache/vimc/vimc.ko" ] || { echo "FAIL: vimc.ko not built" >&2; exit 1; }
rm -rf "$cache/tree"
# What is needed is unpacked: the ~225 MB of packages go (unless they are
# PIRFNAV_VIMC_DEBS's).
[ -z "${PIRFNAV_VIMC_DEBS:-}" ] && rm -rf "$cache/debs"
touch "$cache/ok"
