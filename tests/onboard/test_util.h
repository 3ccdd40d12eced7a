// Shared by the onboard unit tests: a scripted processor (no SIFT), a fake
// camera that is unplugged and comes back, and reading a FILE*'s lines.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "onboard_loop.h"
#include "pirfnav/port/generated_source.h"

namespace onboard_test {

using namespace pirfnav;

// The stage's stand-in for SIFT: no keypoints, no allocation.
class NoFeatures final : public FrameDescriber {
 public:
  Result<int> Describe(const GrayImageView&, Descriptor*, ImagePoint*) const override {
    return 0;
  }
};

// A feature stage on one thread with NoFeatures: what the loop reads its
// frames through, without SIFT.
inline FeatureStage* ScriptedStage() {
  static NoFeatures none;
  static FeatureStage stage;
  Config config;
  config.max_keypoints = 16;
  if (!stage.Init(config, 1, &none).ok()) return nullptr;
  return &stage;
}

// Every 3rd frame a loop closure with frame index - 100, every 7th a bad
// image, else a new place; no allocation.
class ScriptedProcessor final : public FrameProcessor {
 public:
  Status Process(int frame_index, const FeatureSlot& frame, FrameResult* r) override {
    *r = FrameResult{};
    r->frame = frame_index;
    (void)frame;
    if (frame_index % 7 == 6) {
      r->decision = Decision::kBadImage;
      r->reason = Reason::kNotEnoughPirfs;
    } else if (frame_index % 3 == 2) {
      r->decision = Decision::kLoopClosure;
      r->reason = Reason::kAccepted;
      r->store = StoreOutcome::kDiscarded;
      r->matched_frame = frame_index - 100;
      r->matched_location = 1;
      r->has_score = true;
      r->score = 4.25;
    } else {
      r->decision = Decision::kNewPlace;
      r->reason = Reason::kRejectedByTau2;
      r->store = StoreOutcome::kAdded;
      ++locations_;
      r->n_locations = locations_;
      r->n_pirf = 100;
    }
    ++calls;
    return Status::Ok();
  }
  StoreFill fill() const override {
    return {locations_, 4000, static_cast<std::uint64_t>(locations_) * 100, 120000};
  }
  int calls = 0;

 private:
  int locations_ = 0;
};

// Frames from a small generated sequence; after `lose_after` frames the
// camera is "unplugged" (Next: kUnavailable, lost() true) and Reopen()
// fails `failed_reopens` times before it is back.
class FakeCamera final : public FrameSource, public SourceControl {
 public:
  FakeCamera(int lose_after, int failed_reopens, int total)
      : lose_after_(lose_after), failed_reopens_(failed_reopens), total_(total) {
    GeneratedSequenceOptions o;
    o.width = 64;
    o.height = 48;
    o.step_px = 8;
    o.laps = 100;
    (void)gen_.Open(o);
  }
  std::uint64_t dropped() const override { return 7; }
  bool lost() const override { return lost_; }
  Status Reopen() override {
    ++reopen_calls;
    if (reopen_calls <= failed_reopens_) {
      return Status::Error(StatusCode::kNotFound, "fake: still unplugged");
    }
    lost_ = false;
    return Status::Ok();
  }
  int reopen_calls = 0;

 private:
  Status DoNext(Frame* frame) override {
    if (lost_) return Status::Error(StatusCode::kUnavailable, "fake: device lost");
    if (served_ == total_) return Status::Error(StatusCode::kOutOfRange, "end");
    if (served_ == lose_after_ && !was_lost_) {
      lost_ = was_lost_ = true;
      return Status::Error(StatusCode::kUnavailable, "fake: device lost (ENODEV)");
    }
    ++served_;
    return gen_.Next(frame);
  }
  GeneratedSource gen_;
  int lose_after_, failed_reopens_, total_;
  int served_ = 0;
  bool lost_ = false;
  bool was_lost_ = false;
};

inline std::vector<std::string> ReadLines(std::FILE* f) {
  std::vector<std::string> lines;
  std::rewind(f);
  std::string cur;
  for (int c; (c = std::fgetc(f)) != EOF;) {
    if (c == '\n') {
      lines.push_back(cur);
      cur.clear();
    } else {
      cur += static_cast<char>(c);
    }
  }
  if (!cur.empty()) lines.push_back(cur);  // an unterminated last line
  return lines;
}

}  // namespace onboard_test
