#include "sequences.h"

#include <algorithm>
#include <utility>

namespace pirfnav {

Status SequenceChain::Add(FrameSource* source, std::string label) {
  const int n = source->size();
  if (n < 0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "sequence %s: its number of frames is not known", label.c_str());
  }
  const int offset = parts_.empty() ? 0 : parts_.back().offset + parts_.back().length;
  if (n > 1000000000 - offset) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "sequence %s: the stream would exceed 10^9 frames", label.c_str());
  }
  parts_.push_back(Part{source, std::move(label), offset, n});
  return Status::Ok();
}

int SequenceChain::SequenceOf(int frame) const {
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    if (frame >= parts_[k].offset && frame < parts_[k].offset + parts_[k].length) {
      return static_cast<int>(k);
    }
  }
  return -1;
}

void SequenceChain::SkipSequencesBefore(int frame) {
  while (current_ < parts_.size() &&
         parts_[current_].offset + parts_[current_].length <= frame) {
    ++current_;
  }
}

void SequenceChain::PrintTable(std::FILE* out) const {
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const Part& p = parts_[k];
    std::fprintf(out, "  sequence %zu: frames %d..%d (%d) %s\n", k, p.offset,
                 p.offset + p.length - 1, p.length, p.label.c_str());
  }
}

Status SequenceChain::DoNext(Frame* frame) {
  while (current_ < parts_.size()) {
    const Part& p = parts_[current_];
    Status s = p.source->Next(frame);
    if (s.code() == StatusCode::kOutOfRange) {
      ++current_;
      continue;
    }
    // A bad frame too: its index is where it stands in the stream.
    frame->index += p.offset;
    return s;
  }
  return Status::Error(StatusCode::kOutOfRange, "end of the %zu sequences", parts_.size());
}

int SequenceChain::DoSize() const {
  return parts_.empty() ? 0 : parts_.back().offset + parts_.back().length;
}

Status AddShiftedTruth(const GroundTruth& part, int offset, int length, const char* name,
                       GroundTruth* into) {
  for (int q = 0; q <= part.max_frame(); ++q) {
    const std::vector<int>& refs = part.references(q);
    if (refs.empty()) continue;
    if (q >= length) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s: query frame %d, but its sequence has %d frames (a "
                           "per-sequence ground truth numbers its own frames from 0)",
                           name, q, length);
    }
    for (int r : refs) into->Add(q + offset, r + offset);
  }
  return Status::Ok();
}

