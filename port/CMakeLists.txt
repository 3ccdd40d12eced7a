# Frame sources: one interface (pirfnav/port/frame_source.h), one folder and
# one target per backend.
add_library(pirfnav_port INTERFACE)
pirfnav_public_includes(pirfnav_port INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port INTERFACE pirfnav_core)
# port/pirfnav/port/*.h (this interface, the handoff, luma) are installed
# with it; each backend installs its own headers.
pirfnav_export_library(pirfnav_port port HEADERS ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(file)
add_subdirectory(generated)
if(PIRFNAV_WITH_V4L2)
  add_subdirectory(v4l2)
endif()

# Latest-frame handoff between two threads (header-only, plain C++, beside
# the interface it serves): the libcamera backend hands camera buffers
# through it and pirfnav-onboard paces file and generated sources with it,
# so it exists with or without libcamera.
add_library(pirfnav_port_handoff INTERFACE)
pirfnav_public_includes(pirfnav_port_handoff INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
# Its users run two threads (std::mutex, std::condition_variable).
find_package(Threads REQUIRED)
target_link_libraries(pirfnav_port_handoff INTERFACE Threads::Threads)
pirfnav_export_library(pirfnav_port_handoff port_handoff)
add_subdirectory(stage)
if(PIRFNAV_WITH_LIBCAMERA)
  add_subdirectory(libcamera)
endif()
