// RANSAC for F and H on arena scratch (see two_view.h).
//
// Choices the header leaves open, and why:
//  - Minimal samples are solved by Gaussian elimination on their 8x9
//    design matrix A (row pivoting, complete pivoting when a pivot
//    vanishes), not by an eigen-decomposition of A^T A: for an exactly
//    determined system both give the same null vector, but the 9x9
//    eigensolver costs ~5 us a sample against ~0.2 us, and with up to
//    2 x max_iterations samples per Verify() it would be the whole time
//    budget. The "null space is not 1-D" test is a pivot that vanishes
//    next to the first one (rank below 8).
//  - Least-squares refits use the smallest eigenvector of A^T A (with the
//    gap to the next eigenvalue as the rank test), by inverse iteration
//    from the model being refined. F refits weigh each epipolar row by its
//    Sampson normalisation, so the fit minimises pixel errors rather than
//    algebraic ones.
//  - Rank 2: F minus its smallest singular component, F - (F v) v^T, v the
//    smallest right singular vector of F (the smallest eigenvector of
//    F^T F, without trigonometry). That is the nearest rank-2 matrix the
//    SVD gives, at a fraction of JacobiSVD's cost; F v is the epipole.
//  - Each new best model is refined at once (local optimisation, Chum et
//    al. 2003), and the final best is polished by least-squares fits to
//    random subsets of its inliers (see Polish). A sample of noisy inliers
//    fits the others only roughly, so the best raw sample is often not the
//    one whose refit explains most; refined counts also end the search
//    sooner.
//  - An F inlier also satisfies the oriented epipolar constraint (Chum,
//    Werner, Matas 2004): it lies on the side of the epipole its sample
//    says, else its point would be behind a camera. A sample whose own
//    pairs disagree is skipped unscored, which spares the scoring of most
//    samples with an outlier. (It removes few chance inliers of a real
//    scene whose epipole is far outside the image.)
//  - An H inlier's transfer error is within max_error_px in each direction
//    (query -> stored with H, stored -> query with H^-1), not merely their
//    sum: a pair that is off in one image is not a match.
//  - H samples whose four triangles do not keep (or all flip) their
//    orientation between the images are skipped unscored: no plane seen by
//    two cameras does that, such an H sends part of its own sample through
//    the line at infinity.
//  - H stops early when it cannot change the answer: once F has consensus,
//    H is only reported with >= homography_ratio x F's inliers, so its
//    adaptive bound uses at least that inlier count (after that many
//    samples such an H would have been found with `confidence`).
//  - `iterations` counts samples drawn, skipped and degenerate ones
//    included (they cost time too). A model whose first kFirstSampleDraws
//    draws are all degenerate gives up; when both do, kDegenerate.
//  - The reported matrix: F scaled to unit Frobenius norm, H to
//    H(2,2) = 1 (unit Frobenius norm when H(2,2) is about 0).
#include "pirfnav/geometry/two_view.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <utility>

#include "pirfnav/core/rng.h"

namespace pirfnav {

const char* GeometryModelName(GeometryModel m) {
  switch (m) {
    case GeometryModel::kNone:
      return "none";
    case GeometryModel::kFundamental:
      return "fundamental";
    case GeometryModel::kHomography:
      return "homography";
  }
  return "none";
}

const char* GeometryReasonName(GeometryReason r) {
  switch (r) {
    case GeometryReason::kFitted:
      return "fitted";
    case GeometryReason::kTooFewCorrespondences:
      return "too_few_correspondences";
    case GeometryReason::kDegenerate:
      return "degenerate";
    case GeometryReason::kNoConsensus:
      return "no_consensus";
  }
  return "degenerate";
}

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

constexpr int kFundamentalSampleSize = 8;
constexpr int kHomographySampleSize = 4;
constexpr int kMaxSampleSize = 8;
// Two pairs whose query points (or stored points) are within 0.5 px are the
// same point to a sample: together they add no constraint.
constexpr double kSamePointSq = 0.5 * 0.5;
// Bounded redraws: tries for one sample slot, and samples drawn without one
// that is not degenerate, before the set is taken as degenerate for a model.
constexpr int kPicksPerSlot = 32;
constexpr int kFirstSampleDraws = 100;
// F sample flat: its points' scatter in one image has a smaller eigenvalue
// below this fraction of the larger one (RMS distance to their best line
// under 1% of their spread along it).
constexpr double kFlatScatter = 1e-4;
// H sample flat: a triangle of three of its points with a height below 1%
// of its longest side.
constexpr double kFlatTriangle = 1e-2;
// Rank tests: a pivot (elimination) or an eigenvalue (least squares) this
// small next to the largest means the null space is not 1-D.
constexpr double kPivotTolerance = 1e-9;
constexpr double kEigenGap = 1e-12;
// Inverse iteration for the least-squares null vector: the shift (relative
// to the trace) and the steps; each gains the ratio of the two smallest
// eigenvalues, ~1e-3 for a refit on noisy inliers.
constexpr double kInverseShift = 1e-12;
constexpr int kInverseSteps = 3;
constexpr int kRefitRounds = 8;
// The final polish: least-squares fits to this many random subsets of the
// best model's inliers, each of twice a minimal sample (see Polish).
constexpr int kPolishSubsets = 10;
// F and H with no inliers beyond their minimal sample explain nothing.
constexpr int kFundamentalConsensus = kFundamentalSampleSize + 1;
constexpr int kHomographyConsensus = kHomographySampleSize + 1;

// What a minimal sample gave: a hypothesis to score; a model no two real
// views produce (skipped, the set itself is fine); or nothing, because the
// sample is degenerate (collinear, rank-deficient).
enum class SampleFit : std::uint8_t { kFitted, kRejected, kDegenerate };

// points_ holds x1, y1, x2, y2 per usable pair; image 0 is the query frame,
// image 1 the stored one.
inline const double* Pair(const double* points, int i) {
  return points + 4 * i;
}

inline bool SamePoint(double ax, double ay, double bx, double by) {
  const double dx = ax - bx, dy = ay - by;
  return dx * dx + dy * dy <= kSamePointSq;
}

// Whether candidate c repeats, in either image, a point of sample[0..k).
bool ClashesWithSample(const double* points, const int* sample, int k, int c) {
  const double* q = Pair(points, c);
  for (int j = 0; j < k; ++j) {
    const double* p = Pair(points, sample[j]);
    if (SamePoint(p[0], p[1], q[0], q[1]) ||
        SamePoint(p[2], p[3], q[2], q[3])) {
      return true;
    }
  }
  return false;
}

bool DrawSample(const double* points, int m, int size, Rng* rng, int* sample) {
  for (int k = 0; k < size; ++k) {
    int tries = 0;
    for (;;) {
      const int c = static_cast<int>(rng->Below(static_cast<std::uint32_t>(m)));
      if (!ClashesWithSample(points, sample, k, c)) {
        sample[k] = c;
        break;
      }
      if (++tries == kPicksPerSlot) return false;
    }
  }
  return true;
}

// Hartley's similarity for one image of a point set: x' = scale (x - cx),
// putting the centroid at the origin and the mean distance at sqrt(2), so
// the design matrix is well conditioned whatever the pixel coordinates.
struct Normaliser {
  double cx = 0.0, cy = 0.0, scale = 1.0;

