# Tests for port/file. Inputs (PGM/PPM by hand, JPEG via tjCompress2, PNG via
# png_image_write_to_memory) are generated into a temp folder at run time,
# so the codecs are linked here directly.
add_executable(test_port_file test_file_source.cc)
target_link_libraries(test_port_file PRIVATE
  pirfnav_port_file doctest::doctest PkgConfig::TURBOJPEG PNG::PNG)
target_compile_options(test_port_file PRIVATE ${PIRFNAV_WARNINGS})
# The fuzzers' committed corpora, decoded once by the everyday suite.
target_compile_definitions(test_port_file PRIVATE
  PIRFNAV_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")
# The prefix makes `ctest -R port_file` select exactly these tests.
doctest_discover_tests(test_port_file TEST_PREFIX "port_file.")
