// Mode (d): --callgrind, instrumented core frames (see bench_callgrind.h).
#include "bench_callgrind.h"

#include <cstdio>
#include <memory>
#include <string>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define PIRFNAV_HAVE_CALLGRIND 1
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#define CALLGRIND_ZERO_STATS
#endif

#include "bench_common.h"
#include "bench_distractors.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav::bench {

int RunCallgrind(const Options& o, const Config& config) {
  // Frames: the sample if present, else the generated sequence.
  const std::string frames_dir = o.data_dir + "/rtabmap-samples/frames";
  FileSource files;
  GeneratedSource generated;
  FrameSource* source = nullptr;
  if (IsDirectory(frames_dir) && files.Open(frames_dir.c_str(), {}).ok()) {
    source = &files;
  } else {
    GeneratedSequenceOptions go;
    if (!generated.Open(go).ok()) return 1;
    source = &generated;
  }
  SequenceRun run;
  Status s = RunSequence(source, config, true, 0, o.callgrind_frames, &run);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-bench: %s\n", s.message());
    return 1;
  }
  Places pool = run.sift;
  double angle = 0;
  const Places distractors = MakeDistractors(pool, 100000, o.pirfs_per_location,
                                             o.noise, o.seed, &angle);
  auto core = std::make_unique<PirfNav>();
  if (!core->Init(config).ok()) return 1;
  for (std::size_t i = 0; i < distractors.size(); ++i) {
    if (!core->AddLocation(static_cast<int>(i), distractors[i].data(),
                           static_cast<int>(distractors[i].size())).ok()) {
      return 1;
    }
  }
  const int offset = static_cast<int>(distractors.size()) + 100;
  int processed = 0;
  CALLGRIND_ZERO_STATS;
  CALLGRIND_START_INSTRUMENTATION;
  for (std::size_t f = 0; f < run.sift.size(); ++f) {
    FrameResult r;
    if (core->ProcessFrame(offset + static_cast<int>(f), run.sift[f].data(),
                           run.points[f].data(), static_cast<int>(run.sift[f].size()),
                           run.widths[f], run.verify(f), &r).ok()) {
      ++processed;
    }
  }
  CALLGRIND_STOP_INSTRUMENTATION;
  std::printf("callgrind: %d frames through the core against %u stored PIRFs "
              "(%d locations); divide the instrumented Ir by %d\n",
              processed, core->map().stored_pirfs(), core->map().size(),
              processed);
#ifndef PIRFNAV_HAVE_CALLGRIND
  std::printf("callgrind: built without valgrind/callgrind.h: run with "
              "--toggle-collect='pirfnav::PirfNav::ProcessFrame*' instead\n");
#endif
  return 0;
}

}  // namespace pirfnav::bench
