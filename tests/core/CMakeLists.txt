# Unit tests of the core (tests/core is owned by the core test engineer).
#
# test_core  : every core component with hand-computed expectations.
# test_alloc : its own executable because it replaces the global allocation
#              functions (operator new/delete and malloc & co) to count them.

add_executable(test_core
  test_basics.cc
  test_config.cc
  test_search.cc
  test_pirf.cc
  test_map.cc
  test_decision.cc
  test_pipeline_runs.cc
  test_evaluation.cc
)
target_link_libraries(test_core PRIVATE pirfnav_core pirfnav_eval pirfnav_test_main)
target_compile_options(test_core PRIVATE ${PIRFNAV_WARNINGS})
# The prefix makes `ctest -R core` select exactly these tests.
doctest_discover_tests(test_core TEST_PREFIX "core.")

add_executable(test_alloc test_alloc.cc)
# Eigen: the case that checks the counter sees a dynamic matrix allocate
# (the core links Eigen privately).
target_link_libraries(test_alloc PRIVATE pirfnav_core pirfnav_features pirfnav_test_main Eigen3::Eigen)
target_compile_options(test_alloc PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_alloc)  # tests/CMakeLists.txt
# COST: start these first under ctest -j (minutes each under qemu-aarch64,
# where they would otherwise be scheduled last and run alone).
doctest_discover_tests(test_alloc TEST_PREFIX "alloc." PROPERTIES COST 100)

# The SIFT edge's own options (links OpenCV through pirfnav_features).
add_executable(test_features test_features.cc)
target_link_libraries(test_features PRIVATE pirfnav_core pirfnav_features pirfnav_test_main)
target_compile_options(test_features PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_features TEST_PREFIX "features.")
