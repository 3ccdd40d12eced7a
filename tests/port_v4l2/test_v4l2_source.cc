// Tests for port/v4l2 against the scripted fake device: the exact syscall
// sequence, every pixel format (MJPEG from real tjCompress2 output),
// format negotiation and refusals, bad frames, timeouts, EINTR, and unplug
// followed by replug.
#include <doctest/doctest.h>
#include <turbojpeg.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fake_v4l2_device.h"
#include "pirfnav/port/v4l2_source.h"

namespace {

using pirfnav::Frame;
using pirfnav::Status;
using pirfnav::StatusCode;
using pirfnav::V4l2PixelFormat;
using pirfnav::V4l2Source;
using pirfnav::V4l2SourceOptions;
using pirfnav::testing::FakeFormat;
using pirfnav::testing::FakeFrame;
using pirfnav::testing::FakeOp;
using pirfnav::testing::FakeV4l2Device;
using pirfnav::testing::MakeRawFrame;
using pirfnav::testing::PatternY;
using Bytes = std::vector<std::uint8_t>;

bool Contains(const char* haystack, const char* needle) {
  return std::strstr(haystack, needle) != nullptr;
}

// The fake and a source wired to it. The device is declared first so that
// it outlives the source (whose destructor still talks to it).
struct Rig {
  FakeV4l2Device dev;
  V4l2SourceOptions options;
  V4l2Source source;

  Rig() { options.syscalls = &dev; }
  void Only(V4l2PixelFormat format) {
    options.formats[0] = format;
    options.format_count = 1;
  }
  Status Open() { return source.Open(dev.path, options); }
  Status OpenAndStart() {
    PIRFNAV_TRY(Open());
    return source.Start();
  }
  void PushRaw(std::uint32_t seed) {
    dev.frames.push_back(FakeFrame{MakeRawFrame(dev.format(), seed)});
  }
  void Push(Bytes bytes, long bytesused = -1, std::uint32_t flags = 0) {
    FakeFrame f;
    f.bytes = std::move(bytes);
    f.bytesused = bytesused;
    f.flags = flags;
    dev.frames.push_back(std::move(f));
  }
};

// Every pixel of the view against PatternY.
void CheckPattern(const Frame& frame, int width, int height,
                  std::uint32_t seed) {
  REQUIRE(frame.image.width == width);
  REQUIRE(frame.image.height == height);
  int bad = 0;
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = frame.image.row(y);
    for (int x = 0; x < width; ++x) bad += row[x] != PatternY(x, y, seed);
  }
  CHECK(bad == 0);
}

// ---- JPEG helpers (real libjpeg-turbo output, as a webcam would send) ----

// A smooth image: JPEG reproduces it closely, so "close" can be tight.
Bytes SmoothGray(int w, int h, int phase) {
  Bytes g(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      g[static_cast<std::size_t>(y) * w + x] = static_cast<std::uint8_t>(
          40 + (x * 150) / w + (y * 50) / h + phase);
    }
  }
  return g;
}

