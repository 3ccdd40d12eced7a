# End-to-end runs over real and generated sequences (separate executables:
# they exit 77 = skipped when their data is absent).
add_executable(test_e2e_rtabmap test_rtabmap_samples.cc)
target_link_libraries(test_e2e_rtabmap PRIVATE pirfnav pirfnav_eval pirfnav_port_file)
target_compile_definitions(test_e2e_rtabmap PRIVATE
  PIRFNAV_DEFAULT_DATA_DIR="${PIRFNAV_DATA_DIR}")
target_compile_options(test_e2e_rtabmap PRIVATE ${PIRFNAV_WARNINGS})
add_test(NAME e2e.rtabmap_samples COMMAND test_e2e_rtabmap)
set_tests_properties(e2e.rtabmap_samples PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

add_executable(test_e2e_generated test_generated.cc)
target_link_libraries(test_e2e_generated PRIVATE pirfnav pirfnav_eval pirfnav_port_generated)
target_compile_options(test_e2e_generated PRIVATE ${PIRFNAV_WARNINGS})
add_test(NAME e2e.generated COMMAND test_e2e_generated)
# no-sanitizer: SIFT on the whole generated sequence takes over 10 min under
# ASan (it timed out); e2e.rtabmap_samples and the index tests run the same
# pipeline there.
set_tests_properties(e2e.generated PROPERTIES TIMEOUT 600 LABELS no-sanitizer)

add_test(NAME e2e.cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:pirfnav-run>)
add_test(NAME e2e.write_generated
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_write_generated.sh $<TARGET_FILE:pirfnav-run>)
set_tests_properties(e2e.write_generated PROPERTIES TIMEOUT 300)

# Several sequences in one stream, the kidnapped robot (docs/kidnapped.md):
# numbering, ground-truth offsets, the generated start, no false closure
# across a jump, a map saved after one sequence loaded for the next.
add_test(NAME e2e.kidnap_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/kidnap_cli.sh $<TARGET_FILE:pirfnav-run>)
# no-sanitizer: SIFT of the generated frames in ~15 pirfnav-run processes
# (129 s under ASan, like persist.resume_cli, left out there for the same
# reason). What it drives in the library (the generated source's start
# place and sessions, map save and load) runs under ASan in the
# port_generated and persist doctests; the app's sequence bookkeeping
# (apps/pirfnav-run/sequences.cc) is checked natively only.
set_tests_properties(e2e.kidnap_cli PROPERTIES TIMEOUT 300 LABELS no-sanitizer)

# Decisions do not depend on the thread count: pirfnav-run at 1 and 2
# threads (the two-stage pipeline) on the generated sequence and the sample,
# and a resume at 2 threads (issue "Camera rate on every core").
add_test(NAME e2e.threads_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/threads_cli.sh $<TARGET_FILE:pirfnav-run>
                 ${PIRFNAV_DATA_DIR})
set_tests_properties(e2e.threads_cli PROPERTIES TIMEOUT 300 LABELS no-sanitizer)

# tools/eval-suite (where the README's results come from) on the generated
# sequence: its table parses and agrees with pirfnav-run run directly.
# no-sanitizer: SIFT over 2 x 250 frames; the script itself is Python.
add_test(NAME e2e.eval_suite
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/eval_suite.sh $<TARGET_FILE:pirfnav-run>
                 ${PROJECT_SOURCE_DIR}/tools/eval-suite)
set_tests_properties(e2e.eval_suite PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS no-sanitizer)
