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
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)
set(CMAKE_LIBRARY_ARCHITECTURE arm-linux-gnueabihf)
# 64-bit file offsets: without them readdir() fails with EOVERFLOW on ext4
# directories (64-bit hash cookies) under qemu-arm on a 64-bit kernel, and
# stat() on files past 2 GiB or with large inode numbers (NFS, big disks).
# Only off_t changes; no library this project calls takes one.
set(CMAKE_C_FLAGS_INIT "-D_FILE_OFFSET_BITS=64")
set(CMAKE_CXX_FLAGS_INIT "-D_FILE_OFFSET_BITS=64")

# Libraries: armhf only. The cross libc is in /usr/arm-linux-gnueabihf, the
# multiarch packages' libraries in /usr/lib/arm-linux-gnueabihf (a search path
# already under a root is used as it is; every other one, /usr/lib
# included, is re-rooted), so an x86-64 library is never picked.
set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf /usr/lib/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
# Headers and CMake package files: the host's too. Multi-arch -dev packages
# share /usr/include (libopencv-features2d-dev:armhf cannot be installed
# beside the amd64 one; its headers are the same files), and Eigen3Config
# (/usr/share/eigen3/cmake) and doctestConfig (/usr/lib/cmake/doctest) are
# header-only packages.
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# pkg-config (libjpeg, libturbojpeg): the armhf .pc files only, whatever the
# caller's environment says.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/arm-linux-gnueabihf/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")

# ctest (and doctest's test discovery at build time) runs the cross-built
# binaries under user-mode qemu. No -L sysroot: the binaries load the
# multiarch armhf libc and libraries from /lib and /usr/lib/arm-linux-gnueabihf
# like on a board (with -L /usr/arm-linux-gnueabihf a SIFT test hung: the
# cross loader mixed with the multiarch libc).
set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/qemu-arm)