// TJSAMP_GRAY encodes one channel; TJSAMP_422 a colour JPEG (R=G=B) with
// the chroma subsampling most UVC webcams use.
Bytes EncodeJpeg(const Bytes& gray, int w, int h, int subsampling) {
  tjhandle tj = tjInitCompress();
  REQUIRE(tj != nullptr);
  Bytes src;
  int pixel_format = TJPF_GRAY;
  int pitch = w;
  if (subsampling == TJSAMP_GRAY) {
    src = gray;
  } else {
    src.resize(gray.size() * 3);
    for (std::size_t i = 0; i < gray.size(); ++i) {
      src[3 * i] = src[3 * i + 1] = src[3 * i + 2] = gray[i];
    }
    pixel_format = TJPF_RGB;
    pitch = 3 * w;
  }
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  REQUIRE(tjCompress2(tj, src.data(), w, pitch, h, pixel_format, &jpeg, &size,
                      subsampling, 95, TJFLAG_ACCURATEDCT) == 0);
  Bytes out(jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(tj);
  return out;
}

// What libjpeg-turbo itself decodes the JPEG to, as gray.
Bytes ReferenceDecode(const Bytes& jpeg, int w, int h) {
  tjhandle tj = tjInitDecompress();
  REQUIRE(tj != nullptr);
  Bytes out(static_cast<std::size_t>(w) * h);
  REQUIRE(tjDecompress2(tj, jpeg.data(), static_cast<unsigned long>(jpeg.size()),
                        out.data(), w, w, h, TJPF_GRAY, 0) == 0);
  tjDestroy(tj);
  return out;
}

// ---------------------------------------------------------------------------

TEST_CASE("capture sequence: exact syscall order from Open to Stop") {
  Rig rig;
  REQUIRE(rig.Open().ok());
  CHECK(rig.source.format() == V4l2PixelFormat::kGrey);
  CHECK(rig.source.width() == 640);
  CHECK(rig.source.height() == 480);
  CHECK(rig.source.bytes_per_line() == 640);
  REQUIRE(rig.source.Start().ok());
  CHECK(rig.source.streaming());
  CHECK(rig.source.buffer_count() == 4);
  CHECK(rig.dev.LogFrom(0) ==
        "open, QUERYCAP, S_FMT GREY 640x480, G_PARM, REQBUFS 4, "
        "QUERYBUF 0, mmap 0, QUERYBUF 1, mmap 1, QUERYBUF 2, mmap 2, "
        "QUERYBUF 3, mmap 3, QBUF 0, QBUF 1, QBUF 2, QBUF 3, STREAMON");

  for (std::uint32_t i = 0; i < 6; ++i) rig.PushRaw(i);
  std::size_t mark = rig.dev.log.size();
  for (int i = 0; i < 6; ++i) {
    Frame frame;
    REQUIRE(rig.source.Next(&frame).ok());
    CHECK(frame.index == i);
    CHECK(std::strcmp(frame.name, "/dev/video0") == 0);
    CHECK(frame.image.stride == 640);
    CheckPattern(frame, 640, 480, static_cast<std::uint32_t>(i));
    // Zero copy: the buffer behind the frame stays with us until the next
    // call, so the driver holds one fewer.
    CHECK(rig.dev.queued_count() == 3);
  }
  // First call only dequeues; each later one first requeues the buffer the
  // caller was holding. Buffers come back round in queue order.
  CHECK(rig.dev.LogFrom(mark) ==
        "poll, DQBUF 0, QBUF 0, poll, DQBUF 1, QBUF 1, poll, DQBUF 2, "
        "QBUF 2, poll, DQBUF 3, QBUF 3, poll, DQBUF 0, QBUF 0, poll, DQBUF 1");

  mark = rig.dev.log.size();
  rig.source.Stop();
  CHECK_FALSE(rig.source.streaming());
  CHECK(rig.dev.LogFrom(mark) ==
        "STREAMOFF, munmap 0, munmap 1, munmap 2, munmap 3, REQBUFS 0, close");
  CHECK_FALSE(rig.dev.is_open());
  CHECK(rig.dev.mapped_count() == 0);
  // Stop() is idempotent and needs no device.
  mark = rig.dev.log.size();
  rig.source.Stop();
  CHECK(rig.dev.log.size() == mark);
}

TEST_CASE("capture sequence: the destructor stops and closes") {
  FakeV4l2Device dev;
  {
    V4l2SourceOptions options;
    options.syscalls = &dev;
    V4l2Source source;
    REQUIRE(source.Open(dev.path, options).ok());
    REQUIRE(source.Start().ok());
    dev.frames.push_back(FakeFrame{MakeRawFrame(dev.format(), 1)});
    Frame frame;
    REQUIRE(source.Next(&frame).ok());
  }
  CHECK_FALSE(dev.is_open());
  CHECK(dev.mapped_count() == 0);
  CHECK(dev.buffer_count() == 0);  // REQBUFS 0 released them
}

TEST_CASE("capture sequence: start and stop twice on one object") {
  Rig rig;
  for (int round = 0; round < 2; ++round) {
    CAPTURE(round);
    REQUIRE(rig.OpenAndStart().ok());
    for (std::uint32_t i = 0; i < 5; ++i) rig.PushRaw(i);
    for (int i = 0; i < 5; ++i) {
      Frame frame;
      REQUIRE(rig.source.Next(&frame).ok());
      CHECK(frame.index == round * 5 + i);
      CheckPattern(frame, 640, 480, static_cast<std::uint32_t>(i));
    }
    rig.source.Stop();
    CHECK_FALSE(rig.dev.is_open());
    CHECK(rig.dev.mapped_count() == 0);
  }
  CHECK(rig.dev.open_count() == 2);
}

TEST_CASE("capture sequence: Next before Start and bad options") {
  Rig rig;
  Frame frame;
  CHECK(rig.source.Next(&frame).code() == StatusCode::kFailedPrecondition);
  REQUIRE(rig.Open().ok());
  CHECK(rig.source.Next(&frame).code() == StatusCode::kFailedPrecondition);
  CHECK(frame.index == -1);

  Rig bad;
  bad.options.buffer_count = 1;
  CHECK(bad.Open().code() == StatusCode::kInvalidArgument);
  bad.options.buffer_count = V4l2Source::kMaxBuffers + 1;
  CHECK(bad.Open().code() == StatusCode::kInvalidArgument);
  bad.options.buffer_count = 4;
  bad.options.width = 0;
  CHECK(bad.Open().code() == StatusCode::kInvalidArgument);
  bad.options.width = 640;
  bad.options.poll_timeout_ms = -1;
  CHECK(bad.Open().code() == StatusCode::kInvalidArgument);
  bad.options.poll_timeout_ms = 10;
  bad.options.format_count = 0;
  CHECK(bad.Open().code() == StatusCode::kInvalidArgument);
  bad.options.format_count = 1;
  CHECK(bad.source.Open("", bad.options).code() ==
        StatusCode::kInvalidArgument);
  const std::string long_path(V4l2Source::kMaxDevicePath, 'x');
  CHECK(bad.source.Open(long_path.c_str(), bad.options).code() ==
        StatusCode::kInvalidArgument);
  // None of these got as far as the device.
  CHECK(bad.dev.open_count() == 0);
  CHECK(bad.source.Reopen().code() == StatusCode::kFailedPrecondition);
}

TEST_CASE("formats: raw formats give the Y plane with the driver's stride") {
  struct Case {
    V4l2PixelFormat format;
    std::uint32_t fourcc;
    bool zero_copy;
  };
  const Case cases[] = {
      {V4l2PixelFormat::kGrey, V4L2_PIX_FMT_GREY, true},
      {V4l2PixelFormat::kYuyv, V4L2_PIX_FMT_YUYV, false},
      {V4l2PixelFormat::kNv12, V4L2_PIX_FMT_NV12, true},
      {V4l2PixelFormat::kYuv420, V4L2_PIX_FMT_YUV420, true},
  };
  for (const Case& c : cases) {
    for (std::uint32_t padding : {0u, 32u}) {
      CAPTURE(pirfnav::V4l2PixelFormatName(c.format));
      CAPTURE(padding);
      Rig rig;
      rig.dev.line_padding = padding;
      rig.options.width = 322;  // odd half-width: chroma rounding
      rig.options.height = 241;  // odd height: chroma rows round up
      rig.Only(c.format);
      REQUIRE(rig.OpenAndStart().ok());
      REQUIRE(rig.source.format() == c.format);
      CHECK(rig.dev.format().pixelformat == c.fourcc);
      const FakeFormat& f = rig.dev.format();
      CHECK(rig.source.bytes_per_line() == f.bytesperline);
      for (std::uint32_t i = 0; i < 3; ++i) rig.PushRaw(100 + i);
      for (std::uint32_t i = 0; i < 3; ++i) {
        const std::size_t mark = rig.dev.log.size();
        Frame frame;
        REQUIRE(rig.source.Next(&frame).ok());
        CheckPattern(frame, 322, 241, 100 + i);
        if (c.zero_copy) {
          CHECK(frame.image.stride == static_cast<std::ptrdiff_t>(f.bytesperline));
          CHECK(rig.dev.queued_count() == rig.source.buffer_count() - 1);
        } else {
          // Copied out: the driver has its buffer back before we return.
          CHECK(frame.image.stride == 322);
          CHECK(rig.dev.queued_count() == rig.source.buffer_count());
          const std::string tail = rig.dev.LogFrom(mark);
          const std::string idx = std::to_string(i);
          CHECK(tail == "poll, DQBUF " + idx + ", QBUF " + idx);
        }
      }
    }
  }
}

TEST_CASE("formats: preference order picks GREY first then YUYV") {
  Rig rig;
  REQUIRE(rig.Open().ok());
  CHECK(rig.source.format() == V4l2PixelFormat::kGrey);

  Rig yuyv_first;  // the options' order wins over the driver's
  yuyv_first.options.formats[0] = V4l2PixelFormat::kYuyv;
  yuyv_first.options.formats[1] = V4l2PixelFormat::kGrey;
  yuyv_first.options.format_count = 2;
  REQUIRE(yuyv_first.Open().ok());
  CHECK(yuyv_first.source.format() == V4l2PixelFormat::kYuyv);
}

TEST_CASE("formats: MJPEG gray and 4:2:2 frames decode like libjpeg-turbo") {
  for (int subsampling : {TJSAMP_GRAY, TJSAMP_422}) {
    CAPTURE(subsampling);
    Rig rig;
    rig.Only(V4l2PixelFormat::kMjpeg);
    REQUIRE(rig.OpenAndStart().ok());
    CHECK(rig.source.format() == V4l2PixelFormat::kMjpeg);
    CHECK(rig.source.bytes_per_line() == 0);
    const int w = 640, h = 480;
    std::vector<Bytes> sources;
    std::vector<Bytes> jpegs;
    for (int i = 0; i < 3; ++i) {
      sources.push_back(SmoothGray(w, h, i * 5));
      jpegs.push_back(EncodeJpeg(sources.back(), w, h, subsampling));
      rig.Push(jpegs.back());
    }
    for (int i = 0; i < 3; ++i) {
      Frame frame;
      REQUIRE(rig.source.Next(&frame).ok());
      CHECK(frame.index == i);
      REQUIRE(frame.image.width == w);
      REQUIRE(frame.image.height == h);
      CHECK(frame.image.stride == w);
      const Bytes reference = ReferenceDecode(jpegs[i], w, h);
      int differ = 0, max_error = 0;
      long total_error = 0;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const int got = frame.image.row(y)[x];
          differ += got != reference[static_cast<std::size_t>(y) * w + x];
          const int e =
              std::abs(got - sources[i][static_cast<std::size_t>(y) * w + x]);
          max_error = e > max_error ? e : max_error;
          total_error += e;
        }
      }
      CHECK(differ == 0);  // exactly what libjpeg-turbo gives
      CHECK(max_error <= 4);  // and close to what was photographed
      CHECK(static_cast<double>(total_error) / (w * h) < 1.0);
      CHECK(rig.dev.queued_count() == rig.source.buffer_count());
    }
  }
}

