# Tests of lib/pirfnav/index (owned with it): compact kernels, the PIRF tree
# index, step 1 through the index against the exact search.
add_executable(test_index test_index.cc)
target_link_libraries(test_index PRIVATE pirfnav pirfnav_port_generated pirfnav_test_main)
target_compile_options(test_index PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_index)  # tests/CMakeLists.txt
doctest_discover_tests(test_index TEST_PREFIX "index.")
