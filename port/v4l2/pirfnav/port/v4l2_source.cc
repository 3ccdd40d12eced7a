#include "pirfnav/port/v4l2_source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <strings.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <new>

namespace pirfnav {
namespace {

constexpr int kMaxSide = 16384;

std::uint32_t FourCc(V4l2PixelFormat format) {
  switch (format) {
    case V4l2PixelFormat::kGrey:
      return V4L2_PIX_FMT_GREY;
    case V4l2PixelFormat::kYuyv:
      return V4L2_PIX_FMT_YUYV;
    case V4l2PixelFormat::kNv12:
      return V4L2_PIX_FMT_NV12;
    case V4l2PixelFormat::kYuv420:
      return V4L2_PIX_FMT_YUV420;
    case V4l2PixelFormat::kMjpeg:
      return V4L2_PIX_FMT_MJPEG;
  }
  return 0;
}

// The four characters of a fourcc, for messages about what a driver
// offered; unprintable bytes become '?'.
struct FourCcText {
  char text[5];
  explicit FourCcText(std::uint32_t code) {
    for (int i = 0; i < 4; ++i) {
      const char c = static_cast<char>((code >> (8 * i)) & 0xFF);
      text[i] = (c >= 0x20 && c < 0x7F) ? c : '?';
    }
    text[4] = '\0';
  }
};

// strerror() may allocate (unknown codes are formatted on the heap in
// glibc); strerrordesc_np never does and is thread-safe.
const char* ErrnoText(int err) {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 32)
  const char* text = strerrordesc_np(err);
  return text != nullptr ? text : "unknown error";
#else
  return std::strerror(err);
#endif
}

bool ZeroCopy(V4l2PixelFormat format) {
  return format == V4l2PixelFormat::kGrey || format == V4l2PixelFormat::kNv12 ||
         format == V4l2PixelFormat::kYuv420;
}

bool NeedsGrayBuffer(V4l2PixelFormat format) { return !ZeroCopy(format); }

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

const char* V4l2PixelFormatName(V4l2PixelFormat format) {
  switch (format) {
    case V4l2PixelFormat::kGrey:
      return "GREY";
    case V4l2PixelFormat::kYuyv:
      return "YUYV";
    case V4l2PixelFormat::kNv12:
      return "NV12";
    case V4l2PixelFormat::kYuv420:
      return "YUV420";
    case V4l2PixelFormat::kMjpeg:
      return "MJPEG";
  }
  return "?";
}

bool ParseV4l2PixelFormat(const char* name, V4l2PixelFormat* format) {
  for (int i = 0; i < kV4l2PixelFormatCount; ++i) {
    const auto f = static_cast<V4l2PixelFormat>(i);
    if (strcasecmp(name, V4l2PixelFormatName(f)) == 0) {
      *format = f;
      return true;
    }
  }
  return false;
}

V4l2Source::~V4l2Source() { Stop(); }

Status V4l2Source::Open(const char* device, const V4l2SourceOptions& options) {
  Stop();
  if (device == nullptr || device[0] == '\0') {
    return Status::Error(StatusCode::kInvalidArgument, "v4l2: empty device path");
  }
  if (std::strlen(device) >= kMaxDevicePath) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "v4l2: device path longer than %zu bytes",
                         kMaxDevicePath - 1);
  }
  if (options.width < 1 || options.width > kMaxSide || options.height < 1 ||
      options.height > kMaxSide) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: size %dx%d outside [1, %d]", device,
                         options.width, options.height, kMaxSide);
  }
  if (options.buffer_count < 2 || options.buffer_count > kMaxBuffers) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: buffer_count %d outside [2, %d]", device,
                         options.buffer_count, kMaxBuffers);
  }
  if (options.poll_timeout_ms < 0 || options.poll_timeout_ms > 3600000) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: poll_timeout_ms %d outside [0, 3600000]", device,
                         options.poll_timeout_ms);
  }
  if (options.fps < 0 || options.fps > 1000) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: fps %d outside [0, 1000]", device, options.fps);
  }
  if (options.format_count < 1 ||
      options.format_count > kV4l2PixelFormatCount) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: format_count %d outside [1, %d]", device,
                         options.format_count, kV4l2PixelFormatCount);
  }
  for (int i = 0; i < options.format_count; ++i) {
    if (static_cast<int>(options.formats[i]) >= kV4l2PixelFormatCount) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s: formats[%d] is not a V4l2PixelFormat", device,
                           i);
    }
  }
  std::memcpy(device_, device, std::strlen(device) + 1);
  options_ = options;
  sys_ = options.syscalls != nullptr ? options.syscalls : &SystemV4l2Syscalls();
  lost_ = false;
  Status status = OpenDevice();
  if (!status.ok()) CloseDevice();
  return status;
}

