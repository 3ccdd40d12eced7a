#include "onboard_options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "app_args.h"
#include "onboard_loop.h"

namespace pirfnav {
namespace {

bool StartsWith(const char* s, const char* prefix, const char** rest) {
  const std::size_t n = std::strlen(prefix);
  if (std::strncmp(s, prefix, n) != 0) return false;
  *rest = s + n;
  return true;
}

Status CopyArg(const char* kind, const char* value, SourceSpec* out) {
  const std::size_t n = std::strlen(value);
  if (n >= SourceSpec::kMaxArg) {
    return Status::Error(StatusCode::kInvalidArgument, "--source %s: argument too long", kind);
  }
  std::memcpy(out->arg, value, n + 1);
  return Status::Ok();
}

}  // namespace

const char* SourceKindName(SourceKind kind) {
  switch (kind) {
    case SourceKind::kFile: return "file";
    case SourceKind::kGenerated: return "generated";
    case SourceKind::kV4l2: return "v4l2";
    case SourceKind::kLibcamera: return "libcamera";
  }
  return "?";
}

Status ParseSourceSpec(const char* text, SourceSpec* out) {
  *out = SourceSpec{};
  const char* rest = nullptr;
  if (text == nullptr || *text == '\0') {
    return Status::Error(StatusCode::kInvalidArgument, "--source is empty");
  }
  if (StartsWith(text, "file:", &rest)) {
    out->kind = SourceKind::kFile;
    if (*rest == '\0') {
      return Status::Error(StatusCode::kInvalidArgument, "--source file: needs a folder (file:DIR)");
    }
    return CopyArg("file", rest, out);
  }
  if (std::strcmp(text, "generated") == 0) {
    out->kind = SourceKind::kGenerated;
    return Status::Ok();
  }
  if (StartsWith(text, "generated:", &rest)) {
    out->kind = SourceKind::kGenerated;
    if (!ParseIntArg(rest, 1, 1000000, &out->laps)) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "--source generated:LAPS: LAPS must be an integer in [1, 1000000], "
                           "got '%.40s'",
                           rest);
    }
    return Status::Ok();
  }
  if (StartsWith(text, "v4l2:", &rest)) {
    out->kind = SourceKind::kV4l2;
    if (*rest == '\0') {
      return Status::Error(StatusCode::kInvalidArgument,
                           "--source v4l2: needs a device (v4l2:/dev/videoN)");
    }
    return CopyArg("v4l2", rest, out);
  }
  if (std::strcmp(text, "libcamera") == 0) {
    out->kind = SourceKind::kLibcamera;
    return Status::Ok();
  }
  if (StartsWith(text, "libcamera:", &rest)) {
    out->kind = SourceKind::kLibcamera;
    return CopyArg("libcamera", rest, out);
  }
  return Status::Error(StatusCode::kInvalidArgument,
                       "--source '%.60s': expected file:DIR, generated[:LAPS], "
                       "v4l2:/dev/videoN or libcamera[:ID]",
                       text);
}

