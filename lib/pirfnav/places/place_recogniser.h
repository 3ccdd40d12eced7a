// Place recognition with PIRF dictionaries (thesis chapter 3).
//
//   training:   BeginPlace, AddPlaceImage x n_i, EndPlace -> D^i (Algorithm 1)
//   one image:  Recognise -> argmax_i S_i with confidence (eqs. 3.3, 3.4)
//   robot mode: BeginStep, AddStepImage x n_t, EndStep -> p* or a new place
//               (eqs. 3.5-3.7)
//   reduction:  ScoreImage on kept training images, then Reduce(R) (batch),
//               or place_online_scoring + place_reduction_rate (online)
//
// Init() takes all memory from one Arena block sized from the config's
// place_* capacities; nothing after Init allocates (tests/core/test_alloc.cc).
//
// Open points of the thesis, decided here (each is a config field or named
// in the function that implements it):
//  - eq. 3.3 prints a distance threshold, min_j |z - psi_j| < tau, but its
//    tau = 0.6 is "the similarity threshold for feature matching" found
//    "earlier", i.e. 3.3.1's Lowe criterion with threshold 0.6, so tau is
//    read as that ratio. Default (place_vote_rule 2): the angle ratio test
//    acos(z.psi1) < tau * acos(z.psi2), psi1 the nearest PIRF of all and
//    psi2 the nearest PIRF of any other place (not the second nearest of
//    psi1's own place: Algorithm 1 puts a feature tracked through more than
//    W images into several sub-places, so that would be its near copy);
//    z votes for psi1's place. Rule 1 reads "each [place]
//    checks if z_k is similar to any PIRF in its dictionary" literally: the
//    ratio test against the second nearest *in D^i*, every place on its
//    own (and so meets those near copies). Rule 0 is the printed distance (unit vectors: cos > 1 - tau^2/2).
//    Rules 0 and 1 were measured too (docs/places.md): on rtabmap-samples they are
//    at chance level, a place's vote count following its dictionary's size
//    and spread more than the image, so rule 2 is the default.
//    With rules 0 and 1 places vote independently, so one descriptor can
//    vote for several places (the thesis's "parallel" voters).
//  - descriptors beyond max_keypoints are ignored (as in PirfNav).
//  - argmax ties go to the lower place id (the older place).
//  - eq. 3.4 divides by the other places' votes; when they are all zero the
//    denominator counts as one vote, so c = S_win (the formula's value had
//    one other vote been cast). An image with no vote at all has no place
//    (place -1, c = 0). place_confidence_share uses S_win / sum S instead.
//  - eq. 3.7 prints "< theta" for recognition, the text says the step is
//    recognised when r* is *greater* than theta and that new places score
//    low: recognised iff r* > place_r_theta.
//  - eq. 3.6 ties (two places with the most images) go to the larger summed
//    confidence, then the lower id. Images without a place count for none.
//  - a step's new dictionary is built from the step's own images (the
//    window starts afresh at BeginStep); a step of fewer than W images gets
//    one sub-place of all of them (see DictionaryBuilder).
//  - scoring (3.3.4.1): a PIRF that gave a vote scores +1 when its place is
//    the right one and -1 otherwise. "Right" is the true label in the batch
//    re-test (ScoreImage) and the step's recognised place p* online; a step
//    that becomes a new place scores nothing (it was not confirmed).
//  - online reduction runs when a new place does not fit the store: the
//    lowest-scored fraction place_reduction_rate is dropped, then the new
//    dictionary is added (R = 0: ResourceExhausted instead).
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/config.h"
#include "pirfnav/core/status.h"
#include "pirfnav/places/dictionary_builder.h"
#include "pirfnav/places/place_store.h"

