// pirfnav-onboard: the firmware-style PIRF-Nav program for a robot board.
//
// Validates everything, takes all its memory, prints the memory budget as
// the first JSON line, then runs the onboard loop (onboard_loop.h) on the
// chosen source until a signal, --max-frames or the end of the source.
// See PrintOnboardHelp() and README.md for options, events, exit codes.
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "json_line.h"
#include "onboard_loop.h"
#include "onboard_options.h"
#include "paced_source.h"
#include "pirfnav/core/config.h"
#include "pirfnav/persist/map_file.h"
#include "pirfnav/pipeline.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"
#ifdef PIRFNAV_HAVE_V4L2
#include "pirfnav/port/v4l2_source.h"
#endif
#ifdef PIRFNAV_HAVE_LIBCAMERA
#include "pirfnav/port/libcamera_source.h"
#endif

namespace {

using namespace pirfnav;

volatile std::sig_atomic_t g_stop = 0;

extern "C" void OnStopSignal(int) { g_stop = 1; }

void InstallSignals() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  // No SA_RESTART: a blocking wait returns EINTR and the loop sees the flag.
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // A closed stdout is an output error (exit 1), not a silent death.
  std::signal(SIGPIPE, SIG_IGN);
}

int Fail(int code, const char* what, const Status& s) {
  std::fprintf(stderr, "pirfnav-onboard: %s%s%s\n", what, *what ? ": " : "", s.message());
  return code;
}

// Fixed memory taken at start, per part (bytes).
struct MemoryParts {
  MemoryBudget core;
  std::size_t descriptors = 0;    // the feature stage's frame slots
  std::size_t source = 0;         // the source's own buffers
  std::size_t camera_mapped = 0;  // driver buffers mapped into the process
  std::size_t handoff = 0;        // --fps frame ring
  int width = 0;
  int height = 0;
  int threads = 1;          // cores used (--threads)
  int feature_workers = 0;  // threads that read and describe frames (0: the loop's own)
  std::size_t total() const { return core.total + descriptors + source + camera_mapped + handoff; }
};

bool EmitMemory(const MemoryParts& m, const OnboardOptions& o) {
  JsonLine j("memory");
  j.Num("t", 0.0, 3).Str("source", SourceKindName(o.source.kind)).Str("source_arg", o.source.arg);
  j.Int("width", m.width).Int("height", m.height).Num("fps", o.fps, 3);
  j.Int("threads", m.threads).Int("feature_workers", m.feature_workers);
  j.BeginObject("core")
      .UInt("window", m.core.window)
      .UInt("locations", m.core.locations)
      .UInt("pirf_store", m.core.pirf_store)
      .UInt("index", m.core.index)
      .UInt("virtual_location", m.core.virtual_location)
      .UInt("forgetting", m.core.forgetting)
      .UInt("scratch", m.core.scratch)
      .UInt("total", m.core.total)
      .EndObject();
  j.UInt("descriptors", m.descriptors);
  j.UInt("source_buffers", m.source);
  j.UInt("camera_mapped", m.camera_mapped);
  j.UInt("handoff", m.handoff).Int("handoff_slots", o.fps > 0 ? PacedSource::kSlots : 0);
  j.UInt("total", m.total());
  return Emit(stdout, j);
}

class PacedControl final : public SourceControl {
 public:
  explicit PacedControl(const PacedSource* p) : p_(p) {}
  std::uint64_t dropped() const override { return p_->dropped(); }

 private:
  const PacedSource* p_;
};

#ifdef PIRFNAV_HAVE_V4L2
class V4l2Control final : public SourceControl {
 public:
  explicit V4l2Control(V4l2Source* s) : s_(s) {}
  std::uint64_t dropped() const override { return s_->driver_dropped(); }
  bool lost() const override { return s_->device_lost(); }
  Status Reopen() override { return s_->Reopen(); }

 private:
  V4l2Source* s_;
};
#endif

#ifdef PIRFNAV_HAVE_LIBCAMERA
class LibcameraControl final : public SourceControl {
 public:
  explicit LibcameraControl(LibcameraSource* s) : s_(s) {}
  std::uint64_t dropped() const override { return s_->dropped(); }
  bool lost() const override { return s_->device_lost(); }
  Status Reopen() override { return s_->Reopen(); }

 private:
  LibcameraSource* s_;
};
#endif

