# Junction detection (lib/pirfnav/junction), the panoramic route it is
# measured on (port/generated: panorama_route.h), the event scoring of
# pirfnav-junctions and the junction partition of pirfnav-places.
add_executable(test_junction test_junction.cc)
target_link_libraries(test_junction PRIVATE
  pirfnav_core pirfnav_port_generated pirfnav_junction_eval pirfnav_place_labels pirfnav_test_main)
target_compile_options(test_junction PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_junction TEST_PREFIX "junction.")

# Detect() after Init takes no heap (its own executable: it replaces the
# global allocation functions; tests/alloc_count.h).
add_executable(test_junction_alloc test_junction_alloc.cc)
target_link_libraries(test_junction_alloc PRIVATE pirfnav_core pirfnav_port_generated pirfnav_test_main)
target_compile_options(test_junction_alloc PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_junction_alloc)  # tests/CMakeLists.txt
doctest_discover_tests(test_junction_alloc TEST_PREFIX "junction.")
