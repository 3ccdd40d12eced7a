# V4L2 camera backend: memory-mapped streaming from /dev/videoN. Every
# system call goes through V4l2Syscalls, so tests/port_v4l2 runs the whole
# backend against a scripted fake device. MJPEG frames are decoded by the
# file port's ImageDecoder (libjpeg-turbo), not by a second decoder.
include(CheckIncludeFileCXX)
check_include_file_cxx(linux/videodev2.h PIRFNAV_HAVE_VIDEODEV2_H)
if(NOT PIRFNAV_HAVE_VIDEODEV2_H)
  message(FATAL_ERROR "linux/videodev2.h not found (Debian: linux-libc-dev); "
                      "configure with -DPIRFNAV_WITH_V4L2=OFF to build without the V4L2 backend")
endif()

add_library(pirfnav_port_v4l2
  pirfnav/port/v4l2_source.cc
  pirfnav/port/v4l2_syscalls.cc
)
pirfnav_public_includes(pirfnav_port_v4l2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port_v4l2 PUBLIC pirfnav_port pirfnav_port_file)
target_compile_options(pirfnav_port_v4l2 PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
pirfnav_export_library(pirfnav_port_v4l2 port_v4l2 HEADERS ${CMAKE_CURRENT_SOURCE_DIR})