  double X(double x) const { return scale * (x - cx); }
  double Y(double y) const { return scale * (y - cy); }
  Mat3 Matrix() const {
    Mat3 t;
    t << scale, 0.0, -scale * cx, 0.0, scale, -scale * cy, 0.0, 0.0, 1.0;
    return t;
  }
  Mat3 Inverse() const {
    Mat3 t;
    t << 1.0 / scale, 0.0, cx, 0.0, 1.0 / scale, cy, 0.0, 0.0, 1.0;
    return t;
  }
};

// Fits n to points idx[0..count) of one image; false when they all
// coincide. With `flat` given, also tells whether they lie about on a line:
// the smaller eigenvalue of their 2x2 scatter under kFlatScatter of the
// larger (RMS distance to their best line under 1% of their spread).
bool FitNormaliser(const double* points, const int* idx, int count, int image,
                   Normaliser* n, bool* flat = nullptr) {
  const int off = 2 * image;
  double sx = 0.0, sy = 0.0;
  for (int k = 0; k < count; ++k) {
    const double* p = Pair(points, idx[k]) + off;
    sx += p[0];
    sy += p[1];
  }
  n->cx = sx / count;
  n->cy = sy / count;
  double distance = 0.0, xx = 0.0, xy = 0.0, yy = 0.0;
  for (int k = 0; k < count; ++k) {
    const double* p = Pair(points, idx[k]) + off;
    const double dx = p[0] - n->cx, dy = p[1] - n->cy;
    distance += std::sqrt(dx * dx + dy * dy);
    xx += dx * dx;
    xy += dx * dy;
    yy += dy * dy;
  }
  const double mean = distance / count;
  if (!(mean > 0.0) || !std::isfinite(mean)) return false;
  n->scale = std::sqrt(2.0) / mean;
  if (flat != nullptr) {
    const double half_trace = 0.5 * (xx + yy);
    const double root = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
    *flat = !(half_trace - root > kFlatScatter * (half_trace + root));
  }
  return true;
}

// Twice the signed area of triangle a, b, c (x, y at a[0], a[1]).
inline double Cross(const double* a, const double* b, const double* c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

inline double DistanceSq(const double* a, const double* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1];
  return dx * dx + dy * dy;
}

// A 4-point H sample is degenerate when three of its points are (nearly)
// collinear in either image, and rejected unless every triangle keeps its
// orientation between the images (or every one flips: a mirror).
SampleFit ClassifyHomographySample(const double* points, const int* sample) {
  int same = 0, flipped = 0;
  for (int left_out = 0; left_out < 4; ++left_out) {
    const double* tri[3];
    for (int k = 0, t = 0; k < 4; ++k) {
      if (k != left_out) tri[t++] = Pair(points, sample[k]);
    }
    double area_sign = 1.0;
    for (int image = 0; image < 2; ++image) {
      const int off = 2 * image;
      const double* a = tri[0] + off;
      const double* b = tri[1] + off;
      const double* c = tri[2] + off;
      const double cross = Cross(a, b, c);
      const double longest =
          std::max({DistanceSq(a, b), DistanceSq(a, c), DistanceSq(b, c)});
      // |cross| / longest is the triangle's height over its longest side.
      if (!(std::fabs(cross) > kFlatTriangle * longest)) {
        return SampleFit::kDegenerate;
      }
      area_sign *= cross;
    }
    if (area_sign > 0.0) {
      ++same;
    } else {
      ++flipped;
    }
  }
  return same == 4 || flipped == 4 ? SampleFit::kFitted : SampleFit::kRejected;
}

// One epipolar constraint x2^T F x1 = 0 as a row against F's row-major
// entries (normalised coordinates).
inline void FundamentalRow(double u1, double v1, double u2, double v2,
                           double* row) {
  row[0] = u2 * u1;
  row[1] = u2 * v1;
  row[2] = u2;
  row[3] = v2 * u1;
  row[4] = v2 * v1;
  row[5] = v2;
  row[6] = u1;
  row[7] = v1;
  row[8] = 1.0;
}

// The two independent rows of x2 x (H x1) = 0 against H's row-major entries.
inline void HomographyRows(double u1, double v1, double u2, double v2,
                           double* first, double* second) {
  first[0] = 0.0;
  first[1] = 0.0;
  first[2] = 0.0;
  first[3] = -u1;
  first[4] = -v1;
  first[5] = -1.0;
  first[6] = v2 * u1;
  first[7] = v2 * v1;
  first[8] = v2;
  second[0] = u1;
  second[1] = v1;
  second[2] = 1.0;
  second[3] = 0.0;
  second[4] = 0.0;
  second[5] = 0.0;
  second[6] = -u2 * u1;
  second[7] = -u2 * v1;
  second[8] = -u2;
}

// Null vector x of the 8x9 system a (overwritten) by Gaussian elimination
// with complete pivoting; false when the rank is below 8, i.e. a pivot
// vanishes next to the first one. Columns are swapped in place (unknown[]
// remembers which unknown each holds) so every loop runs over contiguous
// entries.
bool NullVectorCompletePivoting(double a[8][9], double x[9]) {
  int unknown[9] = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  double first = 0.0;
  for (int k = 0; k < 8; ++k) {
    // Largest entry of the remaining block: row maxima first, then the
    // column within the winning row (few data-dependent branches: they
    // mispredict half the time and would dominate the cost).
    double row_max[8];
    for (int r = k; r < 8; ++r) {
      double m = 0.0;
      for (int c = k; c < 9; ++c) m = std::max(m, std::fabs(a[r][c]));
      row_max[r] = m;
    }
    int pivot_row = k;
    for (int r = k + 1; r < 8; ++r) {
      pivot_row = row_max[r] > row_max[pivot_row] ? r : pivot_row;
    }
    const double largest = row_max[pivot_row];
    int pivot_col = k;
    while (pivot_col < 8 && std::fabs(a[pivot_row][pivot_col]) != largest) {
      ++pivot_col;
    }
    if (k == 0) first = largest;
    if (!(largest > kPivotTolerance * first) || !(largest > 0.0)) return false;
    if (pivot_row != k) std::swap(a[k], a[pivot_row]);
    if (pivot_col != k) {
      for (int r = 0; r < 8; ++r) std::swap(a[r][k], a[r][pivot_col]);
      std::swap(unknown[k], unknown[pivot_col]);
    }
    const double inverse = 1.0 / a[k][k];
    for (int r = k + 1; r < 8; ++r) {
      const double factor = a[r][k] * inverse;
      for (int c = k + 1; c < 9; ++c) a[r][c] -= factor * a[k][c];
    }
  }
  // The free unknown (last column) set to 1, the rest by back substitution.
  double y[9];
  y[8] = 1.0;
  for (int k = 7; k >= 0; --k) {
    double sum = 0.0;
    for (int c = k + 1; c < 9; ++c) sum += a[k][c] * y[c];
    y[k] = -sum / a[k][k];
  }
  for (int c = 0; c < 9; ++c) x[unknown[c]] = y[c];
  return true;
}

// Rows padded to 10 doubles so that whole-row loops have a fixed length the
// compiler unrolls and vectorises; updating a row's already eliminated
// columns too costs less than the bookkeeping of skipping them (they hold
// zeros, or rounding-level values that are never read again).
constexpr int kRowStride = 10;

inline void SubtractScaledRow(double* __restrict target,
                              const double* __restrict pivot, double factor) {
  for (int c = 0; c < kRowStride; ++c) target[c] -= factor * pivot[c];
}

inline double RowDot(const double* __restrict row, const double* __restrict x) {
  double sum = 0.0;
  for (int c = 0; c < kRowStride; ++c) sum += row[c] * x[c];
  return sum;
}

// The same by elimination with row pivoting only, the last unknown free,
// at about 60% of the cost (the complete pivot search is a long chain of
// dependent compares). It needs the first 8 columns to be of full rank,
// which fails when the last unknown of the null vector is about 0 (e.g.
// F(2,2) in normalised coordinates for nearly affine views): a pivot then
// vanishes and the caller falls back to complete pivoting.
bool NullVectorRowPivoting(const double a[8][9], double x[9]) {
  // Rows are swapped by pointer; a itself is only read from, so the
  // fallback can start again from it.
  alignas(16) double work[8][kRowStride];
  double* row[8];
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 9; ++c) work[r][c] = a[r][c];
    work[r][9] = 0.0;
    row[r] = work[r];
  }
  double inverse[8];
  double first = 0.0;
  for (int k = 0; k < 8; ++k) {
    int pivot_row = k;
    double largest = std::fabs(row[k][k]);
    for (int r = k + 1; r < 8; ++r) {
      const double v = std::fabs(row[r][k]);
      pivot_row = v > largest ? r : pivot_row;
      largest = std::max(largest, v);
    }
    if (k == 0) first = largest;
    if (!(largest > kPivotTolerance * first) || !(largest > 0.0)) return false;
    std::swap(row[k], row[pivot_row]);
    inverse[k] = 1.0 / row[k][k];
    for (int r = k + 1; r < 8; ++r) {
      SubtractScaledRow(row[r], row[k], row[r][k] * inverse[k]);
    }
  }
  // Back substitution with the unknowns not yet solved held at 0, so each
  // row's full dot product is its sum over the solved ones.
  alignas(16) double solved[kRowStride] = {0, 0, 0, 0, 0, 0, 0, 0, 1.0, 0};
  for (int k = 7; k >= 0; --k) {
    // Row k's own column is excluded: solved[k] is still 0 here.
    solved[k] = -RowDot(row[k], solved) * inverse[k];
  }
  for (int c = 0; c < 9; ++c) x[c] = solved[c];
  return true;
}