Status V4l2Source::OpenDevice() {
  // Non-blocking: we wait in poll() with our own timeout, and DQBUF must
  // never block past it.
  const int fd = sys_->Open(device_, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return ErrnoError("open", -fd);
  fd_ = fd;

  v4l2_capability cap;
  std::memset(&cap, 0, sizeof(cap));
  int r = Ioctl(VIDIOC_QUERYCAP, &cap);
  if (r == -ENOTTY || r == -EINVAL) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: not a V4L2 device", device_);
  }
  if (r < 0) return ErrnoError("VIDIOC_QUERYCAP", -r);
  // `capabilities` describes the whole physical device; device_caps (when
  // present) this node, which is what we are about to use.
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0
                                 ? cap.device_caps
                                 : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0) {
    return Status::Error(
        StatusCode::kInvalidArgument, "%s: %s", device_,
        (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0
            ? "multi-planar capture only (not supported)"
            : "not a video capture device");
  }
  if ((caps & V4L2_CAP_STREAMING) == 0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: no streaming I/O (read() only; not supported)",
                         device_);
  }
  PIRFNAV_TRY(NegotiateFormat());
  PIRFNAV_TRY(NegotiateFrameRate());
  // The JPEG arena is sized for the negotiated frame size (kept, and only
  // grown, across Reopen).
  if (format_ == V4l2PixelFormat::kMjpeg) {
    PIRFNAV_TRY(decoder_.Init(DecodeLimits{width_, height_}));
  }
  state_ = State::kOpen;
  return Status::Ok();
}

Status V4l2Source::NegotiateFormat() {
  // Drivers answer an unsupported pixelformat either with EINVAL or, more
  // often (the spec's preferred behaviour), by silently substituting one
  // they have; both mean "try the next preference".
  char offered[5] = "none";
  for (int i = 0; i < options_.format_count; ++i) {
    const V4l2PixelFormat want = options_.formats[i];
    v4l2_format fmt;
    std::memset(&fmt, 0, sizeof(fmt));
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(options_.width);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(options_.height);
    fmt.fmt.pix.pixelformat = FourCc(want);
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    const int r = Ioctl(VIDIOC_S_FMT, &fmt);
    if (r == -EINVAL) continue;
    if (r < 0) return ErrnoError("VIDIOC_S_FMT", -r);
    const v4l2_pix_format& pix = fmt.fmt.pix;
    if (pix.pixelformat != FourCc(want)) {
      std::memcpy(offered, FourCcText(pix.pixelformat).text, sizeof(offered));
      continue;
    }
    // One field per buffer (half a frame) would fail every size check
    // below with a misleading message; say what it is instead.
    if (pix.field == V4L2_FIELD_ALTERNATE || pix.field == V4L2_FIELD_TOP ||
        pix.field == V4L2_FIELD_BOTTOM) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s: driver delivers single fields (field %u); "
                           "only full frames are supported",
                           device_, pix.field);
    }
    if (pix.width < 1 || pix.width > kMaxSide || pix.height < 1 ||
        pix.height > kMaxSide) {
      return Status::Error(StatusCode::kInternal,
                           "%s: driver set %s size %ux%u", device_,
                           V4l2PixelFormatName(want), pix.width, pix.height);
    }
    const std::size_t w = pix.width;
    const std::size_t h = pix.height;
    std::size_t min_line = w;
    if (want == V4l2PixelFormat::kYuyv) min_line = 2 * w;
    if (want == V4l2PixelFormat::kMjpeg) min_line = 0;
    // bytesperline 0 from a raw format means "packed"; smaller than a row
    // would make us read past each line.
    const std::size_t line = pix.bytesperline != 0 ? pix.bytesperline : min_line;
    if (line < min_line) {
      return Status::Error(StatusCode::kInternal,
                           "%s: driver set bytesperline %zu < %zu for %s %zux%zu",
                           device_, line, min_line, V4l2PixelFormatName(want),
                           w, h);
    }
    std::size_t need = 0;
    switch (want) {
      case V4l2PixelFormat::kGrey:
      case V4l2PixelFormat::kYuyv:
        need = line * h;
        break;
      case V4l2PixelFormat::kNv12:  // UV rows as wide as Y rows
        need = line * h + line * ((h + 1) / 2);
        break;
      case V4l2PixelFormat::kYuv420:  // U and V at half the Y stride
        need = line * h + 2 * (line / 2) * ((h + 1) / 2);
        break;
      case V4l2PixelFormat::kMjpeg:
        need = 1;
        break;
    }
    // A driver whose sizeimage rounds differently from us is trusted for
    // what a full frame is, as long as the Y plane (all we read) fits.
    if (want != V4l2PixelFormat::kMjpeg && pix.sizeimage != 0 &&
        pix.sizeimage < need) {
      const std::size_t y_plane = line * (h - 1) + min_line;
      need = pix.sizeimage > y_plane ? pix.sizeimage : y_plane;
    }
    format_ = want;
    width_ = static_cast<int>(w);
    height_ = static_cast<int>(h);
    bytes_per_line_ = want == V4l2PixelFormat::kMjpeg ? 0 : line;
    frame_bytes_ = need;
    return Status::Ok();
  }
  char tried[kV4l2PixelFormatCount * 8] = {};
  for (int i = 0; i < options_.format_count; ++i) {
    if (i > 0) std::strcat(tried, ",");
    std::strcat(tried, V4l2PixelFormatName(options_.formats[i]));
  }
  return Status::Error(StatusCode::kInvalidArgument,
                       "%s: driver accepts none of %s (it offered %s)", device_,
                       tried, offered);
}

