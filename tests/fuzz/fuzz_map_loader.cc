// libFuzzer harness for the map loader (MapFile::LoadFromMemory).
//
// Input: one mode byte, then the map file's bytes.
//   bit 0  set: the harness recomputes every section CRC and the header CRC
//          first, so mutations get past the checksums and reach the
//          content checks (counts, frames, links, floats, config);
//          clear: the bytes are loaded as they are (header/CRC layer).
//   bit 1  selects the PirfNav: float store, or compact store + PIRF index.
// A load that succeeds is followed by a few frames through ProcessFrame, so
// a map that passes the checks but would break the pipeline is found too. A
// load that fails must leave the PirfNav as it was (checked on its sizes
// and counters, cheaply; the unit tests compare the whole state).
//
// Build and run standalone (from the repository root; clang 14, Debian 12):
//   clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined \
//     -fno-sanitize-recover=undefined -fno-exceptions -I lib -I /usr/include/eigen3 \
//     tests/fuzz/fuzz_map_loader.cc lib/pirfnav/core/*.cc lib/pirfnav/pirf/*.cc \
//     lib/pirfnav/map/*.cc lib/pirfnav/decision/*.cc lib/pirfnav/geometry/*.cc lib/pirfnav/index/*.cc \
//     lib/pirfnav/persist/*.cc lib/pirfnav/pirfnav.cc -lz -o fuzz_map_loader
// Seed corpus (the same sources, -DPIRFNAV_MAP_SEEDS, no -fsanitize=fuzzer):
//   clang++ -std=c++20 -O1 -DPIRFNAV_MAP_SEEDS -fno-exceptions -I lib \
//     -I /usr/include/eigen3 tests/fuzz/fuzz_map_loader.cc lib/pirfnav/core/*.cc \
//     lib/pirfnav/pirf/*.cc lib/pirfnav/map/*.cc lib/pirfnav/decision/*.cc lib/pirfnav/geometry/*.cc \
//     lib/pirfnav/index/*.cc lib/pirfnav/persist/*.cc lib/pirfnav/pirfnav.cc -lz \
//     -o make_map_seeds && ./make_map_seeds corpus_map
//   ./fuzz_map_loader -max_total_time=300 corpus_map
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../core/test_util.h"
#include "pirfnav/persist/byte_io.h"
#include "pirfnav/persist/map_file.h"
#include "pirfnav/pirfnav.h"

namespace {

using namespace pirfnav;

// Small capacities (Init once, seeds of tens of KiB) and a store small
// enough that the seeds' runs and the frames after a load forget (float:
// both policies and model update; indexed: lowest-scored PIRFs).
Config FuzzConfig(bool indexed) {
  Config c;
  c.max_keypoints = 24;
  c.max_locations = 64;
  c.max_stored_pirfs = indexed ? 400 : 300;
  c.virtual_capacity = 30;
  c.virtual_rebuild_period = 7;
  c.exclusion_window = 3;
  c.pirf_index = indexed;
  c.forget_policy = indexed ? 1 : 3;
  c.model_update = !indexed;
  return c;
}

// Frame f of a short synthetic route with revisits (24 features, 8 places)
// and its keypoint positions (geom_verify is on: ProcessFrame needs them).
void RouteFrame(int f, Descriptor* out, ImagePoint* points) {
  test::Route route;
  route.per_frame = 24;
  route.shift = 3;
  route.pool_size = 24;
  route.Frame(f % route.length(), 1000u + static_cast<std::uint64_t>(f), out);
  route.Points(f % route.length(), 1000u + static_cast<std::uint64_t>(f), points);
  for (int i = 0; i < route.per_frame; ++i) {  // SIFT-like: non-negative
    for (float& x : out[i].v) x = x < 0 ? -x : x;
    out[i].Normalize();
  }
}

struct Harness {
  PirfNav nav[2];
  MapFile file;
  Descriptor frame[24];
  ImagePoint points[24];
  Harness() {
    for (int k = 0; k < 2; ++k) {
      if (!nav[k].Init(FuzzConfig(k == 1)).ok()) std::abort();
    }
    RouteFrame(3, frame, points);
  }
};

}  // namespace

