// Frames from a V4L2 video capture device (a USB webcam, a CSI bridge with
// a V4L2 driver, the kernel's vivid test driver), by memory-mapped
// streaming.
//
// Life cycle:
//   Open()   open the device, check it can capture and stream, negotiate a
//            pixel format and size;
//   Start()  request the buffers, map them, queue them, stream on; sets up
//            every buffer the source will ever use (the gray conversion
//            buffer too);
//   Next()   wait (poll with a timeout) for a filled buffer, hand out a
//            grayscale view of it; no heap allocation, ever;
//   Stop()   stream off, unmap, release the buffers, close (also done by
//            the destructor).
//
// What Next() returns:
//   OK               a frame; frame->index counts up from 0 over the life of
//                    the object (Reopen() continues the count).
//   kDataLoss        this frame is bad (driver flagged it, fewer bytes than
//                    the format needs, corrupt MJPEG). It still occupies an
//                    index (the FrameSource contract: the caller counts it
//                    as skipped); its buffer is requeued and the stream goes
//                    on, so just call Next() again.
//   kUnavailable     no frame within poll_timeout_ms (device_lost() false):
//                    call Next() again. Or the camera is gone (device_lost()
//                    true, message "<device>: device lost ..."): everything
//                    is already unmapped and closed; call Reopen() with a
//                    backoff (e.g. 0.5 s doubling to 5 s) until it returns
//                    OK. Until then Next() keeps returning this status and
//                    makes no system call.
//   kFailedPrecondition  Next() before Start().
//   kInternal        the driver broke the V4L2 contract, or an unexpected
//                    errno (named in the message).
// EINTR is retried everywhere (within the poll timeout); EAGAIN from
// VIDIOC_DQBUF (a spurious wake-up) goes back to poll.
//
// Buffers: with GREY, NV12 and YUV420 the frame is a zero-copy view of the
// driver's buffer (Y plane, stride = bytesperline), so that buffer stays
// dequeued while the caller holds the frame and is requeued at the start of
// the next Next(). YUYV (Y bytes picked out) and MJPEG (decoded by
// libjpeg-turbo, as in the file port) are converted into one gray buffer set
// up at Start(), and the driver's buffer is requeued at once.
//
// Allocation: Start() allocates the gray buffer (YUYV, MJPEG only; kept
// across Stop/Start when big enough), and Open() the MJPEG decoder's arena
// (sized for the negotiated size; see port/file/pirfnav/port/
// image_decoder.cc); everything else is inline in the object or mapped from
// the driver. Nothing is allocated per frame, MJPEG included (webcams send
// baseline JPEG; a progressive frame would make libjpeg allocate).
//
// Not thread-safe; one thread owns the source.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "pirfnav/port/frame_source.h"
#include "pirfnav/port/image_decoder.h"
#include "pirfnav/port/v4l2_syscalls.h"

namespace pirfnav {

// The pixel formats the backend can turn into gray, in the default order of
// preference: cheapest conversion first, MJPEG (a decode per frame) last.
enum class V4l2PixelFormat : unsigned char {
  kGrey,    // V4L2_PIX_FMT_GREY: 8-bit luma only
  kYuyv,    // V4L2_PIX_FMT_YUYV: packed 4:2:2, Y0 U Y1 V
  kNv12,    // V4L2_PIX_FMT_NV12: Y plane, then interleaved UV at half height
  kYuv420,  // V4L2_PIX_FMT_YUV420: Y plane, then U and V planes (I420)
  kMjpeg,   // V4L2_PIX_FMT_MJPEG: one JPEG image per buffer
};
inline constexpr int kV4l2PixelFormatCount = 5;

// "GREY", "YUYV", "NV12", "YUV420", "MJPEG".
const char* V4l2PixelFormatName(V4l2PixelFormat format);
// Inverse of V4l2PixelFormatName, any case; false for an unknown name.
bool ParseV4l2PixelFormat(const char* name, V4l2PixelFormat* format);

struct V4l2SourceOptions {
  // Requested size; the driver may adjust it (width()/height() tell what it
  // gave). [1, 16384].
  int width = 640;
  int height = 480;
  // Buffers asked for at Start(), [2, V4l2Source::kMaxBuffers]; the driver
  // may give more or fewer (at least 2 are needed: one the caller holds,
  // one the driver fills).
  int buffer_count = 4;
  // How long Next() waits for a frame, ms. [0, 3600000].
  int poll_timeout_ms = 1000;
  // Frame rate asked for with VIDIOC_S_PARM after the format, [0, 1000];
  // 0 leaves the driver's rate alone. A driver that cannot set a rate is
  // not an error: fps() tells what it runs at.
  int fps = 0;
  // Formats tried in this order; the first one the driver accepts as
  // asked wins. Restrict it to force a format.
  V4l2PixelFormat formats[kV4l2PixelFormatCount] = {
      V4l2PixelFormat::kGrey, V4l2PixelFormat::kYuyv, V4l2PixelFormat::kNv12,
      V4l2PixelFormat::kYuv420, V4l2PixelFormat::kMjpeg};
  int format_count = kV4l2PixelFormatCount;
  // nullptr: the real system calls. Tests pass a fake device. Must outlive
  // the source.
  V4l2Syscalls* syscalls = nullptr;
};

class V4l2Source final : public FrameSource {
 public:
  // Buffer bookkeeping is inline; VIDEO_MAX_FRAME (32) is also what older
  // kernels allow.
  static constexpr int kMaxBuffers = 32;
  static constexpr std::size_t kMaxDevicePath = 128;