// Null vector of an 8x9 system: row pivoting, and complete pivoting when
// that meets a vanishing pivot; false when the rank is below 8.
bool NullVector8x9(const double a[8][9], double x[9]) {
  if (NullVectorRowPivoting(a, x)) return true;
  double work[8][9];
  std::memcpy(work, a, sizeof work);
  return NullVectorCompletePivoting(work, x);
}

// Smallest eigenvector of A^T A: the least-squares null vector of A, when
// the null space is 1-D (the next eigenvalue is clear of zero). Found by
// inverse iteration from `start` (the model being refined, already close)
// on one LDLT factorisation, then the second smallest the same way
// orthogonal to it, for the gap: a third of the cost of the full 9x9
// eigen-decomposition, which refits in the RANSAC loop would otherwise
// pay every time.
bool LeastSquaresNullVector(const Mat9& ata, const Vec9& start, Vec9* v) {
  const double trace = ata.trace();
  if (!(trace > 0.0) || !std::isfinite(trace)) return false;
  // Eigenvalues scaled into [0, 1], then shifted off 0 so that an exact
  // null vector still has a pivot to divide by.
  Mat9 shifted = ata / trace;
  shifted.diagonal().array() += kInverseShift;
  const Eigen::LDLT<Mat9> ldlt(shifted);
  if (ldlt.info() != Eigen::Success) return false;
  Vec9 x = start.squaredNorm() > 0.0 ? start.normalized()
                                     : Vec9::Ones().normalized();
  for (int step = 0; step < kInverseSteps; ++step) {
    x = ldlt.solve(x);
    x.normalize();
  }
  // The second smallest: its Rayleigh quotient bounds that eigenvalue from
  // above, so a small one shows the null space is not 1-D.
  Eigen::Index far_axis = 0;
  x.cwiseAbs().minCoeff(&far_axis);
  Vec9 y = Vec9::Unit(far_axis);
  for (int step = 0; step <= kInverseSteps; ++step) {
    y -= y.dot(x) * x;
    y.normalize();
    if (step < kInverseSteps) y = ldlt.solve(y);
  }
  const double second = y.dot(shifted * y) - kInverseShift;
  if (!(second > kEigenGap) || !x.allFinite()) return false;
  *v = x;
  return true;
}

inline Vec9 ToRowMajor(const Mat3& m) {
  Vec9 v;
  for (int k = 0; k < 9; ++k) v(k) = m(k / 3, k % 3);
  return v;
}

inline Mat3 FromRowMajor(const double* e) {
  Mat3 m;
  m << e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8];
  return m;
}

