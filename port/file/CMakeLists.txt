# File-backed frame source: PGM/PPM (hand-written), JPEG (libjpeg-turbo's libjpeg API) and
# PNG (libpng) decoded into buffers set up once in Open().
add_library(pirfnav_port_file
  pirfnav/port/file_source.cc
  pirfnav/port/image_decoder.cc
  pirfnav/port/pnm_decoder.cc
)
pirfnav_public_includes(pirfnav_port_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The headers keep the libjpeg state opaque and never include png.h, so
# the codecs are private (CMake still links them into users: static lib).
target_link_libraries(pirfnav_port_file PUBLIC pirfnav_port)
pirfnav_private_dependency(pirfnav_port_file PkgConfig::JPEG jpeg)
pirfnav_private_dependency(pirfnav_port_file PNG::PNG png)
target_compile_options(pirfnav_port_file PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
pirfnav_export_library(pirfnav_port_file port_file HEADERS ${CMAKE_CURRENT_SOURCE_DIR})