Status V4l2Source::NegotiateFrameRate() {
  // After S_FMT: the rates a driver offers depend on format and size.
  v4l2_streamparm parm;
  std::memset(&parm, 0, sizeof(parm));
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fps_ = 0.0;
  int r;
  if (options_.fps > 0) {
    parm.parm.capture.timeperframe.numerator = 1;
    parm.parm.capture.timeperframe.denominator =
        static_cast<std::uint32_t>(options_.fps);
    r = Ioctl(VIDIOC_S_PARM, &parm);
  } else {
    r = Ioctl(VIDIOC_G_PARM, &parm);
  }
  // ENOTTY / EINVAL: the driver has no frame-rate control; it runs at its
  // own pace, which is fine for a camera.
  if (r == -ENOTTY || r == -EINVAL) return Status::Ok();
  if (r < 0) {
    return ErrnoError(options_.fps > 0 ? "VIDIOC_S_PARM" : "VIDIOC_G_PARM",
                      -r);
  }
  const v4l2_fract& t = parm.parm.capture.timeperframe;
  if (t.numerator != 0 && t.denominator != 0) {
    fps_ = static_cast<double>(t.denominator) / t.numerator;
  }
  return Status::Ok();
}

Status V4l2Source::Start() {
  if (lost_) return MarkLost("Start");
  if (state_ == State::kStreaming) return Status::Ok();
  if (state_ != State::kOpen) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "v4l2: Start() before Open()");
  }
  if (NeedsGrayBuffer(format_)) {
    const std::size_t need =
        static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    if (gray_capacity_ < need) {
      gray_.reset(new (std::nothrow) std::uint8_t[need]);
      gray_capacity_ = gray_ != nullptr ? need : 0;
      if (gray_ == nullptr) {
        return Status::Error(StatusCode::kResourceExhausted,
                             "%s: cannot allocate %zu-byte gray buffer",
                             device_, need);
      }
    }
  }
  Status status = StartStreaming();
  if (!status.ok() && !lost_) ReleaseBuffers(/*release=*/true);
  return status;
}