TEST_CASE("formats: corrupt MJPEG frames are data loss and the stream goes on") {
  Rig rig;
  rig.Only(V4l2PixelFormat::kMjpeg);
  REQUIRE(rig.OpenAndStart().ok());
  const int w = 640, h = 480;
  const Bytes good = EncodeJpeg(SmoothGray(w, h, 0), w, h, TJSAMP_422);
  rig.Push(good);
  Bytes truncated(good.begin(), good.begin() + good.size() / 2);
  rig.Push(truncated);
  rig.Push(Bytes(4096, 0x42));  // not a JPEG at all
  Bytes header_only(good.begin(), good.begin() + 3);  // SOI, then nothing
  header_only.resize(64, 0);
  rig.Push(header_only);
  rig.Push(EncodeJpeg(SmoothGray(320, 240, 0), 320, 240, TJSAMP_422));
  rig.Push(good, 0);  // empty buffer
  rig.Push(good);

  struct Want {
    StatusCode code;
    const char* text;
  };
  const Want want[] = {
      {StatusCode::kOk, ""},
      {StatusCode::kDataLoss, "JPEG"},
      {StatusCode::kDataLoss, "not a JPEG"},
      {StatusCode::kDataLoss, "JPEG"},
      {StatusCode::kDataLoss, "320x240 JPEG in a 640x480 stream"},
      {StatusCode::kDataLoss, "has 0 bytes"},
      {StatusCode::kOk, ""},
  };
  for (int i = 0; i < 7; ++i) {
    CAPTURE(i);
    const std::size_t mark = rig.dev.log.size();
    Frame frame;
    const Status s = rig.source.Next(&frame);
    CAPTURE(s.message());
    CHECK(s.code() == want[i].code);
    CHECK(Contains(s.message(), want[i].text));
    // A bad frame still takes its index (the caller counts it skipped).
    CHECK(frame.index == i);
    if (!s.ok()) {
      CHECK(frame.image.empty());
      CHECK(Contains(s.message(), "/dev/video0"));
    }
    const std::string idx = std::to_string(i % 4);
    CHECK(rig.dev.LogFrom(mark) == "poll, DQBUF " + idx + ", QBUF " + idx);
  }
  Frame frame;
  CHECK(rig.source.Next(&frame).code() == StatusCode::kUnavailable);  // drained
}

