// What a caller gets for every frame. Every field has a defined value, and
// `reason` is always set: a frame that is not a loop closure says why.
#pragma once

#include <cstdint>

#include "pirfnav/geometry/two_view.h"

namespace pirfnav {

enum class Decision : std::uint8_t {
  kNewPlace,     // a new location (added to the map unless the store is full)
  kLoopClosure,  // revisit of matched_location; M_t discarded
  kBadImage,     // too few PIRFs even at w = 2: new place, nothing stored
};

enum class Reason : std::uint8_t {
  kAccepted,         // loop closure accepted (decision kLoopClosure)
  kNotEnoughPirfs,   // bad image (includes the first frame)
  kNoCandidates,     // no location older than the exclusion window yet
  kVirtualWon,       // M_0 scored at least as high as every location
  kBelowTau1,        // best step-1 score (or match count) below tau1
  kRejectedByTau2,   // beta_j - T <= tau2
  kFeatureError,     // the feature step failed (message in the Status)
  kRejectedByGeometry,  // steps 1-4 accepted, but no location of the
                        // neighbourhood passed geometric verification
};
inline constexpr int kReasonCount = 8;

enum class StoreOutcome : std::uint8_t {
  kAdded,       // M_t became a new location
  kDiscarded,   // loop closure: M_t discarded (thesis 4.3.2.4)
  kNotStored,   // bad image: no model
  kStoreFull,   // rejected but the location or PIRF store is full
  kMerged,      // loop closure with model_update: new PIRFs of M_t merged
};

const char* DecisionName(Decision d);
const char* ReasonName(Reason r);
const char* StoreOutcomeName(StoreOutcome s);

// Milliseconds per stage of the pipeline (0 where a stage did not run).
struct StageTimes {
  double decode_ms = 0;      // frame source (filled by the caller/port)
  double features_ms = 0;    // SIFT detect + describe
  double sequential_ms = 0;  // I_t vs I_{t-1}
  double pirf_ms = 0;        // chains, adaptive window, averaging
  double step1_ms = 0;       // M_t vs every model and M_0
  double steps24_ms = 0;     // neighbours, normalisation, decision, map
                             // update (geometry excluded)
  double geometry_ms = 0;    // geometric verification of the candidates
  double total() const {
    return decode_ms + features_ms + sequential_ms + pirf_ms + step1_ms +
           steps24_ms + geometry_ms;
  }
};

struct FrameResult {
  int frame = -1;
  Decision decision = Decision::kBadImage;
  Reason reason = Reason::kNotEnoughPirfs;
  StoreOutcome store = StoreOutcome::kNotStored;