Status V4l2Source::StartStreaming() {
  v4l2_requestbuffers req;
  std::memset(&req, 0, sizeof(req));
  req.count = static_cast<std::uint32_t>(options_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  int r = Ioctl(VIDIOC_REQBUFS, &req);
  if (r == -ENODEV) return MarkLost("VIDIOC_REQBUFS");
  if (r == -EINVAL) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: memory-mapped streaming not supported", device_);
  }
  if (r < 0) return ErrnoError("VIDIOC_REQBUFS", -r);
  // From here on the driver holds buffers: ReleaseBuffers() must give them
  // back even if the count is unusable.
  buffer_count_ = static_cast<int>(
      req.count > static_cast<std::uint32_t>(kMaxBuffers) ? kMaxBuffers
                                                          : req.count);
  if (req.count < 2 || req.count > static_cast<std::uint32_t>(kMaxBuffers)) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: driver gave %u buffers, need [2, %d]", device_,
                         req.count, kMaxBuffers);
  }
  for (int i = 0; i < buffer_count_; ++i) {
    v4l2_buffer buf;
    std::memset(&buf, 0, sizeof(buf));
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = static_cast<std::uint32_t>(i);
    r = Ioctl(VIDIOC_QUERYBUF, &buf);
    if (r == -ENODEV) return MarkLost("VIDIOC_QUERYBUF");
    if (r < 0) return ErrnoError("VIDIOC_QUERYBUF", -r);
    if (buf.length < frame_bytes_) {
      return Status::Error(StatusCode::kInternal,
                           "%s: buffer %d holds %u bytes, a frame needs %zu",
                           device_, i, buf.length, frame_bytes_);
    }
    void* addr = nullptr;
    r = sys_->Mmap(fd_, buf.length, static_cast<off_t>(buf.m.offset), &addr);
    if (r == -ENODEV) return MarkLost("mmap");
    if (r < 0) return ErrnoError("mmap", -r);
    buffers_[i].data = addr;
    buffers_[i].length = buf.length;
  }
  for (int i = 0; i < buffer_count_; ++i) PIRFNAV_TRY(Queue(i));
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  r = Ioctl(VIDIOC_STREAMON, &type);
  if (r == -ENODEV) return MarkLost("VIDIOC_STREAMON");
  if (r < 0) return ErrnoError("VIDIOC_STREAMON", -r);
  state_ = State::kStreaming;
  held_ = -1;
  have_sequence_ = false;
  driver_dropped_ = 0;
  return Status::Ok();
}

void V4l2Source::ReleaseBuffers(bool release) {
  if (release && state_ == State::kStreaming) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    Ioctl(VIDIOC_STREAMOFF, &type);  // also returns every buffer to us
  }
  for (int i = 0; i < kMaxBuffers; ++i) {
    if (buffers_[i].data != nullptr) {
      sys_->Munmap(buffers_[i].data, buffers_[i].length);
    }
    buffers_[i] = MappedBuffer{};
  }
  // After the mappings are gone, so that the driver can free the memory
  // now rather than at close (and does not answer EBUSY).
  if (release && buffer_count_ > 0) {
    v4l2_requestbuffers req;
    std::memset(&req, 0, sizeof(req));
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    Ioctl(VIDIOC_REQBUFS, &req);
  }
  buffer_count_ = 0;
  held_ = -1;
  if (state_ == State::kStreaming) state_ = State::kOpen;
}

void V4l2Source::CloseDevice() {
  if (fd_ >= 0) sys_->Close(fd_);
  fd_ = -1;
  state_ = State::kClosed;
}

void V4l2Source::Stop() {
  if (sys_ == nullptr) return;  // never opened
  ReleaseBuffers(/*release=*/!lost_);
  CloseDevice();
}

Status V4l2Source::Reopen() {
  if (device_[0] == '\0' || sys_ == nullptr) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "v4l2: Reopen() before Open()");
  }
  const bool was_lost = lost_;
  Stop();
  // Cleared for the attempt so that a new ENODEV (unplugged again while we
  // set up) is noticed and torn down by MarkLost().
  lost_ = false;
  Status status = OpenDevice();
  if (status.ok()) status = Start();
  if (!status.ok()) {
    CloseDevice();  // Start() has already released its buffers
    lost_ = lost_ || was_lost;
  }
  return status;
}

Status V4l2Source::MarkLost(const char* during) {
  lost_ = true;
  // The mappings stay valid after an unplug (the kernel keeps the pages
  // until they are unmapped); every ioctl on the fd would fail with
  // ENODEV, so none is made. Both calls are no-ops the second time.
  ReleaseBuffers(/*release=*/false);
  CloseDevice();
  return Status::Error(StatusCode::kUnavailable,
                       "%s: device lost (ENODEV in %s); call Reopen()",
                       device_, during);
}

