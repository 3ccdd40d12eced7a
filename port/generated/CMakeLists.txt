# Generated image sequence with known revisits: lets pirfnav run without a
# dataset; panoramic colour frames along a street graph with junctions
# (panorama_route.h) for junction detection. Plain C++, no dependency beyond the port interface.
add_library(pirfnav_port_generated
  pirfnav/port/generated_source.cc
  pirfnav/port/panorama_route.cc
)
pirfnav_public_includes(pirfnav_port_generated PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port_generated PUBLIC pirfnav_port)
target_compile_options(pirfnav_port_generated PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
pirfnav_export_library(pirfnav_port_generated port_generated HEADERS ${CMAKE_CURRENT_SOURCE_DIR})
