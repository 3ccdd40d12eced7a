# libFuzzer harnesses (PIRFNAV_FUZZ=ON, clang; README: Fuzzing and
# sanitizers). One line per harness:
#
#   pirfnav_add_fuzzer(NAME LIBS target... [SEEDS generator-target args...])
#
# builds NAME from NAME.cc, and when SEEDS is given, runs the generator at
# build time as `generator args... DIR` to fill the generated seed corpus
# (build/tests/fuzz/seeds/NAME). corpus/NAME/ in the source tree is the
# committed corpus: inputs a long run found interesting (merged with
# -merge=1) and every crash ever fixed, kept as regression seeds.
#
# Two CTest tests per harness:
#   fuzz.NAME.replay (label fuzz-replay): every committed and generated
#                    input once, no mutation; a regression test.
#   fuzz.NAME.run    (label fuzz-run): PIRFNAV_FUZZ_SECONDS of fuzzing from
#                    both corpora; new inputs go to build/tests/fuzz/found/
#                    NAME, crashes to build/tests/fuzz/crash/NAME-*.
set(PIRFNAV_FUZZ_SECONDS 45 CACHE STRING "Length of each fuzz.*.run test, seconds")

add_executable(make_image_seeds make_image_seeds.cc)
target_link_libraries(make_image_seeds PRIVATE PkgConfig::TURBOJPEG PNG::PNG)
target_compile_options(make_image_seeds PRIVATE ${PIRFNAV_WARNINGS})

add_custom_target(fuzzers)  # `cmake --build build-fuzz --target fuzzers`

function(pirfnav_add_fuzzer name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "LIBS;SEEDS")
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${arg_LIBS})
  target_compile_options(${name} PRIVATE ${PIRFNAV_WARNINGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})

  set(committed ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(corpora ${committed})
  if(arg_SEEDS)
    set(seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds/${name})
    list(POP_FRONT arg_SEEDS generator)
    add_custom_command(OUTPUT ${seeds}.stamp
      COMMAND ${CMAKE_COMMAND} -E rm -rf ${seeds}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${seeds}
      COMMAND ${generator} ${arg_SEEDS} ${seeds}
      COMMAND ${CMAKE_COMMAND} -E touch ${seeds}.stamp
      DEPENDS ${generator}
      COMMENT "Generating the seed corpus of ${name}")
    add_custom_target(${name}_seeds DEPENDS ${seeds}.stamp)
    add_dependencies(${name} ${name}_seeds)
    list(APPEND corpora ${seeds})
  endif()

  # -runs=0: read and execute every input, then stop.
  add_test(NAME fuzz.${name}.replay COMMAND ${name} -runs=0 ${corpora})
  set_tests_properties(fuzz.${name}.replay PROPERTIES LABELS fuzz-replay TIMEOUT 300)

  set(found ${CMAKE_CURRENT_BINARY_DIR}/found/${name})
  set(crash ${CMAKE_CURRENT_BINARY_DIR}/crash)
  file(MAKE_DIRECTORY ${found} ${crash})
  add_test(NAME fuzz.${name}.run
    COMMAND ${name} -max_total_time=${PIRFNAV_FUZZ_SECONDS} -print_final_stats=1
            -artifact_prefix=${crash}/${name}- ${found} ${corpora})
  math(EXPR timeout "${PIRFNAV_FUZZ_SECONDS} + 300")
  set_tests_properties(fuzz.${name}.run PROPERTIES LABELS fuzz-run TIMEOUT ${timeout})
endfunction()

pirfnav_add_fuzzer(fuzz_pnm_decoder LIBS pirfnav_port_file SEEDS make_image_seeds pnm)
pirfnav_add_fuzzer(fuzz_jpeg_decoder LIBS pirfnav_port_file SEEDS make_image_seeds jpeg)
pirfnav_add_fuzzer(fuzz_png_decoder LIBS pirfnav_port_file SEEDS make_image_seeds png)

# The map loader (lib/pirfnav/persist): its seed writer is the same source
# built with PIRFNAV_MAP_SEEDS (valid maps of each store kind).
add_executable(make_map_seeds fuzz_map_loader.cc)
target_compile_definitions(make_map_seeds PRIVATE PIRFNAV_MAP_SEEDS)
target_link_libraries(make_map_seeds PRIVATE pirfnav_core)
pirfnav_add_fuzzer(fuzz_map_loader LIBS pirfnav_core SEEDS make_map_seeds)
