// Unit tests of the two-view verifier (pirfnav/geometry/two_view.h) on
// scenes built by hand: random 3D points seen by two cameras with a known
// motion, so the true F or H and the true inlier set are known exactly.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/config.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/geometry/two_view.h"

namespace pirfnav {
namespace {

constexpr double kWidth = 640.0;
constexpr double kHeight = 480.0;
constexpr double kPi = 3.14159265358979323846;
// What recovering the inlier set means: most true inliers flagged, few
// outliers (see CheckGeneralScene for the chance rates these bound).
constexpr double kMinRecall = 0.9;
constexpr double kMaxFalseAccept = 0.08;

// Uniform and Gaussian draws from the project's generator (std::
// distributions differ between standard libraries).
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed) {}
  double Uniform(double lo, double hi) {
    const double unit = static_cast<double>(rng_.Next() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * unit;
  }
  double Gaussian() {  // Box-Muller
    const double u = Uniform(1e-12, 1.0), v = Uniform(0.0, 1.0);
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
  }
  int Below(int n) {
    return static_cast<int>(rng_.Below(static_cast<std::uint32_t>(n)));
  }

 private:
  Rng rng_;
};

// Query camera at the origin; the stored one sees x2 = K (R X + t).
struct Motion {
  Eigen::Matrix3d K;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

Eigen::Matrix3d Intrinsics() {
  Eigen::Matrix3d k;
  k << 500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d Rotation(double degrees, double ax, double ay, double az) {
  return Eigen::AngleAxisd(degrees * kPi / 180.0,
                           Eigen::Vector3d(ax, ay, az).normalized())
      .toRotationMatrix();
}

// Translated and turned: a general motion with strong parallax (depths
// 4..10 m, baseline ~0.8 m: 40..100 px of disparity).
Motion GeneralMotion() {
  Motion m;
  m.K = Intrinsics();
  m.R = Rotation(6.0, 0.2, 1.0, 0.1);
  m.t = Eigen::Vector3d(-0.8, 0.1, 0.15);
  return m;
}

// Turning on the spot: x2 = K R K^-1 x1 whatever the depth.
Motion PureRotation() {
  Motion m;
  m.K = Intrinsics();
  m.R = Rotation(9.0, 0.3, 1.0, -0.2);
  return m;
}

// F with x2^T F x1 = 0: K^-T [t]x R K^-1.
Eigen::Matrix3d TrueFundamental(const Motion& m) {
  Eigen::Matrix3d tx;
  tx << 0.0, -m.t.z(), m.t.y(), m.t.z(), 0.0, -m.t.x(), -m.t.y(), m.t.x(), 0.0;
  const Eigen::Matrix3d k_inv = m.K.inverse();
  return k_inv.transpose() * tx * m.R * k_inv;
}

enum class Surface {
  kVolume,  // depths uniform in 4..10 m
  kPlane,   // on the tilted plane n . X = 6 m
};

struct Scene {
  std::vector<PointPair> pairs;  // what the verifier gets
  std::vector<PointPair> exact;  // noise-free positions (inliers only)
  std::vector<std::uint8_t> inlier;
  int inliers = 0;
  int outliers = 0;
};

bool InImage(const Eigen::Vector2d& p) {
  return p.x() >= 0.0 && p.x() < kWidth && p.y() >= 0.0 && p.y() < kHeight;
}

// A 3D point seen by both cameras: a random query pixel at a depth from
// `surface`, kept when it is in front of and inside the stored camera.
bool MakePoint(const Motion& m, Surface surface, Draw* draw,
               Eigen::Vector2d* x1, Eigen::Vector2d* x2) {
  // One draw per statement, here and below: the order in which a call's
  // arguments are evaluated is unspecified (GCC takes them right to left on
  // x86-64, left to right on AArch64), and drawing inside one call's
  // arguments gave the two platforms different scenes. The statements keep
  // x86-64's order, so its scenes are the ones the bounds were set on.
  const double v = draw->Uniform(0.0, kHeight);
  const double u = draw->Uniform(0.0, kWidth);
  const Eigen::Vector3d pixel(u, v, 1.0);
  const Eigen::Vector3d ray = m.K.inverse() * pixel;  // z = 1
  double depth = 0.0;
  if (surface == Surface::kVolume) {
    depth = draw->Uniform(4.0, 10.0);
  } else {
    const Eigen::Vector3d normal =
        Eigen::Vector3d(0.25, -0.15, 1.0).normalized();
    depth = 6.0 / normal.dot(ray);
  }
  const Eigen::Vector3d in_stored = m.R * (depth * ray) + m.t;
  if (in_stored.z() <= 0.1) return false;
  const Eigen::Vector3d projected = m.K * in_stored;
  *x1 = pixel.head<2>();
  *x2 = projected.head<2>() / projected.z();
  return InImage(*x2);
}

PointPair AsPair(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  PointPair p;
  p.x1 = static_cast<float>(a.x());
  p.y1 = static_cast<float>(a.y());
  p.x2 = static_cast<float>(b.x());
  p.y2 = static_cast<float>(b.y());
  return p;
}

// Both points uniform in a width x height image (640 x 480 unless told).
PointPair RandomPair(Draw* draw, double width = kWidth, double height = kHeight) {
  const double v2 = draw->Uniform(0.0, height);  // sequenced: see MakePoint
  const double u2 = draw->Uniform(0.0, width);
  const double v1 = draw->Uniform(0.0, height);
  const double u1 = draw->Uniform(0.0, width);
  return AsPair(Eigen::Vector2d(u1, v1), Eigen::Vector2d(u2, v2));
}

// `inliers` true correspondences with Gaussian noise of noise_px on each
// coordinate, and `outliers` uniform random pixel pairs, shuffled together.
Scene MakeScene(const Motion& m, Surface surface, int inliers, int outliers,
                double noise_px, std::uint64_t seed) {
  Draw draw(seed);
  Scene s;
  s.inliers = inliers;
  s.outliers = outliers;
  while (static_cast<int>(s.exact.size()) < inliers) {
    Eigen::Vector2d x1, x2;
    if (!MakePoint(m, surface, &draw, &x1, &x2)) continue;
    s.exact.push_back(AsPair(x1, x2));
    const double n1y = draw.Gaussian();  // sequenced: see MakePoint
    const double n1x = draw.Gaussian();
    const double n2y = draw.Gaussian();
    const double n2x = draw.Gaussian();
    const Eigen::Vector2d n1(n1x, n1y);
    const Eigen::Vector2d n2(n2x, n2y);
    s.pairs.push_back(AsPair(x1 + noise_px * n1, x2 + noise_px * n2));
    s.inlier.push_back(1);
  }
  for (int i = 0; i < outliers; ++i) {
    s.pairs.push_back(RandomPair(&draw));
    s.exact.push_back(PointPair{});
    s.inlier.push_back(0);
  }
  for (int i = static_cast<int>(s.pairs.size()) - 1; i > 0; --i) {
    const int j = draw.Below(i + 1);
    std::swap(s.pairs[i], s.pairs[j]);
    std::swap(s.exact[i], s.exact[j]);
    std::swap(s.inlier[i], s.inlier[j]);
  }
  return s;
}

// A verifier on its own arena, carved the way the library is: a sizing
// pass, one block of that size, then the real Init.
struct Verifier {
  Arena arena;
  TwoViewVerifier verifier;

  explicit Verifier(int max_pairs) {
    arena.BeginSizing();
    CHECK_FALSE(verifier.Init(&arena, max_pairs));  // sizing gives no memory
    REQUIRE(arena.Allocate(arena.used()).ok());
    REQUIRE(verifier.Init(&arena, max_pairs));
  }

  // Under EIGEN_RUNTIME_NO_MALLOC (PIRFNAV_EIGEN_NO_MALLOC) Eigen asserts
  // on any heap allocation made inside Verify().
  GeometryResult Run(const std::vector<PointPair>& pairs,
                     const GeometryParams& params = GeometryParams{},
                     int n = -1) {
    if (n < 0) n = static_cast<int>(pairs.size());
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
    const GeometryResult r = verifier.Verify(pairs.data(), n, params);
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
    return r;
  }
  const std::uint8_t* mask() const { return verifier.inlier_mask(); }
};

struct Agreement {
  double recall = 0.0;        // true inliers flagged / true inliers
  double false_accept = 0.0;  // outliers flagged / outliers
  int flagged = 0;
};

Agreement Compare(const std::uint8_t* mask, const Scene& s) {
  Agreement a;
  int found = 0, accepted = 0;
  for (std::size_t i = 0; i < s.pairs.size(); ++i) {
    if (mask[i] == 0) continue;
    ++a.flagged;
    if (s.inlier[i] != 0) {
      ++found;
    } else {
      ++accepted;
    }
  }
  a.recall = s.inliers > 0 ? static_cast<double>(found) / s.inliers : 1.0;
  a.false_accept =
      s.outliers > 0 ? static_cast<double>(accepted) / s.outliers : 0.0;
  return a;
}

Eigen::Matrix3d AsMatrix(const double* m) {
  Eigen::Matrix3d out;
  out << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return out;
}

// Sampson distance in pixels of one pair under F (x2^T F x1 = 0).
double SampsonPx(const Eigen::Matrix3d& f, const PointPair& p) {
  const Eigen::Vector3d x1(p.x1, p.y1, 1.0), x2(p.x2, p.y2, 1.0);
  const Eigen::Vector3d l2 = f * x1, l1 = f.transpose() * x2;
  const double e = x2.dot(l2);
  return std::fabs(e) / std::sqrt(l2.x() * l2.x() + l2.y() * l2.y() +
                                  l1.x() * l1.x() + l1.y() * l1.y());
}

// Distance in pixels from x2 to H x1.
double TransferPx(const Eigen::Matrix3d& h, const PointPair& p) {
  const Eigen::Vector3d y = h * Eigen::Vector3d(p.x1, p.y1, 1.0);
  return std::hypot(y.x() / y.z() - p.x2, y.y() / y.z() - p.y2);
}

// The estimated model explains the noise-free true correspondences: RMS
// and worst error in pixels (Sampson for F, transfer for H).
struct ModelError {
  double rms = 0.0;
  double worst = 0.0;
};

ModelError ErrorOnTruth(const GeometryResult& r, const Scene& s) {
  const Eigen::Matrix3d m = AsMatrix(r.matrix);
  ModelError e;
  double sum = 0.0;
  for (std::size_t i = 0; i < s.pairs.size(); ++i) {
    if (s.inlier[i] == 0) continue;
    const double d = r.model == GeometryModel::kHomography
                         ? TransferPx(m, s.exact[i])
                         : SampsonPx(m, s.exact[i]);
    sum += d * d;
    e.worst = std::max(e.worst, d);
  }
  e.rms = std::sqrt(sum / s.inliers);
  return e;
}

// The estimated F against the true one, both scaled to unit Frobenius
// norm, up to sign.
double FundamentalDistance(const double* estimated, const Motion& m) {
  const Eigen::Matrix3d f = AsMatrix(estimated).normalized();
  const Eigen::Matrix3d truth = TrueFundamental(m).normalized();
  return std::min((f - truth).norm(), (f + truth).norm());
}

// A general scene of 150 pairs with `outliers` of them random: F with the
// true inliers, few outliers, and the true epipolar geometry.
//
// Bounds: >= 90% of the true inliers found; <= 8% of the outliers accepted
// (a random pair passes the true F at 2 px about 1.1% of the time here, the
// F maximising the count takes ~2.5%, a wrong F takes what it fits).
//
// 70% outliers needs more than the default 1000 samples: an all-inlier
// 8-point sample then comes once in 0.3^-8 = 15000 draws, and the adaptive
// bound asks for 105000 at confidence 0.999 (at 50% it asks for 1765, so
// the default cap misses the true F in about 2% of sets; these seeds are
// not among them).
void CheckGeneralScene(int outliers, std::uint64_t scene_seed,
                       std::uint64_t ransac_seed) {
  const Motion motion = GeneralMotion();
  const Scene s = MakeScene(motion, Surface::kVolume, 150 - outliers, outliers,
                            0.3, scene_seed);
  Verifier v(200);
  GeometryParams params;
  params.seed = ransac_seed;
  if (outliers > 90) params.max_iterations = 200000;
  const GeometryResult r = v.Run(s.pairs, params);
  CAPTURE(outliers);
  CAPTURE(r.fundamental_inliers);
  CAPTURE(r.homography_inliers);
  CAPTURE(r.iterations);
  REQUIRE(r.model == GeometryModel::kFundamental);
  CHECK(r.reason == GeometryReason::kFitted);
  CHECK(r.correspondences == 150);
  CHECK(r.usable == 150);
  CHECK(r.inliers == r.fundamental_inliers);
  CHECK(r.iterations >= 1);
  const Agreement a = Compare(v.mask(), s);
  CHECK(a.flagged == r.inliers);
  CHECK(a.recall >= kMinRecall);
  CHECK(a.false_accept <= kMaxFalseAccept);
  // With depths 4..10 m a plane explains only a small part of the scene.
  CHECK(r.homography_inliers < 0.5 * r.fundamental_inliers);
  // The noise-free true pairs fit the estimated F: ~0.1 px RMS when the
  // inliers found are exactly the true ones; a high-leverage outlier that
  // happens to lie within 2 px of an epipolar line bends a least-squares F
  // and costs up to ~0.8 px RMS and ~2 px at worst (over 160 sets).
  const ModelError e = ErrorOnTruth(r, s);
  CAPTURE(e.rms);
  CAPTURE(e.worst);
  CHECK(e.rms < 1.0);
  CHECK(e.worst < 2.5);
  CHECK(FundamentalDistance(r.matrix, motion) < 0.05);
}

TEST_CASE("model and reason names") {
  CHECK(std::strcmp(GeometryModelName(GeometryModel::kNone), "none") == 0);
  CHECK(std::strcmp(GeometryModelName(GeometryModel::kFundamental),
                    "fundamental") == 0);
  CHECK(std::strcmp(GeometryModelName(GeometryModel::kHomography),
                    "homography") == 0);
  CHECK(std::strcmp(GeometryReasonName(GeometryReason::kFitted), "fitted") ==
        0);
  CHECK(std::strcmp(GeometryReasonName(GeometryReason::kTooFewCorrespondences),
                    "too_few_correspondences") == 0);
  CHECK(std::strcmp(GeometryReasonName(GeometryReason::kDegenerate),
                    "degenerate") == 0);
  CHECK(std::strcmp(GeometryReasonName(GeometryReason::kNoConsensus),
                    "no_consensus") == 0);
}

TEST_CASE("a verifier that never got its memory answers too few") {
  TwoViewVerifier never;
  const Scene s = MakeScene(GeneralMotion(), Surface::kVolume, 50, 0, 0.3, 5);
  const GeometryResult r = never.Verify(s.pairs.data(), 50, GeometryParams{});
  CHECK(r.model == GeometryModel::kNone);
  CHECK(r.reason == GeometryReason::kTooFewCorrespondences);
  CHECK(r.correspondences == 50);
  CHECK(r.usable == 0);
}

TEST_CASE("general scene without outliers gives F") {
  CheckGeneralScene(0, 11, 1);
}
TEST_CASE("general scene with 30 percent outliers gives F") {
  CheckGeneralScene(45, 12, 1);
}
TEST_CASE("general scene with 50 percent outliers gives F") {
  CheckGeneralScene(75, 13, 1);
}
TEST_CASE("general scene with 70 percent outliers gives F") {
  CheckGeneralScene(105, 14, 1);
}

TEST_CASE("general scenes over several seeds give F") {
  // The bounds above are not one lucky draw.
  for (std::uint64_t k = 0; k < 6; ++k) {
    CheckGeneralScene(45, 300 + k, 3 + k);
    CheckGeneralScene(75, 100 + k, 7 + k);
  }
  for (std::uint64_t k = 0; k < 3; ++k) CheckGeneralScene(105, 200 + k, 9 + k);
}

TEST_CASE("pure rotation gives H") {
  const Motion motion = PureRotation();
  const Scene s = MakeScene(motion, Surface::kVolume, 100, 50, 0.3, 21);
  Verifier v(150);
  const GeometryResult r = v.Run(s.pairs);
  CAPTURE(r.fundamental_inliers);
  CAPTURE(r.homography_inliers);
  REQUIRE(r.model == GeometryModel::kHomography);
  CHECK(r.reason == GeometryReason::kFitted);
  CHECK(r.inliers == r.homography_inliers);
  // Any F through the epipole fits a rotation: F's count is no better.
  CHECK(r.homography_inliers >= 0.8 * r.fundamental_inliers);
  const Agreement a = Compare(v.mask(), s);
  CHECK(a.recall >= kMinRecall);
  CHECK(a.false_accept <= kMaxFalseAccept);
  const ModelError e = ErrorOnTruth(r, s);
  CHECK(e.rms < 0.5);
  CHECK(e.worst < 1.5);
  // H = K R K^-1, H(2,2) = 1 as reported.
  Eigen::Matrix3d truth = motion.K * motion.R * motion.K.inverse();
  truth /= truth(2, 2);
  CHECK(r.matrix[8] == doctest::Approx(1.0));
  CHECK((AsMatrix(r.matrix) - truth).norm() < 0.02 * truth.norm());
}

TEST_CASE("planar scene seen from a translated camera gives H") {
  const Motion motion = GeneralMotion();
  const Scene s = MakeScene(motion, Surface::kPlane, 110, 40, 0.3, 31);
  Verifier v(150);
  const GeometryResult r = v.Run(s.pairs);
  CAPTURE(r.fundamental_inliers);
  CAPTURE(r.homography_inliers);
  REQUIRE(r.model == GeometryModel::kHomography);
  CHECK(r.reason == GeometryReason::kFitted);
  const Agreement a = Compare(v.mask(), s);
  CHECK(a.recall >= kMinRecall);
  CHECK(a.false_accept <= kMaxFalseAccept);
  const ModelError e = ErrorOnTruth(r, s);
  CHECK(e.rms < 0.5);
  CHECK(e.worst < 1.5);
}

TEST_CASE("random pairs find no real model") {
  // A real set of 150 gives ~100+ inliers; random ones give F a few more
  // than its 8 by chance and H a pair or two beyond its 4, so F is the
  // model reported, if any. (How many, against the acceptance rule: the
  // next case.)
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Scene s =
        MakeScene(GeneralMotion(), Surface::kVolume, 0, 150, 0.3, 40 + seed);
    Verifier v(150);
    GeometryParams params;
    params.seed = seed;
    const GeometryResult r = v.Run(s.pairs, params);
    CAPTURE(seed);
    CAPTURE(GeometryModelName(r.model));
    CAPTURE(r.fundamental_inliers);
    CAPTURE(r.homography_inliers);
    CHECK(r.usable == 150);
    CHECK(r.inliers == (r.model == GeometryModel::kNone ? 0 : r.fundamental_inliers));
    CHECK(r.homography_inliers < r.fundamental_inliers);
    if (r.model == GeometryModel::kNone) {
      CHECK(r.reason == GeometryReason::kNoConsensus);
      CHECK(r.inliers == 0);
    }
  }
}

// The most inliers chance gives: `seeds` sets of n pairs, both points of
// each uniform in a width x height image, verified as the detector
// verifies a location (its Config's parameters, a seed per set).
struct ChanceMax {
  int reported = 0;  // the model the verifier reports (what is judged)
  int fundamental = 0;
  int homography = 0;
};

ChanceMax RandomSetsMax(double width, double height, int n, int seeds) {
  const Config c;
  GeometryParams params;
  params.max_error_px = c.geom_max_error_px;
  params.max_iterations = c.geom_max_iterations;
  params.confidence = c.geom_confidence;
  params.homography_ratio = c.geom_homography_ratio;
  Verifier v(n);
  ChanceMax m;
  std::vector<PointPair> pairs(static_cast<std::size_t>(n));
  for (int k = 1; k <= seeds; ++k) {
    Draw draw(7919u * static_cast<std::uint64_t>(k) + static_cast<std::uint64_t>(n));
    for (PointPair& p : pairs) p = RandomPair(&draw, width, height);
    params.seed = static_cast<std::uint64_t>(k);
    const GeometryResult r = v.Run(pairs, params);
    m.reported = std::max(m.reported, r.inliers);
    m.fundamental = std::max(m.fundamental, r.fundamental_inliers);
    m.homography = std::max(m.homography, r.homography_inliers);
  }
  return m;
}

// The acceptance rule (LoopDetector::JudgeFit) asks a fit for a count of
// inliers that chance does not give, besides its share or coverage and
// the view limits; its bars are the Config defaults read below. Chance
// grows with the number of pairs and with a smaller image (a 2 px band
// around an epipolar line is a larger part of a 240 px frame), so a fixed
// bar is above chance only up to some set size. Each row says: at the two
// image sizes the defaults run at, no random set of up to that many pairs
// reaches the bar. The sizes are the largest of the grid where the most
// of 1,000 sets stayed below (2026-12-24, this verifier and seeds; the
// case runs the first kChanceSets of them): a bar loosened below chance
// there fails here. The counts chance gave (reported model, most of 1,000
// sets; F in every case, H at most 5 at 640 x 480 and 6 at 240 x 192):
//   pairs     10  15  20  25  30  40  50  60  75 100 125 150
//   640x480    9  10  10  11  11  12  12  12  13  14  16  15
//   240x192    9  10  11  12  12  14  15  15  17  19  19  21
// So the bars are not above chance at every set size a fit takes (up to
// 150 pairs, below): at 640 x 480 chance reaches the keypoint fits' track
// bar (16) at 125 pairs and the PIRF fits' 13 from 75; at 240 x 192 the
// keypoint track bar from 75 and the keypoint new-closure bar (20) at 150.
// There the rule rests on coverage, share and the view limits, and on
// unrelated real frames giving few correspondences (pirfnav-bench
// --chance on the sample: 24 at most). The PIRF fits' track bar (6) is at
// chance from 10 pairs on (F picks up a pair or two beyond its 8-point
// sample); its row holds only below that. A loosening by one of any bar
// but that one fails with these sets (checked by hand).
constexpr int kChanceSets = 200;
constexpr int kChanceGrid[] = {8, 10, 15, 20, 25, 30, 40, 50, 60, 75, 100, 125, 150};

// A PIRF fit's floor for a new closure: geom_min_inliers, and a share of
// M_t's PIRFs, whose count is at least the n correspondences drawn from it.
int PirfNewClosureBar(const Config& c, int n) {
  return std::max(c.geom_min_inliers, static_cast<int>(std::ceil(c.geom_min_share * n)));
}

TEST_CASE("random pairs stay below the acceptance rule's inlier bars up to measured set sizes") {
  const Config c;
  // The grid reaches the most pairs a fit is given at the defaults.
  CHECK(kChanceGrid[std::size(kChanceGrid) - 1] ==
        std::min(c.geom_keypoints, c.geom_query_keypoints));
  CHECK(kChanceGrid[std::size(kChanceGrid) - 1] == c.max_pirfs_per_image);
  struct Row {
    const char* bar;
    int (*floor)(const Config&, int n);
    int up_to[2];  // pairs, at 640 x 480 and at 240 x 192
  };
  const Row rows[] = {
      {"keypoint fits, lowest bar (new closure or track)",
       [](const Config& k, int) {
         return std::min(k.geom_keypoint_min_inliers, k.geom_keypoint_track_min_inliers);
       },
       {100, 60}},
      {"keypoint fits, new closure (geom_keypoint_min_inliers)",
       [](const Config& k, int) { return k.geom_keypoint_min_inliers; }, {150, 125}},
      {"PIRF fits, new closure (geom_min_inliers, geom_min_share)", PirfNewClosureBar, {60, 30}},
      {"PIRF fits, lowest bar (geom_track_min_inliers)",
       [](const Config& k, int n) { return std::min(PirfNewClosureBar(k, n), k.geom_track_min_inliers); },
       {8, 8}},
  };
  const double sizes[2][2] = {{640.0, 480.0}, {240.0, 192.0}};
  for (int z = 0; z < 2; ++z) {
    for (int n : kChanceGrid) {
      int most = 0;
      for (const Row& row : rows) most = std::max(most, row.up_to[z]);
      if (n > most) break;
      const ChanceMax m = RandomSetsMax(sizes[z][0], sizes[z][1], n, kChanceSets);
      for (const Row& row : rows) {
        if (n > row.up_to[z]) continue;
        const std::string bar = row.bar;
        CAPTURE(bar);
        CAPTURE(sizes[z][0]);
        CAPTURE(sizes[z][1]);
        CAPTURE(n);
        CAPTURE(m.fundamental);
        CAPTURE(m.homography);
        // The reported model's count is what the rule judges.
        CHECK(m.reported < row.floor(c, n));
      }
    }
  }
}

TEST_CASE("fewer than four pairs are too few") {
  const Scene s = MakeScene(GeneralMotion(), Surface::kPlane, 3, 0, 0.0, 50);
  Verifier v(10);
  for (int n = 0; n <= 3; ++n) {
    const GeometryResult r = v.Run(s.pairs, GeometryParams{}, n);
    CAPTURE(n);
    CHECK(r.model == GeometryModel::kNone);
    CHECK(r.reason == GeometryReason::kTooFewCorrespondences);
    CHECK(r.correspondences == n);
    CHECK(r.usable == n);
    CHECK(r.inliers == 0);
    CHECK(r.iterations == 0);
    for (int i = 0; i < n; ++i) CHECK(v.mask()[i] == 0);
  }
  const GeometryResult none = v.verifier.Verify(nullptr, 0, GeometryParams{});
  CHECK(none.reason == GeometryReason::kTooFewCorrespondences);
  const GeometryResult negative =
      v.verifier.Verify(s.pairs.data(), -3, GeometryParams{});
  CHECK(negative.reason == GeometryReason::kTooFewCorrespondences);
  CHECK(negative.correspondences == 0);
}

TEST_CASE("four to seven pairs try H only") {
  const Scene s = MakeScene(GeneralMotion(), Surface::kPlane, 7, 0, 0.1, 60);
  Verifier v(10);
  SUBCASE("four pairs: H fits its own sample only") {
    const GeometryResult r = v.Run(s.pairs, GeometryParams{}, 4);
    CHECK(r.model == GeometryModel::kNone);
    CHECK(r.reason == GeometryReason::kNoConsensus);
    CHECK(r.usable == 4);
    CHECK(r.fundamental_inliers == 0);
    CHECK(r.homography_inliers == 4);
    CHECK(r.inliers == 0);
  }
  SUBCASE("five to seven planar pairs: H") {
    for (int n = 5; n <= 7; ++n) {
      const GeometryResult r = v.Run(s.pairs, GeometryParams{}, n);
      CAPTURE(n);
      CHECK(r.model == GeometryModel::kHomography);
      CHECK(r.reason == GeometryReason::kFitted);
      CHECK(r.fundamental_inliers == 0);  // F was not tried
      CHECK(r.inliers == n);
      for (int i = 0; i < n; ++i) CHECK(v.mask()[i] == 1);
    }
  }
}

TEST_CASE("exact duplicates count once") {
  SUBCASE("one pair repeated is too few") {
    std::vector<PointPair> pairs(150, PointPair{100.f, 120.f, 130.f, 90.f});
    Verifier v(150);
    const GeometryResult r = v.Run(pairs);
    CHECK(r.correspondences == 150);
    CHECK(r.usable == 1);
    CHECK(r.reason == GeometryReason::kTooFewCorrespondences);
    CHECK(r.model == GeometryModel::kNone);
  }
  SUBCASE("copies inside a real set are dropped, the first kept") {
    Scene s = MakeScene(GeneralMotion(), Surface::kVolume, 100, 20, 0.3, 70);
    Draw draw(71);
    for (int k = 0; k < 40; ++k) {
      const int from = draw.Below(120);
      s.pairs.push_back(s.pairs[static_cast<std::size_t>(from)]);
    }
    Verifier v(200);
    const GeometryResult r = v.Run(s.pairs);
    CHECK(r.correspondences == 160);
    CHECK(r.usable == 120);
    REQUIRE(r.model == GeometryModel::kFundamental);
    for (int i = 120; i < 160; ++i) CHECK(v.mask()[i] == 0);
    s.pairs.resize(120);
    const Agreement a = Compare(v.mask(), s);
    CHECK(a.recall >= kMinRecall);
    CHECK(a.false_accept <= kMaxFalseAccept);
  }
}

TEST_CASE("near duplicates are degenerate") {
  // 150 distinct pairs, but only three points to either image once pairs
  // within 0.5 px count as one: no 4-point sample exists.
  const PointPair base[3] = {{100.f, 100.f, 120.f, 110.f},
                             {400.f, 150.f, 380.f, 160.f},
                             {250.f, 380.f, 260.f, 370.f}};
  Draw draw(80);
  std::vector<PointPair> pairs;
  for (int i = 0; i < 150; ++i) {
    PointPair p = base[i % 3];
    p.x1 += static_cast<float>(draw.Uniform(-0.15, 0.15));
    p.y1 += static_cast<float>(draw.Uniform(-0.15, 0.15));
    p.x2 += static_cast<float>(draw.Uniform(-0.15, 0.15));
    p.y2 += static_cast<float>(draw.Uniform(-0.15, 0.15));
    pairs.push_back(p);
  }
  Verifier v(150);
  const GeometryResult r = v.Run(pairs);
  CHECK(r.usable == 150);
  CHECK(r.model == GeometryModel::kNone);
  CHECK(r.reason == GeometryReason::kDegenerate);
  CHECK(r.inliers == 0);
}

TEST_CASE("collinear points are degenerate") {
  // Every point on one line in each image (an affine map between them).
  std::vector<PointPair> pairs;
  for (int i = 0; i < 150; ++i) {
    const double s = i * 3.7;
    pairs.push_back(AsPair(Eigen::Vector2d(20.0 + s, 30.0 + 0.6 * s),
                           Eigen::Vector2d(60.0 + 0.9 * s, 400.0 - 0.5 * s)));
  }
  Verifier v(150);
  const GeometryResult r = v.Run(pairs);
  CHECK(r.usable == 150);
  CHECK(r.model == GeometryModel::kNone);
  CHECK(r.reason == GeometryReason::kDegenerate);
  CHECK(r.inliers == 0);
  for (int i = 0; i < 150; ++i) CHECK(v.mask()[i] == 0);
}

TEST_CASE("non-finite pairs are dropped") {
  Scene s = MakeScene(GeneralMotion(), Surface::kVolume, 110, 40, 0.3, 90);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const int bad[6] = {0, 17, 33, 64, 99, 149};
  s.pairs[0].x1 = nan;
  s.pairs[17].y1 = inf;
  s.pairs[33].x2 = -inf;
  s.pairs[64].y2 = nan;
  s.pairs[99].x1 = nan;
  s.pairs[99].y2 = inf;
  s.pairs[149].x2 = nan;
  int bad_inliers = 0;
  for (int i : bad) {
    bad_inliers += s.inlier[i];
    s.inlier[i] = 0;  // not an inlier to find any more, nor an outlier
  }
  s.inliers -= bad_inliers;
  s.outliers -= 6 - bad_inliers;
  Verifier v(150);
  const GeometryResult r = v.Run(s.pairs);
  CHECK(r.correspondences == 150);
  CHECK(r.usable == 144);
  REQUIRE(r.model == GeometryModel::kFundamental);
  for (int i : bad) CHECK(v.mask()[i] == 0);
  const Agreement a = Compare(v.mask(), s);
  CHECK(a.recall >= kMinRecall);
  CHECK(a.flagged == r.inliers);
}

TEST_CASE("pairs beyond max_pairs are ignored") {
  // 100 scene pairs, then 50 random ones the verifier must not read.
  Scene s = MakeScene(GeneralMotion(), Surface::kVolume, 80, 20, 0.3, 95);
  Draw draw(96);
  for (int i = 0; i < 50; ++i) s.pairs.push_back(RandomPair(&draw));
  Verifier v(100);
  REQUIRE(v.verifier.max_pairs() == 100);
  const GeometryResult r = v.Run(s.pairs);
  CHECK(r.correspondences == 150);
  CHECK(r.usable == 100);
  REQUIRE(r.model == GeometryModel::kFundamental);
  s.pairs.resize(100);
  const Agreement a = Compare(v.mask(), s);
  CHECK(a.recall >= kMinRecall);
  CHECK(a.false_accept <= kMaxFalseAccept);
}

TEST_CASE("same seed gives the same result") {
  const Scene s = MakeScene(GeneralMotion(), Surface::kVolume, 75, 75, 0.3, 99);
  Verifier v(150), other(150);
  GeometryParams params;
  params.seed = 1234;
  const GeometryResult a = v.Run(s.pairs, params);
  const std::vector<std::uint8_t> mask_a(v.mask(), v.mask() + 150);
  // In between, something else: a verifier keeps no state across calls.
  v.Run(MakeScene(PureRotation(), Surface::kVolume, 60, 20, 0.3, 98).pairs);
  const GeometryResult b = v.Run(s.pairs, params);
  const GeometryResult c = other.Run(s.pairs, params);
  for (const GeometryResult* r : {&b, &c}) {
    CHECK(r->model == a.model);
    CHECK(r->reason == a.reason);
    CHECK(r->usable == a.usable);
    CHECK(r->inliers == a.inliers);
    CHECK(r->fundamental_inliers == a.fundamental_inliers);
    CHECK(r->homography_inliers == a.homography_inliers);
    CHECK(r->iterations == a.iterations);
    CHECK(std::memcmp(r->matrix, a.matrix, sizeof a.matrix) == 0);
  }
  CHECK(std::memcmp(v.mask(), mask_a.data(), 150) == 0);
  CHECK(std::memcmp(other.mask(), mask_a.data(), 150) == 0);

  params.seed = 98765;
  const GeometryResult d = v.Run(s.pairs, params);
  REQUIRE(d.model == GeometryModel::kFundamental);
  const Agreement agree = Compare(v.mask(), s);
  CHECK(agree.recall >= kMinRecall);
  CHECK(agree.false_accept <= kMaxFalseAccept);
  CHECK(ErrorOnTruth(d, s).rms < 1.0);
}

}  // namespace
}  // namespace pirfnav
