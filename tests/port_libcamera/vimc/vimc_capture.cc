// Capture test of port/libcamera against a real pipeline: libcamera's vimc
// pipeline handler on the kernel's vimc driver (virtual sensor -> debayer
// -> scaler -> capture, a media-controller device like a CSI camera), in a
// qemu guest (see run-vimc-test.sh). Dynamically linked: the initramfs
// carries its libraries.
//
//   pirfnav-vimc-capture [WIDTH HEIGHT [FRAMES]]
//
// One LibcameraSource (libcamera allows one camera manager per process),
// four starts, each streaming FRAMES frames and stopped:
//   1. the default format list: vimc offers only packed RGB (RGB888,
//      BGR888), so the source must fall through the Y-plane formats to
//      RGB888;
//   2. BGR888 only, 3. RGB888 only (the opposite byte order);
//   4. Reopen() (Stop + Open by id + Start), as after an unplug.
// Every frame must have the configured size, an index above the last one
// (gaps are frames dropped for this consumer, counted), a wide luma range,
// and vimc's colour bars (white, yellow, cyan, green, magenta, red, blue,
// black at 75%) as they look with red and blue in their places: white the
// brightest, black the darkest, yellow above cyan and red above blue. A
// wrong byte order swaps red and blue, which turns yellow into cyan and red
// into blue and fails both. (Only these comparisons: vimc renders the bars
// with green in them darker than the ITU-R values - seen: yellow, cyan,
// green 141 78 67 where 169 134 112 were due, while white, magenta, red,
// blue, black are exact: 191 79 57 22 0 - so green falls below magenta.)
//
// Heap: every allocation is counted (alloc_count.h), by thread: the calls
// to Next() on this (the consumer) thread must allocate nothing; what
// libcamera's threads allocate meanwhile (the completion callback runs on
// libcamera's pipeline thread and requeues the request there: Request::
// reuse(), Camera::queueRequest(), the pipeline handler and IPA) is
// reported per completed frame, not judged.
//
// Prints one line per step and "RESULT PASS" or "RESULT FAIL"; exit 0 or 1,
// 77 when libcamera lists no camera.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "alloc_count.h"  // counting malloc & co. (tests/alloc_count.h)
#include "pirfnav/port/libcamera_source.h"

