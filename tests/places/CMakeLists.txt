# Place recognition with PIRF dictionaries (thesis chapter 3): the core's
# lib/pirfnav/places and pirfnav-places' labels. Allocation-freedom is
# proved in tests/core/test_alloc.cc (it owns the allocation hooks).
add_executable(test_places test_places.cc test_place_labels.cc)
target_include_directories(test_places PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../core)
target_link_libraries(test_places PRIVATE pirfnav_core pirfnav_place_labels pirfnav_test_main)
target_compile_options(test_places PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_places TEST_PREFIX "places.")

add_test(NAME places.cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_places_cli.sh $<TARGET_FILE:pirfnav-places>)
add_test(NAME places.rtabmap_samples COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_places_cli.sh
         $<TARGET_FILE:pirfnav-places> ${PIRFNAV_DATA_DIR})
set_tests_properties(places.rtabmap_samples PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
