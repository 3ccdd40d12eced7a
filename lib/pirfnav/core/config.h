// Every parameter of PIRF-Nav in one struct, with the thesis's defaults.
//
// The fields are declared once, in PIRFNAV_CONFIG_FIELDS, and that single
// list generates the struct, validation, the `--name value` parser, the CLI
// help and the parameter table (docs/parameters.md), so a new parameter cannot be half-wired.
//
// X(type, name, default, min, max, stage, help)
//   type is int, double or bool; min/max bound the value (inclusive).
#pragma once

#include <cstddef>
#include <cstdio>

#include "pirfnav/core/status.h"

namespace pirfnav {

// Hard caps named by the design: the core is sized for them.
inline constexpr int kMaxPirfsPerImageCap = 150;   // thesis 4.3.2.3
inline constexpr int kVirtualCapacityCap = 3000;   // thesis 4.3.2.1
// Verification sets (geom_keypoints) and the query keypoints matched
// against them (geom_query_keypoints): the verifier's scratch is sized for
// these caps.
inline constexpr int kMaxGeomKeypoints = 1000;

#define PIRFNAV_CONFIG_FIELDS(X)                                                \
  /* ---- features (SIFT, OpenCV) ---- */                                       \
  X(int, max_keypoints, 2000, 16, 20000, "features",                            \
    "SIFT keypoints kept per frame, strongest first (capacity of the window)")  \
  X(double, sift_contrast_threshold, 0.01, 0.0005, 1.0, "features",             \
    "SIFT contrast threshold (OpenCV default 0.04); lower finds more features") \
  X(double, sift_edge_threshold, 10.0, 1.0, 100.0, "features",                  \
    "SIFT edge threshold (OpenCV/Lowe default 10)")                             \
  X(double, sift_sigma, 1.6, 0.5, 5.0, "features",                              \
    "SIFT base blur sigma (Lowe default 1.6)")                                  \
  X(int, sift_octave_layers, 3, 1, 8, "features",                               \
    "SIFT layers per octave (Lowe default 3)")                                  \
  X(bool, root_sift, true, 0, 1, "features",                                   \
    "RootSIFT: compare sqrt of L1-normalised SIFT (Hellinger kernel)")          \
  X(int, feature_max_width, 0, 0, 16384, "features",                           \
    "wider frames are area-resized to this width before SIFT (0 = never)")     \
  X(int, geom_feature_max_width, 320, 0, 16384, "features",                    \
    "verification keypoints come from a SIFT of their own on the frame area-resized to this width when it is wider after feature_max_width (0 = the PIRFs' own keypoints)") \
  /* ---- sequential matching and PIRF extraction (thesis 4.2) ---- */         \
  X(double, theta, 0.7, 0.01, 1.0, "pirf",                                      \
    "angle ratio test acos(d.d1)/acos(d.d2) < theta for sequential matching")   \
  X(int, window_initial, 3, 2, 32, "pirf",                                      \
    "initial sliding window w (frames a PIRF must be tracked through)")         \
  X(int, window_max, 5, 2, 32, "pirf",                                          \
    "largest window w_max; the ring buffer holds this many frames")             \
  X(bool, window_persist, false, 0, 1, "pirf",                                  \
    "start each frame at the previous frame's window instead of window_initial")\
  X(bool, skip_featureless_frames, true, 0, 1, "pirf",                          \
    "a frame with < n_pirf_min keypoints is bad and does not cut the chains")   \
  X(int, n_pirf_min, 10, 1, 150, "pirf",                                        \
    "n_pirf_min: fewer PIRFs at w=2 make a bad image (the window shrinks below n_pirf_shrink)") \
  X(int, n_pirf_max, 100, 1, 1000, "pirf",                                      \
    "n_pirf_max: more PIRFs grow the window (up to window_max)")                \
  X(int, n_pirf_shrink, 26, 0, 1000, "pirf",                                    \
    "fewer PIRFs than this shrink the window (clamped to [n_pirf_min, n_pirf_max]; n_pirf_min = the thesis)") \
  X(int, max_pirfs_per_image, 150, 1, kMaxPirfsPerImageCap, "pirf",             \
    "hard cap on PIRFs per image; the most stable chains are kept")             \
  /* ---- map and virtual location M_0 (thesis 4.3.2.1) ---- */               \
  X(int, max_locations, 4000, 1, 1000000, "map",                                \
    "capacity of the location store")                                           \
  X(int, max_stored_pirfs, 120000, 1, 50000000, "map",                          \
    "capacity of the PIRF store (all locations' models together)")              \
  X(int, virtual_capacity, 3000, 5, kVirtualCapacityCap, "map",                 \
    "PIRFs in the virtual location M_0")                                        \
  X(int, virtual_samples_per_model, 5, 1, 150, "map",                           \
    "PIRFs sampled into M_0 from each new location")                            \
  X(double, virtual_sample_fraction, 0.1, 0.0, 1.0, "map",                      \
    "cap samples per model at this fraction of its PIRFs, at least 1 (0 = off)")\
  X(int, virtual_rebuild_period, 300, 0, 1000000, "map",                        \
    "rebuild M_0 from all locations every this many input frames (0 = never)") \
  X(int, seed, 1, 0, 2147483647, "map",                                         \
    "seed of the PRNG that samples M_0 (runs are reproducible)")                \
  X(bool, virtual_skip_recent, true, 0, 1, "map",                               \
    "ignore M_0 samples from locations inside the exclusion window")            \
  /* ---- long-term operation (thesis 3.3.4, 4.3.2.4; pirfnav/map/forgetting.h) */ \
  X(int, forget_policy, 3, 0, 3, "forget",                                      \
    "full store: 0 none (frame not stored), 1 drop least useful PIRFs (each place keeps 1), 2 forget least useful places, 3 PIRFs down to n_pirf_min a place, then places") \
  X(double, forget_fraction, 0.05, 0.0001, 0.5, "forget",                       \
    "share of the store's capacity freed per forgetting event (amortises the in-place compaction)") \
  X(int, forget_hit_frames, 1000, 0, 100000000, "forget",                       \
    "frames of extra life per loop closure to a location: it is forgotten by last_seen + hits x this") \
  X(bool, model_update, false, 0, 1, "forget",                                  \
    "on loop closure merge M_t's PIRFs that match nothing in the matched location into it (4.3.2.4)") \
  /* ---- loop-closure decision (thesis 4.3.2.1-4.3.2.4) ---- */              \
  X(double, match_theta, 0.5, 0.01, 1.0, "decision",                            \
    "angle ratio test theta for step 1 (PIRF of M_t vs model M_i)")             \
  X(double, lone_second_angle_deg, 90.0, 1.0, 180.0, "decision",                \
    "angle used as 'second nearest' for a model with a single PIRF")            \
  X(double, tau1, 3.0, 0.0, 1e6, "decision",                                    \
    "step 1: best score (or match count) must reach tau1")                      \
  X(bool, tau1_on_matches, true, 0, 1, "decision",                             \
    "apply tau1 to the best model's matched-PIRF count instead of its score")   \
  X(int, omega, 3, 0, 100, "decision",                                          \
    "step 2: neighbours on each side summed into beta (eq. 4.4)")               \
  X(double, gaussian_sigma, 2.0, 0.1, 100.0, "decision",                        \
    "step 2: sigma of the Gaussian p_T over the index distance i-k")                             \
  X(bool, gaussian_normalised, false, 0, 1, "decision",                         \
    "normalise p_T to sum 1 (false: peak 1, the scale tau2=3.1 assumes)")       \
  X(int, l_n, 7, 1, 1000, "decision",                                           \
    "step 3: neighbours each side of argmax beta for mean and deviation")       \
  X(double, tau2, 3.1, -1e6, 1e6, "decision",                                   \
    "step 4: accept the loop closure when beta_j - T > tau2")                   \
  X(int, exclusion_window, 10, 0, 1000000, "decision",                          \
    "E: locations created within the last E frames are not candidates")        \
  X(double, relocalise_pad, 1.0, -1e6, 1e6, "decision",                         \
    "value of C_k outside the map in re-localisation (eq. 4.8); 1 = neutral")   \
  /* ---- geometric verification (lib/pirfnav/geometry; not in the thesis) */ \
  X(bool, geom_verify, true, 0, 1, "geometry",                                  \
    "accept a loop closure only when F or H by RANSAC explains its PIRF matches") \
  X(int, geom_min_inliers, 13, 5, 150, "geometry",                              \
    "inliers the verified model needs for a loop closure")                      \
  X(double, geom_min_share, 0.11, 0.0, 1.0, "geometry",                        \
    "inliers / PIRFs of M_t: the share of the view one motion must explain")   \
  X(double, geom_max_error_px, 2.0, 0.1, 100.0, "geometry",                    \
    "inlier threshold in input pixels (Sampson distance for F, transfer for H)") \
  X(int, geom_max_iterations, 1000, 1, 100000, "geometry",                      \
    "RANSAC samples per model at most (adaptive stop below this)")              \
  X(double, geom_confidence, 0.999, 0.5, 0.999999, "geometry",                  \
    "RANSAC adaptive stop: probability of one all-inlier sample")              \
  X(double, geom_homography_ratio, 0.8, 0.0, 1.0, "geometry",                   \
    "report H when its inliers reach this fraction of F's (F degenerate)")     \
  X(int, geom_neighbours, 3, 0, 100, "geometry",                                \
    "locations each side of the re-localised match also verified; best agrees") \
  X(double, geom_max_zoom, 1.25, 0.0, 10.0, "geometry",                           \
    "reject a closure whose inliers see the scene scaled by more than this (or less than 1/this); <= 1 = off") \
  X(double, geom_max_shift, 0.35, 0.0, 1.0, "geometry",                       \
    "reject a closure whose inliers moved by more than this fraction of the view's width (median); 0 = off") \
  X(int, geom_top_matches, 3, 0, 16, "geometry",                               \
    "also verify this many locations with the most step-1 matches elsewhere in the map") \
  X(int, geom_track_ordinals, 2, 0, 100, "geometry",                          \
    "track: after a loop closure, a location at most this many creation ordinals on needs only geom_track_min_inliers; 0 = off") \
  X(int, geom_track_min_inliers, 6, 4, 150, "geometry",                        \
    "inliers a closure on the track needs (no share required; the zoom and shift limits stay)") \
  X(int, geom_keypoints, 150, 0, kMaxGeomKeypoints, "geometry",              \
    "keypoints of a location's frame kept to verify it (the strongest); 0 = verify PIRF matches only") \
  X(int, geom_keypoint_store, 150000, 0, 50000000, "geometry",                \
    "capacity of the verification sets of all locations together, in keypoints (132 B each)") \
  X(int, geom_query_keypoints, 500, 1, kMaxGeomKeypoints, "geometry",         \
    "a query frame's strongest keypoints matched against a location's verification set") \
  X(double, geom_keypoint_ratio, 0.8, 0.1, 1.0, "geometry",                   \
    "keypoint matching: nearest distance < this x second nearest (Lowe's ratio), and mutual") \
  X(int, geom_keypoint_min_inliers, 20, 5, kMaxGeomKeypoints, "geometry",     \
    "inliers a fit on keypoint matches needs (above the chance maximum)")     \
  X(double, geom_keypoint_min_coverage, 0.30, 0.0, 1.0, "geometry",           \
    "keypoint fits, full test: share of the view's textured grid cells holding an inlier (0 = off)") \
  X(int, geom_keypoint_track_min_inliers, 16, 4, kMaxGeomKeypoints, "geometry", \
    "inliers a keypoint fit on the track needs (no share; the zoom and shift limits stay)") \
  X(double, geom_keypoint_track_max_zoom, 1.15, 0.0, 10.0, "geometry",       \
    "keypoint fits on the track: the zoom limit of their (lower) inlier bar; <= 1 = geom_max_zoom") \
  X(double, geom_track_max_stay, 4.0, 0.0, 100.0, "geometry",                   \
    "the track stops vouching for its furthest location (and closes no frame steps 1-4 reject) once it has not moved on for this many times the frames the earlier pass spent there; 0 = no limit") \
  X(bool, geom_track_verify, true, 0, 1, "geometry",                          \
    "on the track, its locations are verified whatever steps 1-4 said (tau1, tau2, M_0 only rank them): a continuation may close on geometry alone") \
  X(bool, bad_image_query, true, 0, 1, "geometry",                             \
    "query a bad image with its raw keypoints; report it if geometry verifies (never stored)") \
  X(int, thin_query_pirfs, 26, 0, 150, "geometry",                            \
    "a frame with fewer PIRFs than this that its PIRFs do not close is queried with its raw keypoints too, as a bad image (bad_image_query); 0 = off") \
  X(bool, geom_zoom_bracket, true, 0, 1, "geometry",                          \
    "beyond the zoom limit, accept a query two successive views of the earlier pass (frames at most 2 apart) bracket: the one before seen larger, the next smaller; both pass every other test") \
  X(bool, geom_bad_image_views, true, 0, 1, "geometry",                       \
    "a bad image's keypoints become a second view of the location the next frame makes (fitted on their own)") \
  /* ---- step 1 at scale (lib/pirfnav/index) ---- */                          \
  X(bool, compact_store, false, 0, 1, "search",                                 \
    "store PIRFs (map and M_0) as uint8 = 512 v and search with int kernels")  \
  X(bool, pirf_index, false, 0, 1, "search",                                    \
    "step 1 via the PIRF tree index, exact ratio test in the locations it finds (implies compact_store)") \
  X(int, index_probes, 12, 1, 128, "search",                                    \
    "index: leaves scanned per PIRF of M_t")                                    \
  X(int, index_beam, 8, 1, 32, "search",                                        \
    "index: tree nodes kept per level per PIRF of M_t")                         \
  X(int, index_hits, 16, 1, 64, "search",                                       \
    "index: nearest stored PIRFs kept per PIRF of M_t; their locations are tested") \
  X(double, index_match_angle_deg, 27.0, 1.0, 90.0, "search",                   \
    "index: a stored PIRF farther than this from a PIRF of M_t is not a hit")  \
  X(bool, compact_sequential, false, 0, 1, "search",                            \
    "sequential matching on uint8 descriptors with the int kernels (as compact_store)") \
  /* ---- place recognition with PIRF dictionaries (thesis ch. 3) ---- */     \
  X(int, place_max_places, 256, 1, 65535, "places",                             \
    "ch3: capacity of place dictionaries (trained + created in robot mode)")   \
  X(int, place_max_pirfs_per_place, 20000, 1, 10000000, "places",              \
    "ch3: capacity of one place's dictionary (all its sub-places)")            \
  X(int, place_max_stored_pirfs, 100000, 1, 50000000, "places",                 \
    "ch3: capacity of the PIRF store of all dictionaries together")            \
  X(int, place_max_step_images, 64, 2, 100000, "places",                        \
    "ch3: capacity of one robot-mode step (images decided together)")          \
  X(int, place_window, 3, 2, 32, "places",                                      \
    "ch3: images per sub-place W (Fig. 3.3's w = 3 matching vectors is W = 4)") \
  X(double, place_theta, 0.6, 0.01, 1.0, "places",                              \
    "ch3: angle ratio test for sequential matching inside a place (3.3.1)")    \
  X(double, place_tau, 0.6, 0.0, 2.0, "places",                                 \
    "ch3 eq. 3.3 tau: the ratio (rules 1, 2) or distance (rule 0) a vote must pass") \
  X(int, place_vote_rule, 2, 0, 2, "places",                                    \
    "ch3 vote: 0 |z-psi|<tau; 1 ratio test in each dictionary; 2 ratio test over all") \
  X(bool, place_confidence_share, false, 0, 1, "places",                        \
    "ch3 eq. 3.4: S_win / sum of all S (false: / sum of the others, as printed)") \
  X(double, place_r_theta, 0.6, -1e6, 1e6, "places",                            \
    "ch3 eq. 3.7: a step is recognised when its reliability r* > theta")       \
  X(double, place_omega1, 0.6, 0.0, 1e6, "places",                              \
    "ch3 eq. 3.7: weight of the step's vote count for p*")                     \
  X(double, place_omega2, 0.4, 0.0, 1e6, "places",                              \
    "ch3 eq. 3.7: weight of the step's summed confidence for p*")              \
  X(bool, place_online_scoring, false, 0, 1, "places",                          \
    "ch3 3.3.4.1 online: a recognised step scores the PIRFs that voted in it") \
  X(double, place_reduction_rate, 0.0, 0.0, 1.0, "places",                      \
    "ch3 R: fraction of lowest-scored PIRFs dropped when the store is full (online; 0 = fail)") \
  X(bool, place_reduce_per_place, false, 0, 1, "places",                        \
    "ch3: reduction drops R of each dictionary instead of R of all PIRFs")

struct Config {
#define PIRFNAV_DECLARE_FIELD(type, name, def, lo, hi, stage, help) \
  type name = def;
  PIRFNAV_CONFIG_FIELDS(PIRFNAV_DECLARE_FIELD)
#undef PIRFNAV_DECLARE_FIELD
};

// Whether locations keep verification sets and verified locations are
// fitted on keypoint matches (geometry/keypoint_matcher.h): geometric
// verification on, with a set size and a pool to keep them in.
inline bool UsesVerificationSets(const Config& c) {
  return c.geom_verify && c.geom_keypoints > 0 && c.geom_keypoint_store > 0;
}

// Range of every field, then the relations between fields. The message
// names the field: "config.window_max = 1 is out of range [2, 32]".
Status Validate(const Config& config);

// Sets one field from text ("0.5", "true", "12"). NotFound for an unknown
// name, InvalidArgument for text that does not parse as the field's type.
// The range is checked by Validate, so values can be set in any order.
Status SetField(Config* config, const char* name, const char* value);

// Reads "name = value" lines ('#' comments, blank lines allowed).
Status LoadConfigFile(Config* config, const char* path);

// Named starting points for a config; --PARAM and --config files refine them.
//   "thesis"   : the defaults above (accuracy on recorded frames).
//   "realtime" : a 640x480 camera at 30 fps on one core: SIFT on frames
//                area-resized to at most 320 wide (half size at 640x480;
//                OpenCV's SIFT doubles its input first, so this costs what
//                SIFT at native size would; smaller frames are left alone),
//                step 1 through the PIRF index over compact descriptors,
//                compact sequential matching. Accuracy cost: pirfnav-bench
//                table (f) and docs/parameters.md.
// Replaces *config with the profile (apps read --profile first, then
// --config, then --PARAM). InvalidArgument naming the profile and listing
// the known ones for any other name; *config is then unchanged.
Status ApplyProfile(Config* config, const char* name);
inline constexpr const char* kProfileNames = "thesis, realtime";

// The part of a command line that sets the starting config, shared by the
// apps so that precedence is the same everywhere: the last `--profile NAME`
// (else default_profile), then every `--config FILE` in order; `--NAME
// VALUE` parameters, read afterwards by the app, override both. NotFound
// for an unreadable config file, InvalidArgument for the rest.
Status ReadConfigArgs(Config* config, int argc, char** argv,
                      const char* default_profile);

// One line per field: name, type, default, range, help (for --help), and a
// Markdown table (for docs/parameters.md) when markdown is true.
void PrintConfigFields(std::FILE* out, bool markdown);
// "name=value" for every field, one per line (echoes the run's config).
void PrintConfig(std::FILE* out, const Config& config);

}  // namespace pirfnav