namespace {

using pirfnav::Frame;
using pirfnav::LibcameraGrayFormat;
using pirfnav::LibcameraGrayFormatName;
using pirfnav::LibcameraSource;
using pirfnav::LibcameraSourceOptions;
using pirfnav::Status;

int g_failures = 0;

void Fail(const char* what, const Status& status) {
  std::printf("FAIL %s: %s\n", what, status.message());
  ++g_failures;
}

// The colour bars, sampled at the middle of each of the 8 bars on the
// middle row, checked as described at the top.
bool BarsInOrder(const pirfnav::GrayImageView& image, int levels[8]) {
  const std::uint8_t* row = image.row(image.height / 2);
  for (int k = 0; k < 8; ++k) levels[k] = row[(2 * k + 1) * image.width / 16];
  constexpr int kMargin = 8;  // luma levels; the pairs differ by 50 and more
  bool ok = levels[1] > levels[2] + kMargin && levels[5] > levels[6] + kMargin;
  for (int k = 1; k < 7; ++k) {
    ok = ok && levels[0] > levels[k] + kMargin && levels[k] > levels[7] + kMargin;
  }
  return ok;
}

struct RunStats {
  int frames = 0;
  int gaps = 0;               // frames skipped between two Next() results
  long next_allocations = 0;  // this thread, inside Next()
  long other_allocations = 0; // every other thread, while streaming
  std::uint64_t completed = 0;
  // The same from the kWarmUp-th frame on: libcamera's start-up (IPA
  // configuration, first requests) left out.
  long steady_other_allocations = 0;
  std::uint64_t steady_completed = 0;
};

// Streams `frames` frames from a started source and checks each.
constexpr int kWarmUp = 5;

bool Stream(LibcameraSource& source, int frames, RunStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const std::uint64_t completed_before = source.completed();
  const long all_before = pirfnav_test::Allocations();
  const long mine_before = pirfnav_test::ThreadAllocations();
  int last_index = -1;
  int first_bars[8] = {};
  bool ok = true;
  long steady_all = 0, steady_mine = 0;
  std::uint64_t steady_completed = 0;
  for (int i = 0; i < frames && ok; ++i) {
    if (i == kWarmUp) {
      steady_all = pirfnav_test::Allocations();
      steady_mine = pirfnav_test::ThreadAllocations();
      steady_completed = source.completed();
    }
    Frame frame;
    const long t0 = pirfnav_test::ThreadAllocations();
    const Status s = source.Next(&frame);
    stats->next_allocations += pirfnav_test::ThreadAllocations() - t0;
    if (!s.ok()) {
      Fail("Next", s);
      return false;
    }
    if (frame.index <= last_index || frame.image.width != source.width() ||
        frame.image.height != source.height() || frame.image.stride < frame.image.width ||
        std::strcmp(frame.name, source.camera_id()) != 0) {
      std::printf("FAIL frame %d: index %d after %d, %dx%d stride %td, name %s\n", i,
                  frame.index, last_index, frame.image.width, frame.image.height,
                  frame.image.stride, frame.name);
      ++g_failures;
      return false;
    }
    if (last_index >= 0) stats->gaps += frame.index - last_index - 1;
    last_index = frame.index;
    int lo = 255, hi = 0;
    for (int y = 0; y < frame.image.height; ++y) {
      const std::uint8_t* row = frame.image.row(y);
      for (int x = 0; x < frame.image.width; ++x) {
        lo = row[x] < lo ? row[x] : lo;
        hi = row[x] > hi ? row[x] : hi;
      }
    }
    int bars[8];
    const bool in_order = BarsInOrder(frame.image, bars);
    if (i == 0) std::memcpy(first_bars, bars, sizeof bars);
    if (hi - lo < 100 || !in_order) {
      std::printf("FAIL frame %d: luma %d..%d, bars %d %d %d %d %d %d %d %d\n", frame.index, lo,
                  hi, bars[0], bars[1], bars[2], bars[3], bars[4], bars[5], bars[6], bars[7]);
      ++g_failures;
      ok = false;
    }
    ++stats->frames;
  }
  const long mine = pirfnav_test::ThreadAllocations() - mine_before;
  stats->other_allocations = pirfnav_test::Allocations() - all_before - mine;
  stats->completed = source.completed() - completed_before;
  if (stats->frames > kWarmUp) {
    stats->steady_other_allocations = pirfnav_test::Allocations() - steady_all -
                                      (pirfnav_test::ThreadAllocations() - steady_mine);
    stats->steady_completed = source.completed() - steady_completed;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("  %d frames in %.1f s (%.1f fps), %d skipped between them; bars %d %d %d %d %d "
              "%d %d %d\n",
              stats->frames, seconds, stats->frames / seconds, stats->gaps, first_bars[0],
              first_bars[1], first_bars[2], first_bars[3], first_bars[4], first_bars[5],
              first_bars[6], first_bars[7]);
  const auto per = [](long n, std::uint64_t d) {
    return d > 0 ? static_cast<double>(n) / static_cast<double>(d) : 0.0;
  };
  std::printf("  heap: Next() on the consumer thread %ld allocations; libcamera's threads %ld "
              "over %llu completed frames (%.1f a frame), %ld over the %llu from frame %d on "
              "(%.1f a frame)\n",
              stats->next_allocations, stats->other_allocations,
              static_cast<unsigned long long>(stats->completed),
              per(stats->other_allocations, stats->completed), stats->steady_other_allocations,
              static_cast<unsigned long long>(stats->steady_completed), kWarmUp,
              per(stats->steady_other_allocations, stats->steady_completed));
  if (stats->next_allocations != 0) {
    std::printf("FAIL Next() allocated on the consumer thread\n");
    ++g_failures;
    ok = false;
  }
  return ok;
}

// One start: prints the configuration, streams, stops.
struct Totals {
  long long frames = 0;  // handed out by Next()
  long long gaps = 0;
  int runs = 0;
};

void Run(LibcameraSource& source, const char* what, LibcameraGrayFormat expected, int frames,
         Totals* totals) {
  std::printf("%s: %s %dx%d stride %zu, %d buffers (%zu bytes mapped), luma image %zu bytes\n",
              what, LibcameraGrayFormatName(source.format()), source.width(), source.height(),
              source.stride(), source.buffer_count(), source.buffer_bytes(),
              source.luma_bytes());
  if (source.format() != expected) {
    std::printf("FAIL %s: format %s, expected %s\n", what,
                LibcameraGrayFormatName(source.format()), LibcameraGrayFormatName(expected));
    ++g_failures;
  }
  const std::size_t pixels =
      static_cast<std::size_t>(source.width()) * static_cast<std::size_t>(source.height());
  if (source.luma_bytes() != pixels) {
    std::printf("FAIL %s: luma image of %zu bytes, %zu expected\n", what, source.luma_bytes(),
                pixels);
    ++g_failures;
  }
  if (source.stride() < static_cast<std::size_t>(source.width()) * 3) {
    std::printf("FAIL %s: stride %zu is short of 3 x %d\n", what, source.stride(),
                source.width());
    ++g_failures;
  }
  RunStats stats;
  Stream(source, frames, &stats);
  totals->frames += stats.frames;
  totals->gaps += stats.gaps;
  ++totals->runs;
  source.Stop();
  if (source.streaming() || source.luma_bytes() != 0 || source.buffer_count() != 0) {
    std::printf("FAIL %s: still streaming, or buffers kept, after Stop\n", what);
    ++g_failures;
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int width = argc > 2 ? std::atoi(argv[1]) : 640;
  const int height = argc > 2 ? std::atoi(argv[2]) : 480;
  const int frames = argc > 3 ? std::atoi(argv[3]) : 30;

  LibcameraSource source;
  Status s = source.StartManager();
  if (!s.ok()) {
    Fail("StartManager", s);
    return 1;
  }
  if (source.camera_count() == 0) {
    std::printf("SKIP: libcamera lists no camera (no vimc here)\n");
    return 77;
  }
  for (int i = 0; i < source.camera_count(); ++i) {
    std::printf("camera %d: %s\n", i, source.camera_id_at(i));
  }

  LibcameraSourceOptions options;
  options.width = width;
  options.height = height;
  // Generous: the guest's CPU is emulated, and vimc renders in software.
  options.timeout_ms = 10000;
  const pirfnav::LibcameraCameraSelector first;  // camera 0
  Totals totals;

  // 1. Defaults: no Y-plane format on vimc, so RGB888 (first packed one).
  s = source.Open(first, options);
  if (s.ok()) s = source.Start();
  if (s.ok()) {
    Run(source, "default formats", LibcameraGrayFormat::kRgb888, frames, &totals);
  } else {
    Fail("Open/Start with the default formats", s);
  }

  // 2., 3. One format each, the two byte orders.
  for (LibcameraGrayFormat f : {LibcameraGrayFormat::kBgr888, LibcameraGrayFormat::kRgb888}) {
    LibcameraSourceOptions one = options;
    one.formats[0] = f;
    one.format_count = 1;
    s = source.Open(first, one);
    if (s.ok()) s = source.Start();
    if (!s.ok()) {
      Fail(LibcameraGrayFormatName(f), s);
      continue;
    }
    Run(source, LibcameraGrayFormatName(f), f, frames, &totals);
  }

  // 4. Reopen(): the same camera by id, with the last options (RGB888).
  s = source.Reopen();
  if (s.ok()) {
    Run(source, "Reopen", LibcameraGrayFormat::kRgb888, frames, &totals);
  } else {
    Fail("Reopen", s);
  }

  // Conservation: every completed frame was handed out, dropped (replaced
  // in the handoff before the consumer took it), or still waiting in the
  // handoff when Stop() came: at most one a run. Index gaps are drops the
  // consumer saw; drops after its last Next() of a run it cannot see.
  const long long completed = static_cast<long long>(source.completed());
  const long long dropped = static_cast<long long>(source.dropped());
  const long long left = completed - totals.frames - dropped;
  std::printf("%d runs: completed %lld frames, handed out %lld, dropped %lld (%lld seen as index "
              "gaps), %lld left in the handoff at Stop()\n",
              totals.runs, completed, totals.frames, dropped, totals.gaps, left);
  if (left < 0 || left > totals.runs || totals.gaps > dropped) {
    std::printf("FAIL frame accounting does not add up\n");
    ++g_failures;
  }
  std::printf("RESULT %s (%d failures)\n", g_failures == 0 ? "PASS" : "FAIL", g_failures);
  std::fflush(stdout);
  return g_failures == 0 ? 0 : 1;
}
