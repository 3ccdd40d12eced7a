// apps/common/evaluation: ground truth, outcomes, precision / recall, sweep.
#include <doctest/doctest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

#include "evaluation.h"

namespace pirfnav {
namespace {

std::string WriteTemp(const char* contents) {
  char name[] = "/tmp/pirfnav_test_gt_XXXXXX";
  const int fd = mkstemp(name);
  REQUIRE(fd >= 0);
  const std::size_t len = std::strlen(contents);
  REQUIRE(write(fd, contents, len) == static_cast<ssize_t>(len));
  close(fd);
  return name;
}

TEST_CASE("GroundTruth: Load, references, Matches with tolerance") {
  const std::string path = WriteTemp("# query,reference\n3,1\n\n3,2  # again\n5,0\n");
  GroundTruth gt;
  REQUIRE(gt.Load(path.c_str()).ok());
  std::remove(path.c_str());
  CHECK(gt.references(3) == std::vector<int>{1, 2});
  CHECK(gt.references(5) == std::vector<int>{0});
  CHECK(gt.references(4).empty());
  CHECK(gt.references(-1).empty());
  CHECK(gt.references(99).empty());
  CHECK(gt.has_references(3));
  CHECK_FALSE(gt.has_references(4));
  CHECK(gt.max_frame() == 5);
  CHECK(gt.Matches(3, 3, 1));       // |2 - 3| = 1 <= 1
  CHECK_FALSE(gt.Matches(3, 4, 1)); // nearest reference 2 is 2 away
  CHECK(gt.Matches(3, 4, 2));
  CHECK_FALSE(gt.Matches(4, 4, 100));  // no references at all
}

TEST_CASE("GroundTruth: malformed lines are DataLoss with the line number") {
  for (const char* text : {"1,2\nx,1\n", "1,2\n3;1\n", "1,2\n-1,2\n", "1,2\n4,\n"}) {
    CAPTURE(text);
    const std::string path = WriteTemp(text);
    GroundTruth gt;
    const Status s = gt.Load(path.c_str());
    std::remove(path.c_str());
    CHECK(s.code() == StatusCode::kDataLoss);
    CHECK(std::string(s.message()).find(":2:") != std::string::npos);
  }
  GroundTruth gt;
  CHECK(gt.Load("/nonexistent/gt.csv").code() == StatusCode::kNotFound);
}

TEST_CASE("ToOutcome: reported only for loop closures, sweep membership") {
  FrameResult lc;
  lc.frame = 10;
  lc.decision = Decision::kLoopClosure;
  lc.reason = Reason::kAccepted;
  lc.matched_frame = 3;
  lc.candidate_frame = 4;  // re-localisation moved the match
  lc.has_score = true;
  lc.score = 5.0;
  const Outcome a = ToOutcome(lc);
  CHECK(a.frame == 10);
  CHECK(a.reported == 3);
  CHECK(a.candidate == 3);
  CHECK(a.in_sweep);
  CHECK(a.score == 5.0);

  FrameResult rej;
  rej.frame = 11;
  rej.decision = Decision::kNewPlace;
  rej.reason = Reason::kRejectedByTau2;
  rej.candidate_frame = 6;
  rej.has_score = true;
  rej.score = 1.0;
  const Outcome b = ToOutcome(rej);
  CHECK(b.reported == -1);
  CHECK(b.candidate == 6);
  CHECK(b.in_sweep);

  rej.reason = Reason::kVirtualWon;  // failed step 1: not in the tau2 sweep
  CHECK_FALSE(ToOutcome(rej).in_sweep);
  FrameResult bad;  // defaults: bad image
  CHECK_FALSE(ToOutcome(bad).in_sweep);
  CHECK(ToOutcome(bad).reported == -1);
}

TEST_CASE("Evaluate, SweepScore and BestRecallAtFullPrecision by hand") {
  GroundTruth gt;
  gt.Add(3, 2);
  gt.Add(5, 0);
  gt.Add(7, 1);
  // Frame 3 -> 2 (TP), 5 -> 9 (FP: reference 0), 4 -> 1 (FP: no reference),
  // 6 nothing, 7 nothing (a missed query).
  std::vector<Outcome> o(5);
  o[0] = {3, 2, 2, true, 6.0};
  o[1] = {5, 9, 9, true, 4.0};
  o[2] = {4, 1, 1, true, 5.0};
  o[3] = {6, -1, 3, false, 0.0};
  o[4] = {7, -1, 1, true, 2.0};
  const Metrics m = Evaluate(o, gt, 1);
  CHECK(m.queries == 3);  // frames 3, 5, 7 have references
  CHECK(m.true_positives == 1);
  CHECK(m.false_positives == 2);
  CHECK(m.precision() == doctest::Approx(1.0 / 3.0));
  CHECK(m.recall() == doctest::Approx(1.0 / 3.0));

  // Sweep thresholds are the in-sweep scores, ascending: 2, 4, 5, 6.
  // A frame counts as positive when score >= threshold, judged by its
  // candidate: 3 (cand 2, TP), 5 (cand 9, FP), 4 (cand 1, FP), 7 (cand 1, TP).
  //   t=2: TP {3, 7} = 2, FP {5, 4} = 2
  //   t=4: TP {3} = 1, FP {5, 4} = 2
  //   t=5: TP 1, FP {4} = 1
  //   t=6: TP 1, FP 0   -> recall 1/3 at precision 1
  const std::vector<SweepPoint> sweep = SweepScore(o, gt, 1);
  REQUIRE(sweep.size() == 4);
  CHECK(sweep[0].threshold == 2.0);
  CHECK(sweep[0].metrics.true_positives == 2);
  CHECK(sweep[0].metrics.false_positives == 2);
  CHECK(sweep[1].threshold == 4.0);
  CHECK(sweep[1].metrics.true_positives == 1);
  CHECK(sweep[1].metrics.false_positives == 2);
  CHECK(sweep[2].metrics.false_positives == 1);
  CHECK(sweep[3].threshold == 6.0);
  CHECK(sweep[3].metrics.true_positives == 1);
  CHECK(sweep[3].metrics.false_positives == 0);
  for (const SweepPoint& p : sweep) CHECK(p.metrics.queries == 3);
  double threshold = -1.0;
  CHECK(BestRecallAtFullPrecision(sweep, &threshold) == doctest::Approx(1.0 / 3.0));
  CHECK(threshold == 6.0);

  const Metrics none;
  CHECK(none.precision() == 1.0);
  CHECK(none.recall() == 0.0);
}

TEST_CASE("Median and Percentile interpolate linearly") {
  // Sorted (1, 2, 3, 4): position p * 3.
  CHECK(Median({3, 1, 2, 4}) == doctest::Approx(2.5));   // pos 1.5
  CHECK(Percentile({3, 1, 2, 4}, 0.0) == 1.0);
  CHECK(Percentile({3, 1, 2, 4}, 1.0) == 4.0);
  CHECK(Percentile({3, 1, 2, 4}, 0.25) == doctest::Approx(1.75));  // pos .75
  CHECK(Median({7}) == 7.0);
  CHECK(Median({}) == 0.0);
}

}  // namespace
}  // namespace pirfnav
