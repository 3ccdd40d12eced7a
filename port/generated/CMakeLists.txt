# Generated image sequence with known revisits: lets pirfnav run without a
# dataset. Plain C++, no dependency beyond the port interface.
add_library(pirfnav_port_generated STATIC
  pirfnav/port/generated_source.cc
)
target_include_directories(pirfnav_port_generated PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port_generated PUBLIC pirfnav_port)
target_compile_options(pirfnav_port_generated PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
