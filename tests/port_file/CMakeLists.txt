# Tests for port/file. Inputs (PGM/PPM by hand, JPEG via tjCompress2 or
# libjpeg's compressor (tests/jpeg_encode.h), PNG via
# png_image_write_to_memory) are generated into a temp folder at run time,
# so the codecs are linked here directly.
add_executable(test_port_file test_file_source.cc test_file_colour.cc)
target_include_directories(test_port_file PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # jpeg_encode.h
target_link_libraries(test_port_file PRIVATE
  pirfnav_port_file pirfnav_test_main PkgConfig::TURBOJPEG PkgConfig::JPEG PNG::PNG)
target_compile_options(test_port_file PRIVATE ${PIRFNAV_WARNINGS})
# The fuzzers' committed corpora, decoded once by the everyday suite.
target_compile_definitions(test_port_file PRIVATE
  PIRFNAV_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")
# The prefix makes `ctest -R port_file` select exactly these tests.
doctest_discover_tests(test_port_file TEST_PREFIX "port_file.")

# Heap use of the JPEG path (its own executable: it replaces the global
# allocation functions; tests/alloc_count.h).
add_executable(test_port_file_heap test_file_heap.cc)
target_include_directories(test_port_file_heap PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_port_file_heap PRIVATE
  pirfnav_port_file pirfnav_test_main PkgConfig::JPEG)
target_compile_options(test_port_file_heap PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_port_file_heap)  # tests/CMakeLists.txt
doctest_discover_tests(test_port_file_heap TEST_PREFIX "port_file.")

# Benchmark and cross-check against TurboJPEG, not a test (README: JPEG
# decoding memory): `cmake --build build --target bench_jpeg_decode`.
add_executable(bench_jpeg_decode EXCLUDE_FROM_ALL bench_jpeg_decode.cc)
target_link_libraries(bench_jpeg_decode PRIVATE pirfnav_port_file PkgConfig::TURBOJPEG)
target_compile_options(bench_jpeg_decode PRIVATE ${PIRFNAV_WARNINGS})
