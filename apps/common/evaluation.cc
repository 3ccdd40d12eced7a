#include "evaluation.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "pirfnav/core/status.h"
#include "pirfnav/core/text_lines.h"

namespace pirfnav {

namespace {

// A line's fields: split at each ',' or TAB when it has one (CSV, TSV),
// else at runs of spaces; blanks around a field trimmed. Up to kMaxFields
// (a longer matrix row is an error, said by the caller).
constexpr int kMaxFields = 16384;

int SplitFields(char* text, char** fields) {
  const bool delimited = std::strpbrk(text, ",\t") != nullptr;
  int n = 0;
  char* p = text;
  for (;;) {
    while (*p == ' ') ++p;
    char* start = p;
    while (*p != '\0' && !(delimited ? (*p == ',' || *p == '\t') : *p == ' ')) ++p;
    char* end = p;
    while (end > start && (end[-1] == ' ' || end[-1] == '\t')) --end;
    const bool last = *p == '\0';
    *end = '\0';
    if (n == kMaxFields) return n + 1;
    fields[n++] = start;
    if (last) break;
    ++p;
    if (!delimited) {
      while (*p == ' ') ++p;
      if (*p == '\0') break;
    }
  }
  return n;
}

bool SameIgnoringCase(const char* a, const char* b) {
  for (; *a != '\0' && *b != '\0'; ++a, ++b) {
    if (std::tolower(static_cast<unsigned char>(*a)) != std::tolower(static_cast<unsigned char>(*b))) {
      return false;
    }
  }
  return *a == *b;
}

// A frame index: digits only, at most 10,000,000.
bool ParseIndex(const char* text, int* value) {
  if (*text == '\0') return false;
  long v = 0;
  for (const char* p = text; *p != '\0'; ++p) {
    if (*p < '0' || *p > '9') return false;
    v = v * 10 + (*p - '0');
    if (v > 10000000) return false;
  }
  *value = static_cast<int>(v);
  return true;
}

bool IsBit(const char* f) { return (f[0] == '0' || f[0] == '1') && f[1] == '\0'; }

// The offending text, shortened, for a message.
const char* Shown(const char* text, char (&buffer)[48]) {
  std::snprintf(buffer, sizeof buffer, "%s", text);
  if (std::strlen(text) >= sizeof buffer) std::memcpy(buffer + sizeof buffer - 4, "...", 4);
  return buffer;
}

}  // namespace

Status GroundTruth::Load(const char* path) {
  // The layout is told by the first line with content: a header
  // "query,reference" or a pair means pairs; a row of three or more 0/1
  // values means a matrix.
  enum class Layout { kUnknown, kPairs, kMatrix } layout = Layout::kUnknown;
  int columns = 0;  // of the matrix
  int rows = 0;
  // A matrix row of a few thousand frames is a long line.
  constexpr int kMaxLine = 2 * kMaxFields + 64;
  std::vector<char> line(kMaxLine + 3);
  std::vector<char*> field_store(kMaxFields);
  char** fields = field_store.data();
  char shown[48];
  char original[48];
  refs_.clear();
  const Status read = ForEachLongTextLine(path, "ground truth", line.data(), kMaxLine,
                                          [&](int line_no, char* text) {
    Shown(text, original);
    const int n = SplitFields(text, fields);
    if (layout == Layout::kUnknown) {
      if (n == 2 && SameIgnoringCase(fields[0], "query") && SameIgnoringCase(fields[1], "reference")) {
        layout = Layout::kPairs;
        return Status::Ok();
      }
      bool bits = n >= 3 && n <= kMaxFields;
      for (int k = 0; bits && k < n; ++k) bits = IsBit(fields[k]);
      layout = bits ? Layout::kMatrix : Layout::kPairs;
      columns = bits ? n : 0;
    }
    if (layout == Layout::kMatrix) {
      // Row = query, column = reference; only references before the query
      // are kept (a frame can only close a loop to an earlier one), so a
      // symmetric matrix reads as it is.
      if (n != columns) {
        return Status::Error(StatusCode::kDataLoss,
                             "ground truth %s:%d: a matrix row of %d values expected "
                             "(as the first row), found %d",
                             path, line_no, columns, n > kMaxFields ? kMaxFields : n);
      }
      for (int c = 0; c < n; ++c) {
        if (!IsBit(fields[c])) {
          return Status::Error(StatusCode::kDataLoss,
                               "ground truth %s:%d: matrix values are 0 or 1, found '%s' "
                               "in column %d",
                               path, line_no, Shown(fields[c], shown), c + 1);
        }
        if (fields[c][0] == '1' && c < rows) Add(rows, c);
      }
      ++rows;
      return Status::Ok();
    }
    int q = 0, r = 0;
    if (n != 2 || !ParseIndex(fields[0], &q) || !ParseIndex(fields[1], &r)) {
      return Status::Error(StatusCode::kDataLoss,
                           "ground truth %s:%d: expected 'query,reference' (two frame "
                           "indices, comma or tab between; or a 0/1 matrix from the first "
                           "line on), found '%s'",
                           path, line_no, original);
    }
    Add(q, r);
    return Status::Ok();
  });
  PIRFNAV_TRY(read);
  if (layout == Layout::kMatrix) {
    if (rows != columns) {
      return Status::Error(StatusCode::kDataLoss,
                           "ground truth %s: an N x N matrix expected (row = query), "
                           "found %d rows of %d values",
                           path, rows, columns);
    }
    if (static_cast<int>(refs_.size()) < rows) refs_.resize(static_cast<std::size_t>(rows));
  }
  return Status::Ok();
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
