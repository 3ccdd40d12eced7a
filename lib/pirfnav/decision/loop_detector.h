// Loop-closure detection against the map: steps 1-4 of thesis 4.3.2.
//
// Decisions taken where the thesis is open (all configurable, see Config):
//  - Step 1, n_wk: the number of searched models, M_0 and M_i themselves
//    included, in which PIRF k found a match; N = searched locations + 1
//    (M_0). So s_i = sum log(N / n_wk) is never negative and a PIRF matched
//    only in M_i scores log N (eq. 4.3's "j != i" read literally gives
//    log(n/0)). Locations inside the exclusion window are not searched and
//    do not count.
//  - Step 1, ties: M_0 wins ties with the best location (no evidence of a
//    loop is not a loop).
//  - tau1: compared with the best location's matched-PIRF count (default,
//    tau1_on_matches), the purpose the thesis gives it (4.4.3: "filter out
//    images with very few matched PIRFs"); or with its score, as 4.3.2
//    words it. The score grows with log N, so once the map holds ~20
//    locations a single matched PIRF would clear tau1 = 3 as a score.
//  - Step 2, p_T(i,k) = exp(-(i-k)^2 / 2 sigma^2), peak 1 (tau2 = 3.1 only
//    makes sense at that scale); normalised to sum 1 when
//    gaussian_normalised. Scores outside the candidate range count as 0.
//  - Step 3, the l_n window is clipped to the candidates; sigma is the
//    population deviation. If no beta_i reaches T (a broad plateau), eq. 4.7
//    would pick location 0 (every C_i = 1); we keep j = argmax beta.
//  - Step 4, re-localisation (eq. 4.8) pads C beyond the map with
//    relocalise_pad (1, the value eq. 4.5 gives a non-peak), so the first
//    and last omega locations stay reachable.
//  - Steps 2-4 measure the distance between locations i and k in creation
//    ordinals (LocationMap::ordinals()), which equal indices until a
//    location is forgotten. A forgotten location's ordinal is a hole: its
//    score counts as 0 in step 2 (like a place outside the candidates), the
//    l_n window of step 3 spans ordinals, and its C is relocalise_pad in
//    step 4 (like a place beyond the map). So forgetting in the middle of
//    the map never makes two places time neighbours that were not.
//  - Step 1 remembers which stored PIRF each match hit (the nearest in
//    M_i), up to kMaxMatchIds per frame, for the usefulness scores of
//    thesis 3.3.4.1 (see UpdatePirfScores in map/forgetting.h).
//  - Steps 2-4 run even when step 1 already rejected, so that every frame
//    with candidates reports the location it would report (the re-localised
//    j') and beta_j - T; only the decision uses the rejection.
//
// Geometric verification (Config::geom_verify; the thesis's future work):
// once steps 1-4 accept, the re-localised j' and the locations within
// geom_neighbours creation ordinals of it are verified (pirfnav/geometry).
// A location with a verification set (map/verification_sets.h,
// geom_keypoints) is fitted on the query frame's keypoints (its own, or
// those detected apart for verification: PirfNav's KeypointView) matched
// against its set (KeypointMatcher); one without is fitted on step 1's own
// matches (PIRF q of M_t -> the nearest stored PIRF of that location, with
// both keypoint positions). A neighbour is only tried when step 1 matched
// it at least geom_min_inliers times (PIRF fits: fewer cannot pass a new
// closure's bar; the track's lower bar does not lower this gate) or tau1
// times (with sets: the cost bound); j' always is. So
// are the geom_top_matches locations with the most step-1 matches elsewhere
// in the map (an earlier pass of the same place may agree better). Each
// is judged by the acceptance test below and the one that passes it best
// is the reported one (ties: more inliers, then the first tried: j', its
// neighbours outwards, the top matches). A PIRF fit is accepted when its
// model has at least geom_min_inliers inliers and they are at least
// geom_min_share of M_t's PIRFs; a keypoint fit when it has at least
// geom_keypoint_min_inliers inliers (above the chance maximum) covering at
// least geom_keypoint_min_coverage of the view (InlierCoverage). On the
// track (after a verified closure, a location at most geom_track_ordinals
// creation ordinals on from it) a count of geom_track_min_inliers (PIRF
// fits) or of geom_keypoint_track_min_inliers within a zoom of
// geom_keypoint_track_max_zoom (keypoint fits) is enough, without share or
// coverage. On the track its locations are verified whatever step 1's
// matches (no gate), and even when steps 1-4 rejected the frame (tau1,
// tau2, M_0; geom_track_verify): a continuation that passes closes the loop
// on geometry alone (`steps_reason` keeps what steps 1-4 said); a trees-lined
// revisit often shares too few PIRFs with its place for step 1's tests while
// the frame's own keypoints verify it. A track still starts only at a
// closure that steps 1-4 and the full test accepted.
// Otherwise the frame is rejected_by_geometry. The count says
// the fit is more than chance (F fits any 8 pairs, H any 4); the share
// says the motion explains the view, not one object in it: a door or
// shopfront repeated in another street gives a consistent but small set
// (measured on the synthetic cities: wrong closures explain <= 0.21 of
// M_t, right ones 0.26 median).
// Steps 1-4 keep their role: they choose where to look; geometry only
// vetoes. A third test, the zoom (InlierZoom), turns away views from
// further along the line of sight; a fourth, the shift (InlierShift, a
// fraction of the image width), views turned away or moved along a facade,
// whose shared part has moved across the frame. A frame's `score` is then
// the weakest margin: min(inliers / geom_min_inliers, share /
// geom_min_share, ln geom_max_zoom / |ln zoom|, geom_max_shift / shift) for
// a PIRF fit, with inliers / geom_keypoint_min_inliers and coverage /
// geom_keypoint_min_coverage in place of the first two for a keypoint fit;
// on the track at least min(inliers / the track's bar, the zoom and shift
// margins) (JudgeFit): accepted exactly when score >= 1, and a sweep
// over it ranks right closures above wrong ones where beta_j - T cannot.
#pragma once

