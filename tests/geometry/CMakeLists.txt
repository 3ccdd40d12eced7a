# Unit tests of the two-view geometric verifier (pirfnav/geometry), on
# synthetic two-camera scenes built in the test itself.
add_executable(test_geometry test_geometry.cc)
# Eigen: the scenes are built with it (the core links Eigen privately).
target_link_libraries(test_geometry PRIVATE pirfnav_core pirfnav_test_main Eigen3::Eigen)
target_compile_options(test_geometry PRIVATE ${PIRFNAV_WARNINGS})
# The prefix makes `ctest -R geometry` select exactly these tests. COST:
# started early under ctest -j, after the alloc.* counts (COST 100): the
# chance test ("random pairs stay below ...") takes over a minute under
# qemu-aarch64, and started last (in the order of the test list) it ran
# alone at the end of the emulated run.
doctest_discover_tests(test_geometry TEST_PREFIX "geometry." PROPERTIES COST 50)
