# Tests for port/v4l2, all on the host against a scripted fake device
# (fake_v4l2_device.h) behind the V4l2Syscalls seam.
#
# test_port_v4l2      : capture sequence, formats, negotiation, errors,
#                       unplug/replug.
# test_port_v4l2_heap : its own executable because it replaces the global
#                       allocation functions to count them.
# TurboJPEG is linked directly: the tests make their MJPEG frames with
# tjCompress2 (and libjpeg's compressor for restart markers,
# tests/jpeg_encode.h). Built with exceptions (doctest), unlike the library.
add_library(pirfnav_fake_v4l2 STATIC fake_v4l2_device.cc)
target_include_directories(pirfnav_fake_v4l2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_fake_v4l2 PUBLIC pirfnav_port_v4l2)
target_compile_options(pirfnav_fake_v4l2 PRIVATE ${PIRFNAV_WARNINGS})

add_executable(test_port_v4l2 test_v4l2_source.cc)
target_link_libraries(test_port_v4l2 PRIVATE
  pirfnav_fake_v4l2 pirfnav_test_main PkgConfig::TURBOJPEG)
target_compile_options(test_port_v4l2 PRIVATE ${PIRFNAV_WARNINGS})
# The prefix makes `ctest -R port_v4l2` select exactly these tests.
doctest_discover_tests(test_port_v4l2 TEST_PREFIX "port_v4l2.")

add_executable(test_port_v4l2_heap test_v4l2_heap.cc)
target_include_directories(test_port_v4l2_heap PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # jpeg_encode.h
target_link_libraries(test_port_v4l2_heap PRIVATE
  pirfnav_fake_v4l2 pirfnav_test_main PkgConfig::TURBOJPEG PkgConfig::JPEG)
target_compile_options(test_port_v4l2_heap PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_port_v4l2_heap)  # tests/CMakeLists.txt
doctest_discover_tests(test_port_v4l2_heap TEST_PREFIX "port_v4l2.")
add_subdirectory(vivid)