namespace {

// Calls add(query, reference) in stream numbering for every pair, in
// query order: own references first, then earlier sequences'.
template <typename Add>
Status VisitGeneratedTruth(const std::vector<const GeneratedSource*>& sources,
                           const std::vector<int>& offsets, double tolerance_px, Add&& add) {
  if (sources.size() != offsets.size()) {
    return Status::Error(StatusCode::kInvalidArgument, "generated truth: %zu sources, %zu offsets",
                         sources.size(), offsets.size());
  }
  std::vector<int> refs(64);
  auto fetch = [&refs](auto&& call) -> Result<int> {
    Result<int> n = call(refs.data(), static_cast<int>(refs.size()));
    if (n.ok() && n.value() > static_cast<int>(refs.size())) {
      refs.resize(static_cast<std::size_t>(n.value()));
      n = call(refs.data(), static_cast<int>(refs.size()));
    }
    return n;
  };
  for (std::size_t k = 0; k < sources.size(); ++k) {
    const GeneratedSource& s = *sources[k];
    for (int q = 0; q < s.size(); ++q) {
      Result<int> n = fetch([&](int* out, int cap) {
        return s.References(q, tolerance_px, out, cap);
      });
      if (!n.ok()) return n.status();
      for (int i = 0; i < n.value(); ++i) {
        add(offsets[k] + q, offsets[k] + refs[static_cast<std::size_t>(i)]);
      }
      for (std::size_t m = 0; m < k; ++m) {
        Result<int> c = fetch([&](int* out, int cap) {
          return s.CrossReferences(*sources[m], q, tolerance_px, out, cap);
        });
        if (!c.ok()) return c.status();
        for (int i = 0; i < c.value(); ++i) {
          add(offsets[k] + q, offsets[m] + refs[static_cast<std::size_t>(i)]);
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace

Status AddGeneratedTruth(const std::vector<const GeneratedSource*>& sources,
                         const std::vector<int>& offsets, double tolerance_px,
                         GroundTruth* into) {
  return VisitGeneratedTruth(sources, offsets, tolerance_px,
                             [into](int q, int r) { into->Add(q, r); });
}

Status WriteGeneratedTruthCsv(std::FILE* file, const std::vector<const GeneratedSource*>& sources,
                              const std::vector<int>& offsets, double tolerance_px) {
  if (sources.size() == 1 && offsets.size() == 1 && offsets[0] == 0) {
    return sources[0]->WriteGroundTruthCsv(file, tolerance_px);
  }
  std::fprintf(file,
               "# pirfnav GENERATED stream of %zu sequences (synthetic world, not a real "
               "dataset), one after another with nothing marking the jumps\n",
               sources.size());
  for (std::size_t k = 0; k < sources.size() && k < offsets.size(); ++k) {
    const GeneratedSequenceOptions& o = sources[k]->options();
    std::fprintf(file,
                 "# sequence %zu: frames [%d,%d) seed=%llu start_place=%d session=%d laps=%d "
                 "frames_per_lap=%d new_territory_frames=%d width=%d height=%d step_px=%d\n",
                 k, offsets[k], offsets[k] + sources[k]->size(),
                 static_cast<unsigned long long>(o.seed), sources[k]->start_place(), o.session,
                 o.laps, o.frames_per_lap, o.new_territory_frames, o.width, o.height, o.step_px);
  }
  std::fprintf(file,
               "# a query refers to an earlier frame of any sequence whose camera position is "
               "within tolerance_px=%g (same world); frames not listed have no reference\n"
               "# query,reference (0-based frame indices of the stream)\n",
               tolerance_px);
  PIRFNAV_TRY(VisitGeneratedTruth(sources, offsets, tolerance_px,
                                  [file](int q, int r) { std::fprintf(file, "%d,%d\n", q, r); }));
  if (std::fflush(file) != 0 || std::ferror(file)) {
    return Status::Error(StatusCode::kInternal, "writing the generated ground truth failed");
  }
  return Status::Ok();
}

std::vector<JumpReport> ReportJumps(const SequenceChain& chain,
                                    const std::vector<FrameResult>& results,
                                    const GroundTruth& gt, int tolerance,
                                    const GroundTruth* near_miss, int window) {
  std::vector<JumpReport> jumps;
  for (int k = 1; k < chain.count(); ++k) {
    const int begin = chain.offset(k), end = begin + chain.length(k);
    JumpReport j;
    j.sequence = k;
    j.first_frame = begin;
    bool seen_first = false;
    for (const FrameResult& r : results) {
      if (r.frame < begin || r.frame >= end) continue;
      seen_first = seen_first || r.frame == begin;
      const bool in_window = r.frame < begin + window;
      const bool query = gt.has_references(r.frame);
      if (query && j.first_query < 0) j.first_query = r.frame;
      j.whole.queries += query;
      if (in_window) j.window.queries += query;
      if (r.decision != Decision::kLoopClosure) continue;
      int* counter = nullptr;
      int* window_counter = nullptr;
      if (gt.Matches(r.frame, r.matched_frame, tolerance)) {
        counter = &j.whole.true_positives;
        window_counter = &j.window.true_positives;
        if (j.first_right < 0) j.first_right = r.frame;
      } else if (near_miss != nullptr && near_miss->Matches(r.frame, r.matched_frame, tolerance)) {
        counter = &j.whole.near_misses;
        window_counter = &j.window.near_misses;
      } else {
        counter = &j.whole.false_positives;
        window_counter = &j.window.false_positives;
        if (j.first_right < 0) ++j.wrong_before_right;
      }
      ++*counter;
      if (in_window) ++*window_counter;
    }
    if (!seen_first) continue;  // the run did not cross this jump
    if (j.first_right >= 0) {
      j.frames_to_right = j.first_right - begin + 1;
      j.query_to_right = j.first_right - j.first_query + 1;
    }
    jumps.push_back(j);
  }
  return jumps;
}

void PrintJumps(std::FILE* out, const std::vector<JumpReport>& jumps, int window) {
  if (jumps.empty()) return;
  std::fprintf(out,
               "jumps (the core is not told; a closure is right or wrong by the combined "
               "ground truth):\n"
               "  seq  first  1st query  1st right  frames to it  wrong before it  "
               "first %d: TP FP precision  whole: TP FP precision recall\n",
               window);
  for (const JumpReport& j : jumps) {
    std::fprintf(out, "  %3d %6d %10d %10d %13d %16d  %13d %2d %9.3f  %10d %2d %9.3f %6.3f\n",
                 j.sequence, j.first_frame, j.first_query, j.first_right, j.frames_to_right,
                 j.wrong_before_right, j.window.true_positives, j.window.false_positives,
                 j.window.precision(), j.whole.true_positives, j.whole.false_positives,
                 j.whole.precision(), j.whole.recall());
  }
  for (const JumpReport& j : jumps) {
    std::fprintf(out,
                 "jump: sequence=%d frame=%d first_query=%d first_right=%d frames_to_right=%d "
                 "wrong_before_right=%d window=%d window_tp=%d window_fp=%d window_near=%d "
                 "window_precision=%.4f tp=%d fp=%d near=%d queries=%d precision=%.4f "
                 "recall=%.4f query_to_right=%d\n",
                 j.sequence, j.first_frame, j.first_query, j.first_right, j.frames_to_right,
                 j.wrong_before_right, window, j.window.true_positives, j.window.false_positives,
                 j.window.near_misses, j.window.precision(), j.whole.true_positives,
                 j.whole.false_positives, j.whole.near_misses, j.whole.queries,
                 j.whole.precision(), j.whole.recall(), j.query_to_right);
  }
}

}  // namespace pirfnav
