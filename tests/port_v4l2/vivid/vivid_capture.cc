// Capture test of port/v4l2 against a real kernel driver: vivid, the
// kernel's virtual camera, in a qemu guest (see run-vivid-test.sh). Linked
// statically: it is the program the guest's /init runs.
//
//   pirfnav-vivid-capture [DEVICE [WIDTH HEIGHT [FRAMES]]]
//
// For GREY, YUYV, NV12 and YUV420 (vivid has no MJPEG), twice each (open,
// start, FRAMES frames, stop): every frame must arrive, have the negotiated
// size and consecutive indices, and look like vivid's colour bars (a wide
// luma range). The Y planes of all formats must agree (vivid renders the
// same picture in each), which catches chroma bytes taken for luma; GREY
// is compared loosely, as vivid renders it full range and the YUV formats
// limited range (16..235). Then
// an unplug: vivid's "Disconnect" control makes the node behave like a
// pulled USB camera (ENODEV) until every file handle is closed; the source
// must report device_lost(), fail Reopen() while the node is still held,
// and stream again after Reopen() once it is released.
//
// Prints one line per step and "RESULT PASS" or "RESULT FAIL"; exit 0 or 1.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "pirfnav/port/v4l2_source.h"

namespace {

using pirfnav::Frame;
using pirfnav::Status;
using pirfnav::StatusCode;
using pirfnav::V4l2PixelFormat;
using pirfnav::V4l2Source;
using pirfnav::V4l2SourceOptions;

int g_failures = 0;

void Fail(const char* what, const Status& status) {
  std::printf("FAIL %s: %s\n", what, status.message());
  ++g_failures;
}

V4l2SourceOptions OptionsFor(V4l2PixelFormat format, int width, int height) {
  V4l2SourceOptions options;
  options.width = width;
  options.height = height;
  options.buffer_count = 4;
  // Generous: a software-emulated guest renders a few frames a second.
  options.poll_timeout_ms = 10000;
  // vivid's default is 5 fps; ask for more so the test takes less time
  // (an emulated guest may not keep up: that shows as a lower rate).
  options.fps = 30;
  options.formats[0] = format;
  options.format_count = 1;
  return options;
}

struct RunStats {
  double mean_luma = 0.0;
  int frames = 0;
};

// Streams `frames` frames and checks each one; returns false on a failure.
bool Stream(V4l2Source& source, int frames, int first_index, RunStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  double luma_sum = 0.0;
  for (int i = 0; i < frames; ++i) {
    Frame frame;
    const Status s = source.Next(&frame);
    if (!s.ok()) {
      Fail("Next", s);
      return false;
    }
    if (frame.index != first_index + i || frame.image.width != source.width() ||
        frame.image.height != source.height() ||
        std::strcmp(frame.name, source.device()) != 0) {
      std::printf("FAIL frame %d: index %d, %dx%d, name %s\n", i, frame.index,
                  frame.image.width, frame.image.height, frame.name);
      ++g_failures;
      return false;
    }
    int lo = 255, hi = 0;
    double sum = 0.0;
    for (int y = 0; y < frame.image.height; ++y) {
      const std::uint8_t* row = frame.image.row(y);
      for (int x = 0; x < frame.image.width; ++x) {
        lo = row[x] < lo ? row[x] : lo;
        hi = row[x] > hi ? row[x] : hi;
        sum += row[x];
      }
    }
    // Colour bars run from white to black: a flat or near-flat frame
    // means we read the wrong bytes (or nothing).
    if (hi - lo < 100) {
      std::printf("FAIL frame %d: luma range only %d..%d\n", frame.index, lo,
                  hi);
      ++g_failures;
      return false;
    }
    luma_sum += sum / (static_cast<double>(frame.image.width) *
                       frame.image.height);
  }
  const double seconds = std::chrono::duration<double>(
                             std::chrono::steady_clock::now() - start)
                             .count();
  stats->mean_luma = luma_sum / frames;
  stats->frames = frames;
  std::printf("  %d frames in %.1f s (%.1f fps), mean luma %.1f, driver "
              "dropped %llu\n",
              frames, seconds, frames / seconds, stats->mean_luma,
              static_cast<unsigned long long>(source.driver_dropped()));
  return true;
}

// vivid's "Disconnect" button, found by name (its id is private to the
// driver), pressed through a second file handle.
bool PressDisconnect(int fd) {
  v4l2_queryctrl q;
  std::memset(&q, 0, sizeof(q));
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (::ioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if (std::strcmp(reinterpret_cast<const char*>(q.name), "Disconnect") == 0) {
      v4l2_control c;
      std::memset(&c, 0, sizeof(c));
      c.id = q.id;
      c.value = 1;
      if (::ioctl(fd, VIDIOC_S_CTRL, &c) != 0) {
        std::printf("FAIL VIDIOC_S_CTRL Disconnect: %s\n", std::strerror(errno));
        return false;
      }
      return true;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  std::printf("FAIL no \"Disconnect\" control on this vivid\n");
  return false;
}

void UnplugTest(const char* device, int width, int height, int frames) {
  V4l2Source source;
  Status s = source.Open(device, OptionsFor(V4l2PixelFormat::kGrey, width, height));
  if (s.ok()) s = source.Start();
  if (!s.ok()) return Fail("unplug Open/Start", s);
  std::printf("unplug: GREY %dx%d\n", source.width(), source.height());
  RunStats stats;
  if (!Stream(source, 5, 0, &stats)) return;

  const int control_fd = ::open(device, O_RDWR | O_CLOEXEC);
  if (control_fd < 0) {
    std::printf("FAIL open control handle: %s\n", std::strerror(errno));
    ++g_failures;
    return;
  }
  if (!PressDisconnect(control_fd)) {
    ::close(control_fd);
    ++g_failures;
    return;
  }
  Frame frame;
  s = source.Next(&frame);
  std::printf("  after disconnect: %s: %s\n", pirfnav::StatusCodeName(s.code()),
              s.message());
  if (s.code() != StatusCode::kUnavailable || !source.device_lost()) {
    std::printf("FAIL expected kUnavailable with device_lost()\n");
    ++g_failures;
  }
  // The node stays "unplugged" while any handle is open.
  s = source.Reopen();
  std::printf("  Reopen while held: %s: %s\n", pirfnav::StatusCodeName(s.code()),
              s.message());
  if (s.ok() || !source.device_lost()) {
    std::printf("FAIL Reopen should fail while the node is disconnected\n");
    ++g_failures;
  }
  ::close(control_fd);
  s = source.Reopen();
  if (!s.ok()) return Fail("Reopen after release", s);
  if (source.device_lost()) {
    std::printf("FAIL device_lost() still true after Reopen\n");
    ++g_failures;
  }
  std::printf("  reopened\n");
  Stream(source, frames, 5, &stats);  // indices continue after the loss
  source.Stop();
}

}  // namespace

int main(int argc, char** argv) {
  const char* device = argc > 1 ? argv[1] : "/dev/video0";
  const int width = argc > 3 ? std::atoi(argv[2]) : 320;
  const int height = argc > 3 ? std::atoi(argv[3]) : 240;
  const int frames = argc > 4 ? std::atoi(argv[4]) : 30;
  const V4l2PixelFormat formats[] = {V4l2PixelFormat::kGrey,
                                     V4l2PixelFormat::kYuyv,
                                     V4l2PixelFormat::kNv12,
                                     V4l2PixelFormat::kYuv420};
  double grey_mean = -1.0;
  double yuv_mean = -1.0;
  for (V4l2PixelFormat format : formats) {
    for (int round = 0; round < 2; ++round) {
      const char* name = pirfnav::V4l2PixelFormatName(format);
      V4l2Source source;
      Status s = source.Open(device, OptionsFor(format, width, height));
      if (!s.ok()) {
        Fail(name, s);
        continue;
      }
      std::printf("%s round %d: %dx%d bytesperline %zu, %.1f fps\n", name,
                  round, source.width(), source.height(),
                  source.bytes_per_line(), source.fps());
      if (source.format() != format) {
        std::printf("FAIL %s: got format %s\n", name,
                    pirfnav::V4l2PixelFormatName(source.format()));
        ++g_failures;
      }
      s = source.Start();
      if (!s.ok()) {
        Fail(name, s);
        continue;
      }
      std::printf("  %d buffers\n", source.buffer_count());
      RunStats stats;
      if (Stream(source, frames, 0, &stats)) {
        // The picture moves a little (timestamp text), so means agree
        // closely but not exactly.
        const bool grey = format == V4l2PixelFormat::kGrey;
        double& reference = grey ? grey_mean : yuv_mean;
        if (reference < 0.0) reference = stats.mean_luma;
        if (std::abs(stats.mean_luma - reference) > 2.0) {
          std::printf("FAIL %s: mean luma %.1f, first %s run gave %.1f\n",
                      name, stats.mean_luma, grey ? "GREY" : "YUV",
                      reference);
          ++g_failures;
        }
        if (grey_mean >= 0.0 && yuv_mean >= 0.0 &&
            std::abs(16.0 + grey_mean * 219.0 / 255.0 - yuv_mean) > 4.0) {
          std::printf("FAIL %s: YUV mean luma %.1f does not match GREY %.1f "
                      "in limited range\n",
                      name, yuv_mean, grey_mean);
          ++g_failures;
        }
      }
      source.Stop();
      if (source.streaming()) {
        std::printf("FAIL %s: still streaming after Stop\n", name);
        ++g_failures;
      }
    }
  }
  UnplugTest(device, width, height, frames);
  std::printf("RESULT %s (%d failures)\n", g_failures == 0 ? "PASS" : "FAIL",
              g_failures);
  std::fflush(stdout);
  return g_failures == 0 ? 0 : 1;
}
