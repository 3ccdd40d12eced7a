# Junction detection (lib/pirfnav/junction), the panoramic route it is
# measured on (port/generated: panorama_route.h), the event scoring of
# pirfnav-junctions and the junction partition of pirfnav-places.
add_executable(test_junction test_junction.cc)
target_link_libraries(test_junction PRIVATE
  pirfnav_core pirfnav_port_generated pirfnav_junction_eval pirfnav_place_labels pirfnav_test_main)
target_compile_options(test_junction PRIVATE ${PIRFNAV_WARNINGS})
doctest_discover_tests(test_junction TEST_PREFIX "junction.")

# Detect() after Init takes no heap (its own executable: it replaces the
# global allocation functions; tests/alloc_count.h).
add_executable(test_junction_alloc test_junction_alloc.cc)
target_link_libraries(test_junction_alloc PRIVATE pirfnav_core pirfnav_port_generated pirfnav_test_main)
target_compile_options(test_junction_alloc PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(test_junction_alloc)  # tests/CMakeLists.txt
doctest_discover_tests(test_junction_alloc TEST_PREFIX "junction.")

# pirfnav-places --partition junctions end to end: generated panoramas
# written as PPM files (pirfnav-junctions --write-dir) are cut into places
# at the junctions the detector finds in them.
add_test(NAME junction.places_partition_junctions
  COMMAND sh -c "d=$(mktemp -d) && trap 'rm -rf $d' EXIT && \
$<TARGET_FILE:pirfnav-junctions> --seeds 1 --frames 300 --write-dir $d >/dev/null && \
$<TARGET_FILE:pirfnav-places> $d --make-labels $d/loops.csv --out-dir $d --train-frames 240 \
--partition junctions && grep -q 'cut at detected junctions' $d/train.csv && \
test $(grep -v '^#' $d/train.csv | cut -d, -f2 | grep -v place | sort -u | wc -l) -ge 3")
