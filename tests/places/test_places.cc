// Thesis chapter 3 in the core: dictionaries by Algorithm 1, voting (eq.
// 3.3), confidence (eq. 3.4), robot-mode reliability (eqs. 3.5-3.7) and new
// places, PIRF scores and reduction (3.3.4.1), and bad input. Descriptors
// are unit axes e_i (dot products 1 or 0: angles 0 or 90 degrees), so every
// expectation below is worked out by hand in its comment.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <vector>

#include "pirfnav/core/config.h"
#include "pirfnav/places/place_recogniser.h"
#include "test_util.h"

namespace pirfnav {
namespace {

using test::Axis;
using test::Raw;

std::vector<Descriptor> Image(std::initializer_list<int> axes) {
  std::vector<Descriptor> d;
  for (int a : axes) d.push_back(Axis(a));
  return d;
}

// Small capacities; W = 3 images per sub-place.
Config SmallConfig() {
  Config c;
  c.max_keypoints = 16;
  c.place_max_places = 4;
  c.place_max_pirfs_per_place = 64;
  c.place_max_stored_pirfs = 64;
  c.place_max_step_images = 8;
  c.place_window = 3;
  return c;
}

// Trains a place from images; returns its id (or fails the test).
int Train(PlaceRecogniser* r, const std::vector<std::vector<Descriptor>>& images) {
  REQUIRE(r->BeginPlace().ok());
  for (const auto& im : images) {
    REQUIRE(r->AddPlaceImage(im.data(), static_cast<int>(im.size())).ok());
  }
  Result<int> id = r->EndPlace();
  REQUIRE_MESSAGE(id.ok(), id.status().message());
  return id.value();
}

// Place 0: 3 images of e0..e3 (one sub-place: PIRFs e0, e1, e2, e3 at
// store indices 0..3). Place 1: 3 images of e10..e12 (indices 4..6).
void TrainTwo(PlaceRecogniser* r) {
  const auto a = Image({0, 1, 2, 3});
  const auto b = Image({10, 11, 12});
  CHECK(Train(r, {a, a, a}) == 0);
  CHECK(Train(r, {b, b, b}) == 1);
}

ImageRecognition Recognise(PlaceRecogniser* r, std::initializer_list<int> axes) {
  const auto im = Image(axes);
  ImageRecognition out;
  REQUIRE(r->Recognise(im.data(), static_cast<int>(im.size()), &out).ok());
  return out;
}

bool Contains(const Status& s, const char* text) {
  return std::strstr(s.message(), text) != nullptr;
}

TEST_CASE("eq. 3.4 confidence: S_win over the others' votes, floor of one vote") {
  CHECK(Confidence(6, 3, false) == doctest::Approx(2.0));
  CHECK(Confidence(6, 0, false) == doctest::Approx(6.0));  // denominator 0 -> 1
  CHECK(Confidence(0, 5, false) == 0.0);                   // no vote: no place
  CHECK(Confidence(6, 3, true) == doctest::Approx(6.0 / 9.0));  // share variant
}

TEST_CASE("eqs. 3.5-3.7 reliability: p* by image count, r* = (w1 n* + w2 sum c)/n") {
  // places 0,0,1,0,-: p* = 0 with 3 images, confidences 2 + 1 + 0.5 = 3.5;
  // r* = (0.6 * 3 + 0.4 * 3.5) / 5 = 3.2 / 5 = 0.64.
  const int places[] = {0, 0, 1, 0, -1};
  const double conf[] = {2.0, 1.0, 3.0, 0.5, 0.0};
  StepReliability r = ComputeReliability(places, conf, 5, 0.6, 0.4);
  CHECK(r.place == 0);
  CHECK(r.images == 3);
  CHECK(r.score == doctest::Approx(0.64));
  // A count tie goes to the larger summed confidence: place 1 (2.0 > 1.0);
  // r* = (0.6 * 1 + 0.4 * 2) / 2 = 0.7.
  const int tie[] = {0, 1};
  const double tie_conf[] = {1.0, 2.0};
  r = ComputeReliability(tie, tie_conf, 2, 0.6, 0.4);
  CHECK(r.place == 1);
  CHECK(r.score == doctest::Approx(0.7));
  // Equal confidence too: the lower id.
  const double same[] = {1.5, 1.5};
  CHECK(ComputeReliability(tie, same, 2, 0.6, 0.4).place == 0);
  // No image has a place: no p*, r* = 0.
  const int none[] = {-1, -1};
  r = ComputeReliability(none, same, 2, 0.6, 0.4);
  CHECK(r.place == -1);
  CHECK(r.score == 0.0);
}

TEST_CASE("Algorithm 1: sub-places of W images slid by one, PIRF = mean of the chain") {
  PlaceRecogniser r;
  REQUIRE(r.Init(SmallConfig()).ok());
  // 5 images, W = 3 -> sub-places (1-3), (2-4), (3-5). e0..e3 are in all
  // five: 4 PIRFs in each of the 3 sub-places = 12. e4 is in images 1-3
  // only: 1 PIRF (first sub-place). e5 is in images 4-5 only: none.
  const auto full = Image({0, 1, 2, 3, 4});
  const auto plain = Image({0, 1, 2, 3});
  const auto tail = Image({0, 1, 2, 3, 5});
  CHECK(Train(&r, {full, full, full, tail, tail}) == 0);
  CHECK(r.store().place_size(0) == 13);

  // The PIRF of a chain that moves is the normalised mean of its W
  // descriptors: e8 seen as (0.96 e8 + 0.28 e9), e8, (0.96 e8 + 0.28 e10).
  // Each link has cos 0.96 (16 deg) against 90 deg for any other feature,
  // so the ratio test passes; the mean is (2.92 e8 + 0.28 e9 + 0.28 e10)/3.
  std::vector<Descriptor> i1 = plain, i2 = plain, i3 = plain;
  i1.push_back(Raw({{8, 0.96f}, {9, 0.28f}}));
  i2.push_back(Axis(8));
  i3.push_back(Raw({{8, 0.96f}, {10, 0.28f}}));
  CHECK(Train(&r, {i1, i2, i3}) == 1);
  REQUIRE(r.store().place_size(1) == 5);
  const Descriptor& pirf = r.store().pirfs()[r.store().group_begin()[1] + 4];
  const float norm = std::sqrt(2.92f * 2.92f + 2 * 0.28f * 0.28f);
  CHECK(pirf.v[8] == doctest::Approx(2.92f / norm));
  CHECK(pirf.v[9] == doctest::Approx(0.28f / norm));
  CHECK(pirf.v[10] == doctest::Approx(0.28f / norm));

  // A place shorter than W (2 images) gets one sub-place of both images.
  CHECK(Train(&r, {Image({20, 21}), Image({20, 22})}) == 2);
  CHECK(r.store().place_size(2) == 1);  // only e20 is in both
}

TEST_CASE("eq. 3.3 voting (rule 2, default): nearest PIRF vs nearest of other places") {
  PlaceRecogniser r;
  REQUIRE(r.Init(SmallConfig()).ok());
  TrainTwo(&r);
  // e0, e1 -> place 0 (angle 0 < 0.6 * 90); e10 -> place 1; e20 is at 90
  // degrees from everything (90 < 54 fails): no vote. S = (2, 1).
  ImageRecognition out = Recognise(&r, {0, 1, 10, 20});
  CHECK(out.place == 0);
  CHECK(out.votes == 2);
  CHECK(out.other_votes == 1);
  CHECK(r.votes(0) == 2);
  CHECK(r.votes(1) == 1);
  CHECK(out.confidence == doctest::Approx(2.0));  // 2 / 1
  // A tie goes to the lower id: S = (1, 1), c = 1 / 1.
  out = Recognise(&r, {0, 10});
  CHECK(out.place == 0);
  CHECK(out.confidence == doctest::Approx(1.0));
  // No vote: no place.
  out = Recognise(&r, {20, 21});
  CHECK(out.place == -1);
  CHECK(out.votes == 0);
  CHECK(out.confidence == 0.0);
  // Only place 1 votes: c = 3 / max(1, 0) = 3.
  out = Recognise(&r, {10, 11, 12});
  CHECK(out.place == 1);
  CHECK(out.confidence == doctest::Approx(3.0));
}

TEST_CASE("rule 2 is not fooled by a place's own repeated PIRFs, but rule 1 is") {
  // Place 0 from 4 images of e0..e3: 2 sub-places, so every PIRF is there
  // twice. Place 1 from 3 images of e10..e12: once.
  const auto a = Image({0, 1, 2, 3});
  const auto b = Image({10, 11, 12});
  for (int rule : {1, 2}) {
    Config c = SmallConfig();
    c.place_vote_rule = rule;
    PlaceRecogniser r;
    REQUIRE(r.Init(c).ok());
    Train(&r, {a, a, a, a});
    Train(&r, {b, b, b});
    CHECK(r.store().place_size(0) == 8);
    const ImageRecognition out = Recognise(&r, {0, 1, 10});
    if (rule == 2) {
      // e0, e1: nearest e0 (0 deg) against place 1's nearest (90 deg).
      CHECK(r.votes(0) == 2);
      CHECK(out.place == 0);
    } else {
      // Rule 1: e0's second nearest in place 0 is its copy (0 deg): the
      // ratio test 0 < 0.6 * 0 fails, so place 0 gets no vote at all.
      CHECK(r.votes(0) == 0);
      CHECK(out.place == 1);
    }
    CHECK(r.votes(1) == 1);
  }
}

TEST_CASE("rule 0 (eq. 3.3 as printed): a distance, and one descriptor votes for every place within it") {
  Config c = SmallConfig();
  c.place_vote_rule = 0;
  c.place_tau = 0.8;  // |z - psi| < 0.8  <=>  cos > 1 - 0.32 = 0.68
  PlaceRecogniser r;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  // (e0 + e10)/sqrt(2): cos 0.707 to e0 and to e10, distance 0.765 < 0.8:
  // one vote for each place.
  std::vector<Descriptor> z = {Raw({{0, 0.70710678f}, {10, 0.70710678f}})};
  ImageRecognition out;
  REQUIRE(r.Recognise(z.data(), 1, &out).ok());
  CHECK(r.votes(0) == 1);
  CHECK(r.votes(1) == 1);
  // With tau = 0.6 (cos > 0.82) the same descriptor votes for neither.
  c.place_tau = 0.6;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  REQUIRE(r.Recognise(z.data(), 1, &out).ok());
  CHECK(out.votes + out.other_votes == 0);
}

TEST_CASE("place_confidence_share: c = S_win / sum of all votes") {
  Config c = SmallConfig();
  c.place_confidence_share = true;
  PlaceRecogniser r;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  CHECK(Recognise(&r, {0, 1, 10}).confidence == doctest::Approx(2.0 / 3.0));
}

Status RunStep(PlaceRecogniser* r, const std::vector<std::vector<Descriptor>>& images,
               StepDecision* d) {
  PIRFNAV_TRY(r->BeginStep());
  for (const auto& im : images) {
    ImageRecognition out;
    PIRFNAV_TRY(r->AddStepImage(im.data(), static_cast<int>(im.size()), &out));
  }
  return r->EndStep(d);
}

TEST_CASE("robot mode: a known step is recognised, an unknown one becomes a new place") {
  PlaceRecogniser r;
  REQUIRE(r.Init(SmallConfig()).ok());
  TrainTwo(&r);
  // Three images of e0..e3: each S = (4, 0), c = 4; r* = (0.6 * 3 + 0.4 *
  // 12) / 3 = 2.2 > 0.6: place 0, nothing added.
  const auto a = Image({0, 1, 2, 3});
  StepDecision d;
  REQUIRE(RunStep(&r, {a, a, a}, &d).ok());
  CHECK(d.recognised);
  CHECK(d.reliability.place == 0);
  CHECK(d.reliability.images == 3);
  CHECK(d.reliability.score == doctest::Approx(2.2));
  CHECK(d.new_place == -1);
  CHECK(r.store().places() == 2);
  // Three images of e20..e22: no vote, r* = 0: a new place (id 2) whose
  // dictionary is the step's one sub-place, e20..e22.
  const auto n = Image({20, 21, 22});
  REQUIRE(RunStep(&r, {n, n, n}, &d).ok());
  CHECK_FALSE(d.recognised);
  CHECK(d.reliability.place == -1);
  CHECK(d.new_place == 2);
  CHECK(d.new_place_pirfs == 3);
  CHECK(r.store().places() == 3);
  CHECK(Recognise(&r, {20, 21}).place == 2);
  // The same step again is now recognised as that place.
  REQUIRE(RunStep(&r, {n, n}, &d).ok());
  CHECK(d.recognised);
  CHECK(d.reliability.place == 2);
}

TEST_CASE("robot mode: r* just under theta makes a new place from a 2-image step") {
  Config c = SmallConfig();
  c.place_confidence_share = true;
  PlaceRecogniser r;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  // Image 1 (e0, e10, e11): S = (1, 2) -> place 1, c = 2/3. Image 2 (e0,
  // e1, e10): S = (2, 1) -> place 0, c = 2/3. Count and confidence tie:
  // p* = 0; r* = (0.6 * 1 + 0.4 * 2/3) / 2 = 0.4333 < 0.6 -> new place.
  // The step has 2 < W images: one sub-place of both, where e0 and e10
  // are tracked: 2 PIRFs.
  StepDecision d;
  REQUIRE(RunStep(&r, {Image({0, 10, 11}), Image({0, 1, 10})}, &d).ok());
  CHECK(d.reliability.place == 0);
  CHECK(d.reliability.images == 1);
  CHECK(d.reliability.score == doctest::Approx(0.43333));
  CHECK_FALSE(d.recognised);
  CHECK(d.new_place == 2);
  CHECK(d.new_place_pirfs == 2);
  // A step through featureless ground: not recognised, nothing tracked.
  REQUIRE(RunStep(&r, {Image({30}), Image({31})}, &d).ok());
  CHECK_FALSE(d.recognised);
  CHECK(d.no_dictionary);
  CHECK(d.new_place == -1);
  CHECK(r.store().places() == 3);
}

TEST_CASE("batch scoring: +1 for a vote for the right place, -1 for a wrong one") {
  PlaceRecogniser r;
  REQUIRE(r.Init(SmallConfig()).ok());
  TrainTwo(&r);
  // Re-test an image of place 1 that sees e0, e1 (place 0) and e10.
  const auto im = Image({0, 1, 10});
  ImageRecognition out;
  REQUIRE(r.ScoreImage(im.data(), 3, 1, &out).ok());
  CHECK(out.place == 0);  // recognised wrongly; the label decides the score
  const int expected[7] = {-1, -1, 0, 0, +1, 0, 0};  // e0 e1 e2 e3 e10 e11 e12
  for (std::uint32_t i = 0; i < 7; ++i) CHECK(r.store().score(i) == expected[i]);
  CHECK_FALSE(r.ScoreImage(im.data(), 3, 5, &out).ok());  // no place 5
}

// Online scoring through a recognised 2-image step: image (e0, e1, e10)
// and image (e0, e2): S = (2, 1) and (2, 0), both place 0, c = 2 and 2;
// r* = (0.6 * 2 + 0.4 * 4) / 2 = 1.4: place 0 confirmed. Scores: e0 +2,
// e1 +1, e2 +1, e3 0, e10 -1, e11 0, e12 0.
void ScoreOnline(PlaceRecogniser* r) {
  StepDecision d;
  REQUIRE(RunStep(r, {Image({0, 1, 10}), Image({0, 2})}, &d).ok());
  REQUIRE(d.recognised);
  REQUIRE(d.reliability.place == 0);
  CHECK(d.reliability.score == doctest::Approx(1.4));
}

TEST_CASE("online scoring and global reduction (R = 0.5)") {
  Config c = SmallConfig();
  c.place_online_scoring = true;
  PlaceRecogniser r;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  ScoreOnline(&r);
  const int expected[7] = {2, 1, 1, 0, -1, 0, 0};
  for (std::uint32_t i = 0; i < 7; ++i) CHECK(r.store().score(i) == expected[i]);
  // floor(0.5 * 7) = 3 to drop, lowest first, ties the later index first:
  // e10 (-1), e12 (0, idx 6), e11 (0, idx 5) -- but that would empty place
  // 1, so e11 stays and e3 (0, idx 3) goes. Left: e0 e1 e2 | e11.
  Result<std::uint32_t> dropped = r.Reduce(0.5);
  REQUIRE(dropped.ok());
  CHECK(dropped.value() == 3);
  CHECK(r.store().total_pirfs() == 4);
  CHECK(r.store().place_size(0) == 3);
  CHECK(r.store().place_size(1) == 1);
  CHECK(r.store().score(0) == 2);
  CHECK(r.store().score(3) == 0);
  CHECK(r.store().pirfs()[3].v[11] == 1.f);
  CHECK(Recognise(&r, {11}).place == 1);
  CHECK(Recognise(&r, {3}).place == -1);  // e3 is gone
  CHECK_FALSE(r.Reduce(1.5).ok());
}

TEST_CASE("per-place reduction drops R of each dictionary") {
  Config c = SmallConfig();
  c.place_online_scoring = true;
  c.place_reduce_per_place = true;
  PlaceRecogniser r;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  ScoreOnline(&r);
  // Place 0 (2, 1, 1, 0): floor(2) = 2 go: e3 (0), e2 (1, the later of
  // the two 1s). Place 1 (-1, 0, 0): floor(1.5) = 1 goes: e10.
  Result<std::uint32_t> dropped = r.Reduce(0.5);
  REQUIRE(dropped.ok());
  CHECK(dropped.value() == 3);
  CHECK(r.store().place_size(0) == 2);
  CHECK(r.store().place_size(1) == 2);
  CHECK(Recognise(&r, {0, 1}).place == 0);
  CHECK(Recognise(&r, {2}).place == -1);
  CHECK(Recognise(&r, {10}).place == -1);
  CHECK(Recognise(&r, {11, 12}).place == 1);
}

TEST_CASE("online reduction makes room for a new place when the store is full") {
  Config c = SmallConfig();
  c.place_max_stored_pirfs = 7;
  c.place_max_pirfs_per_place = 7;
  c.place_reduction_rate = 0.5;
  PlaceRecogniser r;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);  // 4 + 3 = 7: full
  // All scores 0: drop 3, later index first: idx 6, 5 (place 1 keeps idx
  // 4), then idx 3. 4 left + the new place's 2 = 6 <= 7.
  StepDecision d;
  REQUIRE(RunStep(&r, {Image({20, 21}), Image({20, 21})}, &d).ok());
  CHECK(d.new_place == 2);
  CHECK(d.reduced == 3);
  CHECK(r.store().total_pirfs() == 6);
  CHECK(r.store().place_size(1) == 1);
  // With R = 0 a full store is an error that names the capacity.
  c.place_reduction_rate = 0.0;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  const Status s = RunStep(&r, {Image({20, 21}), Image({20, 21})}, &d);
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(s, "config.place_max_stored_pirfs"));
  CHECK(r.store().places() == 2);
}

