# The feature stage: reading, decoding and SIFT of the next frame on a
# thread of their own beside the core (pirfnav/port/feature_stage.h).
add_library(pirfnav_port_stage pirfnav/port/feature_stage.cc)
pirfnav_public_includes(pirfnav_port_stage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_port_stage PUBLIC pirfnav_port pirfnav_features Threads::Threads)
target_compile_options(pirfnav_port_stage PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
pirfnav_export_library(pirfnav_port_stage port_stage HEADERS ${CMAKE_CURRENT_SOURCE_DIR})
