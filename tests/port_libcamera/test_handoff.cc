// LatestFrameHandoff (port/pirfnav/port/latest_frame_handoff.h):
// newest wins, drops are counted, slots come back to the producer exactly
// once, and two threads hammering it see frames in order.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "pirfnav/port/latest_frame_handoff.h"

using pirfnav::LatestFrameHandoff;
constexpr int kNone = LatestFrameHandoff::kNone;

TEST_CASE("empty handoff: nothing to take, Take times out") {
  LatestFrameHandoff h;
  CHECK(h.TryTake() == kNone);
  CHECK(h.held() == kNone);
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(h.Take(std::chrono::milliseconds(30)) == kNone);
  CHECK(std::chrono::steady_clock::now() - t0 >= std::chrono::milliseconds(25));
  CHECK(h.published() == 0);
  CHECK(h.dropped() == 0);
}

TEST_CASE("one frame: published, taken, its slot given back on the next publish") {
  LatestFrameHandoff h;
  CHECK(h.Publish(0) == kNone);  // nothing was in the middle
  CHECK(h.TryTake() == 0);
  CHECK(h.held() == 0);
  CHECK(h.TryTake() == kNone);   // nothing newer: keeps holding 0
  CHECK(h.held() == 0);
  CHECK(h.Publish(1) == kNone);  // middle was empty (the consumer's first take gave back none)
  CHECK(h.TryTake() == 1);       // gives 0 back to the middle
  CHECK(h.Publish(2) == 0);      // ... which the producer gets back, not a drop
  CHECK(h.dropped() == 0);
  CHECK(h.published() == 3);
  CHECK(h.taken() == 2);
}

TEST_CASE("slow consumer: the newest frame wins, every replaced one is a counted drop") {
  LatestFrameHandoff h;
  CHECK(h.Publish(0) == kNone);
  CHECK(h.Publish(1) == 0);  // 0 never taken: dropped, back to the producer
  CHECK(h.Publish(2) == 1);
  CHECK(h.dropped() == 2);
  CHECK(h.TryTake() == 2);
  CHECK(h.TryTake() == kNone);
  CHECK(h.dropped() == 2);
  CHECK(h.published() == 3);
}

TEST_CASE("three slots: the producer always has one to fill") {
  // The producer owns every slot not held by the consumer or in the middle.
  LatestFrameHandoff h;
  std::vector<int> free_slots = {0, 1, 2};
  int taken_last = -1;
  int middle = 0;  // slots in the middle, as the model expects
  for (int round = 0; round < 100; ++round) {
    REQUIRE(!free_slots.empty());
    const int s = free_slots.back();
    free_slots.pop_back();
    const int back = h.Publish(s);
    if (back != kNone) free_slots.push_back(back);
    CHECK((back == kNone) == (middle == 0));
    middle = 1;
    if (round % 3 == 0) {  // consumer takes every third frame
      const bool held_before = h.held() != kNone;
      const int t = h.TryTake();
      REQUIRE(t != kNone);
      CHECK(t == s);  // the newest
      CHECK(t != taken_last);
      taken_last = t;
      middle = held_before ? 1 : 0;  // it gave back what it held
    }
    // Conservation: every slot is the producer's, the middle's or held.
    const int held = h.held() == kNone ? 0 : 1;
    CHECK(static_cast<int>(free_slots.size()) + middle + held == 3);
  }
  CHECK(h.published() == 100);
  CHECK(h.taken() == 34);
  CHECK(h.dropped() == 100 - 34 - 0);  // all but the taken ones; the last one was taken
}

TEST_CASE("Wake() ends a waiting Take at once") {
  LatestFrameHandoff h;
  std::atomic<bool> done{false};
  std::thread consumer([&] {
    CHECK(h.Take(std::chrono::milliseconds(5000)) == kNone);
    done = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto t0 = std::chrono::steady_clock::now();
  h.Wake();
  consumer.join();
  CHECK(done);
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(1000));
}

TEST_CASE("a publish wakes a waiting Take") {
  LatestFrameHandoff h;
  int got = -2;
  std::thread consumer([&] { got = h.Take(std::chrono::milliseconds(5000)); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  CHECK(h.Publish(3) == kNone);
  consumer.join();
  CHECK(got == 3);
}

TEST_CASE("Reset empties and zeroes") {
  LatestFrameHandoff h;
  (void)h.Publish(0);
  (void)h.Publish(1);
  (void)h.TryTake();
  h.Reset();
  CHECK(h.TryTake() == kNone);
  CHECK(h.held() == kNone);
  CHECK(h.published() == 0);
  CHECK(h.dropped() == 0);
  CHECK(h.taken() == 0);
}

// Two threads, 4 slots (as a camera with 4 requests): each slot carries a
// sequence number written before Publish. The consumer must see strictly
// increasing numbers, read the slot's payload intact, and published ==
// taken + dropped (+ the one possibly left in the middle).
TEST_CASE("producer and consumer threads: order, integrity, conservation") {
  constexpr int kSlots = 4;
  constexpr std::uint64_t kFrames = 200000;
  struct Payload {
    std::uint64_t seq = 0;
    std::uint64_t check = 0;  // ~seq: a torn read would not match
  };
  Payload payload[kSlots];
  LatestFrameHandoff h;
  std::atomic<bool> producer_done{false};
  std::atomic<int> producer_starved{0};  // checked after join (no asserts in threads)

  std::thread producer([&] {
    int free_slots[kSlots] = {0, 1, 2, 3};
    int n_free = kSlots;
    for (std::uint64_t seq = 1; seq <= kFrames; ++seq) {
      if (n_free == 0) {
        ++producer_starved;
        break;
      }
      const int s = free_slots[--n_free];
      payload[s].seq = seq;
      payload[s].check = ~seq;
      const int back = h.Publish(s);
      if (back != kNone) free_slots[n_free++] = back;
      // In the camera's case the free slots are queued in the driver: at
      // least N - 2 of them.
      if (n_free < kSlots - 2) ++producer_starved;
      // A camera-like rhythm now and then, so the consumer keeps up at times.
      if ((seq & 0x3F) == 0) std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
    producer_done = true;
    h.Wake();
  });

  std::uint64_t last = 0, taken = 0, bad = 0, out_of_order = 0;
  for (;;) {
    const bool done = producer_done.load();
    const int s = h.Take(std::chrono::milliseconds(100));
    if (s == kNone) {
      if (done) break;
      continue;
    }
    ++taken;
    const Payload p = payload[s];
    if (p.check != ~p.seq) ++bad;
    if (p.seq <= last) ++out_of_order;
    last = p.seq;
    if ((taken & 0xFF) == 0) std::this_thread::yield();  // lag now and then
  }
  producer.join();
  CHECK(producer_starved == 0);
  CHECK(bad == 0);
  CHECK(out_of_order == 0);
  CHECK(last == kFrames);  // the very last frame always gets through
  CHECK(taken > 1000);     // the consumer really ran alongside
  CHECK(h.taken() == taken);
  CHECK(h.published() == kFrames);
  CHECK(h.published() == h.taken() + h.dropped());
  MESSAGE("taken " << taken << ", dropped " << h.dropped() << " of " << kFrames);
}
