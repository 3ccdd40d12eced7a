# pirfnav-onboard: the firmware-style app (README.md here). The loop,
# options, JSON lines and pacing are a library so that tests/onboard can
# unit-test them (and count their allocations) without a camera or SIFT.
find_package(Threads REQUIRED)

add_library(pirfnav_onboard STATIC
  json_line.cc
  onboard_loop.cc
  onboard_options.cc
  paced_source.cc
)
target_include_directories(pirfnav_onboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_onboard PUBLIC pirfnav pirfnav_port pirfnav_port_handoff pirfnav_port_stage Threads::Threads PRIVATE pirfnav_app_args)
target_compile_options(pirfnav_onboard PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

add_executable(pirfnav-onboard main.cc)
target_link_libraries(pirfnav-onboard PRIVATE
  pirfnav_onboard pirfnav_port_file pirfnav_port_generated)
target_compile_options(pirfnav-onboard PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
if(PIRFNAV_WITH_V4L2)
  target_link_libraries(pirfnav-onboard PRIVATE pirfnav_port_v4l2)
  target_compile_definitions(pirfnav-onboard PRIVATE PIRFNAV_HAVE_V4L2)
endif()
if(PIRFNAV_WITH_LIBCAMERA)
  target_link_libraries(pirfnav-onboard PRIVATE pirfnav_port_libcamera)
  target_compile_definitions(pirfnav-onboard PRIVATE PIRFNAV_HAVE_LIBCAMERA)
endif()
