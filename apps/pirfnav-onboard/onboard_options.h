// Command line of pirfnav-onboard (see PrintOnboardHelp / README.md).
#pragma once

#include <cstdio>

#include "pirfnav/core/config.h"
#include "pirfnav/core/status.h"

namespace pirfnav {

enum class SourceKind : unsigned char { kFile, kGenerated, kV4l2, kLibcamera };
const char* SourceKindName(SourceKind kind);  // "file", "generated", ...

// --source file:DIR | generated[:LAPS] | v4l2:/dev/videoN | libcamera[:ID]
struct SourceSpec {
  static constexpr int kMaxArg = 512;
  SourceKind kind = SourceKind::kGenerated;
  int laps = 2;            // generated
  char arg[kMaxArg] = {};  // file: DIR, v4l2: device, libcamera: index or id
};
// kInvalidArgument with a message naming what is wrong.
Status ParseSourceSpec(const char* text, SourceSpec* out);

struct OnboardOptions {
  SourceSpec source;
  bool have_source = false;
  long long max_frames = 0;     // 0: no limit
  double fps = 0.0;             // 0: file/generated as fast as processed
  double health_seconds = 5.0;  // 0: none
  int width = 640;              // generated and cameras
  int height = 480;
  bool size_given = false;
  int max_width = 2048;         // file: largest image (decode buffer)
  int max_height = 2048;
  int buffers = 4;              // camera buffers / requests
  int timeout_ms = 1000;        // camera wait per frame
  int threads = 0;              // cores to use; 0: every online core
  bool print_config = false;
  const char* load_map = nullptr;  // start from this saved map
  const char* save_map = nullptr;  // save the map here (atomically) ...
  long long save_every = 0;        // ... every N processed frames (0: at the end only)
};

void PrintOnboardHelp(std::FILE* out);

// Parses argv into *options and *config (--config FILE first, then
// --PARAM VALUE overrides in order) and checks every value, the config
// included (Validate). Returns -1 to go on, or the exit code to stop with:
// 0 after --help, kExitUsage (2) after a message on `err`.
int ParseOnboardArgs(int argc, char** argv, OnboardOptions* options, Config* config,
                     std::FILE* err);

}  // namespace pirfnav