namespace pirfnav {

struct ImageRecognition {
  int place = -1;           // argmax_i S_i; -1 when no descriptor voted
  int votes = 0;            // S_win
  int other_votes = 0;      // sum of S_j, j != win
  double confidence = 0.0;  // eq. 3.4
  int n_descriptors = 0;
};

// Eqs. 3.5-3.7 over one step's per-image results.
struct StepReliability {
  int place = -1;      // p*: the place most images were assigned to
  int images = 0;      // sum_i Delta_{i p*}
  double score = 0.0;  // r*
};
StepReliability ComputeReliability(const int* places, const double* confidences,
                                   int n, double omega1, double omega2);

// eq. 3.4 (see the decision above).
double Confidence(int votes, int other_votes, bool share);

struct StepDecision {
  int n_images = 0;
  StepReliability reliability;
  bool recognised = false;     // r* > place_r_theta: the step is p*
  int new_place = -1;          // the dictionary added when not recognised
  int new_place_pirfs = 0;
  bool no_dictionary = false;  // not recognised, but no PIRF was tracked
                               // through the step: nothing could be added
  std::uint32_t reduced = 0;   // PIRFs dropped by online reduction
};

class PlaceRecogniser {
 public:
  PlaceRecogniser() = default;
  PlaceRecogniser(const PlaceRecogniser&) = delete;
  PlaceRecogniser& operator=(const PlaceRecogniser&) = delete;

  // Bytes Init() takes for this config (validates it first).
  static Result<std::size_t> Budget(const Config& config);
  // InvalidArgument naming the field for a bad config.
  Status Init(const Config& config);
  // Forgets every place; keeps the memory.
  void Reset();

  // ---- training: one place's image sequence (3.3.1-3.3.2)
  Status BeginPlace();
  Status AddPlaceImage(const Descriptor* descriptors, int n);
  // The new place's id. InvalidArgument for an empty place (no image, one
  // image, or no PIRF tracked through a sub-place); ResourceExhausted
  // naming the capacity that is full. The place is not added on error.
  Result<int> EndPlace();

  // ---- single image (3.3.3)
  Status Recognise(const Descriptor* descriptors, int n, ImageRecognition* out);
  // S_p of the last Recognise / ScoreImage / AddStepImage.
  int votes(int place) const { return votes_[place]; }

  // ---- batch reduction (3.3.4.1): re-test a kept image of right_place,
  // scoring the PIRFs that vote; then Reduce.
  Status ScoreImage(const Descriptor* descriptors, int n, int right_place,
                    ImageRecognition* out);
  // Drops floor(rate * n) lowest-scored PIRFs (n per dictionary with
  // place_reduce_per_place, else all). Returns how many were dropped.
  Result<std::uint32_t> Reduce(double rate);

  // ---- robot mode (3.4)
  Status BeginStep();
  Status AddStepImage(const Descriptor* descriptors, int n, ImageRecognition* out);
  // InvalidArgument for a step of fewer than 2 images (the step is
  // dropped); ResourceExhausted when a new place does not fit.
  Status EndStep(StepDecision* out);

  const PlaceStore& store() const { return store_; }
  const Config& config() const { return config_; }
  std::size_t bytes() const { return bytes_; }

 private:
  enum class Mode { kIdle, kPlace, kStep };
  bool Carve(Arena* arena);
  Status Ready(Mode want, const char* call) const;
  void Vote(const Descriptor* descriptors, int n, bool record_hits,
            ImageRecognition* out);
  // Adds the builder's dictionary; online reduction first when allowed.
  Status AddDictionary(bool allow_reduction, int* id, std::uint32_t* reduced);

  Config config_;
  Arena arena_;
  PlaceStore store_;
  DictionaryBuilder builder_;
  SearchScratch search_;
  int* votes_ = nullptr;            // place_max_places
  int* step_places_ = nullptr;      // place_max_step_images
  double* step_conf_ = nullptr;     // place_max_step_images
  int step_images_ = 0;
  bool step_hits_ = false;          // pending hits recorded in this step
  NearestTwo* overall_ = nullptr;   // max_keypoints: vote rule 2
  float min_cos_ = 1.f;             // eq. 3.3 threshold as a cosine (rule 0)
  float tau_ = 0.6f;                // ratio (rules 1, 2)
  float lone_second_angle_ = 0.f;
  Mode mode_ = Mode::kIdle;
  std::size_t bytes_ = 0;
  bool initialised_ = false;
};

}  // namespace pirfnav