TEST_CASE("bad input: config, empty places, capacities, steps and call order") {
  PlaceRecogniser r;
  ImageRecognition out;
  const auto a = Image({0, 1, 2, 3});
  Status s = r.Recognise(a.data(), 4, &out);
  CHECK(s.code() == StatusCode::kFailedPrecondition);  // before Init

  Config c = SmallConfig();
  c.place_window = 1;
  s = r.Init(c);
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(s, "config.place_window"));
  c = SmallConfig();
  c.place_max_stored_pirfs = 10;
  c.place_max_pirfs_per_place = 20;
  CHECK(Contains(r.Init(c), "config.place_max_stored_pirfs"));
  c = SmallConfig();
  c.place_vote_rule = 2;
  c.place_tau = 1.5;  // not a ratio
  CHECK(Contains(r.Init(c), "config.place_tau"));

  REQUIRE(r.Init(SmallConfig()).ok());
  // No place yet: recognition finds nothing (not an error).
  REQUIRE(r.Recognise(a.data(), 4, &out).ok());
  CHECK(out.place == -1);
  // Empty places: no image, one image, images without a tracked feature.
  REQUIRE(r.BeginPlace().ok());
  Result<int> id = r.EndPlace();
  CHECK(id.status().code() == StatusCode::kInvalidArgument);
  CHECK(Contains(id.status(), "empty place"));
  REQUIRE(r.BeginPlace().ok());
  REQUIRE(r.AddPlaceImage(a.data(), 4).ok());
  CHECK(r.EndPlace().status().code() == StatusCode::kInvalidArgument);
  REQUIRE(r.BeginPlace().ok());
  for (int k = 0; k < 3; ++k) {
    const auto lone = Image({40 + k});
    REQUIRE(r.AddPlaceImage(lone.data(), 1).ok());
  }
  id = r.EndPlace();
  CHECK(Contains(id.status(), "no PIRF"));
  CHECK(r.store().places() == 0);
  // Call order.
  CHECK(r.AddPlaceImage(a.data(), 4).code() == StatusCode::kFailedPrecondition);
  REQUIRE(r.BeginPlace().ok());
  CHECK(r.Recognise(a.data(), 4, &out).code() == StatusCode::kFailedPrecondition);
  CHECK(r.BeginStep().code() == StatusCode::kFailedPrecondition);
  CHECK(r.AddPlaceImage(nullptr, 3).code() == StatusCode::kInvalidArgument);
  r.Reset();

  // Over capacity: a dictionary, the places, a step.
  c = SmallConfig();
  c.place_max_pirfs_per_place = 3;
  REQUIRE(r.Init(c).ok());
  REQUIRE(r.BeginPlace().ok());
  s = Status::Ok();
  for (int k = 0; k < 3 && s.ok(); ++k) s = r.AddPlaceImage(a.data(), 4);
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(s, "config.place_max_pirfs_per_place"));
  CHECK(Contains(r.EndPlace().status(), "config.place_max_pirfs_per_place"));
  CHECK(r.store().places() == 0);

  c = SmallConfig();
  c.place_max_places = 2;
  c.place_max_step_images = 2;
  REQUIRE(r.Init(c).ok());
  TrainTwo(&r);
  const auto extra = Image({20, 21});
  REQUIRE(r.BeginPlace().ok());
  REQUIRE(r.AddPlaceImage(extra.data(), 2).ok());
  REQUIRE(r.AddPlaceImage(extra.data(), 2).ok());
  id = r.EndPlace();
  CHECK(id.status().code() == StatusCode::kResourceExhausted);
  CHECK(Contains(id.status(), "config.place_max_places"));
  // A step of one image is refused (n >= 2), and so is a third image when
  // the step holds two.
  REQUIRE(r.BeginStep().ok());
  REQUIRE(r.AddStepImage(a.data(), 4, &out).ok());
  StepDecision d;
  CHECK(r.EndStep(&d).code() == StatusCode::kInvalidArgument);
  REQUIRE(r.BeginStep().ok());
  REQUIRE(r.AddStepImage(a.data(), 4, &out).ok());
  REQUIRE(r.AddStepImage(a.data(), 4, &out).ok());
  s = r.AddStepImage(a.data(), 4, &out);
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(s, "config.place_max_step_images"));
  REQUIRE(r.EndStep(&d).ok());
  CHECK(d.recognised);  // the two images it holds are place 0
}

}  // namespace
}  // namespace pirfnav
