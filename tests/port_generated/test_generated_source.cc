// Tests of the generated sequence: determinism, option checks, indexing,
// ground truth, and - with OpenCV's SIFT, which the pipeline will use - that
// the world really is trackable and that revisits are recognisable.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "pirfnav/port/generated_source.h"

// Counts heap allocations so a test can assert that Next() makes none.
// GCC's -Wmismatched-new-delete cannot tell that these replacements pair
// malloc with free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
// The nothrow forms too: GeneratedSource::Open allocates with them, and
// they must reach the std::free below (ASan's own would not pair with it).
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

using pirfnav::GeneratedSegment;
using pirfnav::GeneratedSequenceOptions;
using pirfnav::GeneratedSource;
using pirfnav::Result;
using pirfnav::StatusCode;

std::vector<std::uint8_t> Render(const GeneratedSource& src, int index) {
  const GeneratedSequenceOptions& o = src.options();
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(o.width) * o.height);
  const pirfnav::GrayImageSpan span{pixels.data(), o.width, o.height, o.width};
  const pirfnav::Status s = src.RenderTo(index, span);
  REQUIRE_MESSAGE(s.ok(), s.message());
  return pixels;
}

double MeanAbsDiff(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  REQUIRE(a.size() == b.size());
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += std::abs(int{a[i]} - int{b[i]});
  return sum / static_cast<double>(a.size());
}

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Features Sift(std::vector<std::uint8_t>& pixels, const GeneratedSequenceOptions& o) {
  static cv::Ptr<cv::SIFT> sift = cv::SIFT::create();  // default parameters
  const cv::Mat image(o.height, o.width, CV_8UC1, pixels.data());
  Features f;
  sift->detectAndCompute(image, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

struct Match {
  cv::Point2f from, to;
};

// Lowe's ratio test (0.8) on brute-force 2-NN matches.
std::vector<Match> RatioMatches(const Features& a, const Features& b) {
  std::vector<Match> out;
  if (a.descriptors.empty() || b.descriptors.rows < 2) return out;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(a.descriptors, b.descriptors, knn, 2);
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < 0.8f * m[1].distance) {
      out.push_back({a.keypoints[m[0].queryIdx].pt, b.keypoints[m[0].trainIdx].pt});
    }
  }
  return out;
}

// Matches whose displacement agrees with the known camera motion.
int Consistent(const std::vector<Match>& matches, double dx, double dy, double tol) {
  int n = 0;
  for (const Match& m : matches) {
    const double ex = m.to.x - m.from.x - dx, ey = m.to.y - m.from.y - dy;
    if (ex * ex + ey * ey <= tol * tol) ++n;
  }
  return n;
}

TEST_CASE("option validation names the offending field") {
  struct Case {
    const char* field;
    void (*mutate)(GeneratedSequenceOptions&);
  };
  const Case cases[] = {
      {"width", [](GeneratedSequenceOptions& o) { o.width = 8; }},
      {"height", [](GeneratedSequenceOptions& o) { o.height = 100000; }},
      {"step_px", [](GeneratedSequenceOptions& o) { o.step_px = 0; }},
      {"frames_per_lap", [](GeneratedSequenceOptions& o) { o.frames_per_lap = 0; }},
      // Route (9 x 64 px) shorter than the 640 px frame.
      {"frames_per_lap", [](GeneratedSequenceOptions& o) { o.frames_per_lap = 9; }},
      {"laps", [](GeneratedSequenceOptions& o) { o.laps = 0; }},
      {"laps", [](GeneratedSequenceOptions& o) { o.laps = 1 << 30; }},
      {"new_territory_frames", [](GeneratedSequenceOptions& o) { o.new_territory_frames = -1; }},
      {"revisit_offset_px", [](GeneratedSequenceOptions& o) { o.revisit_offset_px = 9.0f; }},
      {"revisit_gain", [](GeneratedSequenceOptions& o) { o.revisit_gain = -0.1f; }},
      {"revisit_noise", [](GeneratedSequenceOptions& o) { o.revisit_noise = 100; }},
  };
  for (const Case& c : cases) {
    GeneratedSequenceOptions o;
    c.mutate(o);
    GeneratedSource src;
    const pirfnav::Status s = src.Open(o);
    CAPTURE(c.field);
    CAPTURE(s.message());
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(std::strstr(s.message(), c.field) != nullptr);
    CHECK_FALSE(src.is_open());
  }
}