int V4l2Source::Ioctl(unsigned long request, void* arg) {
  int r;
  do {
    r = sys_->Ioctl(fd_, request, arg);
  } while (r == -EINTR);
  return r;
}

Status V4l2Source::Queue(int index) {
  v4l2_buffer buf;
  std::memset(&buf, 0, sizeof(buf));
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  buf.index = static_cast<std::uint32_t>(index);
  const int r = Ioctl(VIDIOC_QBUF, &buf);
  if (r == -ENODEV) return MarkLost("VIDIOC_QBUF");
  if (r < 0) return ErrnoError("VIDIOC_QBUF", -r);
  return Status::Ok();
}

Status V4l2Source::Dequeue(int* index, std::uint32_t* bytesused,
                           std::uint32_t* flags) {
  using Clock = std::chrono::steady_clock;
  // One deadline for the whole call, so EINTR and spurious wake-ups cannot
  // stretch the timeout.
  const Clock::time_point deadline =
      Clock::now() + std::chrono::milliseconds(options_.poll_timeout_ms);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - Clock::now());
    const int timeout_ms = left.count() > 0 ? static_cast<int>(left.count()) : 0;
    short revents = 0;
    int r = sys_->Poll(fd_, POLLIN, timeout_ms, &revents);
    if (r == -EINTR) continue;
    if (r == -ENODEV) return MarkLost("poll");
    if (r < 0) return ErrnoError("poll", -r);
    if (r == 0) {
      return Status::Error(StatusCode::kUnavailable,
                           "%s: no frame within %d ms", device_,
                           options_.poll_timeout_ms);
    }
    v4l2_buffer buf;
    std::memset(&buf, 0, sizeof(buf));
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    r = Ioctl(VIDIOC_DQBUF, &buf);
    if (r == 0) {
      if (buf.index >= static_cast<std::uint32_t>(buffer_count_)) {
        return Status::Error(StatusCode::kInternal,
                             "%s: driver dequeued buffer %u of %d", device_,
                             buf.index, buffer_count_);
      }
      // sequence counts every frame the driver captured, so a gap is
      // frames it dropped because all our buffers were busy.
      if (have_sequence_ && buf.sequence > last_sequence_ + 1) {
        driver_dropped_ += buf.sequence - last_sequence_ - 1;
      }
      have_sequence_ = true;
      last_sequence_ = buf.sequence;
      *index = static_cast<int>(buf.index);
      *bytesused = buf.bytesused;
      *flags = buf.flags;
      return Status::Ok();
    }
    if (r == -ENODEV) return MarkLost("VIDIOC_DQBUF");
    if (r != -EAGAIN) return ErrnoError("VIDIOC_DQBUF", -r);
    // EAGAIN: nothing ready after all. With POLLIN that is a spurious
    // wake-up; poll again. With only an error event (POLLERR: the driver
    // has no queued buffer or stopped streaming) polling again would spin.
    if ((revents & POLLIN) == 0) {
      return Status::Error(StatusCode::kInternal,
                           "%s: poll reports an error (revents 0x%x) and no "
                           "buffer is ready",
                           device_, static_cast<unsigned>(revents));
    }
    if (Clock::now() >= deadline) {
      return Status::Error(StatusCode::kUnavailable,
                           "%s: no frame within %d ms", device_,
                           options_.poll_timeout_ms);
    }
  }
}