#include <cstdint>

#include "pirfnav/core/config.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/decision/frame_result.h"
#include "pirfnav/geometry/keypoint_matcher.h"
#include "pirfnav/geometry/two_view.h"
#include "pirfnav/index/compact_search.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"
#include "pirfnav/pirf/sequential_matcher.h"

namespace pirfnav {

// What the index path of the last Step1() did (zeros for the exact paths).
struct Step1IndexStats {
  int hits = 0;             // index hits over all PIRFs of M_t
  int pairs = 0;            // (location, PIRF) pairs tested exactly
  int locations = 0;        // distinct locations read for them
  int virtual_queries = 0;  // PIRFs of M_t searched against M_0
};

struct Step1Result {
  int n_candidates = 0;
  int best = -1;            // argmax s_i over candidates (-1: none)
  double best_score = 0.0;
  int best_matches = 0;
  double virtual_score = 0.0;
  int virtual_matches = 0;
};

// Steps 3's normalisation of eq. 4.5-4.7.
struct Normalisation {
  int j = -1;         // argmax C (argmax beta on a plateau)
  double mean = 0.0;  // mu over beta_{j0-l_n .. j0+l_n}
  double deviation = 0.0;
  double T = 0.0;     // mu + sigma (eq. 4.6)
};

// Step 1 searches the map's store as it is kept: floats with the Eigen
// blocks of descriptor_search.h, or a compact (uint8) store with the integer
// kernels of index/compact_search.h (Config::compact_store). For the latter
// the detector keeps M_0 quantised too: a copy of VirtualLocation's samples,
// refreshed slot by slot when a slot's source frame changes, whole after a
// rebuild or a reset.
//
// With the map's PirfIndex (Config::pirf_index), step 1 is:
//  1. the index gives each PIRF k of M_t its index_hits nearest stored PIRFs
//     within index_match_angle_deg (candidate locations only);
//  2. each location holding a hit is tested for k exactly as the exact
//     search tests it: nearest and second nearest over all of M_i's PIRFs,
//     angle ratio test; a location without a hit counts as no match;
//  3. M_0 is searched exactly (all its samples) for the PIRFs k that have a
//     hit on a stored PIRF that is also an M_0 sample (M_0 samples are
//     copies of stored PIRFs; the detector maps each slot to its store id),
//     and counts as no match for the others.
// So the result differs from the exact search only where the index misses
// a near neighbour or a match lies beyond the hit angle (see the bench).
class LoopDetector {
 public:
  bool Init(Arena* arena, const Config& config);
  // Forgets the quantised copy of M_0 (call when M_0 is reset).
  void InvalidateVirtualCache();

