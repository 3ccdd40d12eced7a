// doctest's main, compiled once (the OBJECT library pirfnav_test_main) and
// linked into every doctest executable: doctest's implementation is the
// costliest part of a test build (~5 s per executable, ~3x that under
// ASan), so each executable no longer compiles its own copy.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>