void PrintOnboardHelp(std::FILE* out) {
  std::fprintf(out,
      "usage: pirfnav-onboard --source SPEC [options] [--PARAM VALUE ...]\n"
      "\n"
      "Runs PIRF-Nav loop-closure detection on a live (or paced) source with\n"
      "all memory taken at start, and writes one JSON object per line on\n"
      "stdout: the memory budget first, then new_place, loop_closure,\n"
      "bad_frame, camera_lost, camera_back, health and a final summary.\n"
      "\n"
      "--source SPEC\n"
      "  file:DIR            images in DIR (.pgm .ppm .jpg .png, natural order)\n"
      "  generated[:LAPS]    synthetic route with known revisits (default 2 laps)\n"
      "  v4l2:/dev/videoN    a V4L2 camera (reopened with backoff when unplugged)\n"
      "  libcamera[:ID]      a libcamera camera by index (default 0) or id\n"
      "options:\n"
      "  --profile NAME         starting parameters: realtime (default: SIFT at\n"
      "                         half size, PIRF index) or thesis (docs/speed.md)\n"
      "  --config FILE          'name = value' lines for any parameter below\n"
      "  --max-frames N         stop after N frames (default 0: no limit)\n"
      "  --fps F                file/generated: emit frames at F fps from a\n"
      "                         producer thread; when processing lags the newest\n"
      "                         frame wins and the others are dropped and counted.\n"
      "                         v4l2: frame rate asked of the driver\n"
      "  --health-seconds S     health line every S seconds (default 5; 0: none)\n"
      "  --width W --height H   generated frame size, or the size asked of a\n"
      "                         camera (default 640x480)\n"
      "  --max-width W --max-height H  file: largest image accepted (default 2048)\n"
      "  --buffers N            camera buffers (v4l2 [2,32], libcamera [3,16]; 4)\n"
      "  --timeout-ms MS        camera wait per frame (default 1000)\n"
      "  --threads N            cores to use (default: every online core): N\n"
      "                         feature workers read and describe frames, a frame\n"
      "                         each, beside the core; 1: one thread. The same\n"
      "                         decisions for any N\n"
      "  --load-map FILE        start from a saved map (made with the same\n"
      "                         config); frame indices continue after its last\n"
      "  --save-map FILE        save the map to FILE (atomically: FILE.tmp,\n"
      "                         fsync, rename) when the loop ends, signals\n"
      "                         included, and every --save-every frames\n"
      "  --save-every N         also save every N processed frames (needs\n"
      "                         --save-map; default 0: at the end only)\n"
      "  --print-config         print the effective parameters and exit\n"
      "  --help                 this text\n"
      "\n"
      "Stops cleanly on SIGINT/SIGTERM (after the frame in progress), saves the\n"
      "map if --save-map is given, and writes the summary line.\n"
      "\n"
      "exit codes: 0 ok (end of source, --max-frames, or a signal);\n"
      "1 runtime failure (init, a fatal source error, output not writable);\n"
      "2 bad command line, parameter value or config file;\n"
      "3 the source cannot be opened at start (missing folder or device, no\n"
      "camera, busy, built without that backend);\n"
      "4 --load-map refused: missing, truncated, corrupt, foreign version or\n"
      "saved with another config (the message says which).\n"
      "A failed save at the end makes the exit code 1.\n"
      "\n"
      "parameters (--NAME VALUE):\n");
  PrintConfigFields(out, false);
}