// Unit eigenvector of the smallest eigenvalue of a symmetric positive
// semi-definite 3x3 matrix. The eigenvalue by Newton's method on the
// characteristic polynomial from 0, which climbs monotonically to the
// smallest root (all roots are >= 0); the vector as the longest cross
// product of two rows of M - lambda I, orthogonal to all of them. No
// trigonometry: the closed-form solver's acos/cos cost as much as a whole
// 8-point solve.
Vec3 SmallestEigenvector(const Mat3& m) {
  const double trace = m.trace();
  if (!(trace > 0.0)) return Vec3::UnitZ();
  const Mat3 n = m / trace;  // eigenvalues in [0, 1], summing to 1
  // The sum of the principal 2x2 minors.
  const double c1 = (n(0, 0) * n(1, 1) - n(0, 1) * n(1, 0)) +
                    (n(0, 0) * n(2, 2) - n(0, 2) * n(2, 0)) +
                    (n(1, 1) * n(2, 2) - n(1, 2) * n(2, 1));
  const double c0 = n.determinant();
  // det(N - l I) = -l^3 + l^2 - c1 l + c0
  double lambda = 0.0;
  for (int step = 0; step < 16; ++step) {
    const double p = ((1.0 - lambda) * lambda - c1) * lambda + c0;
    const double slope = (2.0 - 3.0 * lambda) * lambda - c1;
    if (!(slope < 0.0)) break;
    const double next = lambda - p / slope;
    if (!(next > lambda)) break;  // rounding turned back: converged
    const bool settled = next - lambda <= 1e-14 * next;
    lambda = next;
    if (settled) break;
  }
  const Mat3 shifted = n - lambda * Mat3::Identity();
  const Vec3 r0 = shifted.row(0).transpose(), r1 = shifted.row(1).transpose(),
             r2 = shifted.row(2).transpose();
  Vec3 best = r0.cross(r1);
  for (const Vec3& c : {r0.cross(r2), r1.cross(r2)}) {
    if (c.squaredNorm() > best.squaredNorm()) best = c;
  }
  const double norm = best.norm();
  if (norm > 1e-150) return best / norm;
  // A repeated smallest eigenvalue: any unit vector orthogonal to the
  // largest row lies in its eigenspace.
  Vec3 row = r0;
  if (r1.squaredNorm() > row.squaredNorm()) row = r1;
  if (r2.squaredNorm() > row.squaredNorm()) row = r2;
  if (!(row.squaredNorm() > 0.0)) return Vec3::UnitZ();
  Eigen::Index axis = 0;
  row.cwiseAbs().minCoeff(&axis);
  return row.cross(Vec3::Unit(axis)).normalized();
}

// H in pixels from H fitted to normalised points: T2^-1 H T1.
struct Homography {
  Mat3 forward;   // query -> stored
  Mat3 backward;  // stored -> query, up to scale (the adjugate of forward)
};

bool FinishHomography(const Mat3& normalised, const Normaliser& query,
                      const Normaliser& stored, Homography* h) {
  const Mat3 m = stored.Inverse() * normalised * query.Matrix();
  // adj(M) = [r1 x r2, r2 x r0, r0 x r1] as columns, M's rows r0..r2; a
  // transfer test does not care for the 1/det of the true inverse.
  const Vec3 r0 = m.row(0).transpose(), r1 = m.row(1).transpose(),
             r2 = m.row(2).transpose();
  h->backward.col(0) = r1.cross(r2);
  h->backward.col(1) = r2.cross(r0);
  h->backward.col(2) = r0.cross(r1);
  const double det = r0.dot(h->backward.col(0));
  const double norm = m.norm();
  h->forward = m;
  return std::isfinite(det) &&
         std::fabs(det) > kPivotTolerance * norm * norm * norm;
}

// F with the epipole of the stored image, signed so that the oriented
// epipolar constraint (e x x2) . (F x1) > 0 holds for points in front of
// both cameras (Chum, Werner, Matas 2004): a pair on the epipolar line but
// on the wrong side of the epipole would have to be behind a camera.
struct Epipolar {
  Mat3 f;
  Vec3 epipole;
};

// e with e^T F = 0: orthogonal to F's columns (any two, the best
// conditioned pair taken).
Vec3 StoredEpipole(const Mat3& f) {
  const Vec3 a = f.col(0).cross(f.col(1));
  const Vec3 b = f.col(0).cross(f.col(2));
  const Vec3 c = f.col(1).cross(f.col(2));
  const double na = a.squaredNorm(), nb = b.squaredNorm(), nc = c.squaredNorm();
  if (na >= nb && na >= nc) return a;
  return nb >= nc ? b : c;
}

inline double Orientation(const Epipolar& e, const double* p) {
  const Vec3 line = e.f * Vec3(p[0], p[1], 1.0);
  const Vec3 side = e.epipole.cross(Vec3(p[2], p[3], 1.0));
  return side.dot(line);
}

// 1 / |grad (x2^T F x1)| at pair p: weighting an epipolar row by it turns
// its algebraic residual x2^T F x1 into the Sampson distance, so a refit
// weighs pairs by pixels, not by where they sit in the image. (The
// normalised row's residual equals the pixel one: x2^T T2^T F' T1 x1.)
double SampsonWeight(const Mat3& f, const double* p) {
  const Vec3 line = f * Vec3(p[0], p[1], 1.0);
  const Vec3 back = f.transpose() * Vec3(p[2], p[3], 1.0);
  const double g2 = line.x() * line.x() + line.y() * line.y() +
                    back.x() * back.x() + back.y() * back.y();
  return g2 > 0.0 ? 1.0 / std::sqrt(g2) : 0.0;
}

// The rank-2 matrix nearest to f (Frobenius), f without its smallest
// singular component: f - (f v) v^T, v the smallest eigenvector of f^T f.
// f v is then the left null vector of the result (the epipole), since
// (f v)^T (f - f v v^T) = lambda v^T - lambda v^T = 0.
void NearestRank2(const Mat3& f, Mat3* rank2, Vec3* epipole) {
  const Vec3 v = SmallestEigenvector(f.transpose() * f);
  const Vec3 fv = f * v;
  *rank2 = f - fv * v.transpose();
  // f already (nearly) rank 2: f v is then rounding, take the columns.
  *epipole =
      fv.squaredNorm() > 1e-16 * f.squaredNorm() ? fv : StoredEpipole(*rank2);
}

