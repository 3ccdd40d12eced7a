// pirfnav-map-bench: size and save/load time of map files (MapFile).
//
// Builds a map of N locations of M PIRFs each (random non-negative unit
// descriptors, as SIFT's are) with PirfNav::AddLocation, fills the frame
// window with max_keypoints features per frame (frames without
// sequential matches: bad images, so step 1 is not run), then saves and
// loads it R times per store kind and prints the medians. The load time
// includes the checks (CRC pass, check pass) and, for the index, the
// INDX check passes and fill (a rebuild for a map without INDX). Files go to --dir (default $TMPDIR or /tmp) and are removed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "pirfnav/core/rng.h"
#include "pirfnav/persist/map_file.h"
#include "pirfnav/pirfnav.h"

namespace {

using namespace pirfnav;

void RandomUnit(Rng* rng, Descriptor* d) {
  for (float& x : d->v) x = static_cast<float>(rng->Next() >> 40) / 16777216.f;
  d->Normalize();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int Usage() {
  std::fprintf(stderr,
               "usage: pirfnav-map-bench [--locations N] [--pirfs M] [--repeats R]\n"
               "                         [--store float|compact|index|all] [--dir DIR]\n"
               "defaults: 10000 locations of 60 PIRFs, 3 repeats, all stores\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int locations = 10000, pirfs = 60, repeats = 3;
  std::string store = "all";
  const char* tmp = std::getenv("TMPDIR");
  std::string dir = tmp != nullptr ? tmp : "/tmp";
  for (int i = 1; i < argc; ++i) {
    if (i + 1 >= argc) return Usage();
    const char* a = argv[i];
    const char* v = argv[++i];
    if (!std::strcmp(a, "--locations")) locations = std::atoi(v);
    else if (!std::strcmp(a, "--pirfs")) pirfs = std::atoi(v);
    else if (!std::strcmp(a, "--repeats")) repeats = std::atoi(v);
    else if (!std::strcmp(a, "--store")) store = v;
    else if (!std::strcmp(a, "--dir")) dir = v;
    else return Usage();
  }
  if (locations < 1 || pirfs < 1 || pirfs > kMaxPirfsPerImageCap || repeats < 1) return Usage();
  const std::string path = dir + "/pirfnav-map-bench.map";

  std::printf("map file: %d locations x %d PIRFs, window full (5 frames x 2000 features), "
              "median of %d\n", locations, pirfs, repeats);
  std::printf("%-8s %12s %14s %10s %10s %10s\n", "store", "PIRFs", "bytes", "B/PIRF",
              "save ms", "load ms");
  for (const char* kind : {"float", "compact", "index"}) {
    if (store != "all" && store != kind) continue;
    Config config;
    config.max_locations = locations;
    config.max_stored_pirfs = locations * pirfs;
    config.compact_store = !std::strcmp(kind, "compact");
    config.pirf_index = !std::strcmp(kind, "index");
    auto nav = std::make_unique<PirfNav>();
    auto loaded = std::make_unique<PirfNav>();
    Status s = nav->Init(config);
    if (s.ok()) s = loaded->Init(config);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-map-bench: %s\n", s.message());
      return 1;
    }
    Rng rng(42);
    std::vector<Descriptor> model(static_cast<std::size_t>(pirfs));
    for (int l = 0; l < locations && s.ok(); ++l) {
      for (Descriptor& d : model) RandomUnit(&rng, &d);
      s = nav->AddLocation(l, model.data(), pirfs);
    }
    std::vector<Descriptor> frame(static_cast<std::size_t>(config.max_keypoints));
    // Positions too: with geom_verify (the default) ProcessFrame needs them.
    // Random frames share no chains, so none becomes a location.
    std::vector<ImagePoint> points(frame.size());
    for (int f = 0; f < config.window_max && s.ok(); ++f) {
      for (Descriptor& d : frame) RandomUnit(&rng, &d);
      for (ImagePoint& q : points) {
        q = ImagePoint{static_cast<float>(rng.Below(640)), static_cast<float>(rng.Below(480))};
      }
      FrameResult r;
      s = nav->ProcessFrame(locations + f, frame.data(), points.data(), config.max_keypoints, &r);
    }
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-map-bench: building the map: %s\n", s.message());
      return 1;
    }
    static MapFile file;
    std::vector<double> save_ms, load_ms;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      s = file.Save(*nav, path.c_str());
      save_ms.push_back(MsSince(t0));
      if (!s.ok()) break;
      t0 = std::chrono::steady_clock::now();
      s = file.Load(path.c_str(), loaded.get());
      load_ms.push_back(MsSince(t0));
      if (!s.ok()) break;
    }
    std::remove(path.c_str());
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-map-bench: %s\n", s.message());
      return 1;
    }
    const std::uint64_t bytes = file.stats().bytes;
    const std::uint32_t n = nav->map().stored_pirfs();
    std::printf("%-8s %12u %14llu %10.1f %10.1f %10.1f\n", kind, n,
                static_cast<unsigned long long>(bytes), static_cast<double>(bytes) / n,
                Median(save_ms), Median(load_ms));
  }
  return 0;
}
