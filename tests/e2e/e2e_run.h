// The loop both end-to-end tests run: every frame of a source through a
// default-config Pipeline, one Outcome per frame. Any error fails the run.
#pragma once

#include <vector>

#include "evaluation.h"
#include "pirfnav/pipeline.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav {

// Calls on_result(frame, result) for every processed frame (may be empty).
// profile: a Config profile applied to the defaults (nullptr: none).
template <typename OnResult>
Status RunDefaultPipeline(FrameSource* source, std::vector<Outcome>* outcomes,
                          OnResult&& on_result, const char* profile = nullptr) {
  SetFeatureThreads(1);
  Config config;
  if (profile != nullptr) PIRFNAV_TRY(ApplyProfile(&config, profile));
  Pipeline pipeline;
  PIRFNAV_TRY(pipeline.Init(config));
  for (;;) {
    Frame frame;
    Status s = source->Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) return Status::Ok();
    PIRFNAV_TRY(s);
    FrameResult r;
    PIRFNAV_TRY(pipeline.Process(frame.index, frame.image, &r));
    outcomes->push_back(ToOutcome(r));
    on_result(frame, r);
  }
}

}  // namespace pirfnav