// F and its epipole in pixels from their normalised fit:
// x2^T T2^T F T1 x1 = 0, and e = T2^-1 e' (sign kept: T2 is a similarity).
bool Denormalise(const Mat3& rank2, const Vec3& epipole,
                 const Normaliser& query, const Normaliser& stored,
                 Epipolar* e) {
  e->f = stored.Matrix().transpose() * rank2 * query.Matrix();
  e->epipole = stored.Inverse() * epipole;
  return e->f.allFinite() && e->epipole.allFinite();
}

// The least-squares refits and the scorers of both models. Count() scores
// the first m usable pairs, writes their inlier flags when mask is given,
// and gives up (returning a count no better than the best so far) once
// more than max_outliers pairs have failed.

struct FundamentalModel {
  using Model = Epipolar;
  static constexpr int kSampleSize = kFundamentalSampleSize;

  static SampleFit FitSample(const double* points, const int* sample,
                             Epipolar* e) {
    Normaliser query, stored;
    bool query_flat = true, stored_flat = true;
    if (!FitNormaliser(points, sample, kSampleSize, 0, &query, &query_flat) ||
        query_flat ||
        !FitNormaliser(points, sample, kSampleSize, 1, &stored, &stored_flat) ||
        stored_flat) {
      return SampleFit::kDegenerate;  // coincident or collinear points
    }
    double normalised[kSampleSize][4];
    double a[8][9];
    for (int k = 0; k < kSampleSize; ++k) {
      const double* p = Pair(points, sample[k]);
      double* q = normalised[k];
      q[0] = query.X(p[0]);
      q[1] = query.Y(p[1]);
      q[2] = stored.X(p[2]);
      q[3] = stored.Y(p[3]);
      FundamentalRow(q[0], q[1], q[2], q[3], a[k]);
    }
    double x[9];
    if (!NullVector8x9(a, x)) return SampleFit::kDegenerate;
    const Mat3 fitted = FromRowMajor(x);
    // The sample's own pairs must agree on their side of the epipole; most
    // samples with an outlier do not. A first test with the epipole of
    // the raw fit (its columns' cross product, exact once it is rank 2,
    // close for a sample of inliers whose fit nearly is) drops those
    // before the rank-2 step; the survivors are tested again on the real
    // F. Both in normalised coordinates: a similarity keeps every sign.
    if (SampleSide(fitted, StoredEpipole(fitted), normalised) == 0) {
      return SampleFit::kRejected;
    }
    Mat3 rank2;
    Vec3 epipole;
    NearestRank2(fitted, &rank2, &epipole);
    const int side = SampleSide(rank2, epipole, normalised);
    if (side == 0) return SampleFit::kRejected;
    if (side < 0) epipole = -epipole;
    return Denormalise(rank2, epipole, query, stored, e)
               ? SampleFit::kFitted
               : SampleFit::kDegenerate;
  }

  // +1 or -1 when all sample pairs (normalised x1, y1, x2, y2) are on the
  // same side of the epipole under f, 0 when they disagree.
  static int SampleSide(const Mat3& f, const Vec3& epipole,
                        const double normalised[][4]) {
    int positive = 0;
    for (int k = 0; k < kSampleSize; ++k) {
      const double* q = normalised[k];
      const Vec3 side = epipole.cross(Vec3(q[2], q[3], 1.0));
      if (side.dot(f * Vec3(q[0], q[1], 1.0)) > 0.0) ++positive;
    }
    if (positive == kSampleSize) return 1;
    return positive == 0 ? -1 : 0;
  }

  static bool FitAll(const double* points, const int* idx, int count,
                     const Epipolar& current, Epipolar* e) {
    Normaliser query, stored;
    if (!FitNormaliser(points, idx, count, 0, &query) ||
        !FitNormaliser(points, idx, count, 1, &stored)) {
      return false;
    }
    Mat9 ata = Mat9::Zero();
    Vec9 row;
    for (int k = 0; k < count; ++k) {
      const double* p = Pair(points, idx[k]);
      FundamentalRow(query.X(p[0]), query.Y(p[1]), stored.X(p[2]),
                     stored.Y(p[3]), row.data());
      const double weight = SampsonWeight(current.f, p);
      ata.noalias() += (weight * weight) * (row * row.transpose());
    }
    // The current F in these normalised coordinates: T2^-T F T1^-1.
    const Vec9 start =
        ToRowMajor(stored.Inverse().transpose() * current.f * query.Inverse());
    Vec9 x;
    if (!LeastSquaresNullVector(ata, start, &x)) return false;
    Mat3 rank2;
    Vec3 epipole;
    NearestRank2(FromRowMajor(x.data()), &rank2, &epipole);
    if (!Denormalise(rank2, epipole, query, stored, e)) return false;
    // The side most of the pairs it was fitted to are on.
    int positive = 0;
    for (int k = 0; k < count; ++k) {
      if (Orientation(*e, Pair(points, idx[k])) > 0.0) ++positive;
    }
    if (2 * positive < count) e->epipole = -e->epipole;
    return true;
  }

  // One pair's squared Sampson distance, infinite on the wrong side of
  // the epipole.
  static double Residual(const Epipolar& model, const double* p) {
    const Vec3 x1(p[0], p[1], 1.0), x2(p[2], p[3], 1.0);
    const Vec3 line = model.f * x1, back = model.f.transpose() * x2;
    const double e = x2.dot(line);
    const double g2 = line.x() * line.x() + line.y() * line.y() +
                      back.x() * back.x() + back.y() * back.y();
    if (!(g2 > 0.0) || !(model.epipole.cross(x2).dot(line) > 0.0)) {
      return std::numeric_limits<double>::infinity();
    }
    return e * e / g2;
  }

  // Squared Sampson distance within thr2, e^2 <= thr2 |grad e|^2 with
  // e = x2^T F x1 and its gradient in the four coordinates (the first two
  // entries of F x1 and of F^T x2), and on the model's side of the epipole.
  static int Count(const Epipolar& model, const double* points, int m,
                   double thr2, int max_outliers, std::uint8_t* mask) {
    // Locals: mask writes may alias anything, so matrix reads would reload.
    const Mat3& f = model.f;
    const double f00 = f(0, 0), f01 = f(0, 1), f02 = f(0, 2);
    const double f10 = f(1, 0), f11 = f(1, 1), f12 = f(1, 2);
    const double f20 = f(2, 0), f21 = f(2, 1), f22 = f(2, 2);
    const double ex = model.epipole.x(), ey = model.epipole.y(),
                 ez = model.epipole.z();
    int inliers = 0, outliers = 0;
    for (int i = 0; i < m; ++i) {
      const double* p = Pair(points, i);
      const double x = p[0], y = p[1], u = p[2], v = p[3];
      const double l0 = f00 * x + f01 * y + f02;
      const double l1 = f10 * x + f11 * y + f12;
      const double l2 = f20 * x + f21 * y + f22;
      const double r0 = f00 * u + f10 * v + f20;
      const double r1 = f01 * u + f11 * v + f21;
      const double e = u * l0 + v * l1 + l2;
      bool inlier = e * e <= thr2 * (l0 * l0 + l1 * l1 + r0 * r0 + r1 * r1);
      if (inlier) {
        // (e x x2) . (F x1), x2 = (u, v, 1)
        const double side =
            (ey - ez * v) * l0 + (ez * u - ex) * l1 + (ex * v - ey * u) * l2;
        inlier = side > 0.0;
      }
      if (mask != nullptr) mask[i] = inlier ? 1 : 0;
      if (inlier) {
        ++inliers;
      } else if (++outliers > max_outliers) {
        break;
      }
    }
    return inliers;
  }
};

