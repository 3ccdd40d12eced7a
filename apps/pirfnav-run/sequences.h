// pirfnav-run over several sequences in one run (thesis 4.4: datasets
// combined into one stream, the robot carried elsewhere without warning;
// docs/kidnapped.md).
//
// The sequences are read one after the other as one stream: frame i of
// sequence k is frame offset(k) + i of the run, and the core is never told
// where one ends (an unannounced jump, the kidnapped robot). Ground truth is
// combined the same way: each sequence's own file shifted by its offset,
// or, for generated sequences over one world, computed across them. After
// the run, each jump is scored: false closures across it, and how many
// frames pass before the first right closure.
//
// Offline tooling (an app), so it may allocate.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "evaluation.h"
#include "pirfnav/core/status.h"
#include "pirfnav/decision/frame_result.h"
#include "pirfnav/port/frame_source.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav {

// Several frame sources as one. Each must know its size and outlive the
// chain; Next() hands out their frames in order with the index shifted.
class SequenceChain final : public FrameSource {
 public:
  // `label` names the sequence in messages and in the table of offsets.
  Status Add(FrameSource* source, std::string label);

  int count() const { return static_cast<int>(parts_.size()); }
  int offset(int k) const { return parts_[static_cast<std::size_t>(k)].offset; }
  int length(int k) const { return parts_[static_cast<std::size_t>(k)].length; }
  const std::string& label(int k) const { return parts_[static_cast<std::size_t>(k)].label; }
  // The sequence stream frame `frame` belongs to, or -1 outside the stream.
  int SequenceOf(int frame) const;

  // Next() goes on with the first sequence that has frames at or after
  // `frame`: the sequences before it are not read at all (their files are
  // not decoded). Frames before `frame` inside that sequence are still
  // handed out (the caller skips them). Call before the first Next().
  void SkipSequencesBefore(int frame);

  // "sequence K: frames A..B (N) LABEL" lines, one per sequence.
  void PrintTable(std::FILE* out) const;

 private:
  Status DoNext(Frame* frame) override;
  int DoSize() const override;

  struct Part {
    FrameSource* source;
    std::string label;
    int offset;
    int length;
  };
  std::vector<Part> parts_;
  std::size_t current_ = 0;
};

// Adds `part` (one sequence's ground truth, in its own 0-based numbering)
// to `into`, every query and reference shifted by `offset`. A query at or
// beyond `length` would land in the next sequence: kInvalidArgument
// naming `name`.
Status AddShiftedTruth(const GroundTruth& part, int offset, int length, const char* name,
                       GroundTruth* into);

// Generated sequences run one after another, sources[k] from frame
// offsets[k]: the ground truth of the whole stream at tolerance_px. Each
// frame's references: its own sequence's (GeneratedSource::References)
// and every earlier sequence's over the same world
// (GeneratedSource::CrossReferences), in stream numbering.
Status AddGeneratedTruth(const std::vector<const GeneratedSource*>& sources,
                         const std::vector<int>& offsets, double tolerance_px,
                         GroundTruth* into);

// The same as "query,reference" CSV lines after a '#' header labelling the
// stream generated and naming each sequence's frames, start and session.
// With one sequence: exactly GeneratedSource::WriteGroundTruthCsv.
Status WriteGeneratedTruthCsv(std::FILE* file, const std::vector<const GeneratedSource*>& sources,
                              const std::vector<int>& offsets, double tolerance_px);

// What happened at the start of sequence k >= 1 (the jump into it).
struct JumpReport {
  int sequence = 0;
  int first_frame = 0;    // stream index of its first frame
  int first_query = -1;   // first of its frames with a ground-truth reference
  int first_right = -1;   // first right closure (true positive) in it, or -1
  // first_right - first_frame + 1: the closure came on this frame after
  // the jump (1 = the very first frame); -1 without one.
  int frames_to_right = -1;
  // first_right - first_query + 1: the same counted from the first frame
  // that could close (a jump into new territory has none at first); -1
  // without a right closure.
  int query_to_right = -1;
  int wrong_before_right = 0;  // false closures before first_right (or in all of it)
  Metrics window;         // its first `window` frames
  Metrics whole;          // all its processed frames
};

// One report per sequence k >= 1 whose first frame was processed.
std::vector<JumpReport> ReportJumps(const SequenceChain& chain,
                                    const std::vector<FrameResult>& results,
                                    const GroundTruth& gt, int tolerance,
                                    const GroundTruth* near_miss, int window);

// A table and one "jump: key=value ..." line per jump (for scripts).
void PrintJumps(std::FILE* out, const std::vector<JumpReport>& jumps, int window);

}  // namespace pirfnav