Status V4l2Source::Convert(int index, std::uint32_t bytesused,
                           std::uint32_t flags, Frame* frame) {
  const MappedBuffer& buffer = buffers_[index];
  const auto* data = static_cast<const std::uint8_t*>(buffer.data);
  if ((flags & V4L2_BUF_FLAG_ERROR) != 0) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: frame %d flagged corrupt by the driver", device_,
                         frame->index);
  }
  if (bytesused > buffer.length) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: frame %d claims %u bytes in a %zu-byte buffer",
                         device_, frame->index, bytesused, buffer.length);
  }
  if (bytesused < frame_bytes_) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: frame %d has %u bytes, %s %dx%d needs %zu",
                         device_, frame->index, bytesused,
                         V4l2PixelFormatName(format_), width_, height_,
                         frame_bytes_);
  }
  const auto stride = static_cast<std::ptrdiff_t>(bytes_per_line_);
  switch (format_) {
    case V4l2PixelFormat::kGrey:
    case V4l2PixelFormat::kNv12:
    case V4l2PixelFormat::kYuv420:
      // The Y plane comes first in all three: the frame is the buffer.
      frame->image = GrayImageView{data, width_, height_, stride};
      return Status::Ok();
    case V4l2PixelFormat::kYuyv: {
      std::uint8_t* out = gray_.get();
      for (int y = 0; y < height_; ++y) {
        const std::uint8_t* in = data + y * stride;
        std::uint8_t* row = out + static_cast<std::ptrdiff_t>(y) * width_;
        for (int x = 0; x < width_; ++x) row[x] = in[2 * x];
      }
      frame->image = GrayImageView{out, width_, height_, width_};
      return Status::Ok();
    }
    case V4l2PixelFormat::kMjpeg: {
      // Decode checks the magic too, but would also take a PNG or PGM.
      if (DetectImageFormat(data, bytesused) != ImageFormat::kJpeg) {
        return Status::Error(StatusCode::kDataLoss,
                             "%s: frame %d is not a JPEG image", device_,
                             frame->index);
      }
      GrayImageSpan span{gray_.get(), 0, 0, 0};
      const DecodeLimits limits{width_, height_};
      const Status decoded =
          decoder_.Decode(data, bytesused, device_, limits, gray_capacity_,
                          &span);
      if (!decoded.ok()) {
        // Whatever the decoder's reason, for a camera it is a lost frame.
        return Status::Error(StatusCode::kDataLoss, "%s (frame %d)",
                             decoded.message(), frame->index);
      }
      if (span.width != width_ || span.height != height_) {
        return Status::Error(StatusCode::kDataLoss,
                             "%s: frame %d is a %dx%d JPEG in a %dx%d stream",
                             device_, frame->index, span.width, span.height,
                             width_, height_);
      }
      frame->image = span.view();
      return Status::Ok();
    }
  }
  return Status::Error(StatusCode::kInternal, "%s: unknown format", device_);
}

std::size_t V4l2Source::mapped_bytes() const {
  std::size_t total = 0;
  for (int i = 0; i < buffer_count_; ++i) total += buffers_[i].length;
  return total;
}

Status V4l2Source::DoNext(Frame* frame) {
  frame->image = GrayImageView{};
  frame->index = -1;
  frame->name = device_;
  frame->decode_ms = 0.0;
  if (lost_) return MarkLost("an earlier call");
  if (state_ != State::kStreaming) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "%s: Next() before Start()",
                         device_[0] != '\0' ? device_ : "v4l2");
  }
  // The caller is done with the previous zero-copy frame: give its buffer
  // back before waiting, so the driver has as many as possible to fill.
  if (held_ >= 0) {
    const int previous = held_;
    held_ = -1;
    PIRFNAV_TRY(Queue(previous));
  }
  int index = -1;
  std::uint32_t bytesused = 0;
  std::uint32_t flags = 0;
  PIRFNAV_TRY(Dequeue(&index, &bytesused, &flags));
  const auto start = std::chrono::steady_clock::now();
  frame->index = next_index_++;
  const Status converted = Convert(index, bytesused, flags, frame);
  frame->decode_ms = MsSince(start);
  if (converted.ok() && ZeroCopy(format_)) {
    held_ = index;
    return Status::Ok();
  }
  // Converted into gray_, or a bad frame: the driver can have it back now.
  PIRFNAV_TRY(Queue(index));
  if (!converted.ok()) frame->image = GrayImageView{};
  return converted;
}

Status V4l2Source::ErrnoError(const char* what, int err) const {
  StatusCode code = StatusCode::kInternal;
  switch (err) {
    case ENOENT:
    case ENXIO:
    case ENODEV:
      code = StatusCode::kNotFound;
      break;
    case EACCES:
    case EPERM:
      code = StatusCode::kFailedPrecondition;
      break;
    case EBUSY:
      code = StatusCode::kUnavailable;
      break;
    case ENOMEM:
      code = StatusCode::kResourceExhausted;
      break;
    default:
      break;
  }
  return Status::Error(code, "%s: %s failed: %s (errno %d)", device_, what,
                       ErrnoText(err), err);
}

}  // namespace pirfnav