#ifndef PIRFNAV_MAP_SEEDS

namespace {

void FixCrcs(std::vector<std::uint8_t>* bytes) {
  using namespace persist;
  std::uint8_t* f = bytes->data();
  const std::size_t n = bytes->size();
  if (n < 40) return;
  std::size_t pos = 40;
  const std::uint32_t sections = LoadLe32(f + 16);
  for (std::uint32_t i = 0; i < sections && i < 64 && n - pos >= kSectionHeaderBytes; ++i) {
    std::uint8_t* h = f + pos;
    const std::uint64_t len = LoadLe64(h + 8);
    pos += kSectionHeaderBytes;
    if (len > n - pos) break;
    StoreLe32(h + 16, Crc32(0, f + pos, static_cast<std::size_t>(len)));
    StoreLe32(h + 20, Crc32(0, h, 20));
    pos += static_cast<std::size_t>(len);
  }
  StoreLe32(f + 36, Crc32(0, f, 36));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Harness* h = new Harness;  // once; never freed
  if (size < 1) return 0;
  const std::uint8_t mode = data[0];
  PirfNav& nav = h->nav[(mode >> 1) & 1];
  std::vector<std::uint8_t> bytes(data + 1, data + size);
  if (mode & 1) FixCrcs(&bytes);

  const int size_before = nav.map().size();
  const std::uint32_t pirfs_before = nav.map().stored_pirfs();
  const int last_before = nav.last_frame();
  const int virtual_before = nav.virtual_location().size();
  const int window_before = nav.window().size();
  const Status s = h->file.LoadFromMemory(bytes.data(), bytes.size(), &nav);
  if (!s.ok()) {
    if (h->file.last_error() == MapError::kNone || nav.map().size() != size_before ||
        nav.map().stored_pirfs() != pirfs_before || nav.last_frame() != last_before ||
        nav.virtual_location().size() != virtual_before || nav.window().size() != window_before) {
      std::fprintf(stderr, "refused load changed the map: %s\n", s.message());
      std::abort();
    }
    return 0;
  }
  // A loaded map must carry the pipeline on.
  if (nav.last_frame() < 2147483647 - 4) {
    for (int k = 1; k <= 3; ++k) {
      FrameResult r;
      if (!nav.ProcessFrame(nav.last_frame() + 1, h->frame, h->points, 24, &r).ok()) std::abort();
    }
  }
  return 0;
}

#else  // the seed writer

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  static Harness h;
  int written = 0;
  for (int k = 0; k < 2; ++k) {
    for (int frames : {0, 2, 9, 30}) {
      PirfNav& nav = h.nav[k];
      nav.Reset();
      Descriptor d[24];
      ImagePoint p[24];
      for (int f = 0; f < frames; ++f) {
        RouteFrame(f, d, p);
        FrameResult r;
        if (!nav.ProcessFrame(f, d, p, 24, &r).ok()) return 1;
      }
      const std::string map = std::string(argv[1]) + "/tmp.map";
      if (!h.file.Save(nav, map.c_str()).ok()) return 1;
      std::FILE* in = std::fopen(map.c_str(), "rb");
      std::vector<std::uint8_t> bytes;
      for (int c; in && (c = std::fgetc(in)) != EOF;) bytes.push_back(static_cast<std::uint8_t>(c));
      if (in) std::fclose(in);
      std::remove(map.c_str());
      for (int fix = 0; fix < 2; ++fix) {
        char name[64];
        std::snprintf(name, sizeof name, "/seed-%s-%d-%s", k ? "index" : "float", frames,
                      fix ? "fixcrc" : "raw");
        std::FILE* out = std::fopen((std::string(argv[1]) + name).c_str(), "wb");
        if (out == nullptr) return 1;
        const std::uint8_t mode = static_cast<std::uint8_t>(fix | (k << 1));
        std::fwrite(&mode, 1, 1, out);
        std::fwrite(bytes.data(), 1, bytes.size(), out);
        std::fclose(out);
        ++written;
      }
    }
  }
  std::printf("%d seeds in %s\n", written, argv[1]);
  return 0;
}

#endif
