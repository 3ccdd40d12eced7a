#include "paced_source.h"

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <new>
#include <thread>

namespace pirfnav {

Status PacedSource::Start(FrameSource* inner, double fps, int max_width, int max_height,
                          int wait_ms) {
  Stop();
  if (inner == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument, "paced source: no inner source");
  }
  if (!(fps > 0.0 && fps <= 1000.0)) {
    return Status::Error(StatusCode::kInvalidArgument, "--fps must be in (0, 1000], got %g", fps);
  }
  if (max_width < 1 || max_height < 1 || max_width > 16384 || max_height > 16384) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "paced source: frame bound %dx%d out of range", max_width, max_height);
  }
  const std::size_t bytes = BufferBytes(max_width, max_height);
  buffer_.reset(new (std::nothrow) std::uint8_t[bytes]);
  if (buffer_ == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "paced source: cannot allocate %zu bytes of frame buffers", bytes);
  }
  // Touch every page now, so that the buffers are resident from the start
  // (memory stays flat later, and a short machine fails here, not mid-run).
  std::memset(buffer_.get(), 0, bytes);
  buffer_bytes_ = bytes;
  const std::size_t per_slot = bytes / kSlots;
  for (int i = 0; i < kSlots; ++i) {
    slots_[i] = Slot{};
    slots_[i].pixels = buffer_.get() + per_slot * static_cast<std::size_t>(i);
  }
  inner_ = inner;
  inner_size_ = inner->size();
  period_s_ = 1.0 / fps;
  max_width_ = max_width;
  max_height_ = max_height;
  wait_ms_ = wait_ms < 1 ? 1 : wait_ms;
  handoff_.Reset();
  stop_.store(false);
  ended_.store(false);

  // The producer does not take SIGINT/SIGTERM: they go to the consumer's
  // thread, whose waits they are meant to cut short.
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  const int rc = pthread_create(&thread_, nullptr, &PacedSource::ThreadMain, this);
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  if (rc != 0) {
    return Status::Error(StatusCode::kResourceExhausted, "paced source: cannot start thread (%s)",
                         std::strerror(rc));
  }
  running_ = true;
  return Status::Ok();
}

void PacedSource::Stop() {
  if (!running_) return;
  stop_.store(true);
  pthread_join(thread_, nullptr);
  running_ = false;
}

void* PacedSource::ThreadMain(void* self) {
  static_cast<PacedSource*>(self)->Produce();
  return nullptr;
}

bool PacedSource::Fill(Slot* slot) {
  Frame f;
  Status s = inner_->Next(&f);
  if (s.code() == StatusCode::kOutOfRange) return false;
  slot->index = f.index;
  slot->decode_ms = f.decode_ms;
  std::snprintf(slot->name, sizeof slot->name, "%s", f.name != nullptr ? f.name : "");
  slot->width = slot->height = 0;
  if (s.ok()) {
    if (f.image.width > max_width_ || f.image.height > max_height_) {
      s = Status::Error(StatusCode::kResourceExhausted,
                        "%.80s: frame is %dx%d, larger than the stream's %dx%d", slot->name,
                        f.image.width, f.image.height, max_width_, max_height_);
    } else {
      for (int y = 0; y < f.image.height; ++y) {
        std::memcpy(slot->pixels + static_cast<std::size_t>(y) * f.image.width, f.image.row(y),
                    static_cast<std::size_t>(f.image.width));
      }
      slot->width = f.image.width;
      slot->height = f.image.height;
    }
  }
  slot->status = s;
  return true;
}

void PacedSource::Produce() {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(period_s_));
  int free_slots[kSlots];
  int n_free = 0;
  for (int i = 0; i < kSlots; ++i) free_slots[n_free++] = i;
  auto next = Clock::now();
  while (!stop_.load(std::memory_order_relaxed)) {
    // Wait for the tick in short steps, so that Stop() is prompt at any rate.
    for (;;) {
      const auto now = Clock::now();
      if (now >= next || stop_.load(std::memory_order_relaxed)) break;
      const auto left = next - now;
      std::this_thread::sleep_for(left < std::chrono::milliseconds(50)
                                      ? left
                                      : Clock::duration(std::chrono::milliseconds(50)));
    }
    if (stop_.load(std::memory_order_relaxed)) break;
    next += period;
    const auto now = Clock::now();
    if (next < now) next = now;  // late: no burst to catch up
    // Three slots, at most two away (held + middle): one is always free.
    const int slot = free_slots[--n_free];
    if (!Fill(&slots_[slot])) {
      free_slots[n_free++] = slot;
      break;
    }
    const int back = handoff_.Publish(slot);
    if (back != LatestFrameHandoff::kNone) free_slots[n_free++] = back;
  }
  ended_.store(true, std::memory_order_release);
  handoff_.Wake();
}

Status PacedSource::DoNext(Frame* frame) {
  *frame = Frame{};
  if (!running_) {
    return Status::Error(StatusCode::kFailedPrecondition, "paced source: Next() before Start()");
  }
  int slot = handoff_.TryTake();
  if (slot == LatestFrameHandoff::kNone) {
    if (ended_.load(std::memory_order_acquire)) {
      // Everything published before the end is visible now.
      slot = handoff_.TryTake();
      if (slot == LatestFrameHandoff::kNone) {
        return Status::Error(StatusCode::kOutOfRange, "end of the paced source");
      }
    } else {
      slot = handoff_.Take(std::chrono::milliseconds(wait_ms_));
      if (slot == LatestFrameHandoff::kNone) {
        return Status::Error(StatusCode::kUnavailable, "paced source: no frame within %d ms",
                             wait_ms_);
      }
    }
  }
  const Slot& s = slots_[slot];
  frame->index = s.index;
  frame->decode_ms = s.decode_ms;
  frame->name = s.name;
  if (!s.status.ok()) return s.status;
  frame->image = GrayImageView{s.pixels, s.width, s.height, s.width};
  return Status::Ok();
}

}  // namespace pirfnav
