cmake_minimum_required(VERSION 3.22)
project(pirfnav VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PIRFNAV_BUILD_TESTS "Build the doctest suite" ON)
option(PIRFNAV_EIGEN_NO_MALLOC "Debug: build the core with EIGEN_RUNTIME_NO_MALLOC" OFF)
option(PIRFNAV_NATIVE "Tune for this CPU (-march=native); off for portable and cross builds" OFF)
option(PIRFNAV_WITH_V4L2 "V4L2 camera backend" ON)
option(PIRFNAV_WITH_LIBCAMERA "libcamera camera backend (off by itself when pkg-config finds no libcamera)" ON)
option(PIRFNAV_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer on everything built (GCC or clang); any finding aborts" OFF)
option(PIRFNAV_FUZZ "libFuzzer harnesses in tests/fuzz (clang only; implies PIRFNAV_SANITIZE)" OFF)
set(PIRFNAV_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder holding rtabmap-samples/ (used by the end-to-end test; skipped when absent)")

# Warnings and no exceptions for everything we compile; the OpenCV edge is
# the one place that re-enables exceptions (see lib/pirfnav/features).
set(PIRFNAV_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion)
set(PIRFNAV_NO_EXCEPTIONS -fno-exceptions)
if(PIRFNAV_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizers apply to every target, libraries included, so a bad access in
# the code under test is caught where it happens, not only in the tests.
# -fno-sanitize-recover: undefined behaviour fails the run instead of
# printing and carrying on. Uninstrumented system libraries (OpenCV,
# libjpeg, libpng) are still checked at their interceptors (memcpy & co).
if(PIRFNAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PIRFNAV_FUZZ needs clang (libFuzzer): "
                        "-DCMAKE_CXX_COMPILER=clang++ in a fresh build folder")
  endif()
  set(PIRFNAV_SANITIZE ON)
  # Coverage instrumentation for the mutator in the code under test; only
  # the harness executables link libFuzzer itself (-fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(PIRFNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
  # The allocation-counting tests forward to ASan's allocator, not glibc's
  # (tests/libc_alloc.h).
  add_compile_definitions(PIRFNAV_SANITIZE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
if(PIRFNAV_WITH_LIBCAMERA)
  pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
  if(NOT LIBCAMERA_FOUND)
    message(STATUS "libcamera not found by pkg-config (Debian: libcamera-dev): "
                   "building without the libcamera backend (PIRFNAV_WITH_LIBCAMERA off)")
    set(PIRFNAV_WITH_LIBCAMERA OFF)  # shadows the cache option for this configure
  endif()
endif()
include(cmake/Dependencies.cmake)

# Install and export: `cmake --install BUILD --prefix P` installs headers,
# libraries, apps, lib/cmake/pirfnav (find_package(pirfnav)) and
# lib/pkgconfig/pirfnav.pc; examples/embed uses either.
option(BUILD_SHARED_LIBS "Build the pirfnav libraries shared (default: static)" OFF)
include(cmake/PirfnavInstall.cmake)
if(BUILD_SHARED_LIBS AND NOT DEFINED CMAKE_INSTALL_RPATH)
  # Installed apps find the installed libraries beside them, wherever the
  # prefix is moved.
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

add_subdirectory(lib)
add_subdirectory(port)
add_subdirectory(apps)
include(cmake/PirfnavPackage.cmake)
if(PIRFNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PIRFNAV_FUZZ)
  enable_testing()  # also with PIRFNAV_BUILD_TESTS off: the fuzz.* tests
  add_subdirectory(tests/fuzz)
endif()
