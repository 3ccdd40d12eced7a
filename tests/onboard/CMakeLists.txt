# Tests for apps/pirfnav-onboard.
#
# test_onboard_units : JSON lines, latency window, backoff, options, paced
#                      source, the loop (events, health, camera lost/back
#                      with a fake camera, stop flag) with a scripted
#                      processor.
# test_onboard_heap  : own executable (replaces the allocation functions):
#                      Run() allocates nothing, paced or not.
# test_onboard_app   : the real binary on the generated source (SIFT and
#                      all): JSON, memory line first, signals, drops under
#                      --fps, exit codes.
# rss_flat.sh        : resident memory at 1,000 and N frames (onboard.rss_flat
#                      runs a short version; see the script for the long one).
# Built with exceptions (doctest), unlike the app.
find_package(Threads REQUIRED)

add_executable(test_onboard_units test_onboard_units.cc)
target_link_libraries(test_onboard_units PRIVATE
  pirfnav_onboard pirfnav_port_generated pirfnav_test_main Threads::Threads)
target_compile_options(test_onboard_units PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_onboard_units TEST_PREFIX "onboard.")

add_executable(test_onboard_heap test_onboard_heap.cc)
target_include_directories(test_onboard_heap PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(test_onboard_heap PRIVATE
  pirfnav_onboard pirfnav_port_generated pirfnav_test_main Threads::Threads)
target_compile_options(test_onboard_heap PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_onboard_heap)  # tests/CMakeLists.txt
doctest_discover_tests(test_onboard_heap TEST_PREFIX "onboard.heap.")

# The app runs real SIFT: ~50x slower under qemu-user, and a cross-built
# binary cannot be exec'd without binfmt. Native builds only (the cross CI
# runs the unit and heap tests above).
if(NOT CMAKE_CROSSCOMPILING)
  add_executable(test_onboard_app test_onboard_app.cc)
  target_compile_definitions(test_onboard_app PRIVATE
    PIRFNAV_ONBOARD_EXE="$<TARGET_FILE:pirfnav-onboard>")
  target_link_libraries(test_onboard_app PRIVATE pirfnav_test_main)
  target_compile_options(test_onboard_app PRIVATE ${PIRFNAV_WARNINGS})
  add_dependencies(test_onboard_app pirfnav-onboard)
  doctest_discover_tests(test_onboard_app TEST_PREFIX "onboard.app." PROPERTIES TIMEOUT 300)

  # Resident memory flat over a generated run: 2,000 frames here (~25 s); the
  # 20,000-frame figure in apps/pirfnav-onboard/README.md is the same script
  # with its defaults.
  add_test(NAME onboard.rss_flat
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rss_flat.sh $<TARGET_FILE:pirfnav-onboard> 2000)
  # no-sanitizer: under ASan the 2,000 SIFT frames take about the whole
  # timeout (passed once alone, timed out beside other tests), and freed
  # memory waits in ASan's quarantine, so RSS there says little about ours.
  set_tests_properties(onboard.rss_flat PROPERTIES TIMEOUT 300 ENVIRONMENT "STEP=500"
                       LABELS no-sanitizer)

  # The soak of issue 4, short: a store for 60 places (a generated lap has
  # ~120) with forget_policy 3 and the index; every new place must be
  # stored (forgetting makes room) and RSS stay within 1 % of its value at
  # frame 1,000. The 100,000-frame run is the same script (README,
  # "Long-term operation: forgetting").
  add_test(NAME onboard.soak_forgetting
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rss_flat.sh $<TARGET_FILE:pirfnav-onboard> 3000 160 120
            --forget_policy 3 --pirf_index true --max_locations 60 --max_stored_pirfs 3000)
  # no-sanitizer: as rss_flat (ASan's quarantine says nothing about our RSS).
  set_tests_properties(onboard.soak_forgetting PROPERTIES TIMEOUT 600
    ENVIRONMENT "STEP=500;PCT_LIMIT=1;REQUIRE_ROOM=1" LABELS no-sanitizer)
endif()
