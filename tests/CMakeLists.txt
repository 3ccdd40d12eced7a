find_package(doctest REQUIRED)
include(${doctest_DIR}/doctest.cmake)

# Each area has its own test folder and CMakeLists (owned separately).
add_subdirectory(port_file)
add_subdirectory(port_generated)
add_subdirectory(core)
add_subdirectory(e2e)
if(PIRFNAV_WITH_V4L2)
  add_subdirectory(port_v4l2)
endif()
if(PIRFNAV_WITH_LIBCAMERA)
  add_subdirectory(port_libcamera)
endif()
