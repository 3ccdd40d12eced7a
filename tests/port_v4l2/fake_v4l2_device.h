// A scripted V4L2 capture device behind the V4l2Syscalls seam.
//
// It keeps the state a real vb2-based driver keeps (format, buffers in
// memory, which of them are queued / filled / with the user, streaming on
// or off) and enforces the rules a real one enforces (no S_FMT or REQBUFS
// while buffers are mapped or streaming, no double QBUF, a stale fd after
// replug is EBADF), so a backend that gets the protocol wrong fails here
// and not first on a robot.
//
// Tests script it with:
//   - driver behaviour fields (formats it accepts, how it adjusts sizes,
//     line padding, buffer counts, capabilities);
//   - `frames`, delivered in order into queued buffers when the backend
//     polls; when none is left, the generator (if set) makes one, else poll
//     times out;
//   - FailNext(op, errno): the next call(s) of that operation fail;
//   - Unplug()/Replug(): ENODEV on the open fd, ENOENT on open, then back.
// Every call is appended to `log` ("S_FMT GREY 640x480", "DQBUF 2",
// "poll -> EINTR", ...) so tests can check the exact order.
#pragma once

#include <linux/videodev2.h>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "pirfnav/port/v4l2_syscalls.h"

namespace pirfnav::testing {

enum class FakeOp {
  kOpen, kClose, kQueryCap, kSFmt, kReqBufs, kQueryBuf, kQBuf, kDQBuf,
  kStreamOn, kStreamOff, kMmap, kMunmap, kPoll, kParm,
};

struct FakeFrame {
  std::vector<std::uint8_t> bytes;
  long bytesused = -1;       // what the driver reports; -1: bytes.size()
  std::uint32_t flags = 0;   // e.g. V4L2_BUF_FLAG_ERROR
  std::uint32_t dropped_before = 0;  // sequence numbers skipped before it
};

// Generator mode (the heap test): fills `data` (`length` bytes) and returns
// bytesused. Must not allocate.
using FakeFrameGenerator = std::uint32_t (*)(void* context, std::uint8_t* data,
                                             std::size_t length,
                                             std::uint32_t sequence);

struct FakeFormat {
  std::uint32_t pixelformat = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t bytesperline = 0;
  std::uint32_t sizeimage = 0;
};

class FakeV4l2Device final : public V4l2Syscalls {
 public:
  static constexpr off_t kOffsetStep = 0x100000;  // mmap cookie per buffer

  FakeV4l2Device();

  // ---- driver behaviour (set before the backend opens the device) ----
  const char* path = "/dev/video0";
  std::uint32_t capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  std::vector<std::uint32_t> formats;  // accepted, in the driver's order
  // Unknown pixelformat: EINVAL, or (the common driver behaviour) answer
  // with formats[0].
  bool einval_for_unknown_format = false;
  std::uint32_t max_width = 1920;
  std::uint32_t max_height = 1080;
  std::uint32_t width_step = 1;    // widths rounded down to a multiple
  std::uint32_t line_padding = 0;  // extra bytes per line (raw formats)
  std::uint32_t mjpeg_sizeimage = 0;  // 0: width * height
  std::uint32_t field = V4L2_FIELD_NONE;
  // Frame-rate control (VIDIOC_G_PARM / S_PARM); without it both are
  // ENOTTY, as on drivers that have none.
  bool has_frame_rate = true;
  std::uint32_t fps = 30;      // current rate
  std::uint32_t max_fps = 60;  // S_PARM clamps to [1, max_fps]
  std::uint32_t min_buffers = 2;
  std::uint32_t max_buffers = 8;
  bool logging = true;

  // ---- script ----
  std::deque<FakeFrame> frames;
  void SetGenerator(FakeFrameGenerator generator, void* context) {
    generator_ = generator;
    generator_context_ = context;
  }
  // The next `times` calls of `op` fail with -err (no other effect).
  void FailNext(FakeOp op, int err, int times = 1);
  // The call of `op` after `successes` more successful ones fails with -err.
  void FailAfter(FakeOp op, int successes, int err);
  void Unplug();
  void Replug();

  // ---- observation ----
  std::vector<std::string> log;
  const FakeFormat& format() const { return format_; }
  int open_count() const { return open_count_; }
  bool is_open() const { return open_; }
  bool is_streaming() const { return streaming_; }
  int buffer_count() const { return static_cast<int>(buffers_.size()); }
  int mapped_count() const;
  int queued_count() const { return static_cast<int>(queued_.size()); }
  // Log entries from `from` on, joined by ", " (for readable CHECKs).
  std::string LogFrom(std::size_t from) const;

  // ---- V4l2Syscalls ----
  int Open(const char* path, int flags) override;
  int Close(int fd) override;
  int Ioctl(int fd, unsigned long request, void* arg) override;
  int Mmap(int fd, std::size_t length, off_t offset, void** addr) override;
  int Munmap(void* addr, std::size_t length) override;
  int Poll(int fd, short events, int timeout_ms, short* revents) override;

 private:
  enum class Owner { kUser, kQueued, kDone };
  struct Buffer {
    std::vector<std::uint8_t> memory;
    Owner owner = Owner::kUser;
    bool mapped = false;
    std::uint32_t bytesused = 0;
    std::uint32_t flags = 0;
    std::uint32_t sequence = 0;
  };
  struct Failure {
    FakeOp op;
    int err;
    int skip;  // calls of `op` that still succeed first
  };

  void Log(std::string entry);
  // -err if a failure is scripted for `op` (and logs it), else 0.
  int Scripted(FakeOp op, const char* what);
  int CheckFd(int fd, const char* what);
  int SetFormat(v4l2_format* f);
  int RequestBuffers(v4l2_requestbuffers* req);
  // Moves the next frame into the first queued buffer; false if none.
  bool Fill();

  FakeFormat format_;
  std::vector<Buffer> buffers_;
  std::vector<int> queued_;  // capacity reserved: no allocation per frame
  std::vector<int> done_;
  std::vector<Failure> failures_;
  FakeFrameGenerator generator_ = nullptr;
  void* generator_context_ = nullptr;
  std::uint32_t sequence_ = 0;
  int fd_ = -1;
  int next_fd_ = 3;
  int open_count_ = 0;
  bool open_ = false;
  bool streaming_ = false;
  bool present_ = true;
  bool lost_ = false;
};

// Name of a fourcc as the log prints it ("GREY", "YU12", "MJPG").
std::string FourCcName(std::uint32_t fourcc);

// Test pattern for Y (luma) samples: varies along both axes and with the
// seed, so a wrong stride, offset or frame shows up.
inline std::uint8_t PatternY(int x, int y, std::uint32_t seed) {
  return static_cast<std::uint8_t>((x * 3 + y * 7 + seed * 11) & 0xFF);
}

// A full raw frame (GREY, YUYV, NV12, YUV420) for the device's current
// format: Y = PatternY, chroma bytes 0x55 (U) / 0xAA (V), line padding
// 0xEE, so reading a wrong byte gives a wrong value.
std::vector<std::uint8_t> MakeRawFrame(const FakeFormat& format,
                                       std::uint32_t seed);

}  // namespace pirfnav::testing
