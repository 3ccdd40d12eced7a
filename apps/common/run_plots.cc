#include "run_plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "output_files.h"
#include "text_format.h"
#include "svg_plot.h"

namespace pirfnav {
namespace {

constexpr double kGap = std::numeric_limits<double>::quiet_NaN();

// Colours (colour-blind-safe tableau set) shared by the three pictures.
constexpr const char* kBlue = "#1f77b4";
constexpr const char* kOrange = "#ff7f0e";
constexpr const char* kGreen = "#2ca02c";
constexpr const char* kRed = "#d62728";
constexpr const char* kPurple = "#9467bd";
constexpr const char* kBrown = "#8c564b";
constexpr const char* kGrey = "#8c8c8c";
constexpr const char* kRevisitBand = "#dbe9f6";
constexpr const char* kClosureBand = "#d9f0d3";

SeriesStyle Line(const char* color, double width) {
  SeriesStyle s;
  s.color = color;
  s.line_width = width;
  return s;
}

SeriesStyle Markers(const char* color, Marker marker, double size, bool filled) {
  SeriesStyle s;
  s.color = color;
  s.line_width = 0;
  s.marker = marker;
  s.marker_size = size;
  s.marker_filled = filled;
  return s;
}

const std::vector<int>& Skipped(const RunPlotInput& in) {
  static const std::vector<int> kNone;
  return in.skipped_frames ? *in.skipped_frames : kNone;
}

// The frame axis spans the run, scored or not.
void IncludeFrames(const std::vector<FrameResult>& results, SvgPlot* plot) {
  if (results.empty()) return;
  plot->IncludeX(results.front().frame);
  plot->IncludeX(results.back().frame);
}

}  // namespace

std::string PrecisionRecallSvg(const RunPlotInput& in) {
  const std::vector<Outcome> outcomes = OutcomesOf(*in.results, Skipped(in));
  const GroundTruth& gt = *in.ground_truth;
  const std::vector<SweepPoint> sweep = SweepScore(outcomes, gt, in.tolerance);
  const Metrics run = Evaluate(outcomes, gt, in.tolerance);
  double best_threshold = 0.0;
  const double best_recall = BestRecallAtFullPrecision(sweep, &best_threshold);

  // The sweep rises in threshold, so falls in recall: draw it left to right.
  std::vector<PlotPoint> curve;
  double lowest = run.precision();
  for (auto it = sweep.rbegin(); it != sweep.rend(); ++it) {
    curve.push_back({it->metrics.recall(), it->metrics.precision()});
    lowest = std::min(lowest, it->metrics.precision());
  }
  SvgPlot plot("Precision–recall over the score sweep", "recall", "precision");
  // Wrapped onto two lines by SvgPlot (the test checks it is not cut).
  plot.set_subtitle(StrFormat("%zu thresholds over the frames the score alone decides: with "
                           "geom_verify the verified ones, scored by their weakest acceptance "
                           "margin; without, those past step 1, scored by β_j − T · "
                           "%d ground-truth revisits · tolerance %d frames",
                           sweep.size(), run.queries, in.tolerance));
  // Recall over its whole range; precision from the tenth below the lowest
  // point (at most 0.9), as the field draws it: the top is where it matters.
  // A little room past 1 on both axes, so that points at 1 are not drawn
  // on the frame (the ticks stop at 1).
  const double y_lo = std::min(0.9, std::floor(lowest * 10.0 + 1e-9) / 10.0);
  plot.SetXRange(0.0, 1.02);
  plot.SetYRange(y_lo, 1.0 + 0.02 * (1.0 - y_lo));
  SeriesStyle sweep_style = Line(kBlue, 2.0);
  sweep_style.marker = Marker::kCircle;
  sweep_style.marker_size = 2.5;
  plot.AddSeries(sweep.empty() ? "sweep (no frame to score)" : "sweep over the score",
                 std::move(curve), sweep_style);
  plot.AddSeries(StrFormat("this run (τ2 = %g): precision %.3f, recall %.3f", in.tau2,
                        run.precision(), run.recall()),
                 {{run.recall(), run.precision()}}, Markers(kOrange, Marker::kSquare, 5.5, true));
  if (best_recall > 0.0) {
    plot.AddSeries(StrFormat("best recall at precision 1: %.3f (score ≥ %.2f)", best_recall,
                          best_threshold),
                   {{best_recall, 1.0}}, Markers(kGreen, Marker::kDiamond, 5.5, true));
  }
  return plot.Render();
}

std::string ScoreTraceSvg(const RunPlotInput& in) {
  const std::vector<FrameResult>& results = *in.results;
  // One series per way a scored frame ended, by its `reason` (the CSV's):
  // drawn in this order (later on top), each with its own mark; accepted
  // closures split by the ground truth.
  struct Kind {
    Reason reason;
    const char* legend;
    SeriesStyle style;
    std::vector<PlotPoint> points;
  };
  std::vector<Kind> kinds = {
      {Reason::kVirtualWon, "stopped at step 1: M_0 won",
       Markers(kGrey, Marker::kCircle, 2.5, false), {}},
      {Reason::kBelowTau1, "stopped at step 1: below τ1",
       Markers(kGrey, Marker::kTriangle, 2.8, false), {}},
      // A bad image queried with its raw keypoints (bad_image_query) that
      // did not close a loop.
      {Reason::kNotEnoughPirfs, "bad image, raw keypoints queried, not closed",
       Markers(kBrown, Marker::kSquare, 2.5, false), {}},
      {Reason::kRejectedByTau2, "past step 1, rejected (≤ τ2)",
       Markers(kBlue, Marker::kCircle, 2.5, true), {}},
      {Reason::kRejectedByGeometry, "past τ2, rejected by geometric verification",
       Markers(kPurple, Marker::kDiamond, 3.2, true), {}},
  };
  const auto kind_of = [&](Reason why) -> Kind& {
    for (Kind& k : kinds) {
      if (k.reason == why) return k;
    }
    // No other reason has a score today; should one, it is drawn as itself.
    kinds.push_back({why, ReasonName(why), Markers(kGrey, Marker::kCross, 3.0, true), {}});
    return kinds.back();
  };
  std::vector<PlotPoint> trace, right, wrong;
  int last = -2, scored = 0;
  for (const FrameResult& r : results) {
    if (r.frame != last + 1 || !r.has_score) trace.push_back({static_cast<double>(r.frame), kGap});
    last = r.frame;
    if (!r.has_score) continue;
    ++scored;
    // beta_j - T, whatever `score` is (with geom_verify, the sweep's score
    // is the acceptance test's margin; this trace shows step 3 against tau2).
    const PlotPoint p{static_cast<double>(r.frame), r.tau2_margin};
    trace.push_back(p);
    if (r.decision == Decision::kLoopClosure) {
      const bool ok = in.ground_truth == nullptr ||
                      in.ground_truth->Matches(r.frame, r.matched_frame, in.tolerance);
      (ok ? right : wrong).push_back(p);
    } else {
      kind_of(r.reason).points.push_back(p);
    }
  }
  SvgPlot plot("Loop-closure score per frame", "frame", "score β_j − T");
  plot.set_subtitle(StrFormat("%zu frames, %d scored (candidates older than the exclusion "
                           "window); a gap is a frame without a score",
                           results.size(), scored));
  plot.IncludeY(0.0);
  IncludeFrames(results, &plot);
  if (in.ground_truth != nullptr) {
    plot.AddXBands("ground truth: revisit",
                   FrameRuns(results, [&](const FrameResult& r) {
                     return in.ground_truth->has_references(r.frame);
                   }),
                   kRevisitBand);
  }
  plot.AddSeries("", std::move(trace), Line(kGrey, 1.0), "trace");
  // Only what is drawn has a legend entry.
  const char* accepted = ReasonName(Reason::kAccepted);
  for (Kind& k : kinds) {
    if (k.points.empty()) continue;
    const std::size_t n = k.points.size();
    plot.AddSeries(StrFormat("%s (%zu)", k.legend, n), std::move(k.points), k.style,
                   ReasonName(k.reason));
  }
  const std::size_t n_right = right.size(), n_wrong = wrong.size();
  if (n_right > 0) {
    plot.AddSeries(in.ground_truth ? StrFormat("accepted loop closure, correct (%zu)", n_right)
                                   : StrFormat("accepted loop closure (%zu)", n_right),
                   std::move(right), Markers(kGreen, Marker::kCircle, 4.0, true), accepted);
  }
  if (n_wrong > 0) {
    plot.AddSeries(StrFormat("accepted loop closure, wrong (%zu)", n_wrong), std::move(wrong),
                   Markers(kRed, Marker::kCross, 5.0, true), accepted);
  }
  SeriesStyle tau2 = Line(kOrange, 1.5);
  tau2.dash = "6 4";
  plot.AddHorizontalLine(StrFormat("τ2 = %g", in.tau2), in.tau2, tau2);
  return plot.Render();
}

std::string StoredPirfsSvg(const RunPlotInput& in) {
  const std::vector<FrameResult>& results = *in.results;
  std::vector<PlotPoint> stored;
  for (const FrameResult& r : results) {
    stored.push_back({static_cast<double>(r.frame), static_cast<double>(r.n_stored_pirfs)});
  }
  SvgPlot plot("Accumulated number of stored PIRFs", "frame", "stored PIRFs");
  if (results.empty()) {
    plot.set_subtitle("no frames");
  } else {
    plot.set_subtitle(StrFormat("at the end: %u PIRFs in %d locations (store capacity %u); a "
                             "loop closure discards its model",
                             results.back().n_stored_pirfs, results.back().n_locations,
                             in.pirf_capacity));
  }
  plot.IncludeY(0.0);
  IncludeFrames(results, &plot);
  plot.AddXBands("accepted loop closures",
                 FrameRuns(results, [](const FrameResult& r) {
                   return r.decision == Decision::kLoopClosure;
                 }),
                 kClosureBand);
  plot.AddSeries("stored PIRFs after the frame", std::move(stored), Line(kBlue, 2.0));
  return plot.Render();
}

Status WritePlotFiles(const std::string& dir, const RunPlotInput& in,
                      std::vector<std::string>* written) {
  PIRFNAV_TRY(MakeDirectory(dir));
  const auto write = [&](const char* name, const std::string& svg) -> Status {
    const std::string path = JoinPath(dir, name);
    PIRFNAV_TRY(WriteTextFile(path, svg));
    if (written) written->push_back(path);
    return Status::Ok();
  };
  if (in.ground_truth != nullptr) {
    PIRFNAV_TRY(write("precision_recall.svg", PrecisionRecallSvg(in)));
  }
  PIRFNAV_TRY(write("score_trace.svg", ScoreTraceSvg(in)));
  return write("stored_pirfs.svg", StoredPirfsSvg(in));
}

}  // namespace pirfnav
