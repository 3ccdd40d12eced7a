# The installed package, used the way a user would: install this build
# tree into a prefix under the build folder once (fixture), then build
# examples/embed against it with find_package and with pkg-config, and run
# it on input that needs no ../shared data (see embed_test.cmake).
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(driver ${CMAKE_CURRENT_SOURCE_DIR}/embed_test.cmake)
set(common -DBUILD_DIR=${CMAKE_BINARY_DIR} -DPREFIX=${prefix}
    -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/examples/embed
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
    -DLIBDIR=${CMAKE_INSTALL_LIBDIR} -DCXX=${CMAKE_CXX_COMPILER}
    "-DTOOLCHAIN_FILE=${CMAKE_TOOLCHAIN_FILE}"
    "-DEMULATOR=${CMAKE_CROSSCOMPILING_EMULATOR}")

add_test(NAME install.prefix COMMAND ${CMAKE_COMMAND} ${common} -DMODE=install -P ${driver})
add_test(NAME install.embed_cmake COMMAND ${CMAKE_COMMAND} ${common} -DMODE=cmake -P ${driver})
add_test(NAME install.embed_pkgconfig COMMAND ${CMAKE_COMMAND} ${common} -DMODE=pkgconfig -P ${driver})
set_tests_properties(install.prefix PROPERTIES
  FIXTURES_SETUP pirfnav_installed TIMEOUT 300 COST 5 LABELS "no-sanitizer;no-emulator")
# Each: configure + compile one file (~15 s), then SIFT on 85 + 40 small frames.
set_tests_properties(install.embed_cmake install.embed_pkgconfig PROPERTIES
  FIXTURES_REQUIRED pirfnav_installed TIMEOUT 600 COST 30
  # Under ASan the example's own build is not instrumented, but the
  # installed libraries are: leave these to the plain builds. Cross builds
  # run embed_test.cmake from .ci/cross-arm64 instead (one cheap input).
  LABELS "no-sanitizer;no-emulator")
