# Driver of the install.* tests (tests/install/CMakeLists.txt), also run by
# hand and by .ci/cross-arm64:
#   cmake -DMODE=install|cmake|pkgconfig -DBUILD_DIR=B -DPREFIX=P
#         -DEXAMPLE_DIR=examples/embed -DWORK_DIR=W [-DLIBDIR=lib] [-DCXX=g++]
#         [-DTOOLCHAIN_FILE=f -DEMULATOR=qemu-aarch64] [-DINPUTS=generated;folder]
#         [-DWRITE_FRAMES=OFF]
#         -P embed_test.cmake
#   install    cmake --install B --prefix P.installed, check that the
#              package files (.pc, lib/cmake/pirfnav) name no absolute path,
#              then move P.installed to P (both emptied first): everything
#              below uses the moved copy, so a path of the install baked in
#              anywhere fails. Check that headers, libraries, apps and
#              package files are there, and
#              write W/frames/ with the installed pirfnav-run: 40 PGM frames
#              of the generated route (its first 20 and the last 20 of the
#              lap, which comes back round to them), so the folder input
#              needs no dataset
#              (not with WRITE_FRAMES=OFF)
#   cmake      build examples/embed with find_package(pirfnav), CMAKE_PREFIX_PATH=P
#   pkgconfig  build examples/embed/main.cc with `pkg-config --cflags --libs
#              pirfnav`, PKG_CONFIG_PATH=P/LIBDIR/pkgconfig
# then run the example on each of INPUTS (default both: "generated", the
# raw-luma path, and "folder", the file port on W/frames) and fail unless it
# exits 0 and prints a loop closure.
cmake_minimum_required(VERSION 3.22)
foreach(var MODE BUILD_DIR PREFIX EXAMPLE_DIR WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "embed_test.cmake: -D${var}=... missing")
  endif()
endforeach()
if(NOT LIBDIR)
  set(LIBDIR lib)
endif()
if(NOT DEFINED INPUTS)
  set(INPUTS generated folder)
endif()
set(frames ${WORK_DIR}/frames)

# Runs a command, fails the test with its output unless it exits 0.
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

