#!/bin/sh
# Builds examples/embed/main.cc with pkg-config instead of CMake:
#   PKG_CONFIG_PATH=P/lib/pkgconfig examples/embed/pkgconfig/build.sh OUT [CXX]
# CXX defaults to $CXX, then g++ (aarch64-linux-gnu-g++ for arm64; give
# pkg-config the target's .pc files then: PKG_CONFIG_LIBDIR). The headers
# need C++20, which the .pc file cannot ask for. The rpath lets a shared
# build run from a prefix outside the loader's path.
set -eu
out=$1
cxx=${2:-${CXX:-g++}}
src=$(dirname "$0")/../main.cc
libdir=$(pkg-config --variable=libdir pirfnav)
# shellcheck disable=SC2046  # word splitting of the flags is intended
exec $cxx -std=c++20 -O2 -o "$out" "$src" $(pkg-config --cflags --libs pirfnav) -Wl,-rpath,"$libdir"
