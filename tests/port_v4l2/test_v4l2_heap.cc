// Heap use of the V4L2 backend after Start(): 1,000 frames from the fake
// device per format, counting every operator new and every malloc-family
// call made while Next() runs.
//
// Its own executable because it replaces the global allocation functions.
// (Named "heap", not "alloc": CI's `ctest -R alloc` in the core-only
// no-malloc build must not pick up this target's not-built placeholder.)
#include <doctest/doctest.h>
#include <turbojpeg.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "fake_v4l2_device.h"
#include "jpeg_encode.h"
#include "pirfnav/port/v4l2_source.h"

// ---- counting allocation functions (tests/alloc_count.h) -----------------

#include "../alloc_count.h"

namespace {

using pirfnav::Frame;
using pirfnav::Status;
using pirfnav::StatusCode;
using pirfnav::V4l2PixelFormat;
using pirfnav::V4l2Source;
using pirfnav::V4l2SourceOptions;
using pirfnav::testing::FakeV4l2Device;
using pirfnav::testing::MakeRawFrame;

constexpr int kFrames = 1000;

struct Counts {
  long news;
  long mallocs;
  long frees;
};

// Generator state: a few ready frames copied in turn (no allocation in the
// generator itself); every 100th frame is reported one byte short, so the
// error path runs too.
struct Feed {
  std::vector<std::vector<std::uint8_t>> frames;
  bool short_every_100 = true;
};

std::uint32_t FeedFrame(void* context, std::uint8_t* data, std::size_t length,
                        std::uint32_t sequence) {
  const Feed& feed = *static_cast<const Feed*>(context);
  const std::vector<std::uint8_t>& f = feed.frames[sequence % feed.frames.size()];
  const std::size_t n = f.size() < length ? f.size() : length;
  std::memcpy(data, f.data(), n);
  const bool cut = feed.short_every_100 && sequence % 100 == 99;
  return static_cast<std::uint32_t>(cut ? n - 1 : n);
}

// Streams kFrames frames with counting on, after an uncounted warm-up frame
// (first-use work anywhere below Next(); the JPEG decoder has none left:
// tests/port_file/test_file_heap.cc counts from the first frame).
Counts Stream(FakeV4l2Device& dev, V4l2Source& source, int* ok, int* lost) {
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  *ok = 0;
  *lost = 0;
  const long news0 = pirfnav_test::News();
  const long mallocs0 = pirfnav_test::Allocations();
  const long frees0 = pirfnav_test::Frees();
  for (int i = 0; i < kFrames; ++i) {
    const Status s = source.Next(&frame);
    if (s.ok()) {
      ++*ok;
    } else if (s.code() == StatusCode::kDataLoss) {
      ++*lost;
    }
  }
  (void)dev;
  // Allocations() includes operator new (it goes through malloc).
  const long news = pirfnav_test::News() - news0;
  return Counts{news, pirfnav_test::Allocations() - mallocs0 - news,
                pirfnav_test::Frees() - frees0};
}

TEST_CASE("heap: the counters see operator new and malloc") {
  // Guards against a vacuous zero (e.g. the replacements not linked in).
  const long news0 = pirfnav_test::News();
  const long all0 = pirfnav_test::Allocations();
  auto* p = new std::vector<int>(100);
  void* q = std::malloc(64);
  const long news = pirfnav_test::News() - news0;
  const long all = pirfnav_test::Allocations() - all0;
  std::free(q);
  delete p;
  CHECK(news >= 2);  // the vector object and its storage
  CHECK(all - news == 1);
}

TEST_CASE("heap: raw formats make no allocation in 1000 frames") {
  for (V4l2PixelFormat format :
       {V4l2PixelFormat::kGrey, V4l2PixelFormat::kYuyv,
        V4l2PixelFormat::kNv12, V4l2PixelFormat::kYuv420}) {
    CAPTURE(pirfnav::V4l2PixelFormatName(format));
    FakeV4l2Device dev;
    dev.logging = false;
    V4l2SourceOptions options;
    options.syscalls = &dev;
    options.formats[0] = format;
    options.format_count = 1;
    V4l2Source source;
    REQUIRE(source.Open(dev.path, options).ok());
    REQUIRE(source.Start().ok());
    Feed feed;
    for (std::uint32_t s = 0; s < 3; ++s) {
      feed.frames.push_back(MakeRawFrame(dev.format(), s));
    }
    dev.SetGenerator(FeedFrame, &feed);
    int ok = 0, lost = 0;
    const Counts c = Stream(dev, source, &ok, &lost);
    CHECK(ok == kFrames - 10);
    CHECK(lost == 10);
    CHECK(c.news == 0);
    CHECK(c.mallocs == 0);
    CHECK(c.frees == 0);
  }
}

// 640x480 frames as webcams send them: 4:2:2 and 4:2:0 from TurboJPEG, and
// 4:2:0 with restart markers (libjpeg's compressor; tjCompress2 has no
// restart option). Three frames of each, fed in turn.
std::vector<std::uint8_t> MjpegFrame(int kind, int k, int w, int h) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = static_cast<std::uint8_t>((x + 2 * y + 40 * k) & 0xFF);
      p[1] = static_cast<std::uint8_t>((3 * x + y) & 0xFF);
      p[2] = static_cast<std::uint8_t>((x ^ y) & 0xFF);
    }
  }
  if (kind == 2) {
    pirfnav_test::JpegSpec spec;
    spec.width = w;
    spec.height = h;
    spec.sampling[0][0] = 2;
    spec.sampling[0][1] = 2;
    spec.restart_interval = 8;
    return pirfnav_test::EncodeJpeg(spec, rgb.data());
  }
  tjhandle tj = tjInitCompress();
  REQUIRE(tj != nullptr);
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  REQUIRE(tjCompress2(tj, rgb.data(), w, 3 * w, h, TJPF_RGB, &jpeg, &size,
                      kind == 0 ? TJSAMP_422 : TJSAMP_420, 90, 0) == 0);
  std::vector<std::uint8_t> out(jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(tj);
  return out;
}