  int matched_location = -1;  // accepted loop closure (after re-localisation
                              // and, with geom_verify, verification)
  int matched_frame = -1;     // the frame that created matched_location
  // The location that would be reported if the closure were accepted: the
  // re-localised j' (eq. 4.8-4.9), or the neighbour of j' that geometry
  // verified best when verification ran. Equals matched_location on
  // accepted frames, so a sweep over `score` scores the decision's frame.
  int candidate_location = -1;
  int candidate_frame = -1;
  bool has_score = false;     // steps 2-3 ran
  // What a precision-recall sweep thresholds: with geom_verify, the
  // weakest margin of candidate_location's acceptance test (PIRF fits:
  // geom_inliers / geom_min_inliers, geom_share / geom_min_share; keypoint
  // fits: geom_inliers / geom_keypoint_min_inliers, geom_coverage /
  // geom_keypoint_min_coverage; both: ln geom_max_zoom / |ln geom_zoom|,
  // geom_max_shift / geom_shift), on the track at least its track margin
  // (accepted iff >= 1; frames that reached verification, `verified`);
  // without, beta_j - T of step 3.
  double score = 0.0;
  // Whether `score` alone decides this frame, so a threshold sweep over it
  // is the decision's own curve: past step 1 (M_0, tau1) without geometry,
  // past steps 1-4 (verified) with it.
  bool in_sweep = false;
  double tau2_margin = 0.0;   // beta_j - T of step 3 (eq. 4.5-4.6)
  // What steps 1-4 decided: kAccepted, or the test that rejected the frame
  // (kNoCandidates, kVirtualWon, kBelowTau1, kRejectedByTau2). `reason` is
  // the frame's final word: it differs where geometry had the last one
  // (kRejectedByGeometry after kAccepted here, or kAccepted after a
  // rejection here: a continuation of the track verified on its own,
  // Config::geom_track_verify).
  Reason steps_reason = Reason::kNotEnoughPirfs;
  // Geometric verification (geom_verify; zeros when it did not run).
  bool verified = false;      // verification ran: steps 1-4 accepted, or
                              // the frame is on the track (geom_track_verify)
  int geom_locations = 0;     // locations verified (j' and its neighbours; a
                              // thin frame's raw query adds its own)
  int geom_correspondences = 0;  // of candidate_location
  int geom_inliers = 0;          // of candidate_location's model
  double geom_share = 0.0;       // geom_inliers / PIRFs of M_t (keypoint fits:
                                 // / the smaller of the two keypoint sets)
  double geom_zoom = 0.0;        // LoopDetector::InlierZoom of the best fit (0: too few)
  double geom_zoom_spread = 0.0;  // its 10-90 % range of ln distance ratios (0: too few)
  double geom_shift = 0.0;  // LoopDetector::InlierShift / view width (0: unknown)
  double geom_coverage = 0.0;  // LoopDetector::InlierCoverage of the best fit
  // The verified location continues the previous frame's loop closure
  // (geom_track_ordinals): judged by geom_track_min_inliers as well.
  bool geom_on_track = false;
  // Accepted by the zoom bracket (Config::geom_zoom_bracket): beyond the
  // zoom limit of every location, but between two successive views.
  bool geom_zoom_bracket = false;
  // The fit was made on keypoint matches with candidate_location's
  // verification set (geom_keypoints), not on step 1's PIRF matches.
  bool geom_keypoints = false;
  GeometryModel geom_model = GeometryModel::kNone;
  // The verified model of candidate_location (F or H, row-major; zeros
  // when none): it maps the query frame to geom_model_frame in input
  // pixels: x_stored^T F x_query = 0, or x_stored ~ H x_query.
  double geom_matrix[9] = {};
  // The frame whose keypoints the model was fitted to: the location's
  // source frame, or the bad image before it when its second view fitted
  // better (map/verification_sets.h, "Two views"); -1 when none.
  int geom_model_frame = -1;
  GeometryReason geom_reason = GeometryReason::kTooFewCorrespondences;
  // A frame queried with its raw keypoints: a bad image
  // (Config::bad_image_query), decision kLoopClosure if verified, else
  // kBadImage; or a thin frame its PIRFs did not close
  // (Config::thin_query_pirfs), kLoopClosure if verified, else what its
  // PIRFs decided. Either way the reason the raw query stopped at is in
  // raw_query_reason when it did not close.
  bool raw_query = false;
  Reason raw_query_reason = Reason::kNotEnoughPirfs;
  double best_step1_score = 0.0;     // max_i s_i over candidate locations
  double virtual_step1_score = 0.0;  // s_0
  int best_step1_matches = 0;        // matched PIRFs of that best location

  int n_keypoints = 0;
  int n_sequential_matches = 0;
  int n_pirf = 0;
  int window = 0;
  int n_candidates = 0;   // locations searched in step 1
  int n_locations = 0;    // map size after this frame
  std::uint32_t n_stored_pirfs = 0;
  // Long-term operation (map/forgetting.h): what this frame's forgetting
  // event removed to make room, and PIRFs merged by model_update. Location
  // indices above (candidate_location, matched_location) refer to the map
  // as step 1 saw it, before this frame's forgetting.
  int forgotten_locations = 0;
  std::uint32_t removed_pirfs = 0;
  int merged_pirfs = 0;
  // Keypoints kept in the new location's verification set (store kAdded
  // with geom_keypoints; both views; 0 otherwise).
  int set_keypoints = 0;
  // A bad image's keypoints held for the next location's second view
  // (geom_bad_image_views; 0 otherwise).
  int held_keypoints = 0;
  StageTimes time;
};

}  // namespace pirfnav