  V4l2Source() = default;
  ~V4l2Source() override;
  V4l2Source(const V4l2Source&) = delete;
  V4l2Source& operator=(const V4l2Source&) = delete;

  // Opens `device` (e.g. "/dev/video0") and negotiates the format. Closes
  // whatever was open before. Errors: kInvalidArgument (bad option, not a
  // streaming capture device, no acceptable format: the message names what
  // the driver offered instead), kNotFound (no such device), kUnavailable
  // (busy: another process streams from it), kFailedPrecondition
  // (permission denied), kInternal.
  Status Open(const char* device, const V4l2SourceOptions& options);

  // Requests, maps and queues the buffers and starts streaming. After
  // Open(); OK if already streaming. On failure the device stays open
  // (Stop() closes it) unless it was lost.
  Status Start();

  // Stream off, unmap, release the buffers, close. Idempotent. Keeps the
  // device path and options for Reopen(), and the gray buffer.
  void Stop();

  // Stop(), then Open() + Start() with the same device path and options:
  // the way back after device_lost(). kNotFound while the device is still
  // unplugged; device_lost() stays true until it succeeds.
  Status Reopen();

  // The camera disappeared (ENODEV) since the last successful Open().
  bool device_lost() const { return lost_; }
  bool streaming() const { return state_ == State::kStreaming; }

  // The negotiated format, valid after Open().
  V4l2PixelFormat format() const { return format_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // Driver's bytesperline (0 for MJPEG: compressed).
  std::size_t bytes_per_line() const { return bytes_per_line_; }
  // Frames per second the driver reports (VIDIOC_G_PARM/S_PARM), or 0 when
  // it does not say. Valid after Open().
  double fps() const { return fps_; }
  // Buffers the driver actually gave at Start().
  int buffer_count() const { return buffer_count_; }
  // Bytes of driver buffers mapped at Start() (their VIDIOC_QUERYBUF
  // lengths, so MJPEG is exact too), and of our own memory: the grayscale
  // buffer (YUYV and MJPEG only) plus, for MJPEG, the decoder's arena and
  // state (ImageDecoder::memory_bytes); 0 for the zero-copy formats.
  std::size_t mapped_bytes() const;
  std::size_t buffer_bytes() const {
    return gray_capacity_ + decoder_.memory_bytes();
  }
  const char* device() const { return device_; }
  // Frames the driver dropped (gaps in v4l2_buffer.sequence) because we did
  // not dequeue fast enough; counted since Start().
  std::uint64_t driver_dropped() const { return driver_dropped_; }

 private:
  enum class State : unsigned char { kClosed, kOpen, kStreaming };
  struct MappedBuffer {
    void* data = nullptr;
    std::size_t length = 0;
  };

  Status DoNext(Frame* frame) override;

  Status OpenDevice();
  Status NegotiateFormat();
  Status NegotiateFrameRate();
  Status StartStreaming();
  // Unmaps the buffers; with `release` also stream off and REQBUFS 0 (not
  // after the device is gone: those ioctls would only fail).
  void ReleaseBuffers(bool release);
  void CloseDevice();
  // ENODEV seen: tear everything down without ioctls, remember it, and
  // return the "device lost" status.
  Status MarkLost(const char* during);
  // The one ioctl helper: retries EINTR; returns 0 or -errno.
  int Ioctl(unsigned long request, void* arg);
  Status Queue(int index);
  // Waits for and dequeues one buffer.
  Status Dequeue(int* index, std::uint32_t* bytesused, std::uint32_t* flags);
  // Turns buffer `index` into frame->image.
  Status Convert(int index, std::uint32_t bytesused, std::uint32_t flags,
                 Frame* frame);
  // A syscall failed with `err` (positive errno) outside the lost-device
  // path.
  Status ErrnoError(const char* what, int err) const;

  V4l2Syscalls* sys_ = nullptr;
  V4l2SourceOptions options_;
  char device_[kMaxDevicePath] = {};
  int fd_ = -1;
  State state_ = State::kClosed;
  bool lost_ = false;

  V4l2PixelFormat format_ = V4l2PixelFormat::kGrey;
  int width_ = 0;
  int height_ = 0;
  std::size_t bytes_per_line_ = 0;
  // Smallest bytesused a complete frame can have (raw formats).
  std::size_t frame_bytes_ = 0;
  double fps_ = 0.0;

  MappedBuffer buffers_[kMaxBuffers];
  int buffer_count_ = 0;  // buffers the driver holds for us (REQBUFS)
  int held_ = -1;         // buffer lent to the caller (zero-copy formats)

  // YUYV and MJPEG land here; unique_ptr<T[]> so no zero-fill.
  std::unique_ptr<std::uint8_t[]> gray_;
  std::size_t gray_capacity_ = 0;
  ImageDecoder decoder_;

  int next_index_ = 0;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  std::uint64_t driver_dropped_ = 0;
};

}  // namespace pirfnav
