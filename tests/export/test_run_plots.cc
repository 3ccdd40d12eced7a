// The three pictures of a run from hand-made FrameResults: counts of
// markers, lines and bands, axis ranges and the precision-recall points,
// all worked out by hand below.
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "evaluation.h"
#include "run_plots.h"
#include "svg_plot.h"
#include "xml_mini.h"

namespace pirfnav {
namespace {

FrameResult Frame(int frame, Decision d, Reason why, bool scored, double score,
                  std::uint32_t stored) {
  FrameResult r;
  r.frame = frame;
  r.decision = d;
  r.reason = why;
  r.has_score = scored;
  r.score = score;
  // As the detector without geometry reports them: the score is step 3's
  // beta_j - T, and it alone decides frames past step 1.
  r.tau2_margin = score;
  r.in_sweep = scored && (why == Reason::kAccepted || why == Reason::kRejectedByTau2);
  r.n_stored_pirfs = stored;
  r.store = d == Decision::kLoopClosure ? StoreOutcome::kDiscarded
                                        : (d == Decision::kNewPlace ? StoreOutcome::kAdded
                                                                    : StoreOutcome::kNotStored);
  return r;
}
FrameResult Scored(int frame, Reason why, double score, int candidate, std::uint32_t stored) {
  FrameResult r = Frame(frame, Decision::kNewPlace, why, true, score, stored);
  r.candidate_frame = candidate;
  return r;
}
FrameResult Closed(int frame, int matched, double score, std::uint32_t stored) {
  FrameResult r = Frame(frame, Decision::kLoopClosure, Reason::kAccepted, true, score, stored);
  r.matched_frame = matched;
  r.candidate_frame = matched;
  return r;
}

// Frames 0..9, frame 8 unreadable. Ground truth: 4->1, 5->1, 6->3, 7->3, 8->4.
//   0 bad image            1 new place, no candidates   (no score)
//   2 M_0 won, score 1.0   3 below tau1, score 0.5      (stopped at step 1)
//   4 rejected, 2.0 (candidate 1: right)                 9 rejected, 3.0 (candidate 5: no gt)
//   5 closure -> 1, 6.0 right   6 closure -> 2, 4.0 wrong   7 closure -> 3, 8.0 right
struct Rig {
  std::vector<FrameResult> results = {
      Frame(0, Decision::kBadImage, Reason::kNotEnoughPirfs, false, 0, 0),
      Frame(1, Decision::kNewPlace, Reason::kNoCandidates, false, 0, 10),
      Scored(2, Reason::kVirtualWon, 1.0, 0, 20),
      Scored(3, Reason::kBelowTau1, 0.5, 0, 30),
      Scored(4, Reason::kRejectedByTau2, 2.0, 1, 40),
      Closed(5, 1, 6.0, 40),
      Closed(6, 2, 4.0, 40),
      Closed(7, 3, 8.0, 40),
      Scored(9, Reason::kRejectedByTau2, 3.0, 5, 55),
  };
  std::vector<int> skipped = {8};
  GroundTruth gt;
  RunPlotInput in;
  Rig() {
    gt.Add(4, 1);
    gt.Add(5, 1);
    gt.Add(6, 3);
    gt.Add(7, 3);
    gt.Add(8, 4);
    in.results = &results;
    in.skipped_frames = &skipped;
    in.ground_truth = &gt;
    in.tolerance = 0;
    in.tau2 = 3.1;
    in.pirf_capacity = 1000;
  }
};

std::vector<std::pair<double, double>> Points(const xml_mini::Element& polyline) {
  std::vector<std::pair<double, double>> out;
  const std::string s = polyline.attr("points");
  const char* p = s.c_str();
  char* end = nullptr;
  for (;;) {
    const double x = std::strtod(p, &end);
    if (end == p) break;
    p = end + 1;  // ','
    const double y = std::strtod(p, &end);
    out.push_back({x, y});
    p = end;
  }
  return out;
}
double PxX(double v, double lo, double hi) {
  return SvgPlot::kPlotLeft + (v - lo) / (hi - lo) * (SvgPlot::kPlotRight - SvgPlot::kPlotLeft);
}
double PxY(double v, double lo, double hi) {
  return SvgPlot::kPlotBottom - (v - lo) / (hi - lo) * (SvgPlot::kPlotBottom - SvgPlot::kPlotTop);
}
std::vector<std::string> TickTexts(const xml_mini::Element& root, const char* cls) {
  std::vector<std::string> out;
  for (const auto* t : root.ByClass(cls)) out.push_back(t->text);
  return out;
}

TEST_CASE("plots: precision-recall points of the sweep, the run and the best") {
  Rig rig;
  // Sweep (score >= t among frames 4, 5, 6, 7, 9; 5 queries: 4, 5, 6, 7, 8):
  //   t=2: TP 4,5,7 FP 6,9 -> P 0.6  R 0.6     t=3: TP 5,7 FP 6,9 -> 0.5, 0.4
  //   t=4: TP 5,7 FP 6 -> 0.667, 0.4           t=6: 1.0, 0.4      t=8: 1.0, 0.2
  // Run (tau2 3.1): closures 5, 7 right, 6 wrong -> P 0.667, R 0.4.
  // Best recall at precision 1: 0.4 (t = 6).
  // Lowest precision 0.5 -> y from 0.5 to 1.01; x from 0 to 1.02.
  const auto root = xml_mini::Parse(PrecisionRecallSvg(rig.in));
  const auto series = root->ByClass("series");
  REQUIRE(series.size() == 3);
  CHECK(series[0]->ByClass("marker").size() == 5);
  REQUIRE(series[0]->ByClass("line").size() == 1);
  const auto pts = Points(*series[0]->ByClass("line")[0]);
  const double expected[5][2] = {{0.2, 1.0}, {0.4, 1.0}, {0.4, 2.0 / 3}, {0.4, 0.5}, {0.6, 0.6}};
  REQUIRE(pts.size() == 5);
  for (int i = 0; i < 5; ++i) {
    CAPTURE(i);
    CHECK(pts[i].first == doctest::Approx(PxX(expected[i][0], 0, 1.02)).epsilon(1e-4));
    CHECK(pts[i].second == doctest::Approx(PxY(expected[i][1], 0.5, 1.01)).epsilon(1e-4));
  }
  CHECK(series[1]->attr("data-legend") == "this run (τ2 = 3.1): precision 0.667, recall 0.400");
  const auto* run = series[1]->ByClass("marker")[0];  // a square: x, y is its corner
  const double half = std::strtod(run->attr("width").c_str(), nullptr) / 2;
  CHECK(std::strtod(run->attr("x").c_str(), nullptr) + half ==
        doctest::Approx(PxX(0.4, 0, 1.02)).epsilon(1e-4));
  CHECK(std::strtod(run->attr("y").c_str(), nullptr) + half ==
        doctest::Approx(PxY(2.0 / 3, 0.5, 1.01)).epsilon(1e-4));
  CHECK(series[2]->attr("data-legend") == "best recall at precision 1: 0.400 (score ≥ 6.00)");
  CHECK(TickTexts(*root, "tick-y") ==
        std::vector<std::string>{"0.5", "0.6", "0.7", "0.8", "0.9", "1.0"});
  CHECK(TickTexts(*root, "tick-x").size() == 11);  // 0.0 .. 1.0
}

// The series of a score trace by data-key (the CSV reason), in order.
std::vector<const xml_mini::Element*> SeriesWithKey(const xml_mini::Element& root,
                                                    const std::string& key) {
  std::vector<const xml_mini::Element*> out;
  for (const auto* s : root.ByClass("series")) {
    if (s->attr("data-key") == key) out.push_back(s);
  }
  return out;
}
// frame -> data-key of the series its marker is in; every marker once.
std::map<int, std::string> MarkedFrames(const xml_mini::Element& root) {
  std::map<int, std::string> out;
  for (const auto* s : root.ByClass("series")) {
    for (const auto* m : s->ByClass("marker")) {
      const int frame = std::atoi(m->attr("data-x").c_str());
      CHECK_MESSAGE(out.count(frame) == 0, "frame " << frame << " marked twice");
      out[frame] = s->attr("data-key");
    }
  }
  return out;
}

TEST_CASE("plots: the score trace marks every scored frame once, by kind") {
  Rig rig;
  const auto root = xml_mini::Parse(ScoreTraceSvg(rig.in));
  const auto series = root->ByClass("series");
  // trace line, M_0 won, below tau1, rejected by tau2, right, wrong (only
  // what is drawn: no geometry or raw-query series here).
  REQUIRE(series.size() == 6);
  CHECK(series[0]->attr("data-key") == "trace");
  CHECK(series[0]->ByClass("marker").empty());
  // Frames 2..7 are consecutive and scored; 9 follows the unreadable 8,
  // alone: one polyline of 6 points.
  REQUIRE(series[0]->ByClass("line").size() == 1);
  CHECK(Points(*series[0]->ByClass("line")[0]).size() == 6);
  CHECK(series[1]->attr("data-key") == "virtual_won");
  CHECK(series[1]->ByClass("marker").size() == 1);  // frame 2
  CHECK(series[2]->attr("data-key") == "below_tau1");
  CHECK(series[2]->ByClass("marker").size() == 1);  // frame 3
  CHECK(series[3]->attr("data-key") == "rejected_by_tau2");
  CHECK(series[3]->ByClass("marker").size() == 2);  // frames 4, 9
  CHECK(series[3]->attr("data-legend") == "past step 1, rejected (≤ τ2) (2)");
  CHECK(series[4]->ByClass("marker").size() == 2);  // frames 5, 7
  CHECK(series[5]->ByClass("marker").size() == 1);  // frame 6
  CHECK(series[4]->attr("data-legend") == "accepted loop closure, correct (2)");
  CHECK(series[5]->attr("data-legend") == "accepted loop closure, wrong (1)");
  CHECK(root->ByClass("marker").size() == 7);  // = scored frames
  const std::map<int, std::string> marked = MarkedFrames(*root);
  CHECK(marked == std::map<int, std::string>{{2, "virtual_won"}, {3, "below_tau1"},
                                             {4, "rejected_by_tau2"}, {5, "accepted"},
                                             {6, "accepted"}, {7, "accepted"},
                                             {9, "rejected_by_tau2"}});
  // Ground-truth revisits among the processed frames: 4..7, one band.
  REQUIRE(root->ByClass("band").size() == 1);
  const double w = std::strtod(root->ByClass("band")[0]->attr("width").c_str(), nullptr);
  CHECK(w == doctest::Approx(PxX(7.5, 0, 9) - PxX(3.5, 0, 9)).epsilon(1e-4));
  // tau2 line at 3.1; y: 0 (kept) .. 8 at step 1 (1.33 -> 1); x: frames 0..9.
  REQUIRE(root->ByClass("hline").size() == 1);
  CHECK(std::strtod(root->ByClass("hline")[0]->attr("y1").c_str(), nullptr) ==
        doctest::Approx(PxY(3.1, 0, 8)).epsilon(1e-4));
  CHECK(TickTexts(*root, "tick-y").front() == "0");
  CHECK(TickTexts(*root, "tick-y").back() == "8");
  CHECK(TickTexts(*root, "tick-x").size() == 10);  // 0..9
}

// A run with geometric verification and raw queries of bad images
// (bad_image_query): every reason a scored frame can have.
//   0 bad image, no score           1 new place, no candidates (no score)
//   2 M_0 won 0.5                   3 below tau1 0.8
//   4 rejected by tau2 2.0          5, 6 rejected by geometry 12.0, 30.0 (past tau2)
//   7 closure -> 1, 20.0            8 bad image, raw query not closed, 1.5
//   9 bad image, raw query closed -> 2, 9.0 (a loop closure like 7)
TEST_CASE("plots: frames rejected by geometry and raw queries have their own marks") {
  std::vector<FrameResult> results = {
      Frame(0, Decision::kBadImage, Reason::kNotEnoughPirfs, false, 0, 0),
      Frame(1, Decision::kNewPlace, Reason::kNoCandidates, false, 0, 10),
      Scored(2, Reason::kVirtualWon, 0.5, 0, 20),
      Scored(3, Reason::kBelowTau1, 0.8, 0, 30),
      Scored(4, Reason::kRejectedByTau2, 2.0, 1, 40),
      Scored(5, Reason::kRejectedByGeometry, 12.0, 1, 50),
      Scored(6, Reason::kRejectedByGeometry, 30.0, 2, 60),
      Closed(7, 1, 20.0, 60),
      Frame(8, Decision::kBadImage, Reason::kNotEnoughPirfs, true, 1.5, 60),
      Frame(9, Decision::kLoopClosure, Reason::kAccepted, true, 9.0, 60),
  };
  for (int f : {5, 6, 7, 9}) results[f].verified = true;
  results[8].raw_query = results[9].raw_query = true;
  results[8].raw_query_reason = Reason::kBelowTau1;
  results[9].matched_frame = 2;
  GroundTruth gt;
  gt.Add(7, 1);
  gt.Add(9, 2);
  RunPlotInput in;
  in.results = &results;
  in.ground_truth = &gt;
  in.tau2 = 3.1;
  const auto root = xml_mini::Parse(ScoreTraceSvg(in));

  // Each frame's mark is its CSV reason (ReasonName), every scored frame once.
  std::map<int, std::string> expected;
  for (const FrameResult& r : results) {
    if (r.has_score) expected[r.frame] = ReasonName(r.reason);
  }
  CHECK(MarkedFrames(*root) == expected);
  REQUIRE(SeriesWithKey(*root, "rejected_by_geometry").size() == 1);
  const auto* geometry = SeriesWithKey(*root, "rejected_by_geometry")[0];
  CHECK(geometry->attr("data-legend") == "past τ2, rejected by geometric verification (2)");
  REQUIRE(SeriesWithKey(*root, "not_enough_pirfs").size() == 1);
  CHECK(SeriesWithKey(*root, "not_enough_pirfs")[0]->attr("data-legend") ==
        "bad image, raw keypoints queried, not closed (1)");
  CHECK(SeriesWithKey(*root, "accepted")[0]->attr("data-legend") ==
        "accepted loop closure, correct (2)");

  // Every series a mark of its own: element, colour, filled or not.
  std::set<std::string> looks;
  std::size_t marked_series = 0;
  for (const auto* s : root->ByClass("series")) {
    const auto markers = s->ByClass("marker");
    if (markers.empty()) continue;
    ++marked_series;
    const auto* m = markers[0];
    const std::string fill = m->attrs.count("fill") ? m->attr("fill") : "";
    looks.insert(m->name + " " + m->attr("stroke") + " " + fill);
  }
  CHECK(marked_series == 6);  // M_0, tau1, raw query, tau2, geometry, accepted
  CHECK(looks.size() == marked_series);
  // And a legend row for each, the tau2 line and the revisit band: 8.
  CHECK(root->ByClass("legend")[0]->ByName("text").size() == 8);
}

// Every title and subtitle line within the picture's text margins (at the
// width SvgPlot gives a text, an upper bound of the fonts it names), none
// cut short: on the rig and on a city-sized run with wide numbers.
void CheckTextFits(const std::string& svg) {
  const auto root = xml_mini::Parse(svg);
  std::vector<const xml_mini::Element*> texts = root->ByClass("title");
  const auto subtitles = root->ByClass("subtitle");
  CHECK(subtitles.size() >= 1);
  CHECK(subtitles.size() <= static_cast<std::size_t>(SvgPlot::kSubtitleLines));
  texts.insert(texts.end(), subtitles.begin(), subtitles.end());
  for (const auto* t : texts) {
    CAPTURE(t->text);
    const double size = std::strtod(t->attr("font-size").c_str(), nullptr);
    const double x = std::strtod(t->attr("x").c_str(), nullptr);
    CHECK(t->attr("text-anchor") == "middle");
    const double half = TextWidth(t->text, size) / 2;
    CHECK(x - half >= SvgPlot::kTextLeft);
    CHECK(x + half <= SvgPlot::kTextRight);
    CHECK(t->text.find("…") == std::string::npos);
    CHECK(std::strtod(t->attr("y").c_str(), nullptr) + 3 < SvgPlot::kPlotTop);  // above the frame
  }
}

TEST_CASE("plots: titles and subtitles fit the picture") {
  Rig rig;
  CheckTextFits(PrecisionRecallSvg(rig.in));
  CheckTextFits(ScoreTraceSvg(rig.in));
  CheckTextFits(StoredPirfsSvg(rig.in));
  // 1,500 frames, each scored and revisiting, distinct scores: 1,500
  // thresholds, 1,500 revisits, tolerance 50, a store of 9 digits.
  std::vector<FrameResult> results;
  GroundTruth gt;
  for (int f = 0; f < 1500; ++f) {
    constexpr std::uint32_t kStored = 123456789u;
    results.push_back(f % 3 == 0 ? Closed(f, f / 2, 10.0 + f, kStored)
                                 : Scored(f, Reason::kRejectedByTau2, 0.001 * f, f / 2, kStored));
    results.back().n_locations = 99999;
    gt.Add(f, f / 2);
  }
  RunPlotInput in;
  in.results = &results;
  in.ground_truth = &gt;
  in.tolerance = 50;
  in.tau2 = 3.125;
  in.pirf_capacity = 4000000000u;
  const std::string pr = PrecisionRecallSvg(in);
  CHECK(xml_mini::Parse(pr)->ByClass("subtitle")[0]->text.rfind("1500 thresholds", 0) == 0);
  CheckTextFits(pr);
  CheckTextFits(ScoreTraceSvg(in));
  CheckTextFits(StoredPirfsSvg(in));
}

TEST_CASE("plots: stored PIRFs, one point per frame, closures shaded") {
  Rig rig;
  const auto root = xml_mini::Parse(StoredPirfsSvg(rig.in));
  const auto lines = root->ByClass("line");
  REQUIRE(lines.size() == 1);
  const auto pts = Points(*lines[0]);
  REQUIRE(pts.size() == 9);
  // y: 0..55 -> step 10 (9.2 -> 10), widened to 60.
  CHECK(TickTexts(*root, "tick-y").back() == "60");
  CHECK(pts[8].second == doctest::Approx(PxY(55, 0, 60)).epsilon(1e-4));
  CHECK(pts[8].first == doctest::Approx(PxX(9, 0, 9)).epsilon(1e-4));
  // Closures 5, 6, 7: one band from 4.5 to 7.5.
  REQUIRE(root->ByClass("band").size() == 1);
  CHECK(std::strtod(root->ByClass("band")[0]->attr("x").c_str(), nullptr) ==
        doctest::Approx(PxX(4.5, 0, 9)).epsilon(1e-4));
  CHECK(root->ByClass("subtitle")[0]->text.find("55 PIRFs") != std::string::npos);
}

TEST_CASE("plots: FrameRuns joins consecutive frames only") {
  Rig rig;
  const auto runs = FrameRuns(rig.results, [](const FrameResult& r) { return r.has_score; });
  // Scored: 2..7 and 9 (8 is not in the results).
  REQUIRE(runs.size() == 2);
  CHECK(runs[0] == std::pair<double, double>(1.5, 7.5));
  CHECK(runs[1] == std::pair<double, double>(8.5, 9.5));
}

TEST_CASE("plots: WritePlotFiles writes two pictures without ground truth, three with") {
  Rig rig;
  std::vector<std::string> written;
  REQUIRE(WritePlotFiles("test_run_plots_out", rig.in, &written).ok());
  CHECK(written == std::vector<std::string>{"test_run_plots_out/precision_recall.svg",
                                            "test_run_plots_out/score_trace.svg",
                                            "test_run_plots_out/stored_pirfs.svg"});
  for (const std::string& path : written) {
    std::ifstream f(path);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    CHECK(xml_mini::Parse(text)->name == "svg");
  }
  rig.in.ground_truth = nullptr;
  written.clear();
  REQUIRE(WritePlotFiles("test_run_plots_out/no_gt/", rig.in, &written).ok());
  CHECK(written == std::vector<std::string>{"test_run_plots_out/no_gt/score_trace.svg",
                                            "test_run_plots_out/no_gt/stored_pirfs.svg"});
}

TEST_CASE("plots: an empty run still gives valid pictures") {
  Rig rig;
  rig.results.clear();
  rig.skipped.clear();
  CHECK(xml_mini::Parse(PrecisionRecallSvg(rig.in))->ByClass("marker").size() == 1);  // the run
  CHECK(xml_mini::Parse(ScoreTraceSvg(rig.in))->ByClass("marker").empty());
  CHECK(xml_mini::Parse(StoredPirfsSvg(rig.in))->ByClass("line").empty());
}

}  // namespace
}  // namespace pirfnav
