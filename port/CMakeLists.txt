# Frame sources: one interface (pirfnav/port/frame_source.h), one folder and
# one target per backend.
add_library(pirfnav_port INTERFACE)
target_include_directories(pirfnav_port INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port INTERFACE pirfnav_core)

add_subdirectory(file)
add_subdirectory(generated)
if(PIRFNAV_WITH_V4L2)
  add_subdirectory(v4l2)
endif()

# Latest-frame handoff between two threads (header-only, plain C++). It
# lives with the libcamera backend, its first user, and is also what
# pirfnav-onboard paces file and generated sources with, so it exists with
# or without libcamera.
add_library(pirfnav_port_handoff INTERFACE)
target_include_directories(pirfnav_port_handoff INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/libcamera)
if(PIRFNAV_WITH_LIBCAMERA)
  add_subdirectory(libcamera)
endif()