// What FileSource::Open() allocates (file_source.h): a read buffer as large
// as the largest file and a decode buffer of max_width x max_height. It
// does not report the figure itself, so it is computed here.
// The size of a file stream, as a camera would have one: the first frame
// that decodes (within the first 16). Rewinds the source.
bool ProbeFileSize(FileSource* files, int* width, int* height) {
  bool found = false;
  for (int i = 0; i < 16 && !found; ++i) {
    Frame f;
    const Status s = files->Next(&f);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (s.ok()) {
      *width = f.image.width;
      *height = f.image.height;
      found = true;
    }
  }
  files->Rewind();
  return found;
}

// --save-map through a MapFile (its 64 KiB buffer lives with it).
class FileCheckpoint final : public MapCheckpoint {
 public:
  FileCheckpoint(MapFile* file, const PirfNav* core, const char* path)
      : file_(file), core_(core), path_(path) {}
  Status Save() override { return file_->Save(*core_, path_); }
  const char* path() const override { return path_; }
  std::uint64_t bytes() const override { return file_->stats().bytes; }
  int locations() const override { return core_->map().size(); }
  int last_frame() const override { return core_->last_frame(); }

 private:
  MapFile* file_;
  const PirfNav* core_;
  const char* path_;
};

}  // namespace

int main(int argc, char** argv) {
  OnboardOptions o;
  Config config;
  const int parsed = ParseOnboardArgs(argc, argv, &o, &config, stderr);
  if (parsed >= 0) return parsed;
  if (o.print_config) {
    PrintConfig(stdout, config);
    return kExitOk;
  }
  // stdout: our own fixed buffer (no stdio allocation on first use); every
  // event line is flushed as it is written.
  static char stdout_buffer[1 << 14];
  std::setvbuf(stdout, stdout_buffer, _IOFBF, sizeof stdout_buffer);
  InstallSignals();
  if (o.threads <= 0) o.threads = OnlineCores();
  // Cores are shared by whole frames (port/stage), not inside one SIFT.
  SetFeatureThreads(1);
  RetainFeatureWorkingMemory();  // see its header: no per-frame page faults

  // ---- the source ----
  FileSource files;
  GeneratedSource generated;
  PacedSource paced;
  PacedControl paced_control(&paced);
#ifdef PIRFNAV_HAVE_V4L2
  V4l2Source v4l2;
  V4l2Control v4l2_control(&v4l2);
#endif
#ifdef PIRFNAV_HAVE_LIBCAMERA
  LibcameraSource libcamera;
  LibcameraControl libcamera_control(&libcamera);
#endif
  FrameSource* source = nullptr;
  SourceControl* control = nullptr;
  MemoryParts mem;
  const char* source_name = o.source.arg;
  char name_buf[64];

  switch (o.source.kind) {
    case SourceKind::kFile: {
      FileSourceOptions fo;
      fo.max_width = o.max_width;
      fo.max_height = o.max_height;
      const Status s = files.Open(o.source.arg, fo);
      if (!s.ok()) return Fail(kExitUnavailable, "", s);
      mem.source = files.buffer_bytes();
      mem.width = o.max_width;
      mem.height = o.max_height;
      source = &files;
      break;
    }
    case SourceKind::kGenerated: {
      GeneratedSequenceOptions go;
      go.width = o.width;
      go.height = o.height;
      go.laps = o.source.laps;
      // Keep the default geometry (a place in view for ~10 frames) at any
      // width: 64 px per frame at 640.
      go.step_px = std::max(1, static_cast<int>(std::lround(64.0 * o.width / 640.0)));
      const Status s = generated.Open(go);
      if (!s.ok()) return Fail(kExitRuntime, "generated source", s);
      mem.source = generated.memory_bytes();
      mem.width = go.width;
      mem.height = go.height;
      std::snprintf(name_buf, sizeof name_buf, "generated:%d", go.laps);
      source_name = name_buf;
      source = &generated;
      break;
    }
    case SourceKind::kV4l2: {
#ifdef PIRFNAV_HAVE_V4L2
      V4l2SourceOptions vo;
      vo.width = o.width;
      vo.height = o.height;
      vo.buffer_count = o.buffers;
      vo.poll_timeout_ms = o.timeout_ms;
      vo.fps = static_cast<int>(o.fps);
      Status s = v4l2.Open(o.source.arg, vo);
      if (s.ok()) s = v4l2.Start();
      if (!s.ok()) {
        return Fail(s.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitUnavailable, "",
                    s);
      }
      mem.width = v4l2.width();
      mem.height = v4l2.height();
      mem.source = v4l2.buffer_bytes();
      mem.camera_mapped = v4l2.mapped_bytes();
      source = &v4l2;
      control = &v4l2_control;
#else
      std::fprintf(stderr, "pirfnav-onboard: built without the V4L2 backend\n");
      return kExitUnavailable;
#endif
      break;
    }
    case SourceKind::kLibcamera: {
#ifdef PIRFNAV_HAVE_LIBCAMERA
      LibcameraCameraSelector camera;
      Status s = ParseLibcameraCamera(o.source.arg, &camera);
      if (!s.ok()) return Fail(kExitUsage, "", s);
      LibcameraSourceOptions lo;
      lo.width = o.width;
      lo.height = o.height;
      lo.buffer_count = o.buffers;
      lo.timeout_ms = o.timeout_ms;
      s = libcamera.Open(camera, lo);
      if (s.ok()) s = libcamera.Start();
      if (!s.ok()) {
        return Fail(s.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitUnavailable, "",
                    s);
      }
      mem.width = libcamera.width();
      mem.height = libcamera.height();
      mem.source = libcamera.luma_bytes();
      mem.camera_mapped = libcamera.buffer_bytes();
      source_name = libcamera.camera_id();
      source = &libcamera;
      control = &libcamera_control;
#else
      std::fprintf(stderr, "pirfnav-onboard: built without the libcamera backend "
                           "(PIRFNAV_WITH_LIBCAMERA)\n");
      return kExitUnavailable;
#endif
      break;
    }
  }

  // ---- the core, and the feature stage that feeds it ----
  static PirfNav core;  // static: the object is large, its arena is on the heap
  static FeatureStage stage;
  Status init = core.Init(config);
  if (init.ok()) init = stage.Init(config, o.threads);
  if (!init.ok()) return Fail(kExitRuntime, "init", init);
  mem.core = core.budget();
  mem.descriptors = stage.slot_bytes();
  mem.threads = o.threads;
  mem.feature_workers = stage.workers();

  // ---- pacing: file or generated played like a camera ----
  if (o.fps > 0 && (o.source.kind == SourceKind::kFile ||
                    o.source.kind == SourceKind::kGenerated)) {
    int w = mem.width, h = mem.height;
    if (o.source.kind == SourceKind::kFile && ProbeFileSize(&files, &w, &h)) {
      mem.width = w;
      mem.height = h;
    }
    const Status s = paced.Start(source, o.fps, w, h, 200);
    if (!s.ok()) return Fail(kExitRuntime, "", s);
    mem.handoff = paced.buffer_bytes();
    source = &paced;
    control = &paced_control;
  }

  if (!EmitMemory(mem, o)) {
    std::fprintf(stderr, "pirfnav-onboard: cannot write to stdout\n");
    return kExitRuntime;
  }

  // ---- the saved map ----
  static MapFile map_file;
  LoopSettings settings;
  if (o.load_map != nullptr) {
    const auto t0 = std::chrono::steady_clock::now();
    const Status s = map_file.Load(o.load_map, &core);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-onboard: --load-map %s: %s\n", o.load_map, s.message());
      return kExitMap;
    }
    settings.frame_offset = core.last_frame() + 1;
    JsonLine j("map_loaded");
    j.Str("path", o.load_map).UInt("bytes", map_file.stats().bytes);
    j.Int("locations", map_file.stats().locations).UInt("pirfs", map_file.stats().pirfs);
    j.Int("last_frame", map_file.stats().last_frame);
    j.Num("ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                    .count(), 1);
    if (!Emit(stdout, j)) return kExitRuntime;
  }
  FileCheckpoint checkpoint(&map_file, &core, o.save_map);
  if (o.save_map != nullptr) {
    settings.checkpoint = &checkpoint;
    settings.save_every = o.save_every;
  }
  settings.max_frames = o.max_frames;
  settings.health_seconds = o.health_seconds;
  settings.source_name = source_name;
  settings.threads = o.threads;
  CoreProcessor processor(&core);
  OnboardLoop loop(&processor, &stage, source, control, stdout, settings);
  const int rc = loop.Run(&g_stop);
  paced.Stop();
  return rc;
}