TEST_CASE("calls before Open fail cleanly") {
  GeneratedSource src;
  pirfnav::Frame frame;
  CHECK(src.Next(&frame).code() == StatusCode::kFailedPrecondition);
  CHECK(src.size() == 0);
  CHECK(src.Info(0).status().code() == StatusCode::kFailedPrecondition);
  CHECK(src.WriteGroundTruthCsv(stdout, 24.0).code() == StatusCode::kFailedPrecondition);
}

TEST_CASE("frame count and indices and names") {
  GeneratedSequenceOptions o;
  o.frames_per_lap = 60;
  o.laps = 3;
  o.new_territory_frames = 7;
  GeneratedSource src;
  REQUIRE(src.Open(o).ok());
  CHECK(src.size() == 3 * 60 + 7);
  pirfnav::Frame frame;
  for (int i = 0; i < src.size(); ++i) {
    const pirfnav::Status s = src.Next(&frame);
    REQUIRE_MESSAGE(s.ok(), s.message());
    CHECK(frame.index == i);
    CHECK(frame.image.width == 640);
    CHECK(frame.image.height == 480);
    CHECK(frame.image.stride == 640);
    char expected[32];
    std::snprintf(expected, sizeof(expected), "generated/%06d", i);
    CHECK(std::string(frame.name) == expected);
  }
  CHECK(src.Next(&frame).code() == StatusCode::kOutOfRange);

  // Segments: [0,60) lap 1, [60,67) detour, [67,127) lap 2, [127,187) lap 3.
  CHECK(src.Info(59).value().segment == GeneratedSegment::kFirstLap);
  CHECK(src.Info(60).value().segment == GeneratedSegment::kNewTerritory);
  CHECK(src.Info(66).value().place == 6);
  CHECK(src.Info(67).value().segment == GeneratedSegment::kRevisit);
  CHECK(src.Info(67).value().lap == 2);
  CHECK(src.Info(67).value().place == 0);
  CHECK(src.Info(127 + 5).value().lap == 3);
  CHECK(src.Info(127 + 5).value().place == 5);
  CHECK(src.Info(187).status().code() == StatusCode::kInvalidArgument);

  REQUIRE(src.Seek(185).ok());
  REQUIRE(src.Next(&frame).ok());
  CHECK(frame.index == 185);
  CHECK(src.Seek(188).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("same seed gives identical frames and another seed different ones") {
  GeneratedSequenceOptions o;
  GeneratedSource a, b, c;
  REQUIRE(a.Open(o).ok());
  REQUIRE(b.Open(o).ok());
  o.seed = 2;
  REQUIRE(c.Open(o).ok());
  for (int index : {0, 37, 119, 120, 125, 130, 200, 249}) {
    CAPTURE(index);
    const auto fa = Render(a, index);
    CHECK(fa == Render(b, index));
    CHECK(MeanAbsDiff(fa, Render(c, index)) > 20.0);
  }
  // Next() and RenderTo() agree.
  pirfnav::Frame frame;
  REQUIRE(a.Seek(200).ok());
  REQUIRE(a.Next(&frame).ok());
  CHECK(std::memcmp(frame.image.data, Render(b, 200).data(), 640 * 480) == 0);
}

TEST_CASE("the closed route is seamless: the last lap-1 frame continues into lap 2") {
  GeneratedSequenceOptions o;
  o.revisit_offset_px = 0;
  o.revisit_gain = 0;
  o.revisit_noise = 0;
  GeneratedSource src;
  REQUIRE(src.Open(o).ok());
  const int f = o.frames_per_lap, first_revisit = f + o.new_territory_frames;
  // Without perturbation a revisit is pixel-identical to its lap-1 frame...
  CHECK(Render(src, first_revisit + 17) == Render(src, 17));
  // ...and lap-2 frame 0 is lap-1's last frame shifted by one step.
  const auto last = Render(src, f - 1), next = Render(src, first_revisit);
  for (int y = 0; y < o.height; y += 7) {
    REQUIRE(std::memcmp(&last[y * 640 + o.step_px], &next[y * 640], 640 - o.step_px) == 0);
  }
}

TEST_CASE("ground truth: revisits refer to the earlier frames near them and nothing else does") {
  GeneratedSequenceOptions o;
  o.laps = 3;
  GeneratedSource src;
  REQUIRE(src.Open(o).ok());
  const int f = o.frames_per_lap, n = o.new_territory_frames;
  const double tol = src.default_tolerance_px();
  CHECK(tol == 128.0);
  int refs[64];
  for (int q = 0; q < f + n; ++q) {
    CAPTURE(q);
    Result<int> count = src.References(q, tol, refs, 64);
    REQUIRE(count.ok());
    if (q < f - 2 || q >= f) {
      CHECK(count.value() == 0);  // new places, and the detour
    } else {
      // Lap 1 closes: its last two frames are within two steps of frame 0.
      CHECK(count.value() == q - (f - 3));
      CHECK(refs[0] == 0);
    }
  }
  for (int q = f + n; q < src.size(); ++q) {
    const int k = (q - f - n) % f;
    CAPTURE(q);
    Result<int> count = src.References(q, tol, refs, 64);
    REQUIRE(count.ok());
    // Offsets are at most 2 px, so the frames 0 and +-1 steps away are
    // always within 128 px and +-3 steps never are: 3..5 lap-1 references,
    // and as many of each earlier revisit lap (and of the query's own lap
    // where it wraps round onto its start, at least half a lap back).
    int lap1 = 0;
    bool has_k = false;
    for (int i = 0; i < count.value(); ++i) {
      CAPTURE(refs[i]);
      CHECK(refs[i] < q);
      const int place = refs[i] < f ? refs[i] : (refs[i] - f - n) % f;
      lap1 += refs[i] < f;
      int d = place - k;
      if (d > f / 2) d -= f;
      if (d < -f / 2) d += f;
      CHECK(d >= -2);
      CHECK(d <= 2);
      has_k = has_k || refs[i] == k;
      if (refs[i] >= f + n && (refs[i] - f - n) / f == (q - f - n) / f) {
        CHECK(2 * (q - refs[i]) >= f);  // own lap: only the wrap-around
      }
    }
    CHECK(lap1 >= 3);
    CHECK(lap1 <= 5);
    CHECK(has_k);
    const int lap = (q - f - n) / f;  // 0 for lap 2
    CHECK(count.value() <= 5 * (lap + 2));
  }
  // The end of a revisit lap refers to that lap's own first frames too.
  {
    const int end_of_lap2 = f + n + f - 1;
    Result<int> c = src.References(end_of_lap2, tol, refs, 64);
    REQUIRE(c.ok());
    bool own_start = false;
    for (int i = 0; i < c.value(); ++i) own_start = own_start || refs[i] == f + n;
    CHECK(own_start);
  }
  // Near the lap start references wrap round the closed route.
  Result<int> wrap = src.References(f + n, tol, refs, 64);
  REQUIRE(wrap.ok());
  bool has_last = false;
  for (int i = 0; i < wrap.value(); ++i) has_last = has_last || refs[i] == f - 1;
  CHECK(has_last);
  // snprintf-style: the full count even when the array is short.
  Result<int> full = src.References(f + n + 50, tol, refs, 0);
  Result<int> one = src.References(f + n + 50, tol, refs, 1);
  CHECK(full.value() == one.value());
  CHECK(src.References(f + n, -1.0, refs, 64).status().code() == StatusCode::kInvalidArgument);

  // The CSV lists exactly those pairs, after a header of '#' lines.
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  REQUIRE(src.WriteGroundTruthCsv(file, tol).ok());
  std::rewind(file);
  char line[512];
  int pairs = 0, header = 0, expected = 0;
  bool saw_generated = false;
  while (std::fgets(line, sizeof(line), file)) {
    if (line[0] == '#') {
      REQUIRE(pairs == 0);  // header first
      ++header;
      saw_generated = saw_generated || std::strstr(line, "GENERATED") != nullptr;
      continue;
    }
    int q = -1, r = -1;
    REQUIRE(std::sscanf(line, "%d,%d", &q, &r) == 2);
    CHECK((q >= f + n || q >= f - 2));
    CHECK(r >= 0);
    CHECK(r < q);  // an earlier frame
    CHECK((r < f || r >= f + n));  // never the detour
    ++pairs;
  }
  std::fclose(file);
  for (int q = 0; q < src.size(); ++q) expected += src.References(q, tol, nullptr, 0).value();
  CHECK(header > 0);
  CHECK(saw_generated);
  CHECK(pairs == expected);
}

TEST_CASE("revisits are close to the original but not identical") {
  GeneratedSource src;
  REQUIRE(src.Open(GeneratedSequenceOptions{}).ok());
  const int f = 120, first_revisit = 130;
  for (int k : {0, 30, 77, 119}) {
    CAPTURE(k);
    const auto original = Render(src, k);
    const auto revisit = Render(src, first_revisit + k);
    const auto far = Render(src, (k + f / 2) % f);
    const double near_diff = MeanAbsDiff(original, revisit);
    const double far_diff = MeanAbsDiff(original, far);
    MESSAGE("k=", k, " mean |revisit - original| = ", near_diff,
            ", |far - original| = ", far_diff);
    CHECK(near_diff > 1.0);
    CHECK(near_diff < 0.6 * far_diff);
  }
}

TEST_CASE("the largest allowed perturbation and odd sizes stay inside the panorama") {
  GeneratedSequenceOptions o;
  o.width = 97;  // odd sizes, a route exactly one frame long, one-frame detour
  o.height = 33;
  o.step_px = 97;
  o.frames_per_lap = 1;
  o.new_territory_frames = 1;
  o.laps = 40;
  o.revisit_offset_px = 8.0f;
  o.revisit_gain = 0.5f;
  o.revisit_noise = 64;
  GeneratedSource src;
  const pirfnav::Status s = src.Open(o);
  REQUIRE_MESSAGE(s.ok(), s.message());
  pirfnav::Frame frame;
  int frames = 0;
  while (src.Next(&frame).ok()) ++frames;
  CHECK(frames == 41);
  int refs[4];
  // The only lap-1 frame is within 8*sqrt(2) px of every revisit.
  CHECK(src.References(2, 12.0, refs, 4).value() == 1);
}

TEST_CASE("many laps cost no memory and render anywhere") {
  GeneratedSequenceOptions o;
  GeneratedSource two, many;
  REQUIRE(two.Open(o).ok());
  o.laps = 800;  // ~96 000 frames
  REQUIRE(many.Open(o).ok());
  CHECK(many.memory_bytes() == two.memory_bytes());
  CHECK(many.size() == 800 * 120 + 10);
  MESSAGE("memory_bytes = ", many.memory_bytes(), " for ", many.size(), " frames");
  CHECK(many.memory_bytes() < 8u * 1024 * 1024);
  const int last = many.size() - 1;
  CHECK(many.Info(last).value().lap == 800);
  int refs[8];
  Result<int> count = many.References(last, many.default_tolerance_px(), refs, 8);
  REQUIRE(count.ok());
  CHECK(count.value() >= 3);
  (void)Render(many, last);
}

TEST_CASE("Next() does not allocate and is fast") {
  GeneratedSource src;
  GeneratedSequenceOptions o;
  o.laps = 3;
  REQUIRE(src.Open(o).ok());
  pirfnav::Frame frame;
  double clean_ms = 0, revisit_ms = 0;
  const long before = g_allocations.load();
  for (int i = 0; i < src.size(); ++i) {
    if (!src.Next(&frame).ok()) break;
    (i < 130 ? clean_ms : revisit_ms) += frame.decode_ms;
  }
  const long after = g_allocations.load();
  CHECK(after == before);
  CHECK(frame.index == src.size() - 1);
  MESSAGE("render ms/frame: lap 1 + detour ", clean_ms / 130, ", revisits ",
          revisit_ms / (src.size() - 130));
}

TEST_CASE("SIFT finds several hundred keypoints per frame") {
  GeneratedSource src;
  REQUIRE(src.Open(GeneratedSequenceOptions{}).ok());
  int min_count = 1 << 30, max_count = 0;
  long total = 0, frames = 0;
  // Lap 1, detour and lap 2 frames.
  for (int index : {0, 15, 40, 60, 90, 119, 120, 125, 129, 130, 170, 249}) {
    auto pixels = Render(src, index);
    const int count = static_cast<int>(Sift(pixels, src.options()).keypoints.size());
    CAPTURE(index);
    CHECK(count >= 200);
    min_count = std::min(min_count, count);
    max_count = std::max(max_count, count);
    total += count;
    ++frames;
  }
  MESSAGE("SIFT keypoints per 640x480 frame: min ", min_count, ", mean ", total / frames,
          ", max ", max_count);
}

TEST_CASE("SIFT tracks features across 5 frames and recognises revisits") {
  GeneratedSource src;
  const GeneratedSequenceOptions o;
  REQUIRE(src.Open(o).ok());
  const int f = o.frames_per_lap, first_revisit = f + o.new_territory_frames;

  // Tracking: frame k and k+4 (4 steps = 256 px apart, the span of a
  // 5-frame PIRF window) share many features whose motion is the camera's.
  for (int k : {10, 70}) {
    auto a = Render(src, k);
    auto b = Render(src, k + 4);
    const auto matches = RatioMatches(Sift(a, o), Sift(b, o));
    const int consistent = Consistent(matches, -4.0 * o.step_px, 0.0, 2.0);
    MESSAGE("frame ", k, " -> ", k + 4, ": ", matches.size(), " ratio matches, ", consistent,
            " consistent with the camera motion");
    CHECK(consistent >= 150);
  }

  // Recognition: lap-2 frame k vs its lap-1 reference and a far lap-1 frame.
  for (int k : {5, 33, 64, 100}) {
    auto revisit = Render(src, first_revisit + k);
    auto reference = Render(src, k);
    auto far = Render(src, (k + f / 2) % f);  // half the route away: no shared pixel
    const Features fr = Sift(revisit, o);
    const auto near_matches = RatioMatches(fr, Sift(reference, o));
    const auto far_matches = RatioMatches(fr, Sift(far, o));
    const pirfnav::GeneratedFrameInfo info = src.Info(first_revisit + k).value();
    const int consistent = Consistent(near_matches, info.x_px - k * o.step_px, info.y_px, 2.0);
    MESSAGE("lap-2 frame ", k, ": ", near_matches.size(), " ratio matches with its lap-1 "
            "reference (", consistent, " at the true offset), ", far_matches.size(),
            " with a far lap-1 frame");
    CHECK(consistent >= 150);
    CHECK(near_matches.size() >= 5 * (far_matches.size() + 1));
  }
}

// ---- Sessions: a lap starting elsewhere, a later visit (kidnapped robot) --

std::string GroundTruthText(const GeneratedSource& src) {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  REQUIRE(src.WriteGroundTruthCsv(file, src.half_view_tolerance_px()).ok());
  std::rewind(file);
  std::string text;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, file)) > 0) text.append(buf, n);
  std::fclose(file);
  return text;
}