int ParseOnboardArgs(int argc, char** argv, OnboardOptions* o, Config* config,
                     std::FILE* err) {
  *o = OnboardOptions{};
  bool max_size_given = false;
  const AppFlag flags[] = {{"--print-config", &o->print_config}};
  AppArgsSpec spec;
  spec.app = "pirfnav-onboard";
  // realtime unless told: this app serves live cameras.
  spec.default_profile = "realtime";
  spec.print_help = PrintOnboardHelp;
  spec.flags = flags;
  spec.flag_count = 1;
  spec.err = err;
  const ArgsOutcome outcome = WalkAppArgs(spec, argc, argv, config,
                                          [&](const char* a, const char* v) {
    bool ok = true;
    if (!std::strcmp(a, "--source")) {
      const Status s = ParseSourceSpec(v, &o->source);
      if (!s.ok()) {
        std::fprintf(err, "pirfnav-onboard: %s\n", s.message());
        return ArgUse::kFailed;
      }
      o->have_source = true;
    } else if (!std::strcmp(a, "--max-frames")) {
      ok = ParseIntArg(v, 0, 1000000000000LL, &o->max_frames);
    } else if (!std::strcmp(a, "--fps")) {
      ok = ParseDoubleArg(v, 0.0, 1000.0, &o->fps) && o->fps > 0.0;
    } else if (!std::strcmp(a, "--health-seconds")) {
      ok = ParseDoubleArg(v, 0.0, 86400.0, &o->health_seconds);
    } else if (!std::strcmp(a, "--width")) {
      ok = ParseIntArg(v, 16, 16384, &o->width);
      o->size_given = true;
    } else if (!std::strcmp(a, "--height")) {
      ok = ParseIntArg(v, 16, 16384, &o->height);
      o->size_given = true;
    } else if (!std::strcmp(a, "--max-width")) {
      ok = ParseIntArg(v, 16, 16384, &o->max_width);
      max_size_given = true;
    } else if (!std::strcmp(a, "--max-height")) {
      ok = ParseIntArg(v, 16, 16384, &o->max_height);
      max_size_given = true;
    } else if (!std::strcmp(a, "--buffers")) {
      ok = ParseIntArg(v, 2, 32, &o->buffers);
    } else if (!std::strcmp(a, "--timeout-ms")) {
      ok = ParseIntArg(v, 1, 3600000, &o->timeout_ms);
    } else if (!std::strcmp(a, "--threads")) {
      ok = ParseIntArg(v, 1, 64, &o->threads);
    } else if (!std::strcmp(a, "--load-map")) {
      o->load_map = v;
    } else if (!std::strcmp(a, "--save-map")) {
      o->save_map = v;
    } else if (!std::strcmp(a, "--save-every")) {
      ok = ParseIntArg(v, 0, 1000000000000LL, &o->save_every);
    } else {
      return ArgUse::kUnknown;
    }
    return ok ? ArgUse::kTaken : ArgUse::kBadValue;
  });
  switch (outcome) {
    case ArgsOutcome::kContinue: break;
    case ArgsOutcome::kHelpShown: return kExitOk;
    case ArgsOutcome::kUsageError:
    case ArgsOutcome::kConfigMissing: return kExitUsage;  // documented: config errors are usage
  }
  const Status valid = Validate(*config);
  if (!valid.ok()) {
    std::fprintf(err, "pirfnav-onboard: %s\n", valid.message());
    return kExitUsage;
  }
  if (o->print_config) return -1;
  if (!o->have_source) {
    std::fprintf(err, "pirfnav-onboard: --source is required (see --help)\n");
    return kExitUsage;
  }
  if (o->save_every > 0 && o->save_map == nullptr) {
    std::fprintf(err, "pirfnav-onboard: --save-every needs --save-map\n");
    return kExitUsage;
  }
  // Options that do not apply to the chosen source are mistakes, not no-ops.
  const SourceKind k = o->source.kind;
  if (k == SourceKind::kFile && o->size_given) {
    std::fprintf(err, "pirfnav-onboard: --width/--height do not apply to file sources "
                      "(frames keep their size; --max-width/--max-height bound it)\n");
    return kExitUsage;
  }
  if (k != SourceKind::kFile && max_size_given) {
    std::fprintf(err, "pirfnav-onboard: --max-width/--max-height apply to file sources only\n");
    return kExitUsage;
  }
  if (k == SourceKind::kGenerated && (o->width < 32 || o->height < 32 || o->width > 4096 ||
                                      o->height > 4096)) {
    std::fprintf(err, "pirfnav-onboard: generated frames must be 32..4096 px a side, got %dx%d\n",
                 o->width, o->height);
    return kExitUsage;
  }
  if (k == SourceKind::kLibcamera && o->fps > 0) {
    std::fprintf(err, "pirfnav-onboard: --fps is not supported for libcamera sources "
                      "(the camera runs at its own rate)\n");
    return kExitUsage;
  }
  if (k == SourceKind::kLibcamera && o->buffers < 3) {
    std::fprintf(err, "pirfnav-onboard: libcamera needs --buffers >= 3\n");
    return kExitUsage;
  }
  if (k == SourceKind::kV4l2 && o->fps > 0 && o->fps != std::floor(o->fps)) {
    std::fprintf(err, "pirfnav-onboard: --fps for a V4L2 camera must be a whole number\n");
    return kExitUsage;
  }
  if (k == SourceKind::kLibcamera && o->buffers > 16) {
    std::fprintf(err, "pirfnav-onboard: libcamera allows --buffers up to 16\n");
    return kExitUsage;
  }
  return -1;
}

}  // namespace pirfnav
