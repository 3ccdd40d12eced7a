# Evaluation against ground truth (offline tooling shared by apps and tests).
add_library(pirfnav_eval STATIC common/evaluation.cc)
target_include_directories(pirfnav_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(pirfnav_eval PUBLIC pirfnav_core)
target_compile_options(pirfnav_eval PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

add_executable(pirfnav-run pirfnav-run/main.cc)
target_link_libraries(pirfnav-run PRIVATE pirfnav pirfnav_eval pirfnav_port_file pirfnav_port_generated)
target_compile_options(pirfnav-run PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# Benchmark: per-stage times, step-1 scaling with the map, memory (see
# apps/pirfnav-bench/main.cc). Uses valgrind's client requests when present.
add_executable(pirfnav-bench pirfnav-bench/main.cc)
target_link_libraries(pirfnav-bench PRIVATE pirfnav pirfnav_eval pirfnav_port_file pirfnav_port_generated)
target_compile_options(pirfnav-bench PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# Firmware-style onboard app: live sources, JSON event lines, fixed memory
# (apps/pirfnav-onboard/README.md).
add_subdirectory(pirfnav-onboard)

# Map files: size and save/load time at a given map size (lib/pirfnav/persist).
add_executable(pirfnav-map-bench pirfnav-map-bench/main.cc)
target_link_libraries(pirfnav-map-bench PRIVATE pirfnav_core)
target_compile_options(pirfnav-map-bench PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