std::vector<int> Refs(const GeneratedSource& src, int q) {
  std::vector<int> refs(64);
  const Result<int> n = src.References(q, src.half_view_tolerance_px(), refs.data(), 64);
  REQUIRE(n.ok());
  refs.resize(static_cast<std::size_t>(std::min(n.value(), 64)));
  return refs;
}

std::vector<int> CrossRefs(const GeneratedSource& later, const GeneratedSource& earlier, int q,
                           double tol) {
  std::vector<int> refs(64);
  const Result<int> n = later.CrossReferences(earlier, q, tol, refs.data(), 64);
  REQUIRE_MESSAGE(n.ok(), n.status().message());
  refs.resize(static_cast<std::size_t>(std::min(n.value(), 64)));
  return refs;
}

TEST_CASE("start_place 0 and session 0 given explicitly are the default sequence") {
  GeneratedSequenceOptions o;
  GeneratedSource a, b;
  REQUIRE(a.Open(o).ok());
  o.start_place = 0;
  o.session = 0;
  REQUIRE(b.Open(o).ok());
  CHECK(b.start_place() == 0);
  for (int index : {0, 57, 119, 120, 129, 130, 200, 249}) {
    CAPTURE(index);
    CHECK(Render(a, index) == Render(b, index));
    CHECK(b.Info(index).value().route_place ==
          (index < 120 ? index : index < 130 ? -1 : (index - 130) % 120));
  }
  CHECK(GroundTruthText(a) == GroundTruthText(b));
  CHECK(GroundTruthText(a).find("start_place") == std::string::npos);
}

