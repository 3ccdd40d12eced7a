// LatestFrameHandoff: hands frames from one producer thread to one consumer
// thread, newest first, dropping (and counting) the frames the consumer was
// too slow to take. Never allocates, never queues without bound.
//
// Only slot indices move; the slots themselves (camera buffers, a ring of
// preallocated images) live with the caller. It is a triple-buffer
// exchange: at any time the consumer holds at most one slot, the handoff
// holds at most one ("the middle"), and the producer owns the rest.
//
//   producer                    middle                  consumer
//   Publish(s)  ── s fresh ──▶  [s*]  ── TryTake() ──▶  holds s
//               ◀── returned ──        ◀── gives back ─ the slot it held
//
// Publish() puts a filled slot in the middle and returns what was there:
//   - a fresh slot the consumer never took: a dropped frame (counted), or
//   - the slot the consumer gave back when it last took one, or
//   - kNone.
// Either way the returned slot belongs to the producer again (to refill, or
// for a camera, to requeue). TryTake() swaps the consumer's slot for the
// middle one only if the middle one is fresh, so the consumer always gets
// the newest frame and keeps its slot (and the frame in it) until the next
// take. With N slots the producer therefore always owns N - 2: three
// buffers are enough for a producer that fills one while the consumer reads
// another.
//
// Memory order: Publish() releases the slot's contents to the consumer, a
// take acquires them; the slot given back is released to the producer the
// same way. Take() waits on a condition variable (glibc's does not
// allocate); Publish() only notifies, so the producer never blocks on a
// slow consumer.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace pirfnav {

class LatestFrameHandoff {
 public:
  static constexpr int kNone = -1;
  // Slot indices are [0, kMaxSlots).
  static constexpr int kMaxSlots = 0xFFFF;

  LatestFrameHandoff() = default;
  LatestFrameHandoff(const LatestFrameHandoff&) = delete;
  LatestFrameHandoff& operator=(const LatestFrameHandoff&) = delete;

  // Empties the handoff and zeroes the counters. Only while neither thread
  // uses it (before the producer starts).
  void Reset() {
    state_.store(kEmpty, std::memory_order_relaxed);
    held_ = kNone;
    published_.store(0, std::memory_order_relaxed);
    dropped_.store(0, std::memory_order_relaxed);
    taken_.store(0, std::memory_order_relaxed);
  }

  // ---- producer thread ----

  // Publishes `slot` (in [0, kMaxSlots), its contents written). Returns the
  // slot the producer owns again, or kNone (see above).
  int Publish(int slot) {
    const std::uint32_t prev = state_.exchange(
        kFresh | static_cast<std::uint32_t>(slot), std::memory_order_acq_rel);
    published_.fetch_add(1, std::memory_order_relaxed);
    if ((prev & kFresh) != 0) dropped_.fetch_add(1, std::memory_order_relaxed);
    // Lock/unlock between the state change and the notify: a consumer that
    // checked the state under the lock and is about to wait cannot miss it.
    { std::lock_guard<std::mutex> lock(mutex_); }
    ready_.notify_one();
    return SlotOf(prev);
  }

  // ---- consumer thread ----

  // If a frame newer than the one held was published, gives the held slot
  // back and returns the new one (held from now on). Else kNone, and the
  // held slot stays held.
  int TryTake() {
    if ((state_.load(std::memory_order_acquire) & kFresh) == 0) return kNone;
    // Only the producer changes the state in between, and it only ever
    // writes fresh slots: what comes back is fresh.
    const std::uint32_t prev =
        state_.exchange(Encode(held_), std::memory_order_acq_rel);
    held_ = SlotOf(prev);
    taken_.fetch_add(1, std::memory_order_relaxed);
    return held_;
  }

  // TryTake(), waiting up to `timeout` for a publish or a Wake().
  int Take(std::chrono::milliseconds timeout) {
    const int slot = TryTake();
    if (slot != kNone) return slot;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      const std::uint64_t wakes = wakes_;
      ready_.wait_for(lock, timeout, [&] {
        return (state_.load(std::memory_order_acquire) & kFresh) != 0 ||
               wakes_ != wakes;
      });
    }
    return TryTake();
  }

  // The slot the consumer holds (kNone before its first take).
  int held() const { return held_; }

  // ---- any thread ----

  // Makes a waiting Take() return now (stop, end of stream, camera lost);
  // the caller's own flag says why.
  void Wake() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++wakes_;
    }
    ready_.notify_all();
  }

  std::uint64_t published() const { return published_.load(std::memory_order_relaxed); }
  // Published frames replaced before the consumer took them.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t taken() const { return taken_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint32_t kFresh = 1u << 31;
  static constexpr std::uint32_t kSlotMask = 0xFFFFu;
  static constexpr std::uint32_t kEmpty = kSlotMask;  // no slot, not fresh

  static std::uint32_t Encode(int slot) {
    return slot == kNone ? kEmpty : static_cast<std::uint32_t>(slot);
  }
  static int SlotOf(std::uint32_t state) {
    const std::uint32_t slot = state & kSlotMask;
    return slot == kSlotMask ? kNone : static_cast<int>(slot);
  }

  std::atomic<std::uint32_t> state_{kEmpty};
  int held_ = kNone;  // consumer's
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> taken_{0};

  std::mutex mutex_;
  std::condition_variable ready_;
  std::uint64_t wakes_ = 0;  // under mutex_
};

}  // namespace pirfnav
