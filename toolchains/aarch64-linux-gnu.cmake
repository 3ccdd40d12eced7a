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
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(PIRFNAV_CROSS_TRIPLE aarch64-linux-gnu)
set(PIRFNAV_CROSS_ARCH arm64)
set(PIRFNAV_CROSS_QEMU qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/linux-gnu-cross.cmake)