TEST_CASE("start_place and session are checked and name themselves") {
  for (int bad : {-2, 120, 1000}) {
    GeneratedSequenceOptions o;
    o.start_place = bad;
    GeneratedSource src;
    const pirfnav::Status s = src.Open(o);
    CAPTURE(bad);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(std::strstr(s.message(), "start_place") != nullptr);
  }
  for (int bad : {-1, (1 << 20) + 1}) {
    GeneratedSequenceOptions o;
    o.session = bad;
    GeneratedSource src;
    const pirfnav::Status s = src.Open(o);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(std::strstr(s.message(), "session") != nullptr);
  }
}

TEST_CASE("a lap can start anywhere on the route") {
  GeneratedSequenceOptions o;
  GeneratedSource base, shifted;
  REQUIRE(base.Open(o).ok());
  o.start_place = 57;
  REQUIRE(shifted.Open(o).ok());
  CHECK(shifted.start_place() == 57);
  CHECK(shifted.size() == base.size());
  // Session 0, lap 1: the same plain crops, 57 places on (round the loop).
  for (int i : {0, 10, 62, 63, 119}) {
    CAPTURE(i);
    CHECK(Render(shifted, i) == Render(base, (57 + i) % 120));
    const pirfnav::GeneratedFrameInfo info = shifted.Info(i).value();
    CHECK(info.place == i);
    CHECK(info.route_place == (57 + i) % 120);
    CHECK(info.x_px == ((57 + i) % 120) * o.step_px);
  }
  CHECK(Render(shifted, 125) == Render(base, 125));  // the detour is not on the route
  // Revisits follow the same shifted route.
  CHECK(shifted.Info(130).value().route_place == 57);
  CHECK(std::abs(shifted.Info(130).value().x_px - 57 * o.step_px) <= 2.0);
  // Its own ground truth: the revisit of frame 0 is frame 0 (same place).
  const std::vector<int> refs = Refs(shifted, 130);
  CHECK(std::find(refs.begin(), refs.end(), 0) != refs.end());
  // Lap 1 closes onto its own start: frame 119 is place 56, next to 57.
  const std::vector<int> wrap = Refs(shifted, 119);
  CHECK(std::find(wrap.begin(), wrap.end(), 0) != wrap.end());
  CHECK(GroundTruthText(shifted).find("start_place=57") != std::string::npos);
}

