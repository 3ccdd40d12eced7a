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

// Loads `contents` through a temporary file.
Status LoadText(const char* contents, GroundTruth* gt) {
  const std::string path = WriteTemp(contents);
  const Status s = gt->Load(path.c_str());
  std::remove(path.c_str());
  return s;
}

// The ground truth most layout cases spell: 3 revisits 1, 5 revisits 0.
void CheckThreeOneFiveZero(const char* text) {
  CAPTURE(text);
  GroundTruth gt;
  REQUIRE(LoadText(text, &gt).ok());
  CHECK(gt.references(3) == std::vector<int>{1});
  CHECK(gt.references(5) == std::vector<int>{0});
  CHECK(gt.max_frame() == 5);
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

TEST_CASE("GroundTruth: an optional 'query,reference' header line first") {
  for (const char* text : {"query,reference\n3,1\n5,0\n",
                           "# comment first\n\nquery,reference\r\n3,1\n5,0\n",
                           "  Query , Reference  # the city files' header\n3,1\n5,0\n",
                           "3,1\n5,0\n"}) {
    CheckThreeOneFiveZero(text);
  }
  // Only a header: an empty ground truth.
  const std::string path = WriteTemp("query,reference\n");
  GroundTruth gt;
  CHECK(gt.Load(path.c_str()).ok());
  std::remove(path.c_str());
  CHECK(gt.max_frame() == -1);
}

TEST_CASE("GroundTruth: malformed lines are DataLoss with the line number") {
  for (const char* text : {"1,2\nx,1\n", "1,2\n3;1\n", "1,2\n-1,2\n", "1,2\n4,\n",
                           // the header only as the first non-comment line
                           "1,2\nquery,reference\n", "query,reference\nquery,reference\n",
                           "1,2\nquery,reference,extra\n", "# c\nquery,ref\n"}) {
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

TEST_CASE("GroundTruth: CSV, TSV or blank-separated pairs, with or without a header") {
  for (const char* text : {"query\treference\n3\t1\n5\t0\n", "3\t1\n5\t0\n", "3 1\n5   0\n",
                           "Query Reference\n3 1\n5 0\n", "3 , 1\n5,0\n"}) {
    CheckThreeOneFiveZero(text);
  }
}

TEST_CASE("GroundTruth: an N x N 0/1 matrix, row = query, left of the diagonal") {
  // Frames 2 and 3 revisit 0; symmetric, as many datasets ship it, with a
  // diagonal of ones (a frame matches itself) that must not count.
  for (const char* text : {"1,0,1,1\n0,1,0,0\n1,0,1,0\n1,0,0,1\n",
                           "# matrix\n1 0 1 1\n0 1 0 0\n\n1 0 1 0\n1 0 0 1\n",
                           "1\t0\t1\t1\n0\t1\t0\t0\n1\t0\t1\t0\n1\t0\t0\t1\n"}) {
    CAPTURE(text);
    GroundTruth gt;
    REQUIRE(LoadText(text, &gt).ok());
    CHECK(gt.references(0).empty());
    CHECK(gt.references(1).empty());
    CHECK(gt.references(2) == std::vector<int>{0});
    CHECK(gt.references(3) == std::vector<int>{0});
    CHECK(gt.max_frame() == 3);  // every row is a frame, loops or not
  }
  // A long row (a 2,000-frame dataset) reads too.
  std::string big;
  for (int r = 0; r < 2000; ++r) {
    for (int c = 0; c < 2000; ++c) {
      big += (r == 1999 && c == 7) ? '1' : '0';
      big += c + 1 < 2000 ? ',' : '\n';
    }
  }
  GroundTruth gt;
  REQUIRE(LoadText(big.c_str(), &gt).ok());
  CHECK(gt.references(1999) == std::vector<int>{7});
  CHECK(gt.max_frame() == 1999);
}

TEST_CASE("GroundTruth: what was expected and what was found, with the line") {
  struct Bad {
    const char* text;
    const char* line;
    const char* says;
  };
  for (const Bad& b : {Bad{"1,2\nx,1\n", ":2:", "found 'x,1'"},
                       Bad{"1,2\n3,1x\n", ":2:", "found '3,1x'"},
                       Bad{"1,2\n3,1,4\n", ":2:", "expected 'query,reference'"},
                       Bad{"0,1,0\n0,1\n0,0,1\n", ":2:", "a matrix row of 3 values expected"},
                       Bad{"0,1,0\n0,2,0\n0,0,1\n", ":2:", "0 or 1, found '2' in column 2"},
                       Bad{"0,1,0\n0,1,0\n", "", "N x N matrix expected"}}) {
    CAPTURE(b.text);
    GroundTruth gt;
    const Status s = LoadText(b.text, &gt);
    CHECK(s.code() == StatusCode::kDataLoss);
    CAPTURE(s.message());
    CHECK(std::string(s.message()).find(b.line) != std::string::npos);
    CHECK(std::string(s.message()).find(b.says) != std::string::npos);
  }
}

TEST_CASE("ToOutcome: reported only for loop closures, sweep membership from the result") {
  FrameResult lc;
  lc.frame = 10;
  lc.decision = Decision::kLoopClosure;
  lc.reason = Reason::kAccepted;
  lc.matched_frame = 3;
  lc.candidate_frame = 3;  // the detector reports its candidate when it accepts
  lc.has_score = true;
  lc.in_sweep = true;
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
  rej.reason = Reason::kRejectedByGeometry;
  rej.candidate_frame = 6;
  rej.has_score = true;
  rej.in_sweep = true;  // verified: its inliers decide it
  rej.score = 9.0;
  const Outcome b = ToOutcome(rej);
  CHECK(b.reported == -1);
  CHECK(b.candidate == 6);
  CHECK(b.in_sweep);
  CHECK(b.score == 9.0);

  rej.in_sweep = false;  // stopped before the score decides (e.g. M_0 won)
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
  CHECK(none.near_misses == 0);

  // No near-miss truth given or an empty one: the same numbers.
  const GroundTruth empty;
  const Metrics same = Evaluate(o, gt, 1, &empty);
  CHECK(same.true_positives == 1);
  CHECK(same.false_positives == 2);
  CHECK(same.near_misses == 0);
  CHECK(m.near_misses == 0);

  // PR-AUC, highest threshold first: t=6 (R 1/3, P 1), t=5 and t=4 (no
  // recall gained), t=2 (R 2/3, P 1/2): 1/3 * 1 + 1/3 * 1/2 = 1/2.
  CHECK(PrecisionRecallAuc(sweep) == doctest::Approx(0.5));
}

TEST_CASE("Evaluate with near misses: neither true nor false positives") {
  GroundTruth gt;  // strict
  gt.Add(10, 2);
  gt.Add(11, 3);
  gt.Add(12, 4);
  GroundTruth loose;  // a superset, wider
  loose.Add(10, 2);
  loose.Add(10, 6);
  loose.Add(11, 3);
  loose.Add(11, 7);
  loose.Add(13, 5);  // only loose references: not a query
  loose.Add(14, 0);  // only loose references, not reported
  // 10 -> 2: TP. 11 -> 8: near miss (loose 7, tolerance 1). 12 -> 9: FP
  // (no loose references at all). 13 -> 5: near miss. 15 -> 1: FP (no
  // references anywhere). 14 reports nothing.
  std::vector<Outcome> o(6);
  o[0] = {10, 2, 2, true, 9.0};
  o[1] = {11, 8, 8, true, 8.0};
  o[2] = {12, 9, 9, true, 7.0};
  o[3] = {13, 5, 5, true, 6.0};
  o[4] = {15, 1, 1, true, 5.0};
  o[5] = {14, -1, 0, true, 4.0};  // rejected; its candidate 0 is loose

  const Metrics plain = Evaluate(o, gt, 1);
  CHECK(plain.queries == 3);
  CHECK(plain.true_positives == 1);
  CHECK(plain.false_positives == 4);
  CHECK(plain.near_misses == 0);

  const Metrics m = Evaluate(o, gt, 1, &loose);
  CHECK(m.queries == 3);  // 10, 11, 12: loose-only 13 and 14 are not queries
  CHECK(m.true_positives == 1);
  CHECK(m.near_misses == 2);      // 11 -> 8, 13 -> 5
  CHECK(m.false_positives == 2);  // 12 -> 9, 15 -> 1
  CHECK(m.precision() == doctest::Approx(1.0 / 3.0));  // 1 / (1 + 2)
  CHECK(m.recall() == doctest::Approx(1.0 / 3.0));

  // Tolerance 0: 11 -> 8 is no longer within a loose reference (7): FP.
  const Metrics exact = Evaluate(o, gt, 0, &loose);
  CHECK(exact.true_positives == 1);
  CHECK(exact.near_misses == 1);
  CHECK(exact.false_positives == 3);

  // A report that is a true positive is never a near miss, even when the
  // loose truth also holds it.
  GroundTruth also;
  also.Add(10, 2);
  const Metrics tp = Evaluate({o[0]}, gt, 0, &also);
  CHECK(tp.true_positives == 1);
  CHECK(tp.near_misses == 0);
}

TEST_CASE("SweepScore with near misses, and PR-AUC by hand") {
  GroundTruth gt;
  gt.Add(10, 2);
  gt.Add(11, 3);
  gt.Add(12, 4);
  gt.Add(16, 1);
  GroundTruth loose;
  loose.Add(11, 7);
  loose.Add(14, 0);
  // In-sweep, by descending score, judged by candidate:
  //   9: 10 -> 2 TP;  8: 14 -> 0 near miss;  7: 12 -> 9 FP;
  //   6: 11 -> 3 TP (rejected, but its candidate is right);  5: 15 -> 1 FP.
  // 16 failed step 1 (not in the sweep) although its candidate is right.
  std::vector<Outcome> o(6);
  o[0] = {10, 2, 2, true, 9.0};
  o[1] = {14, 0, 0, true, 8.0};
  o[2] = {12, 9, 9, true, 7.0};
  o[3] = {11, -1, 3, true, 6.0};
  o[4] = {15, -1, 1, true, 5.0};
  o[5] = {16, -1, 1, false, 0.0};
  const std::vector<SweepPoint> sweep = SweepScore(o, gt, 0, &loose);
  REQUIRE(sweep.size() == 5);  // thresholds 5, 6, 7, 8, 9
  // threshold: TP, FP, near; precision; recall (4 queries)
  //   9: 1 0 0  P 1    R 1/4
  //   8: 1 0 1  P 1    R 1/4   (the near miss costs no precision)
  //   7: 1 1 1  P 1/2  R 1/4
  //   6: 2 1 1  P 2/3  R 2/4
  //   5: 2 2 1  P 1/2  R 2/4
  const int tp[5] = {2, 2, 1, 1, 1}, fp[5] = {2, 1, 1, 0, 0}, near[5] = {1, 1, 1, 1, 0};
  for (int i = 0; i < 5; ++i) {
    CAPTURE(i);
    CHECK(sweep[i].threshold == 5.0 + i);
    CHECK(sweep[i].metrics.queries == 4);
    CHECK(sweep[i].metrics.true_positives == tp[i]);
    CHECK(sweep[i].metrics.false_positives == fp[i]);
    CHECK(sweep[i].metrics.near_misses == near[i]);
  }
  double threshold = -1.0;
  CHECK(BestRecallAtFullPrecision(sweep, &threshold) == doctest::Approx(0.25));
  CHECK(threshold == 8.0);  // the lowest threshold reaching it (9 gives the same)
  // PR-AUC: t=9 +1/4 * 1, t=8 and t=7 nothing, t=6 +1/4 * 2/3, t=5 nothing.
  CHECK(PrecisionRecallAuc(sweep) == doctest::Approx(0.25 + 0.25 * 2.0 / 3.0));

  // Without the near-miss truth, 14 -> 0 is a false positive: at 8 the
  // precision drops to 1/2 and the best recall at precision 1 is still 1/4.
  const std::vector<SweepPoint> plain = SweepScore(o, gt, 0);
  REQUIRE(plain.size() == 5);
  CHECK(plain[3].metrics.false_positives == 1);
  CHECK(plain[3].metrics.near_misses == 0);
  CHECK(PrecisionRecallAuc(plain) == doctest::Approx(0.25 + 0.25 * 2.0 / 4.0));
}

TEST_CASE("PrecisionRecallAuc: perfect, empty and near-miss-only points") {
  CHECK(PrecisionRecallAuc({}) == 0.0);
  GroundTruth gt;
  gt.Add(10, 0);
  gt.Add(11, 1);
  // Both queries found, ranked above a wrong one: area 1.
  std::vector<Outcome> o = {{10, 0, 0, true, 3.0}, {11, 1, 1, true, 2.0},
                            {12, 5, 5, true, 1.0}};
  CHECK(PrecisionRecallAuc(SweepScore(o, gt, 0)) == doctest::Approx(1.0));
  // The wrong one ranked first: 1/2 * 1/2 + 1/2 * 2/3.
  o[2].score = 4.0;
  CHECK(PrecisionRecallAuc(SweepScore(o, gt, 0)) ==
        doctest::Approx(0.5 * 0.5 + 0.5 * 2.0 / 3.0));
  // A point that admits only a near miss (TP + FP = 0, precision 1 by
  // convention) gains no recall, so it adds nothing.
  GroundTruth loose;
  loose.Add(12, 5);
  CHECK(PrecisionRecallAuc(SweepScore(o, gt, 0, &loose)) == doctest::Approx(1.0));
  // No queries at all: recall 0 everywhere.
  GroundTruth none;
  CHECK(PrecisionRecallAuc(SweepScore(o, none, 0)) == 0.0);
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
