# Unit tests of the two-view geometric verifier (pirfnav/geometry), on
# synthetic two-camera scenes built in the test itself.
add_executable(test_geometry test_geometry.cc)
# Eigen: the scenes are built with it (the core links Eigen privately).
target_link_libraries(test_geometry PRIVATE pirfnav_core pirfnav_test_main Eigen3::Eigen)
target_compile_options(test_geometry PRIVATE ${PIRFNAV_WARNINGS})
# The prefix makes `ctest -R geometry` select exactly these tests.
doctest_discover_tests(test_geometry TEST_PREFIX "geometry.")