  Step1Result Step1(int frame, const Descriptor* m_t, int n_pirf,
                    const LocationMap& map, VirtualLocation* virtual_location);
  // Steps 2-4 on the scores of the last Step1(), then geometric
  // verification of the accepted neighbourhood; fills the decision fields
  // of `result` (not the store outcome). query_points: the keypoint
  // position of each PIRF of M_t in the query frame (nullptr: unknown, so
  // nothing can be verified). `frame` seeds the verifier's PRNG.
  void Steps24(const Step1Result& step1, const LocationMap& map,
               const ImagePoint* query_points, int frame, FrameResult* result);
  // Without positions (tests of steps 2-4 with geom_verify off).
  void Steps24(const Step1Result& step1, const LocationMap& map,
               FrameResult* result) {
    Steps24(step1, map, nullptr, 0, result);
  }
  // The correspondences of location g from the last step 1: PIRF q of M_t
  // (position query_points[q]) and the stored PIRF it matched (with a known
  // position). Writes at most kMaxPirfsPerImageCap pairs; returns how many.
  int Correspondences(int g, const LocationMap& map,
                      const ImagePoint* query_points, PointPair* pairs) const;
  // The query frame's keypoints for verification (strongest first; its
  // own or those detected apart; descriptors and positions stay valid
  // through every Steps24 of the frame: PirfNav clears them when the frame
  // ends): with verification sets
  // (geom_keypoints > 0) a location that has one is verified on matches of
  // these against its set instead of step 1's PIRF matches.
  void SetQueryKeypoints(const Descriptor* descriptors, const ImagePoint* points, int n) {
    keypoints_.SetQuery(descriptors, points, n);
  }
  // Width in pixels of the image the next Steps24() query comes from
  // (PirfNav sets it per frame: the caller's image width, else the span of
  // the frame's keypoints): the shift limit (geom_max_shift) is a fraction
  // of it. 0: unknown, no shift limit.
  void SetViewWidth(float width) { view_width_ = width; }

  // The track (geom_track_ordinals): after every frame, whether it closed a
  // loop and on which location; the next frame's verification reads it.
  void EndFrame(const FrameResult& result, const LocationMap& map);
  void ClearTrack() {
    track_ordinal_ = -1;
    head_ = TrackHead{};
  }
  // After loading a map whose last frame was last_frame: a loop closure
  // there marked its location seen at that frame (LocationMap::MarkSeen),
  // and only then is a location last seen after the frame it was made at.
  void RestoreTrack(const LocationMap& map, int last_frame);
  // The track's head (geom_track_max_stay), which RestoreTrack cannot find
  // again from the map: saved with it (persist, section TRCK).
  struct TrackHead {
    std::int64_t ordinal = -1;  // -1: no track
    int frame = -1;
    int span = 1;
  };
  TrackHead track_head() const { return head_; }
  // After RestoreTrack; ignored without a track.
  void RestoreTrackHead(const TrackHead& head) {
    if (track_ordinal_ < 0) return;
    head_ = head;
  }

  // Per-candidate scores of the last frame (valid up to n_candidates).
  const double* step1_scores() const { return s_; }
  // Whether PIRF q of the last M_t matched candidate g (g < n_candidates) /
  // matched in M_0: for agreement tests between search variants.
  bool matched(int g, int q) const {
    return (matched_[static_cast<std::size_t>(g) * kWords + q / 64] >> (q % 64)) & 1u;
  }
  bool virtual_matched(int q) const { return virtual_matched_[q]; }
  const Step1IndexStats& index_stats() const { return index_stats_; }
  // Bytes of Init that belong to the index path (for the memory budget).
  std::size_t index_scratch_bytes() const { return index_scratch_bytes_; }
  // M_0 slots not mapped to a stored PIRF at the last step 1 (0 normally).
  int unmapped_virtual_slots() const { return unmapped_slots_; }
  const double* beta() const { return beta_; }
  // Store ids of the PIRFs that matched in the last step 1 (the nearest in
  // M_i of each matched (i, PIRF of M_t) pair), in no particular order; and
  // the matches that did not fit in kMaxMatchIds (their ids are unknown).
  const std::uint32_t* match_ids() const { return match_ids_; }
  int n_match_ids() const { return n_match_ids_; }
  int lost_match_ids() const { return lost_match_ids_; }
  static constexpr int kMaxMatchIds = 64 * kMaxPirfsPerImageCap;
  const double* normalised() const { return c_; }

