# Long-term operation: usefulness scores, forgetting policies, model update
# (lib/pirfnav/map/forgetting.h).
add_executable(test_forgetting test_forgetting.cc)
target_link_libraries(test_forgetting PRIVATE pirfnav_core pirfnav_test_main)
target_compile_options(test_forgetting PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_forgetting TEST_PREFIX "forgetting.")