// x2 within thr2 (squared px) of m x1, tested without a division:
// |m x1 - w x2|^2 <= thr2 w^2, w the third coordinate of m x1.
inline bool Transfers(const double* m, double x, double y, double u, double v,
                      double thr2) {
  const double w = m[6] * x + m[7] * y + m[8];
  const double ex = m[0] * x + m[1] * y + m[2] - u * w;
  const double ey = m[3] * x + m[4] * y + m[5] - v * w;
  return w != 0.0 && ex * ex + ey * ey <= thr2 * (w * w);
}

struct HomographyModel {
  using Model = Homography;
  static constexpr int kSampleSize = kHomographySampleSize;

  static SampleFit FitSample(const double* points, const int* sample,
                             Homography* h) {
    switch (ClassifyHomographySample(points, sample)) {
      case SampleFit::kFitted:
        break;
      case SampleFit::kRejected:
        return SampleFit::kRejected;
      case SampleFit::kDegenerate:
        return SampleFit::kDegenerate;
    }
    Normaliser query, stored;
    if (!FitNormaliser(points, sample, kSampleSize, 0, &query) ||
        !FitNormaliser(points, sample, kSampleSize, 1, &stored)) {
      return SampleFit::kDegenerate;
    }
    double a[8][9];
    for (int k = 0; k < kSampleSize; ++k) {
      const double* p = Pair(points, sample[k]);
      HomographyRows(query.X(p[0]), query.Y(p[1]), stored.X(p[2]),
                     stored.Y(p[3]), a[2 * k], a[2 * k + 1]);
    }
    double x[9];
    if (!NullVector8x9(a, x) ||
        !FinishHomography(FromRowMajor(x), query, stored, h)) {
      return SampleFit::kDegenerate;
    }
    return SampleFit::kFitted;
  }

  static bool FitAll(const double* points, const int* idx, int count,
                     const Homography& current, Homography* h) {
    Normaliser query, stored;
    if (!FitNormaliser(points, idx, count, 0, &query) ||
        !FitNormaliser(points, idx, count, 1, &stored)) {
      return false;
    }
    Mat9 ata = Mat9::Zero();
    Vec9 first, second;
    for (int k = 0; k < count; ++k) {
      const double* p = Pair(points, idx[k]);
      HomographyRows(query.X(p[0]), query.Y(p[1]), stored.X(p[2]),
                     stored.Y(p[3]), first.data(), second.data());
      ata.noalias() += first * first.transpose();
      ata.noalias() += second * second.transpose();
    }
    // The current H in these normalised coordinates: T2 H T1^-1.
    const Vec9 start =
        ToRowMajor(stored.Matrix() * current.forward * query.Inverse());
    Vec9 x;
    if (!LeastSquaresNullVector(ata, start, &x)) return false;
    return FinishHomography(FromRowMajor(x.data()), query, stored, h);
  }

  // One pair's larger squared transfer error of the two directions.
  static double Residual(const Homography& h, const double* p) {
    const Vec3 to_stored = h.forward * Vec3(p[0], p[1], 1.0);
    const Vec3 to_query = h.backward * Vec3(p[2], p[3], 1.0);
    if (to_stored.z() == 0.0 || to_query.z() == 0.0) {
      return std::numeric_limits<double>::infinity();
    }
    const double fx = to_stored.x() / to_stored.z() - p[2];
    const double fy = to_stored.y() / to_stored.z() - p[3];
    const double bx = to_query.x() / to_query.z() - p[0];
    const double by = to_query.y() / to_query.z() - p[1];
    return std::max(fx * fx + fy * fy, bx * bx + by * by);
  }

  // Transfer error within max_error_px both ways (thr2 its square).
  static int Count(const Homography& h, const double* points, int m,
                   double thr2, int max_outliers, std::uint8_t* mask) {
    double fwd[9], bwd[9];
    for (int k = 0; k < 9; ++k) {
      fwd[k] = h.forward(k / 3, k % 3);
      bwd[k] = h.backward(k / 3, k % 3);
    }
    int inliers = 0, outliers = 0;
    for (int i = 0; i < m; ++i) {
      const double* p = Pair(points, i);
      const bool inlier = Transfers(fwd, p[0], p[1], p[2], p[3], thr2) &&
                          Transfers(bwd, p[2], p[3], p[0], p[1], thr2);
      if (mask != nullptr) mask[i] = inlier ? 1 : 0;
      if (inlier) {
        ++inliers;
      } else if (++outliers > max_outliers) {
        break;
      }
    }
    return inliers;
  }
};

// Samples to draw for an all-inlier sample with `confidence` when
// `inliers` of m pairs are inliers: log(1 - confidence) / log(1 - w^s).
int IterationBound(int inliers, int m, int sample_size, double confidence,
                   int cap) {
  if (inliers <= 0 || !(confidence < 1.0)) return cap;
  if (!(confidence > 0.0)) return 1;
  const double all_inlier =
      std::pow(static_cast<double>(inliers) / m, sample_size);
  if (all_inlier >= 1.0) return 1;
  const double bound = std::log1p(-confidence) / std::log1p(-all_inlier);
  if (!(bound < cap)) return cap;
  return std::max(1, static_cast<int>(std::ceil(bound)));
}

struct SearchSettings {
  double thr2 = 4.0;
  int max_iterations = 1000;
  double confidence = 0.999;
  // The model matters only with this many inliers (0: any): the adaptive
  // bound never assumes fewer.
  int relevant_inliers = 0;
};

template <typename Kind>
struct Search {
  typename Kind::Model model;
  int inliers = 0;
  int draws = 0;   // samples drawn, whatever became of them
  int fitted = 0;  // of them not degenerate (scored or rejected)
};