  // The pure parts, for tests and tools. `ordinal` (n increasing entries)
  // gives each location's position in time; nullptr means ordinal = index.
  // kernel[d] = p_T(i, i +- d), d = 0..omega.
  static void GaussianKernel(int omega, double sigma, bool normalised,
                             double* kernel);
  static void SmoothNeighbours(const double* s, int n, int omega,
                               const double* kernel, double* beta,
                               const std::uint32_t* ordinal = nullptr);
  static Normalisation Normalise(const double* beta, int n, int l_n,
                                 double* c,
                                 const std::uint32_t* ordinal = nullptr);
  static int Relocalise(const double* c, int n, int omega,
                        const double* kernel, double pad, double* c_prime,
                        const std::uint32_t* ordinal = nullptr);

  // Correspondences the verifier takes at most: a location's PIRF matches
  // (<= kMaxPirfsPerImageCap) or its keypoint matches (<= the smaller cap
  // of geom_keypoints and geom_query_keypoints).
  static constexpr int kMaxVerifyPairs =
      kMaxGeomKeypoints > kMaxPirfsPerImageCap ? kMaxGeomKeypoints : kMaxPirfsPerImageCap;

  // How much larger the query sees what both views share, whatever the
  // model: exp of the median log ratio of query to stored distances
  // between inliers (each paired with its next kZoomPartners inliers,
  // pairs closer than kZoomMinPx in either image left out); 0 when fewer
  // than kZoomMinPairs remain (n <= kMaxVerifyPairs). logs holds
  // n x kZoomPartners floats. *spread (when given): the 10-90 % range of those
  // log ratios, how unevenly the views are scaled across what they share
  // (a measurement, reported per frame; no decision uses it yet).
  static double InlierZoom(const PointPair* pairs, const std::uint8_t* inliers,
                           int n, float* logs, double* spread = nullptr);
  static constexpr int kZoomPartners = 8;
  static constexpr int kZoomMinPairs = 8;
  static constexpr float kZoomMinPx = 8.f;
  // How far what both views share moved between them: the median of
  // |query - stored| over the inliers, in input pixels (0 without
  // inliers). scratch holds n floats (n <= kMaxVerifyPairs).
  static double InlierShift(const PointPair* pairs, const std::uint8_t* inliers,
                            int n, float* scratch);
  // How much of the view the inliers cover: of the cells of a
  // kCoverageColumns x kCoverageRows grid over the bounding box of the
  // query's points (query[0, n_query), the keypoints or PIRFs the
  // correspondences were drawn from), the share that holds an inlier's
  // query point among those that hold any query point (0 without either).
  // One repeated object (a shopfront, a door) fills a corner of the view;
  // a revisit's inliers lie wherever the view has texture.
  static double InlierCoverage(const PointPair* pairs, const std::uint8_t* inliers, int n,
                               const ImagePoint* query, int n_query);
  static constexpr int kCoverageColumns = 8;
  static constexpr int kCoverageRows = 6;

  static constexpr int kMaxOmega = 100;  // Config range of omega
  static constexpr int kMaxTopMatches = 16;  // Config range of geom_top_matches

 private:
  static constexpr int kWords = (kMaxPirfsPerImageCap + 63) / 64;