TEST_CASE("refused format: driver substitutes another so the next preference is tried") {
  Rig rig;
  rig.dev.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG};
  REQUIRE(rig.OpenAndStart().ok());
  CHECK(rig.source.format() == V4l2PixelFormat::kYuyv);
  CHECK(rig.dev.LogFrom(0).rfind(
            "open, QUERYCAP, S_FMT GREY 640x480, S_FMT YUYV 640x480, G_PARM, "
            "REQBUFS 4",
            0) == 0);
}

TEST_CASE("refused format: EINVAL falls back to the next preference") {
  Rig rig;
  rig.dev.formats = {V4L2_PIX_FMT_NV12};
  rig.dev.einval_for_unknown_format = true;
  REQUIRE(rig.OpenAndStart().ok());
  CHECK(rig.source.format() == V4l2PixelFormat::kNv12);
  CHECK(rig.dev.LogFrom(0).rfind(
            "open, QUERYCAP, S_FMT GREY 640x480 -> EINVAL, "
            "S_FMT YUYV 640x480 -> EINVAL, S_FMT NV12 640x480, G_PARM, "
            "REQBUFS 4",
            0) == 0);
  rig.PushRaw(7);
  Frame frame;
  REQUIRE(rig.source.Next(&frame).ok());
  CheckPattern(frame, 640, 480, 7);
}