if(MODE STREQUAL "install")
  # Relocatable: installed into one folder, used from another. The package
  # files may name no absolute path (of the install, the build, this
  # machine's libraries): everything they point at is relative to where
  # they lie, or found again by name on the user's machine.
  set(installed ${PREFIX}.installed)
  file(REMOVE_RECURSE ${PREFIX} ${installed} ${frames})
  run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${installed})
  file(GLOB package_files ${installed}/${LIBDIR}/pkgconfig/*.pc
                          ${installed}/${LIBDIR}/cmake/pirfnav/*.cmake)
  if(NOT package_files)
    message(FATAL_ERROR "no package files under ${installed}/${LIBDIR}")
  endif()
  foreach(f IN LISTS package_files)
    file(READ ${f} text)
    string(REGEX REPLACE "(^|\n)[ \t]*#[^\n]*" "\\1" text "${text}")  # comments
    # A path starts a word, a value or a -I/-L flag ("/" alone is CMake's
    # test for an install at the root).
    string(REGEX MATCH "(^|[\n \t;\"'=:(]|-[IL])/[A-Za-z0-9_.][^\n \t;\")]*" hit "${text}")
    if(hit)
      message(FATAL_ERROR "${f} names an absolute path: ${hit}")
    endif()
  endforeach()
  file(RENAME ${installed} ${PREFIX})
  foreach(f include/pirfnav/pirfnav.h include/pirfnav/pipeline.h
            include/pirfnav/core/status.h include/pirfnav/port/frame_source.h
            include/pirfnav/port/file_source.h include/pirfnav/port/generated_source.h
            ${LIBDIR}/cmake/pirfnav/pirfnavConfig.cmake
            ${LIBDIR}/cmake/pirfnav/pirfnavConfigVersion.cmake
            ${LIBDIR}/cmake/pirfnav/pirfnavTargets.cmake
            ${LIBDIR}/pkgconfig/pirfnav.pc
            bin/pirfnav-run bin/pirfnav-bench bin/pirfnav-onboard
            bin/pirfnav-places bin/pirfnav-map-bench bin/pirfnav-junctions)
    if(NOT EXISTS ${PREFIX}/${f})
      message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
    endif()
  endforeach()
  file(GLOB libs ${PREFIX}/${LIBDIR}/libpirfnav_core.*)
  if(NOT libs)
    message(FATAL_ERROR "not installed: ${PREFIX}/${LIBDIR}/libpirfnav_core.{a,so}")
  endif()
  # The installed app runs from the prefix (shared builds: its rpath) ...
  run("installed pirfnav-run --help" ${EMULATOR} ${PREFIX}/bin/pirfnav-run --help)
  if(DEFINED WRITE_FRAMES AND NOT WRITE_FRAMES)
    return()  # no folder input wanted (cross builds: rendering is slow emulated)
  endif()
  # ... and writes the folder input.
  run("pirfnav-run --write-generated" ${EMULATOR} ${PREFIX}/bin/pirfnav-run
      --write-generated ${WORK_DIR}/generated --generated-laps 1)
  file(MAKE_DIRECTORY ${frames})
  foreach(frame 0000 0001 0002 0003 0004 0005 0006 0007 0008 0009
                0010 0011 0012 0013 0014 0015 0016 0017 0018 0019)
    # Lap 1 closes: its last frames (up to 119) come back round to its
    # first ones. Both runs, in order (the file port sorts names naturally).
    math(EXPR back "${frame} + 100")
    file(COPY ${WORK_DIR}/generated/${frame}.pgm ${WORK_DIR}/generated/0${back}.pgm
         DESTINATION ${frames})
  endforeach()
  file(REMOVE_RECURSE ${WORK_DIR}/generated)
  message(STATUS "installed into ${installed}, moved to ${PREFIX}; 40 frames in ${frames}")
  return()
endif()

set(exe ${WORK_DIR}/embed-${MODE}/embed)
if(MODE STREQUAL "cmake")
  set(toolchain "")
  if(TOOLCHAIN_FILE)
    set(toolchain -DCMAKE_TOOLCHAIN_FILE=${TOOLCHAIN_FILE})
  endif()
  file(REMOVE_RECURSE ${WORK_DIR}/embed-cmake)
  run("configure examples/embed" ${CMAKE_COMMAND} -S ${EXAMPLE_DIR} -B ${WORK_DIR}/embed-cmake
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX} ${toolchain})
  run("build examples/embed" ${CMAKE_COMMAND} --build ${WORK_DIR}/embed-cmake)
elseif(MODE STREQUAL "pkgconfig")
  if(NOT CXX)
    set(CXX g++)
  endif()
  file(REMOVE_RECURSE ${WORK_DIR}/embed-pkgconfig)
  file(MAKE_DIRECTORY ${WORK_DIR}/embed-pkgconfig)
  set(ENV{PKG_CONFIG_PATH} ${PREFIX}/${LIBDIR}/pkgconfig)
  run("pkg-config build of examples/embed" sh ${EXAMPLE_DIR}/pkgconfig/build.sh ${exe} ${CXX})
else()
  message(FATAL_ERROR "embed_test.cmake: MODE=${MODE}: install, cmake or pkgconfig")
endif()

foreach(input IN LISTS INPUTS)
  if(input STREQUAL "folder")
    run("embed ${frames}" ${EMULATOR} ${exe} ${frames})
  else()
    run("embed (generated)" ${EMULATOR} ${exe})
  endif()
  message(STATUS "embed ${input}:\n${run_output}")
  if(NOT run_output MATCHES "loop closure with frame")
    message(FATAL_ERROR "embed ${input}: no loop closure printed")
  endif()
endforeach()