  // Marks PIRF q of M_t as matched in candidate g / in M_0.
  void RecordMatch(int g, int q, int store_id);
  // Geometric verification of the neighbourhood of j (see the class
  // comment) and of the track's locations; j < 0: steps 1-4 rejected the
  // frame, only the track's locations are tried. Fills the geometry fields
  // and candidate of `result` when it fitted anything (j < 0 and no track
  // location among the n candidates: nothing, false). Returns whether the
  // closure is confirmed.
  bool VerifyNeighbourhood(int j, int n, const LocationMap& map,
                           const ImagePoint* query_points, int n_query,
                           int frame, FrameResult* result);
  // What a fit says about the views (the FrameResult fields of that name).
  struct Judgement {
    double zoom = 0.0, spread = 0.0, shift = 0.0, share = 0.0, coverage = 0.0;
    bool on_track = false;
    // The margin with the zoom limits left out (the zoom bracket).
    double zoomless = 0.0;
  };
  // One fit of one view of a location (its source frame's, its second
  // view's, or its PIRF matches: view_frame is the frame the model maps
  // into), as judged: the reported candidate, and the fits kept for the
  // zoom bracket.
  struct ViewFit {
    int location = -1;
    int view_frame = -1;
    bool keypoints = false;
    GeometryResult fit;
    Judgement judged;
  };
  // Fits that passed all but the zoom limit, kept for the zoom bracket:
  // two of successive views of the earlier pass, one seeing the scene
  // larger and one smaller, place the query between them.
  static constexpr int kMaxZoomedFits = 8;  // the first 8 of a frame's fits (taken at Init)
  // Among zoomed_[0, n_zoomed_): the bracket's nearer fit and its margin
  // (-1 and 0 when no two fits bracket the query).
  int FindZoomBracket(const std::uint32_t* ordinal, double* margin) const;
  ViewFit* zoomed_ = nullptr;  // kMaxZoomedFits
  int n_zoomed_ = 0;
  // What one location's fit was made from: its PIRF matches, or keypoint
  // matches with its verification set (the floors differ: a fit on a few
  // hundred keypoints reaches more inliers by chance than one on M_t).
  struct FitInput {
    int pairs = 0;
    bool keypoints = false;
    int share_base = 0;  // what `share` divides the inliers by
    const ImagePoint* query = nullptr;  // the query points drawn from (coverage)
    int n_query = 0;
  };
  // The acceptance test's margin for the fit just made on pairs_[0,
  // n_pairs) of one location (its creation ordinal: the track): the frame's
  // score were it the reported one; 0 without a model. Measures zoom and
  // shift from the verifier's inlier mask into *j.
  double JudgeFit(const GeometryResult& fit, const FitInput& input, std::int64_t ordinal,
                  Judgement* j);
  // Whether a location of this creation ordinal continues the last frame's
  // loop closure (geom_track_ordinals on from its location).
  bool OnTrack(std::int64_t ordinal) const {
    return track_ordinal_ >= 0 && config_.geom_track_ordinals > 0 && ordinal >= track_ordinal_ &&
           ordinal - track_ordinal_ <= config_.geom_track_ordinals &&
           !(ordinal <= head_.ordinal && Overstayed());
  }
  // A track whose furthest location (its head) has not moved on for longer
  // than geom_track_max_stay times the frames the earlier pass spent there
  // has stopped keeping up with that pass: the camera has gone on (down the
  // street, still seeing the place it left) or stopped. It vouches no more
  // for its head or what lies behind it, and it closes no frame that steps
  // 1-4 rejected; a location beyond the head, verified as a neighbour of a
  // frame steps 1-4 accepted, is still on it (the track has moved on).
  bool Overstayed() const {
    return config_.geom_track_max_stay > 0.0 && head_.ordinal >= 0 &&
           frame_ - head_.frame >= config_.geom_track_max_stay * head_.span;
  }
  // Steps 1-4 rejected the frame for `why`: on the track its locations are
  // still verified (geom_track_verify), and one that passes closes the loop.
  void RejectUnlessTrackVerifies(Reason why, int n, const LocationMap& map,
                                 const ImagePoint* query_points, int frame,
                                 FrameResult* result);
  // VerifyNeighbourhood, its time added to result->time.geometry_ms.
  bool VerifyTimed(int j, int n, const LocationMap& map, const ImagePoint* query_points,
                   int frame, FrameResult* result);
  // The frame closes the loop on its candidate.
  static void AcceptCandidate(FrameResult* result);
  void RecordVirtualMatch(int q);
  // Step 1's two exhaustive searches, once for both stores: the n
  // candidates (a group per location) and M_0 (one group over its samples,
  // recent ones masked). `search(in_virtual, groups, n_groups, mask, visit)`
  // runs the float or compact kernel over the store it names.
  template <typename Search>
  void MatchCandidatesAndVirtual(int frame, int n, const LocationMap& map,
                                 VirtualLocation& virtual_location,
                                 Search&& search);
  void MatchFloat(int frame, const Descriptor* m_t, int n_pirf, int n,
                  const LocationMap& map, VirtualLocation* virtual_location);
  void MatchCompact(int frame, const Descriptor* m_t, int n_pirf, int n,
                    const LocationMap& map, VirtualLocation* virtual_location);
  void MatchIndexed(int frame, const Descriptor* m_t, int n_pirf, int n,
                    const LocationMap& map, VirtualLocation* virtual_location);
  // Refreshes the quantised M_0 copy (and with the index, the slot -> store
  // id map and the membership bits).
  void SyncVirtual(const VirtualLocation& virtual_location, const LocationMap& map);
  void MapSlot(int slot, const LocationMap& map);

