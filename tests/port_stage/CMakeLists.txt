# The feature stage: worker threads that read and describe frames for the
# core, checked against the one-thread path.
add_executable(test_port_stage test_feature_stage.cc)
target_link_libraries(test_port_stage PRIVATE pirfnav_port_stage pirfnav_test_main)
target_compile_options(test_port_stage PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_port_stage TEST_PREFIX "port_stage/")