TEST_CASE("refused format: nothing acceptable is a clear error and closes") {
  Rig rig;
  rig.dev.formats = {V4L2_PIX_FMT_RGB24};
  const Status s = rig.Open();
  CAPTURE(s.message());
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(s.message(), "/dev/video0"));
  CHECK(Contains(s.message(), "GREY,YUYV,NV12,YUV420,MJPEG"));
  CHECK(Contains(s.message(), "offered RGB3"));
  CHECK_FALSE(rig.dev.is_open());
  Frame frame;
  CHECK(rig.source.Next(&frame).code() == StatusCode::kFailedPrecondition);

  Rig forced;  // a forced format the driver lacks
  forced.Only(V4l2PixelFormat::kMjpeg);
  forced.dev.formats = {V4L2_PIX_FMT_YUYV};
  const Status f = forced.Open();
  CHECK(f.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(f.message(), "none of MJPEG (it offered YUYV)"));

  Rig einval;
  einval.dev.formats = {V4L2_PIX_FMT_RGB24};
  einval.dev.einval_for_unknown_format = true;
  const Status e = einval.Open();
  CHECK(e.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(e.message(), "offered none"));
}

TEST_CASE("refused format: busy device and single-field drivers") {
  Rig busy;
  busy.dev.FailNext(FakeOp::kSFmt, EBUSY);
  const Status b = busy.Open();
  CHECK(b.code() == StatusCode::kUnavailable);
  CHECK(Contains(b.message(), "VIDIOC_S_FMT"));
  CHECK_FALSE(busy.dev.is_open());

  Rig fields;
  fields.dev.field = V4L2_FIELD_ALTERNATE;
  const Status f = fields.Open();
  CHECK(f.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(f.message(), "single fields"));
}

TEST_CASE("capabilities: open and QUERYCAP failures name the reason") {
  {
    Rig rig;
    rig.dev.capabilities = V4L2_CAP_VIDEO_CAPTURE;  // read() only
    const Status s = rig.Open();
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "no streaming"));
    CHECK_FALSE(rig.dev.is_open());
  }
  {
    Rig rig;
    rig.dev.capabilities = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    const Status s = rig.Open();
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "multi-planar"));
  }
  {
    Rig rig;
    rig.dev.capabilities = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING;
    CHECK(Contains(rig.Open().message(), "not a video capture device"));
  }
  {
    Rig rig;
    rig.dev.FailNext(FakeOp::kQueryCap, ENOTTY);
    const Status s = rig.Open();
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "not a V4L2 device"));
  }
  {
    Rig rig;
    const Status s = rig.source.Open("/dev/video9", rig.options);
    CHECK(s.code() == StatusCode::kNotFound);
    CHECK(Contains(s.message(), "/dev/video9: open failed"));
  }
  {
    Rig rig;
    rig.dev.FailNext(FakeOp::kOpen, EACCES);
    CHECK(rig.Open().code() == StatusCode::kFailedPrecondition);
  }
  {
    Rig rig;  // EINTR is retried on every ioctl
    rig.dev.FailNext(FakeOp::kQueryCap, EINTR);
    rig.dev.FailNext(FakeOp::kReqBufs, EINTR);
    REQUIRE(rig.OpenAndStart().ok());
    CHECK(rig.dev.LogFrom(0).rfind(
              "open, QUERYCAP -> EINTR, QUERYCAP, S_FMT GREY 640x480, "
              "G_PARM, REQBUFS -> EINTR, REQBUFS 4",
              0) == 0);
  }
}

TEST_CASE("size: the driver's adjusted width and height are used") {
  Rig rig;
  rig.dev.max_width = 320;
  rig.dev.max_height = 240;
  rig.options.width = 1000;
  rig.options.height = 1000;
  REQUIRE(rig.OpenAndStart().ok());
  CHECK(rig.source.width() == 320);
  CHECK(rig.source.height() == 240);
  rig.PushRaw(3);
  Frame frame;
  REQUIRE(rig.source.Next(&frame).ok());
  CheckPattern(frame, 320, 240, 3);

  Rig step;
  step.dev.width_step = 16;
  step.options.width = 330;
  step.options.height = 200;
  step.Only(V4l2PixelFormat::kYuyv);
  REQUIRE(step.OpenAndStart().ok());
  CHECK(step.source.width() == 320);
  CHECK(step.source.height() == 200);
  step.PushRaw(4);
  REQUIRE(step.source.Next(&frame).ok());
  CheckPattern(frame, 320, 200, 4);
}

