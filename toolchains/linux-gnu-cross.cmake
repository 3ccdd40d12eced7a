# What the two Arm toolchain files share: how CMake and pkg-config find the
# target's libraries among Debian's multiarch packages, and the emulator
# that runs the cross-built tests. Included by aarch64-linux-gnu.cmake and
# arm-linux-gnueabihf.cmake after they set:
#   PIRFNAV_CROSS_TRIPLE  GNU triple, also the multiarch folder name
#   PIRFNAV_CROSS_ARCH    Debian architecture (arm64, armhf)
#   PIRFNAV_CROSS_QEMU    user-mode qemu binary (qemu-aarch64, qemu-arm)
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${PIRFNAV_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${PIRFNAV_CROSS_TRIPLE}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${PIRFNAV_CROSS_TRIPLE})

# Libraries: the target's only. The cross libc is in /usr/TRIPLE, the
# multiarch packages' libraries in /usr/lib/TRIPLE (a search path already
# under a root is used as it is; every other one, /usr/lib included, is
# re-rooted), so an x86-64 library is never picked.
set(CMAKE_FIND_ROOT_PATH /usr/${PIRFNAV_CROSS_TRIPLE} /usr/lib/${PIRFNAV_CROSS_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
# Headers and CMake package files: the host's too. Multi-arch -dev packages
# share /usr/include (libopencv-features2d-dev:ARCH cannot be installed
# beside the amd64 one; its headers are the same files), and Eigen3Config
# (/usr/share/eigen3/cmake) and doctestConfig (/usr/lib/cmake/doctest) are
# header-only packages.
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# pkg-config (libjpeg, libturbojpeg): the target's .pc files only,
# whatever the caller's environment says.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${PIRFNAV_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")

# ctest (and doctest's test discovery at build time) runs the cross-built
# binaries under user-mode qemu. No -L sysroot: the binaries load the
# target's multiarch libc and libraries from /lib and /usr/lib/TRIPLE like
# on a board (with -L /usr/TRIPLE a SIFT test hung on arm64: the cross
# loader mixed with the multiarch libc).
set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/${PIRFNAV_CROSS_QEMU})
