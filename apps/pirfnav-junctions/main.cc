// pirfnav-junctions: measures junction detection (thesis 3.4,
// lib/pirfnav/junction) on generated panoramic routes
// (port/generated/pirfnav/port/panorama_route.h), one route per seed.
//
// Prints per seed and in total: junction passages found within +-K frames,
// missed, false junctions per 100 frames (junction_eval.h), and how often
// the number of paths is exact at a node's centre. --per-frame adds one
// CSV line a frame; --write-dir writes the frames as PPM files with a
// truth.csv, as input for the file port (pirfnav-places --partition
// junctions).
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "app_args.h"
#include "junction_eval.h"
#include "pirfnav/junction/junction_detector.h"
#include "pirfnav/port/panorama_route.h"

namespace {

using namespace pirfnav;

void PrintHelp() {
  std::printf(
      "usage: pirfnav-junctions [options]\n"
      "  --seeds A-B        route seeds A..B (default 1-5)\n"
      "  --frames N         frames per route (default 600)\n"
      "  --k K              tolerance in frames (default 2)\n"
      "  --width W --height H  panorama size (default 360 x 120)\n"
      "  --noise N          per-channel noise of the generator (default 8)\n"
      "  --concrete F       share of blocks with grey concrete ground (default 0)\n"
      "  --overcast         grey sky instead of blue\n"
      "  --crop-bottom F --crop-top F  the detector's crop band (default 0.2, 0.5)\n"
      "  --per-frame        CSV line per frame: seed,frame,truth_paths,truth_junction,\n"
      "                     paths,junction,reason,distance_m\n"
      "  --write-dir DIR    write frame_NNNNN.ppm, truth.csv and loops.csv (frames\n"
      "                     within 2 m, 30+ frames apart) for the first seed only\n"
      "  --help             this text\n"
      "exit codes: 0 ok, 1 runtime failure, 2 bad command line\n");
}

bool ParseSeeds(const char* s, int* a, int* b) {
  char* end = nullptr;
  const long x = std::strtol(s, &end, 10);
  if (end == s) return false;
  long y = x;
  if (*end == '-') {
    const char* t = end + 1;
    y = std::strtol(t, &end, 10);
    if (end == t) return false;
  }
  if (*end != '\0' || x < 0 || y < x || y > 1000000) return false;
  *a = static_cast<int>(x);
  *b = static_cast<int>(y);
  return true;
}

Status WritePpm(const char* path, const RgbImageView& img) {
  std::FILE* f = std::fopen(path, "wb");
  if (f == nullptr) {
    return Status::Error(StatusCode::kNotFound, "%s: %s", path, std::strerror(errno));
  }
  std::fprintf(f, "P6\n%d %d\n255\n", img.width, img.height);
  bool ok = true;
  for (int y = 0; y < img.height && ok; ++y) {
    ok = std::fwrite(img.row(y), 3, static_cast<std::size_t>(img.width), f) ==
         static_cast<std::size_t>(img.width);
  }
  ok = std::fclose(f) == 0 && ok;
  return ok ? Status::Ok() : Status::Error(StatusCode::kDataLoss, "%s: write failed", path);
}

}  // namespace