TEST_CASE("frame rate: asked for with S_PARM and reported when known") {
  Rig rig;
  REQUIRE(rig.Open().ok());
  CHECK(rig.source.fps() == 30.0);  // G_PARM: the driver's own rate

  Rig asked;
  asked.options.fps = 15;
  REQUIRE(asked.Open().ok());
  CHECK(asked.dev.LogFrom(0) == "open, QUERYCAP, S_FMT GREY 640x480, S_PARM 1/15");
  CHECK(asked.source.fps() == 15.0);

  Rig clamped;  // the driver's answer is what counts
  clamped.options.fps = 120;
  REQUIRE(clamped.Open().ok());
  CHECK(clamped.source.fps() == 60.0);

  Rig none;  // no frame-rate control: not an error
  none.dev.has_frame_rate = false;
  none.options.fps = 15;
  REQUIRE(none.OpenAndStart().ok());
  CHECK(none.source.fps() == 0.0);

  Rig failing;
  failing.dev.FailNext(FakeOp::kParm, EIO);
  const Status s = failing.Open();
  CHECK(s.code() == StatusCode::kInternal);
  CHECK(Contains(s.message(), "VIDIOC_G_PARM"));
  CHECK_FALSE(failing.dev.is_open());

  Rig bad;
  bad.options.fps = -1;
  CHECK(bad.Open().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("buffers: the driver's buffer count is used and too few fail") {
  Rig more;
  more.dev.min_buffers = 6;
  REQUIRE(more.OpenAndStart().ok());
  CHECK(more.source.buffer_count() == 6);
  CHECK(more.dev.queued_count() == 6);

  Rig few;
  few.dev.min_buffers = 1;
  few.dev.max_buffers = 1;
  REQUIRE(few.Open().ok());
  const Status s = few.source.Start();
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(s.message(), "gave 1 buffers"));
  // The one buffer was handed back; the device stays open until Stop().
  CHECK(few.dev.buffer_count() == 0);
  CHECK(few.dev.is_open());
  few.source.Stop();
  CHECK_FALSE(few.dev.is_open());

  Rig failing;  // mmap fails on the third buffer: the first two unmapped
  failing.dev.FailAfter(FakeOp::kMmap, 2, ENOMEM);
  REQUIRE(failing.Open().ok());
  const Status m = failing.source.Start();
  CHECK(m.code() == StatusCode::kResourceExhausted);
  CHECK(failing.dev.mapped_count() == 0);
  CHECK(failing.dev.buffer_count() == 0);
  // And a second Start() works.
  REQUIRE(failing.source.Start().ok());
  CHECK(failing.dev.mapped_count() == 4);
}

TEST_CASE("bytesused: short odd or flagged frames are data loss and requeued") {
  for (V4l2PixelFormat format :
       {V4l2PixelFormat::kGrey, V4l2PixelFormat::kYuyv,
        V4l2PixelFormat::kNv12, V4l2PixelFormat::kYuv420}) {
    CAPTURE(pirfnav::V4l2PixelFormatName(format));
    Rig rig;
    rig.Only(format);
    REQUIRE(rig.OpenAndStart().ok());
    const FakeFormat f = rig.dev.format();
    const long full = f.sizeimage;
    rig.Push(MakeRawFrame(f, 0));
    rig.Push(MakeRawFrame(f, 1), full - 1);      // one byte short (odd)
    rig.Push(MakeRawFrame(f, 2), full / 2 + 1);  // half a frame
    rig.Push(MakeRawFrame(f, 3), 0);             // nothing
    rig.Push(MakeRawFrame(f, 4), -1, V4L2_BUF_FLAG_ERROR);
    rig.Push(MakeRawFrame(f, 5), full + 7);      // more than the buffer
    rig.Push(MakeRawFrame(f, 6));
    const StatusCode want[] = {StatusCode::kOk,       StatusCode::kDataLoss,
                               StatusCode::kDataLoss, StatusCode::kDataLoss,
                               StatusCode::kDataLoss, StatusCode::kDataLoss,
                               StatusCode::kOk};
    for (int i = 0; i < 7; ++i) {
      CAPTURE(i);
      Frame frame;
      const Status s = rig.source.Next(&frame);
      CAPTURE(s.message());
      CHECK(s.code() == want[i]);
      CHECK(frame.index == i);
      if (s.ok()) {
        CheckPattern(frame, 640, 480, static_cast<std::uint32_t>(i));
      } else {
        CHECK(frame.image.empty());
        // The bad buffer went straight back to the driver.
        CHECK(rig.dev.queued_count() == rig.source.buffer_count());
      }
    }
  }
  Rig rig;
  REQUIRE(rig.OpenAndStart().ok());
  rig.Push(MakeRawFrame(rig.dev.format(), 0), 640 * 480 - 1);
  Frame frame;
  const Status s = rig.source.Next(&frame);
  CHECK(std::string(s.message()) ==
        "/dev/video0: frame 0 has 307199 bytes, GREY 640x480 needs 307200");
}

TEST_CASE("timeout: no frame is Unavailable and takes no index") {
  Rig rig;
  rig.options.poll_timeout_ms = 5;
  REQUIRE(rig.OpenAndStart().ok());
  Frame frame;
  const Status s = rig.source.Next(&frame);
  CHECK(s.code() == StatusCode::kUnavailable);
  CHECK(std::string(s.message()) == "/dev/video0: no frame within 5 ms");
  CHECK_FALSE(rig.source.device_lost());
  CHECK(frame.index == -1);
  CHECK(rig.source.streaming());
  rig.PushRaw(9);
  REQUIRE(rig.source.Next(&frame).ok());
  CHECK(frame.index == 0);
  CheckPattern(frame, 640, 480, 9);
  // Timing out while holding a zero-copy frame still requeues it.
  CHECK(rig.source.Next(&frame).code() == StatusCode::kUnavailable);
  CHECK(rig.dev.queued_count() == 4);
}

TEST_CASE("EINTR and EAGAIN: retried without losing the frame") {
  Rig rig;
  REQUIRE(rig.OpenAndStart().ok());
  rig.PushRaw(1);
  rig.PushRaw(2);
  Frame frame;
  REQUIRE(rig.source.Next(&frame).ok());
  rig.dev.FailNext(FakeOp::kQBuf, EINTR);
  rig.dev.FailNext(FakeOp::kPoll, EINTR, 2);
  rig.dev.FailNext(FakeOp::kDQBuf, EINTR);
  rig.dev.FailNext(FakeOp::kDQBuf, EAGAIN);  // spurious wake-up
  const std::size_t mark = rig.dev.log.size();
  REQUIRE(rig.source.Next(&frame).ok());
  CHECK(frame.index == 1);
  CheckPattern(frame, 640, 480, 2);
  CHECK(rig.dev.LogFrom(mark) ==
        "QBUF -> EINTR, QBUF 0, poll -> EINTR, poll -> EINTR, poll, "
        "DQBUF -> EINTR, DQBUF -> EAGAIN, poll, DQBUF 1");
}

TEST_CASE("errors: an unexpected errno is Internal and names the call") {
  Rig rig;
  REQUIRE(rig.OpenAndStart().ok());
  rig.PushRaw(1);
  rig.dev.FailNext(FakeOp::kDQBuf, EIO);
  Frame frame;
  const Status s = rig.source.Next(&frame);
  CHECK(s.code() == StatusCode::kInternal);
  CHECK(Contains(s.message(), "VIDIOC_DQBUF failed"));
  CHECK(Contains(s.message(), "errno 5"));
  CHECK_FALSE(rig.source.device_lost());
  REQUIRE(rig.source.Next(&frame).ok());  // the frame was still there
  CheckPattern(frame, 640, 480, 1);
}

TEST_CASE("sequence: gaps count as frames the driver dropped") {
  Rig rig;
  REQUIRE(rig.OpenAndStart().ok());
  rig.PushRaw(0);
  FakeFrame late{MakeRawFrame(rig.dev.format(), 1)};
  late.dropped_before = 3;
  rig.dev.frames.push_back(late);
  Frame frame;
  REQUIRE(rig.source.Next(&frame).ok());
  REQUIRE(rig.source.Next(&frame).ok());
  CHECK(frame.index == 1);  // our index counts delivered frames
  CHECK(rig.source.driver_dropped() == 3);
}

// Streams `n` raw frames and checks them; the next expected index is
// *index.
void StreamFrames(Rig& rig, int n, int* index) {
  for (int i = 0; i < n; ++i) rig.PushRaw(static_cast<std::uint32_t>(*index + i));
  for (int i = 0; i < n; ++i) {
    Frame frame;
    REQUIRE(rig.source.Next(&frame).ok());
    CHECK(frame.index == *index);
    CheckPattern(frame, rig.source.width(), rig.source.height(),
                 static_cast<std::uint32_t>(*index));
    ++*index;
  }
}

TEST_CASE("unplug: ENODEV mid-stream then replug and Reopen") {
  for (V4l2PixelFormat format :
       {V4l2PixelFormat::kGrey, V4l2PixelFormat::kYuyv}) {
    // GREY holds a buffer, so the first call to see ENODEV is its QBUF;
    // YUYV holds none, so it is poll (POLLERR|POLLHUP) and then DQBUF.
    CAPTURE(pirfnav::V4l2PixelFormatName(format));
    Rig rig;
    rig.Only(format);
    REQUIRE(rig.OpenAndStart().ok());
    int index = 0;
    StreamFrames(rig, 3, &index);

    rig.dev.Unplug();
    std::size_t mark = rig.dev.log.size();
    Frame frame;
    Status s = rig.source.Next(&frame);
    CAPTURE(s.message());
    CHECK(s.code() == StatusCode::kUnavailable);
    CHECK(Contains(s.message(), "/dev/video0: device lost"));
    CHECK(rig.source.device_lost());
    CHECK_FALSE(rig.source.streaming());
    const std::string expect_start =
        format == V4l2PixelFormat::kGrey
            ? "[unplug], QBUF -> ENODEV, munmap 0"
            : "[unplug], poll -> POLLERR|POLLHUP, DQBUF -> ENODEV, munmap 0";
    CHECK(rig.dev.LogFrom(mark - 1).rfind(expect_start, 0) == 0);
    // Torn down without further ioctls (they would only fail): unmapped
    // and closed.
    CHECK(rig.dev.LogFrom(mark).find("STREAMOFF") == std::string::npos);
    CHECK(rig.dev.mapped_count() == 0);
    CHECK_FALSE(rig.dev.is_open());

    // While lost, Next() answers at once without touching the device.
    mark = rig.dev.log.size();
    for (int i = 0; i < 3; ++i) {
      s = rig.source.Next(&frame);
      CHECK(s.code() == StatusCode::kUnavailable);
      CHECK(Contains(s.message(), "device lost"));
      CHECK(frame.index == -1);
    }
    CHECK(rig.dev.log.size() == mark);

    // Still unplugged: Reopen fails, the source stays lost.
    s = rig.source.Reopen();
    CHECK(s.code() == StatusCode::kNotFound);
    CHECK(rig.source.device_lost());
    CHECK(rig.dev.LogFrom(mark) == "open -> ENOENT");
    CHECK(rig.source.Next(&frame).code() == StatusCode::kUnavailable);

    rig.dev.Replug();
    REQUIRE(rig.source.Reopen().ok());
    CHECK_FALSE(rig.source.device_lost());
    CHECK(rig.source.streaming());
    CHECK(rig.source.format() == format);
    CHECK(rig.dev.open_count() == 2);
    StreamFrames(rig, 5, &index);  // indices continue from 3
    CHECK(index == 8);
    rig.source.Stop();
    CHECK(rig.dev.mapped_count() == 0);
  }
}

TEST_CASE("unplug: lost again while reopening then a later Reopen works") {
  Rig rig;
  REQUIRE(rig.OpenAndStart().ok());
  int index = 0;
  StreamFrames(rig, 2, &index);
  rig.dev.Unplug();
  Frame frame;
  CHECK(rig.source.Next(&frame).code() == StatusCode::kUnavailable);
  rig.dev.Replug();
  // Gone again half-way through setting up: the buffers mapped so far are
  // released and the source is still lost.
  rig.dev.FailNext(FakeOp::kQBuf, ENODEV);
  const Status s = rig.source.Reopen();
  CHECK(s.code() == StatusCode::kUnavailable);
  CHECK(Contains(s.message(), "device lost"));
  CHECK(rig.source.device_lost());
  CHECK(rig.dev.mapped_count() == 0);
  CHECK_FALSE(rig.dev.is_open());
  REQUIRE(rig.source.Reopen().ok());
  StreamFrames(rig, 3, &index);
  CHECK(index == 5);
}

TEST_CASE("unplug: ENODEV from Stop-time ioctls is harmless") {
  Rig rig;
  REQUIRE(rig.OpenAndStart().ok());
  int index = 0;
  StreamFrames(rig, 1, &index);
  rig.dev.Unplug();  // gone, but nobody has called Next() yet
  rig.source.Stop();
  CHECK(rig.dev.mapped_count() == 0);
  CHECK_FALSE(rig.dev.is_open());
}

TEST_CASE("names: pixel format names round-trip") {
  for (int i = 0; i < pirfnav::kV4l2PixelFormatCount; ++i) {
    const auto f = static_cast<V4l2PixelFormat>(i);
    V4l2PixelFormat parsed = V4l2PixelFormat::kGrey;
    REQUIRE(pirfnav::ParseV4l2PixelFormat(pirfnav::V4l2PixelFormatName(f),
                                          &parsed));
    CHECK(parsed == f);
  }
  V4l2PixelFormat parsed = V4l2PixelFormat::kGrey;
  CHECK(pirfnav::ParseV4l2PixelFormat("mjpeg", &parsed));
  CHECK(parsed == V4l2PixelFormat::kMjpeg);
  CHECK_FALSE(pirfnav::ParseV4l2PixelFormat("RGB24", &parsed));
}

}  // namespace
