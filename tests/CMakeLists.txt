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

# Each area has its own test folder and CMakeLists (owned separately).
add_subdirectory(port_file)
add_subdirectory(port_generated)
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(e2e)
add_subdirectory(index)
add_subdirectory(places)
add_subdirectory(persist)
add_subdirectory(forgetting)
if(PIRFNAV_WITH_V4L2)
  add_subdirectory(port_v4l2)
endif()
if(PIRFNAV_WITH_LIBCAMERA)
  add_subdirectory(port_libcamera)
endif()
add_subdirectory(onboard)
add_subdirectory(export)
add_subdirectory(install)  # installs into a temporary prefix, builds examples/embed against it
