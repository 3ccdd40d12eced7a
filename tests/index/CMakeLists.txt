# Tests of lib/pirfnav/index (owned with it): compact kernels, the PIRF tree
# index, step 1 through the index against the exact search.
add_executable(test_index test_index.cc)
target_link_libraries(test_index PRIVATE pirfnav pirfnav_port_generated pirfnav_test_main)
target_compile_options(test_index PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_index)  # tests/CMakeLists.txt
# SIFT of the generated sequence once per ctest run (fixture index.sift_cache),
# read by the other entries through PIRFNAV_SIFT_CACHE (generated_sift.h).
set(sift_cache ENVIRONMENT PIRFNAV_SIFT_CACHE=${CMAKE_CURRENT_BINARY_DIR}/generated.sift)
add_executable(index_sift_cache index_sift_cache.cc)
target_link_libraries(index_sift_cache PRIVATE pirfnav pirfnav_port_generated)
target_compile_options(index_sift_cache PRIVATE ${PIRFNAV_WARNINGS})
add_test(NAME index.sift_cache COMMAND index_sift_cache)
set_tests_properties(index.sift_cache PROPERTIES ${sift_cache} FIXTURES_SETUP index_sift
                     COST 50)
doctest_discover_tests(test_index TEST_PREFIX "index."
                       PROPERTIES ${sift_cache} FIXTURES_REQUIRED index_sift)
if(PIRFNAV_SANITIZE)
  # The kernels left out of the sanitizers' per-element instrumentation
  # (pirfnav/core/checked_range.h) must still catch an out-of-range or
  # misaligned access: each bad call must die with the finding.
  add_executable(index_range_check range_check.cc)
  target_link_libraries(index_range_check PRIVATE pirfnav)
  target_compile_options(index_range_check PRIVATE ${PIRFNAV_WARNINGS})
  foreach(mode gather subset gemm misaligned)
    add_test(NAME index.range_check.${mode} COMMAND index_range_check ${mode})
  endforeach()
  set_tests_properties(index.range_check.gather index.range_check.subset index.range_check.gemm
                       PROPERTIES PASS_REGULAR_EXPRESSION "unaddressable memory|heap-buffer-overflow")
  set_tests_properties(index.range_check.misaligned
                       PROPERTIES PASS_REGULAR_EXPRESSION "misaligned pointer|misaligned address")
  add_test(NAME index.range_check.ok COMMAND index_range_check ok)
  set_tests_properties(index.range_check.ok PROPERTIES PASS_REGULAR_EXPRESSION "ok: all calls returned")
endif()