// Indices of the flagged pairs among m, into order; returns their count.
int GatherInliers(const std::uint8_t* mask, int m, int* order) {
  int count = 0;
  for (int i = 0; i < m; ++i) {
    if (mask[i] != 0) order[count++] = i;
  }
  return count;
}

// Scratch of a refit: the inlier list, the model's inlier flags (*mask)
// and a trial's (*spare), swapped when the trial is kept.
struct RefitScratch {
  int* order;
  std::uint8_t** mask;
  std::uint8_t** spare;
};

// Scores a model into *mask, then refits it by least squares on its
// inliers while that keeps at least as many; returns the final count.
template <typename Kind>
int Refine(const double* points, int m, double thr2,
           const RefitScratch& scratch, typename Kind::Model* model) {
  int* order = scratch.order;
  std::uint8_t** mask = scratch.mask;
  std::uint8_t** spare = scratch.spare;
  int inliers = Kind::Count(*model, points, m, thr2, m, *mask);
  for (int round = 0; round < kRefitRounds; ++round) {
    if (inliers < Kind::kSampleSize) break;
    const int count = GatherInliers(*mask, m, order);
    typename Kind::Model refit;
    if (!Kind::FitAll(points, order, count, *model, &refit)) break;
    const int refit_inliers = Kind::Count(refit, points, m, thr2, m, *spare);
    if (refit_inliers < inliers) break;
    *model = refit;
    std::swap(*mask, *spare);
    const bool settled = refit_inliers == inliers;
    inliers = refit_inliers;
    if (settled) break;
  }
  return inliers;
}

// Every draw counts against the adaptive bound. Until a first sample that
// is not degenerate, the bound waits for up to kFirstSampleDraws draws, so
// neither a small max_iterations nor a few unlucky draws make a set look
// degenerate; none in that many means it is, for this model.
//
// Each new best is refined at once (local optimisation, Chum et al. 2003)
// rather than only the last: a sample of noisy inliers fits the rest of
// them only roughly, and the best raw sample is often not the one whose
// refit explains the most. Refined counts also end the search sooner.
// On return *scratch.mask holds the best model's inlier flags.
template <typename Kind>
Search<Kind> RunRansac(const double* points, int m, const SearchSettings& s,
                       const RefitScratch& scratch, Rng* rng) {
  Search<Kind> best;
  int bound = IterationBound(s.relevant_inliers, m, Kind::kSampleSize,
                             s.confidence, s.max_iterations);
  int sample[kMaxSampleSize];
  typename Kind::Model candidate;
  while (best.draws < bound || best.fitted == 0) {
    if (best.fitted == 0 && best.draws == kFirstSampleDraws) break;
    ++best.draws;
    const SampleFit fit = DrawSample(points, m, Kind::kSampleSize, rng, sample)
                              ? Kind::FitSample(points, sample, &candidate)
                              : SampleFit::kDegenerate;
    if (fit == SampleFit::kDegenerate) continue;
    ++best.fitted;
    if (fit == SampleFit::kRejected) continue;
    // Stop scoring once it cannot beat the best: inliers > best.inliers
    // needs fewer than m - best.inliers outliers.
    const int inliers = Kind::Count(candidate, points, m, s.thr2,
                                    m - best.inliers - 1, nullptr);
    if (inliers > best.inliers) {
      best.model = candidate;
      best.inliers = Refine<Kind>(points, m, s.thr2, scratch, &best.model);
      bound = IterationBound(std::max(best.inliers, s.relevant_inliers), m,
                             Kind::kSampleSize, s.confidence, s.max_iterations);
    }
  }
  return best;
}

// MSAC's cost: squared errors, truncated at the threshold.
template <typename Kind>
double TruncatedCost(const typename Kind::Model& model, const double* points,
                     int m, double thr2) {
  double cost = 0.0;
  for (int i = 0; i < m; ++i) {
    cost += std::min(Kind::Residual(model, Pair(points, i)), thr2);
  }
  return cost;
}

// Least-squares fits to random subsets of the best model's inliers, each
// refined and kept when it beats the best (the inner RANSAC of Chum et
// al.'s local optimisation). Refining a model on all its inliers settles
// where its own inlier set puts it: one high-leverage outlier that a
// slightly wrong model admits keeps it there, shutting out true inliers
// near the threshold. Most small subsets miss that outlier, and their fit
// lands near the model the true inliers agree on. As both models may count
// the same, a tie goes to the lower MSAC cost (squared errors truncated at
// the threshold): a count cannot tell the bent model from the true one,
// their errors can.
template <typename Kind>
void Polish(const double* points, int m, double thr2,
            const RefitScratch& scratch, Rng* rng, Search<Kind>* best) {
  constexpr int kSubset = 2 * Kind::kSampleSize;
  // Subsets of at most half the inliers; fewer (or no model, and *mask
  // from some earlier call) leave nothing to polish, nor does a model that
  // all pairs fit (its least-squares fit on them is the one to have).
  if (best->inliers < 2 * kSubset || best->inliers == m) return;
  int* order = scratch.order;
  int count = GatherInliers(*scratch.mask, m, order);
  double best_cost = -1.0;  // computed when first needed
  for (int t = 0; t < kPolishSubsets && count >= 2 * kSubset; ++t) {
    // A random subset in order[0..kSubset): partial Fisher-Yates, which
    // leaves order a permutation of the same inliers.
    for (int k = 0; k < kSubset; ++k) {
      const auto left = static_cast<std::uint32_t>(count - k);
      const int j = k + static_cast<int>(rng->Below(left));
      std::swap(order[k], order[j]);
    }
    typename Kind::Model trial;
    if (!Kind::FitAll(points, order, kSubset, best->model, &trial)) continue;
    const int inliers =
        Kind::Count(trial, points, m, thr2, m - best->inliers, nullptr);
    if (inliers < best->inliers) continue;
    // Refine scores into *mask: restored below unless the refined model
    // wins, by count or, on a tie, by its cost.
    typename Kind::Model refined = trial;
    const int refined_inliers =
        Refine<Kind>(points, m, thr2, scratch, &refined);
    bool wins = refined_inliers > best->inliers;
    double refined_cost = -1.0;
    if (refined_inliers == best->inliers) {
      if (best_cost < 0.0) {
        best_cost = TruncatedCost<Kind>(best->model, points, m, thr2);
      }
      refined_cost = TruncatedCost<Kind>(refined, points, m, thr2);
      wins = refined_cost < best_cost;
    }
    if (wins) {
      best->model = refined;
      best->inliers = refined_inliers;
      best_cost = refined_cost;  // still to compute after a strict win
    } else {
      Kind::Count(best->model, points, m, thr2, m, *scratch.mask);
    }
    count = GatherInliers(*scratch.mask, m, order);
  }
}

