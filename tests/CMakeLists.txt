find_package(doctest REQUIRED)
include(${doctest_DIR}/doctest.cmake)

# Every doctest case is its own ctest entry. Two guards on all of them:
# an entry that runs no case fails (a name doctest's filter cannot match -
# a ';' splits it into two entries - would otherwise pass having tested
# nothing), and a case that needs data it cannot find exits with 77
# (pirfnav::test::kSkipCode), which ctest reports as skipped, not passed.
# The wrapper replaces doctest's function; CMake keeps the original as
# _doctest_discover_tests.
set(PIRFNAV_DOCTEST_GUARDS
    FAIL_REGULAR_EXPRESSION "test cases: +0 [|]"
    SKIP_RETURN_CODE 77)
function(doctest_discover_tests target)
  set(args ${ARGN})
  list(FIND args PROPERTIES at)
  if(at EQUAL -1)
    list(APPEND args PROPERTIES ${PIRFNAV_DOCTEST_GUARDS})
  else()
    math(EXPR at "${at} + 1")
    list(INSERT args ${at} ${PIRFNAV_DOCTEST_GUARDS})
  endif()
  _doctest_discover_tests(${target} ${args})
endfunction()

# For test executables that replace malloc & co to count allocations: under
# ASan their replacements run before the sanitizer has mapped its shadow
# memory (the dynamic loader mallocs during ASan's own start-up), so their
# own code is left uninstrumented; the libraries they test keep ASan, and
# UBSan stays on everywhere. See tests/libc_alloc.h for where they forward,
# and tests/lsan_loader_suppression.cc for the one leak report this causes.
function(pirfnav_counting_allocator target)
  if(PIRFNAV_SANITIZE)
    target_compile_options(${target} PRIVATE -fno-sanitize=address)
    target_sources(${target} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/lsan_loader_suppression.cc)
  endif()
endfunction()

# Compile options for the test code alone (every target below; the
# libraries it tests keep the build's flags). The sanitizer build gives -O1
# (.ci/sanitize): the test bodies are mostly assertion macros, whose
# instrumented -O2 code was most of that build's time, while the time its
# tests take is the libraries' (still -O2).
set(PIRFNAV_TEST_COMPILE_OPTIONS "" CACHE STRING
    "Extra compile options for the test code only (;-separated, e.g. -O1)")
add_compile_options(${PIRFNAV_TEST_COMPILE_OPTIONS})

# doctest's main, compiled once for every test executable (link
# pirfnav_test_main instead of doctest::doctest; it carries doctest along).
add_library(pirfnav_test_main OBJECT test_main.cc)
target_link_libraries(pirfnav_test_main PUBLIC doctest::doctest)

# Each area has its own test folder and CMakeLists (owned separately).
# PIRFNAV_TEST_AREAS narrows the build to some of them (a cross build that
# runs only the core's and the ports' tests under emulation builds only
# those); empty = all. port_v4l2 and port_libcamera also need their port.
set(PIRFNAV_TEST_AREAS "" CACHE STRING
    "Test folders to build (;-separated, e.g. core;geometry); empty: all")
set(pirfnav_all_test_areas port_file port_generated port_stage core geometry e2e index places persist junction
    forgetting port_v4l2 port_libcamera onboard export
    install  # install: installs into a temporary prefix, builds examples/embed against it
    repo)    # repo: checks of the tracked files (no machine paths)
set(pirfnav_test_areas ${PIRFNAV_TEST_AREAS})
if(NOT pirfnav_test_areas)
  set(pirfnav_test_areas ${pirfnav_all_test_areas})
endif()
foreach(area IN LISTS pirfnav_test_areas)
  if(NOT area IN_LIST pirfnav_all_test_areas)
    message(FATAL_ERROR "PIRFNAV_TEST_AREAS: no test folder '${area}' "
                        "(known: ${pirfnav_all_test_areas})")
  endif()
endforeach()
foreach(area IN LISTS pirfnav_all_test_areas)  # in this order
  if(NOT area IN_LIST pirfnav_test_areas)
    continue()
  elseif(area STREQUAL "port_v4l2" AND NOT PIRFNAV_WITH_V4L2)
    continue()
  elseif(area STREQUAL "port_libcamera" AND NOT PIRFNAV_WITH_LIBCAMERA)
    continue()
  endif()
  add_subdirectory(${area})
endforeach()
