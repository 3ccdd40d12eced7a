# libcamera camera backend (Debian 12: libcamera 0.0.3, `pkg-config
# libcamera`). libcamera's headers need C++17 (we build C++20) and, as the
# platform notes found, compile with -fno-exceptions -fno-rtti; both are on
# here so that a dependency on either would not go unnoticed.
# The latest-frame handoff it uses (port/pirfnav/port/latest_frame_handoff.h)
# is plain C++ and available without libcamera as pirfnav_port_handoff (see
# port/CMakeLists.txt).
add_library(pirfnav_port_libcamera
  pirfnav/port/libcamera_options.cc
  pirfnav/port/libcamera_source.cc
)
pirfnav_public_includes(pirfnav_port_libcamera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port_libcamera PUBLIC pirfnav_port pirfnav_port_handoff)
pirfnav_private_dependency(pirfnav_port_libcamera PkgConfig::LIBCAMERA libcamera)
target_compile_options(pirfnav_port_libcamera PRIVATE
  ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS} -fno-rtti)
if(PIRFNAV_SANITIZE)
  # UBSan's vptr check needs the type info of every polymorphic class it
  # meets, and -fno-rtti emits none for LibcameraSource: users of this
  # backend (the onboard app, its tests) go without that one check.
  target_compile_options(pirfnav_port_libcamera PUBLIC -fno-sanitize=vptr)
endif()
pirfnav_export_library(pirfnav_port_libcamera port_libcamera HEADERS ${CMAKE_CURRENT_SOURCE_DIR})
