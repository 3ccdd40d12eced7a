#include "evaluation.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

#include "pirfnav/core/text_lines.h"

namespace pirfnav {

namespace {

// "query,reference", letter case and blanks ignored.
bool IsHeaderLine(const char* text) {
  static const char kHeader[] = "query,reference";
  const char* h = kHeader;
  for (const char* p = text; *p != '\0'; ++p) {
    if (*p == ' ' || *p == '\t') continue;
    if (*h == '\0' ||
        std::tolower(static_cast<unsigned char>(*p)) != static_cast<unsigned char>(*h)) {
      return false;
    }
    ++h;
  }
  return *h == '\0';
}

}  // namespace

Status GroundTruth::Load(const char* path) {
  bool first = true;
  return ForEachTextLine(path, "ground truth", [&](int line_no, char* text) {
    const bool header_allowed = first;
    first = false;
    if (header_allowed && IsHeaderLine(text)) return Status::Ok();
    char* end = nullptr;
    const long q = std::strtol(text, &end, 10);
    if (end == text || *end != ',') {
      return Status::Error(StatusCode::kDataLoss,
                           "ground truth %s:%d: expected 'query,reference'",
                           path, line_no);
    }
    const char* r_text = end + 1;
    const long r = std::strtol(r_text, &end, 10);
    if (end == r_text || q < 0 || r < 0 || q > 10000000 || r > 10000000) {
      return Status::Error(StatusCode::kDataLoss,
                           "ground truth %s:%d: bad frame index", path, line_no);
    }
    Add(static_cast<int>(q), static_cast<int>(r));
    return Status::Ok();
  });
}

void GroundTruth::Add(int query, int reference) {
  if (query >= static_cast<int>(refs_.size())) refs_.resize(query + 1);
  refs_[query].push_back(reference);
}

const std::vector<int>& GroundTruth::references(int query) const {
  static const std::vector<int> kNone;
  if (query < 0 || query >= static_cast<int>(refs_.size())) return kNone;
  return refs_[query];
}

bool GroundTruth::Matches(int query, int reported, int tolerance) const {
  for (int r : references(query)) {
    if (std::abs(r - reported) <= tolerance) return true;
  }
  return false;
}

Outcome ToOutcome(const FrameResult& r) {
  Outcome o;
  o.frame = r.frame;
  o.reported = r.decision == Decision::kLoopClosure ? r.matched_frame : -1;
  o.in_sweep = r.in_sweep;
  // candidate_frame is the frame the decision reports when it accepts.
  o.candidate = r.candidate_frame;
  o.score = r.score;
  return o;
}

std::vector<Outcome> OutcomesOf(const std::vector<FrameResult>& results,
                                const std::vector<int>& skipped_frames) {
  std::vector<Outcome> outcomes;
  outcomes.reserve(results.size() + skipped_frames.size());
  for (const FrameResult& r : results) outcomes.push_back(ToOutcome(r));
  for (int frame : skipped_frames) {
    Outcome o;
    o.frame = frame;
    outcomes.push_back(o);
  }
  return outcomes;
}

namespace {

// One positive report (query -> reported frame) into m.
void Count(const GroundTruth& gt, const GroundTruth* near_miss, int tolerance,
           int query, int reported, Metrics* m) {
  if (gt.Matches(query, reported, tolerance)) {
    ++m->true_positives;
  } else if (near_miss != nullptr && near_miss->Matches(query, reported, tolerance)) {
    ++m->near_misses;
  } else {
    ++m->false_positives;
  }
}

}  // namespace

Metrics Evaluate(const std::vector<Outcome>& outcomes, const GroundTruth& gt,
                 int tolerance, const GroundTruth* near_miss) {
  Metrics m;
  for (const Outcome& o : outcomes) {
    if (gt.has_references(o.frame)) ++m.queries;
    if (o.reported < 0) continue;
    Count(gt, near_miss, tolerance, o.frame, o.reported, &m);
  }
  return m;
}

std::vector<SweepPoint> SweepScore(const std::vector<Outcome>& outcomes,
                                   const GroundTruth& gt, int tolerance,
                                   const GroundTruth* near_miss) {
  std::vector<double> thresholds;
  for (const Outcome& o : outcomes) {
    if (o.in_sweep) thresholds.push_back(o.score);
  }
  std::sort(thresholds.begin(), thresholds.end());
  thresholds.erase(std::unique(thresholds.begin(), thresholds.end()),
                   thresholds.end());
  std::vector<SweepPoint> sweep;
  // Each threshold just below a score admits that score.
  for (double t : thresholds) {
    SweepPoint p;
    p.threshold = t;
    for (const Outcome& o : outcomes) {
      if (gt.has_references(o.frame)) ++p.metrics.queries;
      if (!o.in_sweep || o.score < t) continue;
      Count(gt, near_miss, tolerance, o.frame, o.candidate, &p.metrics);
    }
    sweep.push_back(p);
  }
  return sweep;
}

double BestRecallAtFullPrecision(const std::vector<SweepPoint>& sweep,
                                 double* threshold) {
  double best = 0.0;
  for (const SweepPoint& p : sweep) {
    if (p.metrics.false_positives == 0 && p.metrics.recall() > best) {
      best = p.metrics.recall();
      if (threshold) *threshold = p.threshold;
    }
  }
  return best;
}

double PrecisionRecallAuc(const std::vector<SweepPoint>& sweep) {
  // Highest threshold first: recall grows (never shrinks) along the walk.
  double auc = 0.0;
  double previous_recall = 0.0;
  for (auto it = sweep.rbegin(); it != sweep.rend(); ++it) {
    const double recall = it->metrics.recall();
    if (recall > previous_recall) {
      auc += (recall - previous_recall) * it->metrics.precision();
      previous_recall = recall;
    }
  }
  return auc;
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] * (1.0 - frac) + values[hi] * frac;
}

double Median(std::vector<double> values) { return Percentile(std::move(values), 0.5); }

}  // namespace pirfnav