TEST_CASE("heap: MJPEG makes no allocation in 1000 frames") {
  const int w = 640, h = 480;
  const std::string kinds[] = {"4:2:2", "4:2:0", "4:2:0 with restart markers"};
  for (int kind = 0; kind < 3; ++kind) {
    CAPTURE(kinds[kind]);
    Feed feed;
    for (int k = 0; k < 3; ++k) feed.frames.push_back(MjpegFrame(kind, k, w, h));
    if (kind == 2) {
      const std::vector<std::uint8_t>& f = feed.frames[0];
      bool has_rst = false;
      for (std::size_t i = 0; i + 1 < f.size(); ++i) {
        has_rst = has_rst || (f[i] == 0xFF && f[i + 1] >= 0xD0 && f[i + 1] <= 0xD7);
      }
      REQUIRE(has_rst);
    }
    FakeV4l2Device dev;
    dev.logging = false;
    V4l2SourceOptions options;
    options.syscalls = &dev;
    options.formats[0] = V4l2PixelFormat::kMjpeg;
    options.format_count = 1;
    V4l2Source source;
    REQUIRE(source.Open(dev.path, options).ok());
    REQUIRE(source.Start().ok());
    dev.SetGenerator(FeedFrame, &feed);
    int ok = 0, lost = 0;
    const Counts c = Stream(dev, source, &ok, &lost);
    CHECK(ok == kFrames - 10);
    CHECK(lost == 10);  // cut JPEGs: decoded, found truncated, skipped
    // libjpeg's working memory comes from the decoder's arena (made at
    // Open), also on the frames that fail; before that change libjpeg
    // (inside tjDecompress2) made about 7 mallocs a frame.
    MESSAGE(kinds[kind] << ": mallocs per MJPEG frame: "
            << static_cast<double>(c.mallocs) / kFrames);
    CHECK(c.news == 0);
    CHECK(c.mallocs == 0);
    CHECK(c.frees == 0);
  }
}

}  // namespace
