# Checks of the repository's files themselves (not of a build).
# No absolute path of one machine in any tracked file (skipped, 77, outside
# a git checkout).
add_test(NAME repo.no_machine_paths COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/no_machine_paths.sh)
set_tests_properties(repo.no_machine_paths PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
