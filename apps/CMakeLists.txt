# Evaluation against ground truth (offline tooling shared by apps and tests).
add_library(pirfnav_eval STATIC common/evaluation.cc)
target_include_directories(pirfnav_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(pirfnav_eval PUBLIC pirfnav_core)
target_compile_options(pirfnav_eval PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# The command-line walker and number parsers every app shares.
add_library(pirfnav_app_args STATIC common/app_args.cc)
target_include_directories(pirfnav_app_args PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(pirfnav_app_args PUBLIC pirfnav_core)
target_compile_options(pirfnav_app_args PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# Topological map export (JSON, DOT) and SVG pictures of a run
# (pirfnav-run --export-map / --plot; see the headers in common/).
add_library(pirfnav_export STATIC
  common/map_export.cc
  common/output_files.cc
  common/run_plots.cc
  common/svg_plot.cc
  common/text_format.cc)
target_include_directories(pirfnav_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(pirfnav_export PUBLIC pirfnav_eval pirfnav_core)
target_compile_options(pirfnav_export PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

add_executable(pirfnav-run pirfnav-run/main.cc pirfnav-run/sequences.cc)
target_link_libraries(pirfnav-run PRIVATE pirfnav pirfnav_app_args pirfnav_eval pirfnav_export pirfnav_port_file pirfnav_port_generated pirfnav_port_stage)
target_compile_options(pirfnav-run PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# Benchmark: per-stage times, step-1 scaling with the map, memory (see
# apps/pirfnav-bench/main.cc: one file per table). Uses valgrind's client
# requests when present.
add_executable(pirfnav-bench
  pirfnav-bench/main.cc
  pirfnav-bench/bench_callgrind.cc
  pirfnav-bench/bench_common.cc
  pirfnav-bench/bench_distractors.cc
  pirfnav-bench/bench_geometry.cc
  pirfnav-bench/bench_chance.cc
  pirfnav-bench/bench_index.cc
  pirfnav-bench/bench_memory.cc
  pirfnav-bench/bench_options.cc
  pirfnav-bench/bench_settings.cc
  pirfnav-bench/bench_speed.cc
  pirfnav-bench/bench_throughput.cc)
target_link_libraries(pirfnav-bench PRIVATE pirfnav pirfnav_app_args pirfnav_eval pirfnav_port_file pirfnav_port_generated pirfnav_port_stage)
target_compile_options(pirfnav-bench PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# Firmware-style onboard app: live sources, JSON event lines, fixed memory
# (apps/pirfnav-onboard/README.md).
add_subdirectory(pirfnav-onboard)

# Place recognition with PIRF dictionaries (thesis chapter 3).
add_library(pirfnav_place_labels STATIC pirfnav-places/place_labels.cc)
target_include_directories(pirfnav_place_labels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/pirfnav-places)
target_link_libraries(pirfnav_place_labels PUBLIC pirfnav_eval)
target_compile_options(pirfnav_place_labels PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
add_executable(pirfnav-places pirfnav-places/main.cc)
target_link_libraries(pirfnav-places PRIVATE pirfnav pirfnav_app_args pirfnav_place_labels pirfnav_port_file)
target_compile_options(pirfnav-places PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
# Map files: size and save/load time at a given map size (lib/pirfnav/persist).
add_executable(pirfnav-map-bench pirfnav-map-bench/main.cc)
target_link_libraries(pirfnav-map-bench PRIVATE pirfnav_core)
target_compile_options(pirfnav-map-bench PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# No test runs the two benchmarks: in a sanitizer build (never installed)
# they are left out of `all` (build them by name), since compiling them
# instrumented checks nothing the Release build does not.
if(PIRFNAV_SANITIZE)
  set_target_properties(pirfnav-bench pirfnav-map-bench PROPERTIES EXCLUDE_FROM_ALL ON)
endif()

# The apps are installed (bin/); their helper libraries above (eval,
# app_args, export, place_labels, onboard) stay static and in the tree:
# they are linked into the executables, not part of the exported package.
install(TARGETS pirfnav-run pirfnav-bench pirfnav-onboard pirfnav-places pirfnav-map-bench
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Junction detection measured on generated panoramic routes (thesis 3.4;
# docs/junctions.md). junction_eval: the event scoring, tested in
# tests/junction.
add_library(pirfnav_junction_eval STATIC pirfnav-junctions/junction_eval.cc)
target_include_directories(pirfnav_junction_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/pirfnav-junctions)
target_compile_options(pirfnav_junction_eval PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
add_executable(pirfnav-junctions pirfnav-junctions/main.cc)
target_link_libraries(pirfnav-junctions PRIVATE pirfnav_core pirfnav_app_args pirfnav_junction_eval pirfnav_port_generated)
target_compile_options(pirfnav-junctions PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
# Installed with the other programs (docs/junctions.md runs it).
install(TARGETS pirfnav-junctions RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
