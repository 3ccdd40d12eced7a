// The handoff allocates nothing: not in Publish (the libcamera completion
// callback), not in Take (the consumer), not in waiting or waking, with two
// threads running. Own executable: it replaces the allocation functions.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "alloc_count.h"
#include "pirfnav/port/latest_frame_handoff.h"

using pirfnav::LatestFrameHandoff;

TEST_CASE("no allocation in Publish / Take / Wake across 100,000 frames, two threads") {
  LatestFrameHandoff h;
  std::atomic<int> phase{0};  // 0 wait, 1 run, 2 done
  std::atomic<bool> running{false};
  std::thread producer([&] {
    running.store(true);
    while (phase.load() == 0) std::this_thread::yield();
    int free_slots[4] = {0, 1, 2, 3};
    int n_free = 4;
    for (int i = 0; i < 100000 && n_free > 0; ++i) {
      const int s = free_slots[--n_free];
      const int back = h.Publish(s);
      if (back != LatestFrameHandoff::kNone) free_slots[n_free++] = back;
      if ((i & 0x3FF) == 0) std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    phase.store(2);
    h.Wake();
  });
  // Count from once the producer runs: a thread's own start-up may
  // allocate (seen under ASan on a loaded machine: 2, before the loop), and
  // that is std::thread's, not the handoff's. Warm up one wait (first use
  // of the condition variable) too.
  while (!running.load()) std::this_thread::yield();
  (void)h.Take(std::chrono::milliseconds(1));
  const long before = pirfnav_test::Allocations();
  phase.store(1);
  long taken = 0;
  for (;;) {
    const bool done = phase.load() == 2;
    if (h.Take(std::chrono::milliseconds(10)) != LatestFrameHandoff::kNone) {
      ++taken;
    } else if (done) {
      break;
    }
  }
  const long after = pirfnav_test::Allocations();
  producer.join();
  CHECK(after - before == 0);
  CHECK(h.published() == 100000);
  CHECK(taken > 0);
  MESSAGE("taken " << taken << ", dropped " << h.dropped());
}
