# The core, in pipeline order: features -> pirf -> map -> decision;
# places/ is thesis chapter 3 (place recognition with PIRF dictionaries);
# junction/ is its 3.4 (junction detection on panoramic colour frames).
# Everything but features/ is plain C++ with Eigen and no exceptions;
# features/ is the OpenCV edge (see its header).
# Static unless BUILD_SHARED_LIBS (the libraries users link are exported
# as pirfnav::core, pirfnav::features, pirfnav::pipeline; see
# cmake/PirfnavInstall.cmake).
add_library(pirfnav_core
  pirfnav/core/status.cc
  pirfnav/core/descriptor.cc
  pirfnav/core/arena.cc
  pirfnav/core/box_resample.cc
  pirfnav/core/config.cc
  pirfnav/core/text_lines.cc
  pirfnav/core/descriptor_search.cc
  pirfnav/pirf/frame_window.cc
  pirfnav/pirf/sequential_matcher.cc
  pirfnav/pirf/pirf_extractor.cc
  pirfnav/map/forgetting.cc
  pirfnav/map/location_map.cc
  pirfnav/map/verification_sets.cc
  pirfnav/map/virtual_location.cc
  pirfnav/decision/frame_result.cc
  pirfnav/decision/loop_detector.cc
  pirfnav/geometry/two_view.cc
  pirfnav/geometry/keypoint_matcher.cc
  pirfnav/junction/omni_unwrap.cc
  pirfnav/junction/junction_detector.cc
  pirfnav/index/compact.cc
  pirfnav/index/pirf_index.cc
  pirfnav/index/compact_sequential.cc
  pirfnav/pirfnav.cc
  pirfnav/places/place_store.cc
  pirfnav/places/dictionary_builder.cc
  pirfnav/places/place_recogniser.cc
  pirfnav/persist/byte_io.cc
  pirfnav/persist/index_section.cc
  pirfnav/persist/map_file.cc
)
pirfnav_public_includes(pirfnav_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(PIRFNAV_SANITIZE)
  # The exact search's float GEMM (Eigen's gebp kernel, instantiated in this
  # file only) without per-packet instrumentation: instrumented it was ~90 %
  # of the sanitizer test run's index cases (10x their Release time). Its
  # entry checks the whole ranges instead (pirfnav/core/checked_range.h).
  set_source_files_properties(pirfnav/core/descriptor_search.cc PROPERTIES
                              COMPILE_OPTIONS "-fno-sanitize=address,undefined")
endif()
# The headers need C++20 (<bit> in persist/byte_io.h): users get it too.
target_compile_features(pirfnav_core PUBLIC cxx_std_20)
# zlib: CRC-32 of the map file's sections (pirfnav/persist).
find_package(ZLIB REQUIRED)
# Eigen is private: it is header-only and no installed header includes it
# (only the .cc files do), so users neither find nor link it. BUILD_INTERFACE
# keeps it out of the exported targets, where a static library would carry
# it as a link-only dependency.
target_link_libraries(pirfnav_core PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
pirfnav_private_dependency(pirfnav_core ZLIB::ZLIB zlib)
# Eigen's GEMM packs its operands in buffers it puts on the stack below this
# size and on the heap above it; our search blocks (kSearch*Block) need
# ~200 KiB, so raising the limit keeps ProcessFrame allocation-free.
target_compile_definitions(pirfnav_core PRIVATE EIGEN_STACK_ALLOCATION_LIMIT=524288)
target_compile_options(pirfnav_core PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
# Compact-descriptor kernels (pirfnav/index/compact.cc): plain loops GCC
# vectorises for the baseline ISA (SSE2 on x86-64, NEON on AArch64). With
# this option AVX2 and AVX-512 (x86-64-v4) clones are added and picked at
# load time on CPUs that have them (GCC target_clones); no -march flags
# either way, and the same integer results from every clone.
option(PIRFNAV_DISPATCH "x86-64: AVX2 and AVX-512 clones of the compact kernels, chosen at run time" ON)
if(PIRFNAV_DISPATCH)
  set_property(SOURCE pirfnav/index/compact.cc APPEND PROPERTY COMPILE_DEFINITIONS PIRFNAV_DISPATCH)
endif()
if(PIRFNAV_EIGEN_NO_MALLOC)
  # Debug proof: Eigen asserts on any heap allocation while it is disabled.
  # Public in the build tree only: tests that call Eigen themselves switch
  # it too; an installed user's Eigen code is none of pirfnav's business.
  target_compile_definitions(pirfnav_core PUBLIC $<BUILD_INTERFACE:EIGEN_RUNTIME_NO_MALLOC>)
endif()

# The OpenCV edge: the only target that may see cv:: and exceptions.
add_library(pirfnav_features pirfnav/features/sift_extractor.cc)
target_link_libraries(pirfnav_features PUBLIC pirfnav_core)
pirfnav_private_dependency(pirfnav_features pirfnav_opencv opencv)
target_compile_options(pirfnav_features PRIVATE ${PIRFNAV_WARNINGS})

# Frame in, decision out: the SIFT edge glued to the core.
add_library(pirfnav pirfnav/pipeline.cc)
target_link_libraries(pirfnav PUBLIC pirfnav_features pirfnav_core)
target_compile_options(pirfnav PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})

# lib/pirfnav/**.h are installed once, with the core.
pirfnav_export_library(pirfnav_core core HEADERS ${CMAKE_CURRENT_SOURCE_DIR})
pirfnav_export_library(pirfnav_features features)
pirfnav_export_library(pirfnav pipeline)
