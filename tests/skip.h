// A test case that needs data it cannot find (the rtabmap sample under
// PIRFNAV_DATA_DIR) ends its process with this code: ctest, told by
// tests/CMakeLists.txt's SKIP_RETURN_CODE, lists it as skipped instead of
// passed. ctest runs each doctest case in its own process, so nothing else
// is cut short; run by hand, the executable stops at the first skip.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace pirfnav::test {

inline constexpr int kSkipCode = 77;

[[noreturn]] inline void SkipTest(const char* why) {
  std::printf("SKIPPED: %s\n", why);
  std::exit(kSkipCode);  // flushes stdout
}

}  // namespace pirfnav::test
