# Tests of lib/pirfnav/persist (the map file).
#
# test_persist       : format, refusals (truncated, corrupt, foreign,
#                      config mismatch: named error, state unchanged) and
#                      exact resume (synthetic route, generated images, the
#                      real sample when PIRFNAV_DATA_DIR has it).
# test_persist_alloc : own executable (replaces the allocation functions):
#                      Load and Save allocate nothing.
# onboard_map.sh     : pirfnav-onboard --save-map/--save-every/--load-map,
#                      a save on SIGTERM, exit codes.
# resume_cli.sh      : pirfnav-run --range 0:k --save-map, then --load-map
#                      --range k+1:N in a new process, equals one run.
add_executable(test_persist test_map_file.cc test_resume.cc)
target_link_libraries(test_persist PRIVATE pirfnav pirfnav_port_file pirfnav_port_generated
                      pirfnav_test_main)
target_compile_definitions(test_persist PRIVATE PIRFNAV_DEFAULT_DATA_DIR="${PIRFNAV_DATA_DIR}")
target_include_directories(test_persist PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_compile_options(test_persist PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_persist TEST_PREFIX "persist." PROPERTIES TIMEOUT 600)

add_executable(test_persist_alloc test_persist_alloc.cc)
target_include_directories(test_persist_alloc PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(test_persist_alloc PRIVATE pirfnav pirfnav_port pirfnav_test_main)
target_compile_options(test_persist_alloc PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_persist_alloc)  # tests/CMakeLists.txt
doctest_discover_tests(test_persist_alloc TEST_PREFIX "persist.alloc.")

add_test(NAME persist.resume_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/resume_cli.sh $<TARGET_FILE:pirfnav-run>
                 ${PIRFNAV_DATA_DIR})
set_tests_properties(persist.resume_cli PROPERTIES TIMEOUT 900)

add_test(NAME persist.onboard_map
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/onboard_map.sh $<TARGET_FILE:pirfnav-onboard>)
set_tests_properties(persist.onboard_map PROPERTIES TIMEOUT 300)
