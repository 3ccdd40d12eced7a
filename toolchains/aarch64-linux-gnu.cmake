# Cross build for 64-bit Arm Linux boards (Raspberry Pi 4/5, Jetson, i.MX8)
# on a Debian 12 x86-64 host, against Debian's multiarch arm64 packages.
# .ci/cross-arm64 installs them, builds, and runs the unit tests; by hand:
#   dpkg --add-architecture arm64 && apt-get update
#   apt-get install -y crossbuild-essential-arm64 qemu-user
#   apt-get install -y --no-remove --no-install-recommends \
#       libopencv-core-dev:arm64 libopencv-features2d406:arm64 \
#       libjpeg62-turbo-dev:arm64 libturbojpeg0-dev:arm64 libpng-dev:arm64
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=toolchains/aarch64-linux-gnu.cmake
#   cmake --build build-arm64 -j2 && ctest --test-dir build-arm64
# (plus the host's own packages, .ci/install-deps: the OpenCV headers of
# libopencv-features2d-dev, Eigen and doctest serve both architectures).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# Libraries: arm64 only. The cross libc is in /usr/aarch64-linux-gnu, the
# multiarch packages' libraries in /usr/lib/aarch64-linux-gnu (a search path
# already under a root is used as it is; every other one, /usr/lib
# included, is re-rooted), so an x86-64 library is never picked.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /usr/lib/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
# Headers and CMake package files: the host's too. Multi-arch -dev packages
# share /usr/include (libopencv-features2d-dev:arm64 cannot be installed
# beside the amd64 one; its headers are the same files), and Eigen3Config
# (/usr/share/eigen3/cmake) and doctestConfig (/usr/lib/cmake/doctest) are
# header-only packages.
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# pkg-config (libjpeg, libturbojpeg): the arm64 .pc files only, whatever the
# caller's environment says.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")

# ctest (and doctest's test discovery at build time) runs the cross-built
# binaries under user-mode qemu. No -L sysroot: the binaries load the
# multiarch arm64 libc and libraries from /lib and /usr/lib/aarch64-linux-gnu
# like on a board (with -L /usr/aarch64-linux-gnu a SIFT test hung: the
# cross loader mixed with the multiarch libc).
set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/qemu-aarch64)
