// Junction detection (lib/pirfnav/junction), the generated panoramic route
// (port/generated/pirfnav/port/panorama_route.h), the event scoring of
// pirfnav-junctions and the junction partition of pirfnav-places.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "junction_eval.h"
#include "panorama_drawing.h"
#include "pirfnav/junction/junction_detector.h"
#include "pirfnav/junction/omni_unwrap.h"
#include "pirfnav/port/luma.h"
#include "pirfnav/port/panorama_route.h"
#include "place_labels.h"

namespace pirfnav {
namespace {

using pirfnav_test::Opening;
using pirfnav_test::TestPanorama;

constexpr int kW = 360;
constexpr int kH = 120;

JunctionOptions SmallOptions() {
  JunctionOptions o;
  o.max_width = kW;
  o.max_height = kH;
  return o;
}

JunctionResult DetectOn(const std::vector<Opening>& openings, std::uint64_t seed = 1) {
  JunctionDetector d;
  REQUIRE(d.Init(SmallOptions()).ok());
  TestPanorama p(kW, kH);
  p.Draw(openings, seed);
  JunctionResult r;
  const Status s = d.Detect(p.view(), &r);
  REQUIRE_MESSAGE(s.ok(), s.message());
  return r;
}

// Circular distance between columns.
int ColumnGap(int a, int b, int w = kW) {
  int d = std::abs(a - b) % w;
  return d > w / 2 ? w - d : d;
}

TEST_CASE("a dead end has one path, a road two, a T three, a crossing four") {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const JunctionResult one = DetectOn({{180, 40}}, seed);
    CHECK(one.paths == 1);
    CHECK_FALSE(one.junction);
    CHECK(one.reason == JunctionReason::kTooFewPaths);

    const JunctionResult two = DetectOn({{90, 40}, {270, 40}}, seed);
    CHECK(two.paths == 2);
    CHECK_FALSE(two.junction);

    const JunctionResult three = DetectOn({{90, 40}, {180, 40}, {270, 40}}, seed);
    CHECK(three.paths == 3);
    CHECK(three.junction);
    CHECK(three.reason == JunctionReason::kJunction);
    REQUIRE(three.paths == 3);
    CHECK(ColumnGap(three.peak_columns[0], 90) <= 3);
    CHECK(ColumnGap(three.peak_columns[1], 180) <= 3);
    CHECK(ColumnGap(three.peak_columns[2], 270) <= 3);

    const JunctionResult four = DetectOn({{45, 40}, {135, 40}, {225, 40}, {315, 40}}, seed);
    CHECK(four.paths == 4);
    CHECK(four.junction);
  }
}

TEST_CASE("a corner (two streets at 90 degrees) is not a junction") {
  const JunctionResult r = DetectOn({{180, 40}, {270, 40}});
  CHECK(r.paths == 2);
  CHECK_FALSE(r.junction);
  CHECK(r.reason == JunctionReason::kTooFewPaths);
}

TEST_CASE("a path split by the panorama's left/right edge counts once") {
  // Centred on the seam: half of it at columns 0.., half at ..359.
  const JunctionResult r = DetectOn({{0, 40}, {120, 40}, {240, 40}});
  CHECK(r.paths == 3);
  CHECK(r.junction);
  bool seam = false;
  for (int i = 0; i < r.paths && i < JunctionResult::kMaxPaths; ++i) {
    seam = seam || ColumnGap(r.peak_columns[i], 0) <= 3;
  }
  CHECK(seam);
  // Off-centre on the seam too.
  CHECK(DetectOn({{350, 40}, {170, 40}}).paths == 2);
}

TEST_CASE("the profile is the smoothed road fraction per column") {
  JunctionDetector d;  // the profile lives in the detector
  REQUIRE(d.Init(SmallOptions()).ok());
  TestPanorama p(kW, kH);
  p.Draw({{90, 40}, {270, 40}});
  JunctionResult r;
  REQUIRE(d.Detect(p.view(), &r).ok());
  REQUIRE(r.profile != nullptr);
  CHECK(r.profile_width == kW);
  CHECK(r.profile[90] > r.profile_mean);
  CHECK(r.profile[0] < r.profile_mean);
  CHECK(r.profile_min <= r.profile[0]);
  CHECK(r.profile_max >= r.profile[90]);
  CHECK(r.road_samples > 0);
  CHECK(r.background_samples > 0);
  CHECK(r.road_fraction > 0.f);
  CHECK(r.road_fraction < 1.f);
}

TEST_CASE("a frame of one colour has a flat profile and no path") {
  JunctionDetector d;
  REQUIRE(d.Init(SmallOptions()).ok());
  TestPanorama p(kW, kH);
  p.Fill(112, 112, 116);
  JunctionResult r;
  REQUIRE(d.Detect(p.view(), &r).ok());
  CHECK(r.paths == 0);
  CHECK_FALSE(r.junction);
  CHECK(r.reason == JunctionReason::kFlatProfile);
}

TEST_CASE("options are validated, naming the field") {
  auto bad = [](void (*edit)(JunctionOptions*), const char* field) {
    JunctionOptions o;
    edit(&o);
    const Status s = Validate(o);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK_MESSAGE(std::strstr(s.message(), field) != nullptr, s.message());
    JunctionDetector d;
    CHECK(d.Init(o).code() == StatusCode::kInvalidArgument);
    CHECK(JunctionDetector::Budget(o).status().code() == StatusCode::kInvalidArgument);
  };
  CHECK(Validate(JunctionOptions{}).ok());
  bad([](JunctionOptions* o) { o->max_width = 0; }, "max_width");
  bad([](JunctionOptions* o) { o->max_height = -3; }, "max_height");
  bad([](JunctionOptions* o) { o->histogram_bins = 1; }, "histogram_bins");
  bad([](JunctionOptions* o) { o->crop_bottom = 0.6; }, "crop");
  bad([](JunctionOptions* o) { o->crop_top = 1.5; }, "crop");
  bad([](JunctionOptions* o) { o->road_band_top = 0.0; }, "road_band");
  bad([](JunctionOptions* o) { o->background_band_bottom = -0.1; }, "background_band");
  bad([](JunctionOptions* o) { o->mask_sigma = 9.0; }, "mask_sigma");
  bad([](JunctionOptions* o) { o->mask_sigma = NAN; }, "mask_sigma");
  bad([](JunctionOptions* o) { o->profile_sigma_deg = -1.0; }, "profile_sigma_deg");
  bad([](JunctionOptions* o) { o->likelihood_ratio = 0.0; }, "likelihood_ratio");
  bad([](JunctionOptions* o) { o->histogram_floor = 2.0; }, "histogram_floor");
  bad([](JunctionOptions* o) { o->min_intensity = 800; }, "min_intensity");
  bad([](JunctionOptions* o) { o->min_peak_over_mean = 1.5; }, "min_peak_over_mean");
  bad([](JunctionOptions* o) { o->min_contrast = -0.5; }, "min_contrast");
  bad([](JunctionOptions* o) { o->junction_min_paths = 0; }, "junction_min_paths");
}

TEST_CASE("the thesis's defaults") {
  const JunctionOptions o;
  CHECK(o.histogram_bins == 30);
  CHECK(o.crop_bottom == 0.2);
  CHECK(o.crop_top == 0.5);
  CHECK(o.mask_sigma == 1.0);
  CHECK(o.junction_min_paths == 3);
}

TEST_CASE("bad input gets a Status, never a crash") {
  TestPanorama p(kW, kH);
  p.Draw({{90, 40}, {270, 40}});
  JunctionResult r;
  {
    JunctionDetector d;  // no Init
    CHECK(d.Detect(p.view(), &r).code() == StatusCode::kFailedPrecondition);
    CHECK(r.reason == JunctionReason::kNotRun);
    CHECK(d.DetectOmnidirectional(p.view(), UnwrapParams{}, kW, kH, &r).code() ==
          StatusCode::kFailedPrecondition);
  }
  JunctionDetector d;
  REQUIRE(d.Init(SmallOptions()).ok());
  CHECK(d.Detect(p.view(), nullptr).code() == StatusCode::kInvalidArgument);
  CHECK(d.Detect(RgbImageView{}, &r).code() == StatusCode::kInvalidArgument);
  CHECK(r.paths == 0);
  CHECK_FALSE(r.junction);
  RgbImageView v = p.view();
  v.width = 0;
  CHECK(d.Detect(v, &r).code() == StatusCode::kInvalidArgument);
  v = p.view();
  v.stride = 3 * kW - 1;
  CHECK(d.Detect(v, &r).code() == StatusCode::kInvalidArgument);
  TestPanorama big(kW + 1, kH);
  big.Draw({{90, 40}});
  CHECK(d.Detect(big.view(), &r).code() == StatusCode::kResourceExhausted);
  // Two rows: the bands (road: 0-0.1 of 2 rows) have no row.
  TestPanorama flat(kW, 2);
  flat.Fill(100, 100, 100);
  const Status tiny = d.Detect(flat.view(), &r);
  CHECK(tiny.code() == StatusCode::kInvalidArgument);
  CHECK(std::strstr(tiny.message(), "has no row") != nullptr);
  // All black: no road sample.
  TestPanorama black(kW, kH);
  black.Fill(0, 0, 0);
  CHECK(d.Detect(black.view(), &r).code() == StatusCode::kDataLoss);
  CHECK(r.reason == JunctionReason::kNoRoadSamples);
  CHECK(r.paths == 0);
  CHECK_FALSE(r.junction);
  // The detector still works afterwards.
  REQUIRE(d.Detect(p.view(), &r).ok());
  CHECK(r.paths == 2);
}

TEST_CASE("Init on a caller's buffer") {
  const JunctionOptions o = SmallOptions();
  const Result<std::size_t> bytes = JunctionDetector::Budget(o);
  REQUIRE(bytes.ok());
  CHECK(bytes.value() >= 3u * kW * kH);
  std::vector<unsigned char> buffer(bytes.value() + 1);
  JunctionDetector d;
  CHECK(d.Init(o, buffer.data() + 1, bytes.value() - 1).code() == StatusCode::kResourceExhausted);
  REQUIRE(d.Init(o, buffer.data() + 1, bytes.value()).ok());  // misaligned on purpose
  TestPanorama p(kW, kH);
  p.Draw({{90, 40}, {180, 40}, {270, 40}});
  JunctionResult r;
  REQUIRE(d.Detect(p.view(), &r).ok());
  CHECK(r.paths == 3);
  CHECK(d.memory_bytes() == bytes.value());
}

// ---- unwrap

TEST_CASE("the unwrap maps known polar points where expected") {
  // An omni frame whose every pixel encodes its own coordinates.
  const int ow = 201, oh = 201;
  std::vector<std::uint8_t> omni(3 * ow * oh);
  for (int y = 0; y < oh; ++y) {
    for (int x = 0; x < ow; ++x) {
      std::uint8_t* p = &omni[static_cast<std::size_t>(3 * (y * ow + x))];
      p[0] = static_cast<std::uint8_t>(x);
      p[1] = static_cast<std::uint8_t>(y);
      p[2] = 7;
    }
  }
  const RgbImageView view{omni.data(), ow, oh, 3 * ow};
  UnwrapParams u;
  u.cx = 100;
  u.cy = 100;
  u.inner_radius = 10;
  u.outer_radius = 90;
  u.bilinear = false;
  const int pw = 360, ph = 80;  // 1 degree a column, 1 px of radius a row
  std::vector<std::uint8_t> pano(3 * pw * ph);
  const RgbImageSpan out{pano.data(), pw, ph, 3 * pw};
  REQUIRE(UnwrapOmnidirectional(view, u, out).ok());
  auto at = [&](int x, int y) { return &pano[static_cast<std::size_t>(3 * (y * pw + x))]; };
  // Column 0 is azimuth 0.5 deg (+x), row 0 radius 89.5: (189.497, 99.219).
  CHECK(at(0, 0)[0] == 189);
  CHECK(at(0, 0)[1] == 99);
  // Column 89 is azimuth 89.5 deg: straight up (-y) counter-clockwise.
  CHECK(std::abs(at(89, 0)[0] - 101) <= 1);
  CHECK(at(89, 0)[1] == 11);  // 100 - 89.497 = 10.503
  // Column 179 (179.5 deg) at the bottom row (radius 10.5): (89.5, 99.9).
  CHECK(std::abs(at(179, ph - 1)[0] - 90) <= 1);
  CHECK(std::abs(at(179, ph - 1)[1] - 100) <= 1);
  // Clockwise: azimuth 89.5 deg points down (+y).
  u.clockwise = true;
  REQUIRE(UnwrapOmnidirectional(view, u, out).ok());
  CHECK(at(89, 0)[1] == 189);  // 100 + 89.497
  // Bilinear at the same point agrees to a level.
  u.clockwise = false;
  u.bilinear = true;
  REQUIRE(UnwrapOmnidirectional(view, u, out).ok());
  CHECK(std::abs(at(0, 0)[0] - 189) <= 1);
  CHECK(std::abs(at(0, 0)[1] - 99) <= 1);
  // Outside the frame: black.
  u.outer_radius = 150;
  REQUIRE(UnwrapOmnidirectional(view, u, out).ok());
  CHECK(at(45, 0)[2] == 0);
  // Bad parameters and buffers.
  u.outer_radius = u.inner_radius;
  CHECK(UnwrapOmnidirectional(view, u, out).code() == StatusCode::kInvalidArgument);
  u.outer_radius = 90;
  u.cx = NAN;
  CHECK(std::strstr(Validate(u).message(), "cx") != nullptr);
  u.cx = 100;
  CHECK(UnwrapOmnidirectional(RgbImageView{}, u, out).code() == StatusCode::kInvalidArgument);
  CHECK(UnwrapOmnidirectional(view, u, RgbImageSpan{}).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("an omnidirectional frame is unwrapped, then detected") {
  // Wrap a hand-made panorama into an omni image (the inverse map), unwrap
  // it again inside the detector.
  TestPanorama p(kW, kH);
  p.Draw({{90, 40}, {180, 40}, {270, 40}});
  const int ow = 321, oh = 321;
  const double c = 160, inner = 20, outer = 150;
  std::vector<std::uint8_t> omni(3 * ow * oh, 0);
  for (int y = 0; y < oh; ++y) {
    for (int x = 0; x < ow; ++x) {
      const double dx = x - c, dy = c - y;
      const double r = std::sqrt(dx * dx + dy * dy);
      if (r < inner || r >= outer) continue;
      double a = std::atan2(dy, dx) * 180.0 / 3.14159265358979323846;
      if (a < 0) a += 360.0;
      const int px = static_cast<int>(a / 360.0 * kW) % kW;
      int py = static_cast<int>((outer - r) / (outer - inner) * kH);
      py = py >= kH ? kH - 1 : py;
      std::memcpy(&omni[static_cast<std::size_t>(3 * (y * ow + x))],
                  p.view().row(py) + 3 * px, 3);
    }
  }
  JunctionDetector d;
  REQUIRE(d.Init(SmallOptions()).ok());
  UnwrapParams u;
  u.cx = c;
  u.cy = c;
  u.inner_radius = inner;
  u.outer_radius = outer;
  JunctionResult r;
  const Status s = d.DetectOmnidirectional(RgbImageView{omni.data(), ow, oh, 3 * ow}, u, kW, kH, &r);
  REQUIRE_MESSAGE(s.ok(), s.message());
  CHECK(r.paths == 3);
  CHECK(r.junction);
  CHECK(d.panorama().width == kW);
  CHECK(d.DetectOmnidirectional(RgbImageView{omni.data(), ow, oh, 3 * ow}, u, kW + 1, kH, &r)
            .code() == StatusCode::kResourceExhausted);
}

// ---- the generated route

TEST_CASE("the generated panoramic route is deterministic") {
  PanoramaRouteOptions o;
  o.frames = 40;
  o.seed = 3;
  PanoramaRouteSource a, b, c;
  REQUIRE(a.Open(o).ok());
  REQUIRE(b.Open(o).ok());
  o.seed = 4;
  REQUIRE(c.Open(o).ok());
  bool any_difference = false;
  for (int i = 0; i < 40; ++i) {
    Frame fa, fb, fc;
    REQUIRE(a.Next(&fa).ok());
    REQUIRE(b.Next(&fb).ok());
    REQUIRE(c.Next(&fc).ok());
    REQUIRE(fa.index == i);
    const RgbImageView ra = a.rgb(), rb = b.rgb(), rc = c.rgb();
    REQUIRE(ra.width == 360);
    REQUIRE(ra.height == 120);
    CHECK(std::memcmp(ra.data, rb.data, 3 * 360 * 120) == 0);
    any_difference = any_difference || std::memcmp(ra.data, rc.data, 3 * 360 * 120) != 0;
    const PanoramaTruth ta = a.Truth(i).value(), tb = b.Truth(i).value();
    CHECK(ta.x_m == tb.x_m);
    CHECK(ta.junction == tb.junction);
    // The luma view is BT.601 of the colour view.
    CHECK(fa.image.data[37] == Luma(ra.data[3 * 37], ra.data[3 * 37 + 1], ra.data[3 * 37 + 2]));
  }
  CHECK(any_difference);
  Frame f;
  CHECK(a.Next(&f).code() == StatusCode::kOutOfRange);
  // Random access renders the same frame again.
  std::vector<std::uint8_t> rgb(3 * 360 * 120);
  REQUIRE(b.RenderTo(39, RgbImageSpan{rgb.data(), 360, 120, 3 * 360}, GrayImageSpan{}).ok());
  CHECK(std::memcmp(rgb.data(), b.rgb().data, rgb.size()) == 0);
  CHECK(b.RenderTo(40, RgbImageSpan{rgb.data(), 360, 120, 3 * 360}, GrayImageSpan{}).code() ==
        StatusCode::kInvalidArgument);
  CHECK(b.RenderTo(0, RgbImageSpan{rgb.data(), 359, 120, 3 * 360}, GrayImageSpan{}).code() ==
        StatusCode::kInvalidArgument);
}

TEST_CASE("the generated street graphs have dead ends, corners, T and X junctions") {
  int deg[5] = {};
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    PanoramaRouteOptions o;
    o.seed = seed;
    o.frames = 10;
    PanoramaRouteSource s;
    REQUIRE(s.Open(o).ok());
    CHECK(s.nodes() == 20);
    CHECK(s.edges() >= 19);  // a spanning tree at least
    for (int n = 0; n < s.nodes(); ++n) {
      const int d = s.degree(n);
      REQUIRE(d >= 1);
      REQUIRE(d <= 4);
      ++deg[d];
    }
  }
  CHECK(deg[1] > 0);
  CHECK(deg[2] > 0);
  CHECK(deg[3] > 0);
  CHECK(deg[4] > 0);
}

TEST_CASE("the route's ground truth: junction near nodes of degree >= 3") {
  PanoramaRouteOptions o;
  o.frames = 600;
  PanoramaRouteSource s;
  REQUIRE(s.Open(o).ok());
  int junction_frames = 0;
  for (int i = 0; i < o.frames; ++i) {
    const PanoramaTruth t = s.Truth(i).value();
    if (t.node >= 0) {
      CHECK(t.distance_m <= o.junction_radius_m);
      CHECK(t.paths == s.degree(t.node));
      CHECK(t.junction == (t.paths >= 3));
    } else {
      CHECK(t.paths == 2);
      CHECK_FALSE(t.junction);
    }
    junction_frames += t.junction ? 1 : 0;
  }
  CHECK(junction_frames > 0);
  CHECK(s.Truth(o.frames).status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("bad route options are refused, naming the field") {
  PanoramaRouteOptions o;
  o.grid_rows = 1;
  PanoramaRouteSource s;
  const Status st = s.Open(o);
  CHECK(st.code() == StatusCode::kInvalidArgument);
  CHECK(std::strstr(st.message(), "grid_rows") != nullptr);
  Frame f;
  CHECK(s.Next(&f).code() == StatusCode::kFailedPrecondition);
  o = PanoramaRouteOptions{};
  o.horizon = 1.0;
  CHECK(s.Open(o).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("on the generated route the detector meets the issue's targets") {
  // One route, 300 frames (docs/junctions.md has the ten-seed figures).
  PanoramaRouteOptions ro;
  ro.frames = 300;
  ro.seed = 1;
  PanoramaRouteSource source;
  REQUIRE(source.Open(ro).ok());
  JunctionOptions jo;
  jo.max_width = ro.width;
  jo.max_height = ro.height;
  JunctionDetector detector;
  REQUIRE(detector.Init(jo).ok());
  std::vector<bool> truth, detected;
  Frame frame;
  while (source.Next(&frame).ok()) {
    JunctionResult r;
    REQUIRE(detector.Detect(source.rgb(), &r).ok());
    truth.push_back(source.Truth(frame.index).value().junction);
    detected.push_back(r.junction);
  }
  const JunctionScore score = ScoreJunctions(truth, detected, 2);
  CHECK(score.frames == 300);
  CHECK(score.passages >= 3);
  CHECK(score.found_rate() >= 0.85);
  CHECK(score.false_per_100() <= 1.0);
}

// ---- scoring and partition

std::vector<bool> Flags(const char* s) {
  std::vector<bool> out;
  for (; *s != '\0'; ++s) out.push_back(*s == '1');
  return out;
}

TEST_CASE("junction events are scored within +-K frames") {
  //                               0123456789012345
  const std::vector<bool> t = Flags("0011100000011000");
  const std::vector<bool> d = Flags("0000001000000001");
  JunctionScore s = ScoreJunctions(t, d, 2);
  CHECK(s.frames == 16);
  CHECK(s.passages == 2);
  CHECK(s.found == 1);  // frame 6 is within 2 of frame 4; frame 15 is 3 past 12
  CHECK(s.detections == 2);
  CHECK(s.false_detections == 1);
  CHECK(s.false_per_100() == doctest::Approx(100.0 / 16));
  s = ScoreJunctions(t, d, 3);
  CHECK(s.found == 2);
  CHECK(s.false_detections == 0);
  s = ScoreJunctions(t, t, 0);
  CHECK(s.found == 2);
  CHECK(s.false_detections == 0);
  CHECK(TrueRuns(t).size() == 2);
}

TEST_CASE("places are cut at junctions (pirfnav-places --partition junctions)") {
  std::vector<bool> j(20, false);
  j[5] = j[6] = true;
  j[12] = j[13] = true;
  std::vector<int> p = PartitionAtJunctions(j, 2);
  REQUIRE(p.size() == 20);
  CHECK(p[0] == 0);
  CHECK(p[4] == 0);
  CHECK(p[5] == 1);  // the junction opens the next place
  CHECK(p[11] == 1);
  CHECK(p[12] == 2);
  CHECK(p[19] == 2);
  // A cut that would leave a place of one frame is skipped.
  std::vector<bool> early(10, false);
  early[1] = true;
  p = PartitionAtJunctions(early, 2);
  CHECK(p[1] == 0);
  CHECK(p[9] == 0);
  // A last place of one frame joins the one before.
  std::vector<bool> late(10, false);
  late[9] = true;
  p = PartitionAtJunctions(late, 2);
  CHECK(p[9] == 0);
  late[9] = false;
  late[8] = true;
  p = PartitionAtJunctions(late, 2);
  CHECK(p[8] == 1);
  CHECK(p[9] == 1);
  // Labels: training places from the partition, test frames by their
  // references' place.
  GroundTruth gt;
  gt.Add(21, 3);
  gt.Add(22, 15);
  gt.Add(22, 16);
  gt.Add(22, 2);
  std::vector<LabelledFrame> train, test;
  REQUIRE(LabelsFromPartition(gt, PartitionAtJunctions(j, 2), &train, &test).ok());
  REQUIRE(train.size() == 20);
  CHECK(train[5].place == "1");
  REQUIRE(test.size() == 2);
  CHECK(test[0].frame == 21);
  CHECK(test[0].place == "0");
  CHECK(test[1].place == "2");
  CHECK(LabelsFromPartition(gt, {0, 2, 2}, &train, &test).code() == StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace pirfnav