TEST_CASE("a random start is drawn from seed and session, the same every time") {
  GeneratedSequenceOptions o;
  o.start_place = pirfnav::kRandomStartPlace;
  std::vector<int> starts;
  for (int session = 0; session < 6; ++session) {
    o.session = session;
    GeneratedSource a, b;
    REQUIRE(a.Open(o).ok());
    REQUIRE(b.Open(o).ok());
    CHECK(a.start_place() == b.start_place());
    CHECK(a.start_place() >= 0);
    CHECK(a.start_place() < o.frames_per_lap);
    CHECK(a.options().start_place == pirfnav::kRandomStartPlace);
    starts.push_back(a.start_place());
  }
  std::sort(starts.begin(), starts.end());
  CHECK(std::unique(starts.begin(), starts.end()) - starts.begin() >= 3);
  MESSAGE("random starts of sessions 0..5 (seed 1), sorted: ", starts[0], " ", starts[1], " ",
          starts[2], " ", starts[3], " ", starts[4], " ", starts[5]);
}

TEST_CASE("a later session sees the same places, never the same pixels, and a detour of its own") {
  GeneratedSequenceOptions o;
  GeneratedSource first, later;
  REQUIRE(first.Open(o).ok());
  o.session = 1;
  o.start_place = 30;
  REQUIRE(later.Open(o).ok());
  CHECK(later.SameWorld(first));
  for (int i : {0, 45, 100}) {
    CAPTURE(i);
    const auto seen = Render(later, i);
    const auto original = Render(first, (30 + i) % 120);
    const auto far = Render(first, (30 + i + 60) % 120);
    const double near_diff = MeanAbsDiff(seen, original);
    CHECK(near_diff > 1.0);
    CHECK(near_diff < 0.6 * MeanAbsDiff(seen, far));
    CHECK(later.Info(i).value().segment == GeneratedSegment::kFirstLap);
  }
  CHECK(MeanAbsDiff(Render(later, 124), Render(first, 124)) > 20.0);  // detours differ
  // Its revisit laps differ from session 0's too (own offsets and noise).
  CHECK(Render(later, 130) != Render(first, 130 + 30));
}

