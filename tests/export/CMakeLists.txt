# Tests of the map export and the pictures (apps/common: pirfnav_export).
#
# test_export     : hand-made runs -> exact nodes and edges (JSON parsed back,
#                   DOT statements), SVG well-formed with the expected
#                   markers, lines, bands and axis ranges.
# test_export_cli : pirfnav-run --export-map / --plot on the generated
#                   sequence (SIFT and all, ~30 s): files appear, parse and
#                   agree with the run's CSV. Runs `dot -Tsvg` when graphviz
#                   is installed (not a dependency).
# JSON is read with tests/onboard/json_mini.h.
add_executable(test_export test_map_export.cc test_svg_plot.cc test_run_plots.cc)
target_include_directories(test_export PRIVATE ${CMAKE_SOURCE_DIR}/tests/onboard)
target_link_libraries(test_export PRIVATE pirfnav_export pirfnav_test_main)
target_compile_options(test_export PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_export TEST_PREFIX "export.")

# Runs the real binary: native builds only (as tests/onboard's app test).
if(NOT CMAKE_CROSSCOMPILING)
  add_executable(test_export_cli test_export_cli.cc)
  target_include_directories(test_export_cli PRIVATE ${CMAKE_SOURCE_DIR}/tests/onboard)
  target_compile_definitions(test_export_cli PRIVATE PIRFNAV_RUN_EXE="$<TARGET_FILE:pirfnav-run>")
  target_link_libraries(test_export_cli PRIVATE pirfnav_test_main)
  target_compile_options(test_export_cli PRIVATE ${PIRFNAV_WARNINGS})
  add_dependencies(test_export_cli pirfnav-run)
  doctest_discover_tests(test_export_cli TEST_PREFIX "export.cli." PROPERTIES TIMEOUT 300)
endif()
