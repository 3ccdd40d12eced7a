// Two-view geometric verification of a loop-closure candidate.
//
// The thesis leaves geometry as future work; a false closure folds a SLAM
// map, so the decision asks, before it accepts, whether the PIRF matches
// between the query and the candidate location are explained by one rigid
// camera motion. Correspondences are pixel positions of a PIRF's keypoint
// in the query frame and in the frame the location was made from.
//
// Models, both fitted by RANSAC on fixed scratch (no allocation after Init):
//  - the fundamental matrix F (general 3D scene, camera translated), from
//    normalised 8-point samples (Hartley), scored by the Sampson distance in
//    pixels, refined on its inliers (normalised 8-point over all of them);
//  - the homography H (planar scene, or a camera turning on the spot, where
//    F is degenerate: any F through the epipole fits), from normalised
//    4-point DLT samples, scored by the larger of its two transfer errors
//    in pixels (query -> stored by H, stored -> query by its inverse: an
//    inlier is within max_error_px both ways), refined on its inliers.
// Model rule: H is reported when its inliers reach
// homography_ratio x F's inliers (F's extra freedom then explains almost
// nothing more, the sign of a degenerate F); otherwise F.
//
// Adaptive stop: after each better model, the iteration bound becomes
// log(1 - confidence) / log(1 - w^s) (w the inlier ratio, s the sample
// size), capped at max_iterations.
//
// The PRNG is seeded from params.seed at every Verify(), so a result depends
// only on its input (same seed, same answer; resuming from a saved map needs
// no generator state).
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"

namespace pirfnav {

// One correspondence: (x1, y1) in the query frame, (x2, y2) in the stored
// location's frame, in pixels.
struct PointPair {
  float x1 = 0.f, y1 = 0.f;
  float x2 = 0.f, y2 = 0.f;
};

enum class GeometryModel : std::uint8_t {
  kNone,         // nothing fitted
  kFundamental,  // F, general scene
  kHomography,   // H, planar scene or pure rotation
};

enum class GeometryReason : std::uint8_t {
  kFitted,                 // a model with `inliers` inliers (judge them)
  kTooFewCorrespondences,  // fewer usable pairs than a 4-point sample
  kDegenerate,             // no non-degenerate sample (duplicates, collinear)
  kNoConsensus,            // samples fitted, but no model beyond its sample
};

const char* GeometryModelName(GeometryModel m);
const char* GeometryReasonName(GeometryReason r);

struct GeometryParams {
  double max_error_px = 2.0;   // inlier threshold (Sampson / transfer), px
  int max_iterations = 1000;   // per model
  double confidence = 0.999;   // adaptive stop
  double homography_ratio = 0.8;
  std::uint64_t seed = 1;
};

struct GeometryResult {
  GeometryModel model = GeometryModel::kNone;
  GeometryReason reason = GeometryReason::kTooFewCorrespondences;
  int correspondences = 0;   // pairs given
  int usable = 0;            // after dropping non-finite and duplicate pairs
  int inliers = 0;           // of the reported model (0 when kNone)
  int fundamental_inliers = 0;
  int homography_inliers = 0;
  int iterations = 0;        // F + H samples drawn
  double matrix[9] = {};     // the model, row-major, maps query -> stored
};

class TwoViewVerifier {
 public:
  // Scratch for up to max_pairs correspondences (sizing pass included).
  bool Init(Arena* arena, int max_pairs);
  int max_pairs() const { return max_pairs_; }

  // Fits F and H to pairs[0..n) (n beyond max_pairs() is truncated).
  // Never fails: every input, NaN and degenerate sets included, gives a
  // result with its reason.
  GeometryResult Verify(const PointPair* pairs, int n,
                        const GeometryParams& params);

  // Inlier flags of the reported model for the pairs of the last Verify()
  // (index into the pairs given; 0 for dropped pairs).
  const std::uint8_t* inlier_mask() const { return best_mask_; }

 private:
  // Drops non-finite and exactly repeated pairs among pairs[0..count) and
  // fills points_ / usable_ with the rest, in their given order.
  int CleanPairs(const PointPair* pairs, int count);

  // Implementation's scratch, all taken at Init. Per-usable arrays are
  // indexed by the compacted (cleaned) pair order; usable_ maps back.
  bool ready_ = false;                  // every pointer below was taken
  int max_pairs_ = 0;
  std::uint8_t* best_mask_ = nullptr;   // by original index (the output)
  std::uint8_t* fundamental_mask_ = nullptr;  // per usable pair
  std::uint8_t* homography_mask_ = nullptr;   // per usable pair
  std::uint8_t* spare_mask_ = nullptr;  // a refit's trial; swapped in
  double* points_ = nullptr;            // x1, y1, x2, y2 per usable pair
  int* usable_ = nullptr;               // usable pair -> original index
  int* order_ = nullptr;                // sort order, then inlier lists
};

}  // namespace pirfnav
