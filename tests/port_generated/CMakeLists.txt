# Generated sequence tests. OpenCV (SIFT) is linked here only, to check that
# the synthetic world is what the feature step needs; the library itself has
# no OpenCV dependency. Built with exceptions (OpenCV and the allocation
# counter need them), unlike the library.
add_executable(test_port_generated test_generated_source.cc)
target_link_libraries(test_port_generated PRIVATE pirfnav_port_generated pirfnav_opencv pirfnav_test_main)
target_compile_options(test_port_generated PRIVATE ${PIRFNAV_WARNINGS})
# Prefix so that `ctest -R port_generated` selects exactly these tests.
doctest_discover_tests(test_port_generated TEST_PREFIX "port_generated/")