int main(int argc, char** argv) {
  int seed_a = 1, seed_b = 5, k = 2;
  PanoramaRouteOptions route;
  JunctionOptions jo;
  bool per_frame = false;
  const char* write_dir = nullptr;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (!std::strcmp(a, "--help")) {
      PrintHelp();
      return 0;
    }
    if (!std::strcmp(a, "--per-frame")) {
      per_frame = true;
      continue;
    }
    if (!std::strcmp(a, "--overcast")) {
      route.overcast = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "pirfnav-junctions: %s needs a value (see --help)\n", a);
      return 2;
    }
    const char* v = argv[++i];
    bool ok = true;
    if (!std::strcmp(a, "--seeds")) ok = ParseSeeds(v, &seed_a, &seed_b);
    else if (!std::strcmp(a, "--frames")) ok = ParseIntArg(v, 1, 10000000, &route.frames);
    else if (!std::strcmp(a, "--k")) ok = ParseIntArg(v, 0, 1000, &k);
    else if (!std::strcmp(a, "--width")) ok = ParseIntArg(v, 8, 8192, &route.width);
    else if (!std::strcmp(a, "--height")) ok = ParseIntArg(v, 8, 8192, &route.height);
    else if (!std::strcmp(a, "--noise")) ok = ParseIntArg(v, 0, 64, &route.noise);
    else if (!std::strcmp(a, "--concrete")) ok = ParseDoubleArg(v, 0.0, 1.0, &route.concrete_share);
    else if (!std::strcmp(a, "--crop-bottom")) ok = ParseDoubleArg(v, 0.0, 1.0, &jo.crop_bottom);
    else if (!std::strcmp(a, "--crop-top")) ok = ParseDoubleArg(v, 0.0, 1.0, &jo.crop_top);
    else if (!std::strcmp(a, "--write-dir")) write_dir = v;
    else {
      std::fprintf(stderr, "pirfnav-junctions: unknown option %s (see --help)\n", a);
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "pirfnav-junctions: bad value '%s' for %s\n", v, a);
      return 2;
    }
  }
  jo.max_width = route.width;
  jo.max_height = route.height;
  JunctionDetector detector;
  Status s = detector.Init(jo);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-junctions: %s\n", s.message());
    return s.code() == StatusCode::kInvalidArgument ? 2 : 1;
  }
  if (write_dir != nullptr) {
    ::mkdir(write_dir, 0755);  // may exist; failures show when writing
    seed_b = seed_a;
  }
  if (per_frame) {
    std::printf("seed,frame,truth_paths,truth_junction,paths,junction,reason,distance_m\n");
  }
  JunctionScore total;
  double detect_ms = 0.0;
  int centre_frames = 0, centre_exact = 0, total_centre = 0, total_exact = 0;
  std::printf("%s| seed | frames | nodes (deg 1/2/3/4) | passages | found +-%d | missed | "
              "detections | false | false / 100 frames | paths exact at node centres |\n"
              "%s|---|---|---|---|---|---|---|---|---|---|\n",
              per_frame ? "# " : "", k, per_frame ? "# " : "");
  for (int seed = seed_a; seed <= seed_b; ++seed) {
    route.seed = static_cast<std::uint64_t>(seed);
    PanoramaRouteSource source;
    s = source.Open(route);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-junctions: %s\n", s.message());
      return s.code() == StatusCode::kInvalidArgument ? 2 : 1;
    }
    std::FILE* truth_csv = nullptr;
    if (write_dir != nullptr) {
      const std::string p = std::string(write_dir) + "/truth.csv";
      truth_csv = std::fopen(p.c_str(), "w");
      if (truth_csv == nullptr) {
        std::fprintf(stderr, "pirfnav-junctions: %s: %s\n", p.c_str(), std::strerror(errno));
        return 1;
      }
      std::fprintf(truth_csv, "# generated panoramic route, seed %d\nframe,paths,junction\n", seed);
    }
    std::vector<bool> truth, detected;
    centre_frames = centre_exact = 0;
    for (;;) {
      Frame frame;
      s = source.Next(&frame);
      if (s.code() == StatusCode::kOutOfRange) break;
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-junctions: %s\n", s.message());
        return 1;
      }
      const PanoramaTruth t = source.Truth(frame.index).value();
      JunctionResult r;
      const auto t0 = std::chrono::steady_clock::now();
      s = detector.Detect(source.rgb(), &r);
      detect_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                       .count();
      if (!s.ok() && s.code() != StatusCode::kDataLoss) {
        std::fprintf(stderr, "pirfnav-junctions: frame %d: %s\n", frame.index, s.message());
        return 1;
      }
      truth.push_back(t.junction);
      detected.push_back(r.junction);
      if (t.node >= 0 && t.distance_m <= 2.0) {
        ++centre_frames;
        centre_exact += r.paths == t.paths ? 1 : 0;
      }
      if (per_frame) {
        std::printf("%d,%d,%d,%d,%d,%d,%s,%.2f\n", seed, frame.index, t.paths, t.junction ? 1 : 0,
                    r.paths, r.junction ? 1 : 0, JunctionReasonName(r.reason), t.distance_m);
      }
      if (write_dir != nullptr) {
        char name[64];
        std::snprintf(name, sizeof name, "/frame_%05d.ppm", frame.index);
        s = WritePpm((std::string(write_dir) + name).c_str(), source.rgb());
        if (!s.ok()) {
          std::fprintf(stderr, "pirfnav-junctions: %s\n", s.message());
          return 1;
        }
        std::fprintf(truth_csv, "%d,%d,%d\n", frame.index, t.paths, t.junction ? 1 : 0);
      }
    }
    if (truth_csv != nullptr) {
      std::fclose(truth_csv);
      // Loop-closure ground truth of the same frames, for pirfnav-places
      // --make-labels: frame q closes a loop to an earlier frame r that
      // stood within 2 m of it, at least 30 frames before.
      const std::string p = std::string(write_dir) + "/loops.csv";
      std::FILE* loops = std::fopen(p.c_str(), "w");
      if (loops == nullptr) {
        std::fprintf(stderr, "pirfnav-junctions: %s: %s\n", p.c_str(), std::strerror(errno));
        return 1;
      }
      std::fprintf(loops, "query,reference\n");
      for (int q = 0; q < route.frames; ++q) {
        const PanoramaTruth tq = source.Truth(q).value();
        for (int r = 0; r + 30 <= q; ++r) {
          const PanoramaTruth tr = source.Truth(r).value();
          const double dx = tq.x_m - tr.x_m, dy = tq.y_m - tr.y_m;
          if (dx * dx + dy * dy <= 4.0) std::fprintf(loops, "%d,%d\n", q, r);
        }
      }
      std::fclose(loops);
    }
    const JunctionScore sc = ScoreJunctions(truth, detected, k);
    int deg[5] = {};
    for (int n = 0; n < source.nodes(); ++n) {
      const int d = source.degree(n);
      if (d >= 1 && d <= 4) ++deg[d];
    }
    std::printf("%s| %d | %d | %d (%d/%d/%d/%d) | %d | %d | %d | %d | %d | %.2f | %d/%d |\n",
                per_frame ? "# " : "", seed, sc.frames, source.nodes(), deg[1], deg[2], deg[3],
                deg[4], sc.passages, sc.found, sc.passages - sc.found, sc.detections,
                sc.false_detections, sc.false_per_100(), centre_exact, centre_frames);
    total.frames += sc.frames;
    total.passages += sc.passages;
    total.found += sc.found;
    total.detections += sc.detections;
    total.false_detections += sc.false_detections;
    total_centre += centre_frames;
    total_exact += centre_exact;
  }
  std::printf("%s| all | %d | | %d | %d (%.1f %%) | %d | %d | %d | %.2f | %d/%d |\n",
              per_frame ? "# " : "", total.frames, total.passages, total.found,
              100.0 * total.found_rate(), total.passages - total.found, total.detections,
              total.false_detections, total.false_per_100(), total_exact, total_centre);
  std::printf("%sdetector: %.3f ms a frame (mean over %d frames of %dx%d, %zu bytes)\n",
              per_frame ? "# " : "", total.frames ? detect_ms / total.frames : 0.0,
              total.frames, route.width, route.height, detector.memory_bytes());
  return 0;
}
