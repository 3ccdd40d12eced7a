# Cross build for 32-bit Arm Linux boards (Debian armhf: ARMv7-A, VFPv3-D16,
# hard float, Thumb-2; no NEON unless asked for, e.g. for a Pi 2-4 on a
# 32-bit OS: -DCMAKE_CXX_FLAGS="-mcpu=cortex-a7 -mfpu=neon-vfpv4") on a
# Debian 12 x86-64 host, against Debian's multiarch armhf packages. The
# counterpart of aarch64-linux-gnu.cmake (see its notes); not part of CI:
#   dpkg --add-architecture armhf && apt-get update
#   apt-get install -y crossbuild-essential-armhf qemu-user
#   apt-get install -y --no-remove --no-install-recommends \
#       libopencv-core-dev:armhf libopencv-features2d406:armhf \
#       libjpeg62-turbo-dev:armhf libturbojpeg0-dev:armhf libpng-dev:armhf \
#       libcamera-dev:armhf
#   cmake -S . -B build-armhf -DCMAKE_TOOLCHAIN_FILE=toolchains/arm-linux-gnueabihf.cmake
#   cmake --build build-armhf -j2 && ctest --test-dir build-armhf -R ... -E ...
#     (the same test patterns as .ci/cross-arm64)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(PIRFNAV_CROSS_TRIPLE arm-linux-gnueabihf)
set(PIRFNAV_CROSS_ARCH armhf)
set(PIRFNAV_CROSS_QEMU qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/linux-gnu-cross.cmake)
# 64-bit file offsets: without them readdir() fails with EOVERFLOW on ext4
# directories (64-bit hash cookies) under qemu-arm on a 64-bit kernel, and
# stat() on files past 2 GiB or with large inode numbers (NFS, big disks).
# Only off_t changes; no library this project calls takes one.
set(CMAKE_C_FLAGS_INIT "-D_FILE_OFFSET_BITS=64")
set(CMAKE_CXX_FLAGS_INIT "-D_FILE_OFFSET_BITS=64")