void ReportMatrix(Mat3 m, bool homography, double* out) {
  const double norm = m.norm();
  if (homography && std::fabs(m(2, 2)) > 1e-12 * norm) {
    m /= m(2, 2);
  } else if (norm > 0.0) {
    m /= norm;
  }
  for (int k = 0; k < 9; ++k) out[k] = m(k / 3, k % 3);
}

}  // namespace

bool TwoViewVerifier::Init(Arena* arena, int max_pairs) {
  max_pairs_ = std::max(max_pairs, 0);
  const auto n = static_cast<std::size_t>(max_pairs_);
  best_mask_ = arena->Take<std::uint8_t>(n);
  fundamental_mask_ = arena->Take<std::uint8_t>(n);
  homography_mask_ = arena->Take<std::uint8_t>(n);
  spare_mask_ = arena->Take<std::uint8_t>(n);
  points_ = arena->Take<double>(4 * n);
  usable_ = arena->Take<int>(n);
  order_ = arena->Take<int>(n);
  ready_ = best_mask_ && fundamental_mask_ && homography_mask_ && spare_mask_ &&
           points_ && usable_ && order_;
  return ready_;
}

int TwoViewVerifier::CleanPairs(const PointPair* pairs, int count) {
  if (count <= 0) return 0;
  int finite = 0;
  for (int i = 0; i < count; ++i) {
    const PointPair& p = pairs[i];
    if (std::isfinite(p.x1) && std::isfinite(p.y1) && std::isfinite(p.x2) &&
        std::isfinite(p.y2)) {
      order_[finite++] = i;
    }
  }
  // Equal pairs end up adjacent, the first given first; it is the one kept.
  auto key = [pairs](int i) {
    const PointPair& p = pairs[i];
    return std::make_tuple(p.x1, p.y1, p.x2, p.y2, i);
  };
  std::sort(order_, order_ + finite,
            [&key](int a, int b) { return key(a) < key(b); });
  std::uint8_t* keep = spare_mask_;  // by original index, until compacted
  std::memset(keep, 0, static_cast<std::size_t>(count));
  for (int k = 0; k < finite; ++k) {
    const PointPair& p = pairs[order_[k]];
    if (k > 0) {
      const PointPair& q = pairs[order_[k - 1]];
      if (p.x1 == q.x1 && p.y1 == q.y1 && p.x2 == q.x2 && p.y2 == q.y2)
        continue;
    }
    keep[order_[k]] = 1;
  }
  int m = 0;
  for (int i = 0; i < count; ++i) {
    if (keep[i] == 0) continue;
    double* point = points_ + 4 * m;
    point[0] = pairs[i].x1;
    point[1] = pairs[i].y1;
    point[2] = pairs[i].x2;
    point[3] = pairs[i].y2;
    usable_[m++] = i;
  }
  return m;
}

GeometryResult TwoViewVerifier::Verify(const PointPair* pairs, int n,
                                       const GeometryParams& params) {
  GeometryResult result;
  result.correspondences = std::max(n, 0);
  const int given =
      (ready_ && pairs != nullptr) ? std::clamp(n, 0, max_pairs_) : 0;
  if (given > 0) std::memset(best_mask_, 0, static_cast<std::size_t>(given));
  const int m = CleanPairs(pairs, given);
  result.usable = m;
  if (m < kHomographySampleSize) return result;  // kTooFewCorrespondences

  Rng rng(params.seed);
  SearchSettings settings;
  const double threshold = std::max(params.max_error_px, 0.0);
  settings.thr2 = threshold * threshold;
  settings.max_iterations = std::max(params.max_iterations, 1);
  settings.confidence = params.confidence;

  std::uint8_t* f_mask = fundamental_mask_;
  std::uint8_t* h_mask = homography_mask_;
  std::uint8_t* spare = spare_mask_;
  Epipolar fundamental{Mat3::Zero(), Vec3::Zero()};
  int f_inliers = 0;
  int fitted = 0;  // samples, of both models, that were not degenerate
  if (m >= kFundamentalSampleSize) {
    const RefitScratch scratch{order_, &f_mask, &spare};
    Search<FundamentalModel> f =
        RunRansac<FundamentalModel>(points_, m, settings, scratch, &rng);
    Polish(points_, m, settings.thr2, scratch, &rng, &f);
    result.iterations += f.draws;
    fitted += f.fitted;
    f_inliers = f.inliers;
    if (f_inliers > 0) fundamental = f.model;
  }
  const bool f_consensus = f_inliers >= kFundamentalConsensus;

  // With F standing, H is only reported from homography_ratio x F's inliers.
  if (f_consensus) {
    const double needed = std::ceil(params.homography_ratio * f_inliers);
    if (needed > 0.0) {
      settings.relevant_inliers = needed < m ? static_cast<int>(needed) : m;
    }
  }
  const RefitScratch scratch{order_, &h_mask, &spare};
  Search<HomographyModel> h =
      RunRansac<HomographyModel>(points_, m, settings, scratch, &rng);
  Polish(points_, m, settings.thr2, scratch, &rng, &h);
  result.iterations += h.draws;
  fitted += h.fitted;
  const int h_inliers = h.inliers;
  const bool h_consensus = h_inliers >= kHomographyConsensus;
  result.fundamental_inliers = f_inliers;
  result.homography_inliers = h_inliers;

  const std::uint8_t* mask = nullptr;
  if (h_consensus &&
      (!f_consensus || h_inliers >= params.homography_ratio * f_inliers)) {
    result.model = GeometryModel::kHomography;
    result.inliers = h_inliers;
    ReportMatrix(h.model.forward, true, result.matrix);
    mask = h_mask;
  } else if (f_consensus) {
    result.model = GeometryModel::kFundamental;
    result.inliers = f_inliers;
    ReportMatrix(fundamental.f, false, result.matrix);
    mask = f_mask;
  } else {
    // Samples were fitted but none explained more than itself, or every
    // draw was degenerate.
    result.reason =
        fitted > 0 ? GeometryReason::kNoConsensus : GeometryReason::kDegenerate;
    return result;
  }
  result.reason = GeometryReason::kFitted;
  for (int i = 0; i < m; ++i) best_mask_[usable_[i]] = mask[i];
  return result;
}

}  // namespace pirfnav