TEST_CASE("CrossReferences: ground truth of a later session against an earlier one") {
  GeneratedSequenceOptions o;
  GeneratedSource first, later, elsewhere;
  REQUIRE(first.Open(o).ok());
  o.session = 1;
  o.start_place = 30;
  o.laps = 1;
  REQUIRE(later.Open(o).ok());
  const double tol = first.half_view_tolerance_px();
  for (int i = 0; i < 120; ++i) {
    CAPTURE(i);
    const int place = (30 + i) % 120;
    const std::vector<int> refs = CrossRefs(later, first, i, tol);
    // Half a view (320 px, 5 steps): places within 4 steps, in both laps
    // of the earlier session (its lap 2 starts at frame 130).
    CHECK(std::find(refs.begin(), refs.end(), place) != refs.end());
    CHECK(std::find(refs.begin(), refs.end(), 130 + place) != refs.end());
    for (int r : refs) {
      CAPTURE(r);
      CHECK((r < 120 || r >= 130));  // never the earlier detour
      const int rp = first.Info(r).value().route_place;
      int d = rp - place;
      if (d > 60) d -= 120;
      if (d < -60) d += 120;
      CHECK(std::abs(d) <= 5);
    }
  }
  // Its detour is new territory for the earlier session.
  for (int i = 120; i < 130; ++i) CHECK(CrossRefs(later, first, i, tol).empty());
  // The same session's detour is the same strip.
  const std::vector<int> same = CrossRefs(first, first, 125, 0.0);
  REQUIRE(same.size() == 1);
  CHECK(same[0] == 125);
  // Another world: no shared place at all.
  GeneratedSequenceOptions other;
  other.seed = 2;
  REQUIRE(elsewhere.Open(other).ok());
  CHECK_FALSE(elsewhere.SameWorld(first));
  for (int i : {0, 60, 200}) CHECK(CrossRefs(elsewhere, first, i, tol).empty());
  // Arguments.
  int refs[4];
  CHECK(later.CrossReferences(first, 130, tol, refs, 4).status().code() ==
        StatusCode::kInvalidArgument);  // later has 130 frames
  CHECK(later.CrossReferences(first, 0, -1.0, refs, 4).status().code() ==
        StatusCode::kInvalidArgument);
  GeneratedSource closed;
  CHECK(later.CrossReferences(closed, 0, tol, refs, 4).status().code() ==
        StatusCode::kFailedPrecondition);
  // snprintf-style count.
  CHECK(later.CrossReferences(first, 10, tol, nullptr, 0).value() ==
        static_cast<int>(CrossRefs(later, first, 10, tol).size()));
}

}  // namespace
