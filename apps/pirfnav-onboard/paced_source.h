// PacedSource: plays a finite source (files, the generated sequence) like a
// camera. A producer thread takes the inner source's frames at a fixed rate
// and copies each into one of kSlots preallocated buffers, handed to the
// consumer through a LatestFrameHandoff: Next() always returns the newest
// frame, and the frames the consumer was too slow for are dropped and
// counted, never queued.
//
// The producer does not catch up after a slow inner Next() (a late frame
// is late, not followed by a burst), and the stream ends (kOutOfRange)
// once the inner source has ended and its last frame was handed out.
//
// Allocation: Start() allocates the buffers and the thread; after that,
// neither thread allocates (the inner source's own decoding aside: see its
// header).
#pragma once

#include <pthread.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "pirfnav/core/status.h"
#include "pirfnav/port/frame_source.h"
#include "pirfnav/port/latest_frame_handoff.h"

namespace pirfnav {

class PacedSource final : public FrameSource {
 public:
  // One the consumer holds, one in the handoff, one being filled.
  static constexpr int kSlots = 3;

  PacedSource() = default;
  ~PacedSource() override { Stop(); }
  PacedSource(const PacedSource&) = delete;
  PacedSource& operator=(const PacedSource&) = delete;

  // Bytes Start() will allocate for frames up to max_width x max_height.
  static std::size_t BufferBytes(int max_width, int max_height) {
    return static_cast<std::size_t>(kSlots) * static_cast<std::size_t>(max_width) *
           static_cast<std::size_t>(max_height);
  }

  // Starts the producer: `inner` (not owned, used by the producer thread
  // only from now on) at `fps` frames per second, (0, 1000]. A frame larger
  // than max_width x max_height is handed on as a bad frame
  // (kResourceExhausted, named). Next() waits up to wait_ms for a frame.
  Status Start(FrameSource* inner, double fps, int max_width, int max_height, int wait_ms);
  // Stops and joins the producer. Idempotent.
  void Stop();

  std::uint64_t dropped() const { return handoff_.dropped(); }
  std::uint64_t published() const { return handoff_.published(); }
  std::size_t buffer_bytes() const { return buffer_bytes_; }

 private:
  struct Slot {
    std::uint8_t* pixels = nullptr;  // into buffer_
    int width = 0;
    int height = 0;
    int index = -1;
    double decode_ms = 0.0;
    Status status;
    char name[96] = {};
  };

  Status DoNext(Frame* frame) override;
  int DoSize() const override { return inner_size_; }

  static void* ThreadMain(void* self);
  void Produce();
  // Fills `slot` from the inner source; false at its end.
  bool Fill(Slot* slot);

  FrameSource* inner_ = nullptr;
  int inner_size_ = -1;
  double period_s_ = 0.0;
  int max_width_ = 0;
  int max_height_ = 0;
  int wait_ms_ = 0;
  std::unique_ptr<std::uint8_t[]> buffer_;
  std::size_t buffer_bytes_ = 0;
  Slot slots_[kSlots];
  LatestFrameHandoff handoff_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> ended_{false};
  pthread_t thread_{};
  bool running_ = false;
};

}  // namespace pirfnav