  Config config_;
  SearchScratch scratch_;
  // Compact path (nullptr unless compact_store).
  QueryDescriptor* queries_ = nullptr;    // M_t widened, kMaxPirfsPerImageCap
  std::int32_t* int_dots_ = nullptr;      // kCompactScratchInts
  NearestTwoInt* int_state_ = nullptr;    // kCompactMaxQueries
  CompactDescriptor* virtual_compact_ = nullptr;  // virtual_capacity
  int* virtual_frames_ = nullptr;         // source frame of each cached slot
  int virtual_cached_size_ = 0;
  std::uint64_t virtual_cached_rebuilds_ = ~std::uint64_t{0};
  // Index path (nullptr unless pirf_index).
  IndexScratch index_scratch_;
  IndexHit* hits_ = nullptr;            // kMaxPirfsPerImageCap x index_hits
  int* hit_count_ = nullptr;            // kMaxPirfsPerImageCap
  int* loc_head_ = nullptr;             // max_locations, -1 when untouched
  int* pair_next_ = nullptr;            // kMaxPirfsPerImageCap x index_hits
  int* pair_query_ = nullptr;
  int* pair_location_ = nullptr;
  std::int32_t* loc_queries_ = nullptr; // kMaxPirfsPerImageCap
  QueryDescriptor* m0_queries_ = nullptr;  // kMaxPirfsPerImageCap
  int* m0_query_index_ = nullptr;       // kMaxPirfsPerImageCap
  std::uint32_t* slot_id_ = nullptr;    // virtual_capacity, kNoId if unmapped
  std::uint64_t* m0_member_ = nullptr;  // max_stored_pirfs bits
  int unmapped_slots_ = 0;
  Step1IndexStats index_stats_;
  std::size_t index_scratch_bytes_ = 0;
  static constexpr std::uint32_t kNoId = 0xffffffffu;
  std::uint64_t* matched_ = nullptr;  // max_locations x kWords bits
  std::uint32_t* match_ids_ = nullptr;  // kMaxMatchIds
  std::uint8_t* match_query_ = nullptr;  // PIRF of M_t of each match id
  int n_query_ = 0;                      // PIRFs of M_t at the last step 1
  // Creation ordinal of the location the previous frame closed on (EndFrame,
  // RestoreTrack); -1: none.
  std::int64_t track_ordinal_ = -1;
  // The track's head: the furthest location (creation ordinal) this run of
  // closures has reached, the frame it first closed there, and how many
  // frames the earlier pass spent there (to the next location's source
  // frame; at least 1). frame_: the frame being verified.
  TrackHead head_;
  int frame_ = -1;
  float view_width_ = 0.f;  // SetViewWidth
  TwoViewVerifier verifier_;
  KeypointMatcher keypoints_;            // verification sets only
  bool use_sets_ = false;                // geom_verify with geom_keypoints > 0
  PointPair* pairs_ = nullptr;           // max_pairs_
  float* zoom_logs_ = nullptr;           // max_pairs_ x kZoomPartners
  int max_pairs_ = 0;
  int n_match_ids_ = 0;
  int lost_match_ids_ = 0;
  int* match_count_ = nullptr;        // per location
  double* s_ = nullptr;
  double* beta_ = nullptr;
  double* c_ = nullptr;
  double* c_prime_ = nullptr;
  int n_wk_[kMaxPirfsPerImageCap] = {};
  bool virtual_matched_[kMaxPirfsPerImageCap] = {};
  double kernel_[kMaxOmega + 1] = {};
  float lone_angle_ = 0.f;
};

}  // namespace pirfnav
