# Tests for port/libcamera.
#
# test_port_libcamera        : the latest-frame handoff (order, drops,
#                              conservation, two threads) and the camera-free
#                              parts of the backend (selector, formats,
#                              option ranges, calls before Open()).
# test_port_libcamera_heap   : own executable (replaces the allocation
#                              functions): the handoff never allocates.
# test_port_libcamera_camera : a real camera through libcamera; exits 77
#                              (skipped) when the camera manager lists none,
#                              as on this machine and in CI.
# vimc/                      : the same backend on a real pipeline: libcamera's
#                              vimc pipeline handler and the kernel's vimc
#                              driver in a qemu guest (port_libcamera.vimc,
#                              see vimc/run-vimc-test.sh).
# Built with exceptions (doctest), unlike the library.
find_package(Threads REQUIRED)

add_executable(test_port_libcamera test_handoff.cc test_libcamera_options.cc)
target_link_libraries(test_port_libcamera PRIVATE
  pirfnav_port_libcamera pirfnav_test_main Threads::Threads)
target_compile_options(test_port_libcamera PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_port_libcamera TEST_PREFIX "port_libcamera.")

add_executable(test_port_libcamera_heap test_handoff_heap.cc)
target_include_directories(test_port_libcamera_heap PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_port_libcamera_heap PRIVATE
  pirfnav_port_handoff pirfnav_test_main Threads::Threads)
target_compile_options(test_port_libcamera_heap PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_port_libcamera_heap)  # tests/CMakeLists.txt
doctest_discover_tests(test_port_libcamera_heap TEST_PREFIX "port_libcamera.heap.")

add_executable(test_port_libcamera_camera test_libcamera_camera.cc)
target_link_libraries(test_port_libcamera_camera PRIVATE pirfnav_port_libcamera)
target_compile_options(test_port_libcamera_camera PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
add_test(NAME port_libcamera.camera COMMAND test_port_libcamera_camera)
set_tests_properties(port_libcamera.camera PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
add_subdirectory(vimc)
