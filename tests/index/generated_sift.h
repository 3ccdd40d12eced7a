// The index tests' input: SIFT of a small generated sequence (320 x 240,
// two laps of 100 frames and a 10-frame detour), and a file cache of it.
//
// SIFT is most of what those cases cost (three times more under ASan) and
// each ctest entry is its own process, so the fixture entry
// index.sift_cache (index_sift_cache.cc) computes it once per ctest run
// into the file named by PIRFNAV_SIFT_CACHE, which ctest sets for the index
// entries only; they read it. Run by hand (no variable, or no file) a case
// computes it itself.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "pirfnav/core/config.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/core/status.h"
#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav::test {

struct GeneratedData {
  std::vector<std::vector<Descriptor>> frames;
  std::vector<std::vector<ImagePoint>> points;  // keypoint positions (geometry)
  int frames_per_lap = 0;
};

inline Status ComputeGeneratedSift(GeneratedData* d) {
  GeneratedSequenceOptions o;
  o.width = 320;
  o.height = 240;
  o.step_px = 32;
  o.frames_per_lap = 100;
  o.laps = 2;
  o.new_territory_frames = 10;
  *d = GeneratedData{};
  d->frames_per_lap = o.frames_per_lap;
  GeneratedSource source;
  PIRFNAV_TRY(source.Open(o));
  Config c;
  SiftExtractor sift;
  PIRFNAV_TRY(sift.Init(c));
  std::vector<Descriptor> buffer(static_cast<std::size_t>(c.max_keypoints));
  std::vector<ImagePoint> positions(buffer.size());
  for (;;) {
    Frame f;
    const Status s = source.Next(&f);
    if (s.code() == StatusCode::kOutOfRange) break;
    PIRFNAV_TRY(s);
    Result<int> n = sift.Extract(f.image, buffer.data(), positions.data());
    if (!n.ok()) return n.status();
    d->frames.emplace_back(buffer.begin(), buffer.begin() + n.value());
    d->points.emplace_back(positions.begin(), positions.begin() + n.value());
  }
  return Status::Ok();
}

inline constexpr char kGeneratedSiftMagic[8] = {'P', 'N', 'S', 'I', 'F', 'T', '1', '\n'};

// False when PATH is null, missing, or not a whole cache file.
inline bool LoadGeneratedSift(const char* path, GeneratedData* d) {
  if (path == nullptr) return false;
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) return false;
  char magic[8];
  std::int32_t header[2];
  bool ok = std::fread(magic, 1, 8, f) == 8 && std::memcmp(magic, kGeneratedSiftMagic, 8) == 0 &&
            std::fread(header, sizeof header, 1, f) == 1 && header[1] > 0;
  if (ok) {
    d->frames_per_lap = header[0];
    d->frames.assign(static_cast<std::size_t>(header[1]), {});
    d->points.assign(d->frames.size(), {});
  }
  for (std::size_t i = 0; ok && i < d->frames.size(); ++i) {
    std::int32_t n = 0;
    ok = std::fread(&n, sizeof n, 1, f) == 1 && n >= 0;
    if (!ok) break;
    d->frames[i].resize(static_cast<std::size_t>(n));
    d->points[i].resize(static_cast<std::size_t>(n));
    ok = std::fread(d->frames[i].data(), sizeof(Descriptor), d->frames[i].size(), f) ==
             d->frames[i].size() &&
         std::fread(d->points[i].data(), sizeof(ImagePoint), d->points[i].size(), f) ==
             d->points[i].size();
  }
  ok = ok && std::fgetc(f) == EOF;
  std::fclose(f);
  return ok;
}

// Written to PATH.tmp, then renamed: a reader never sees half a file.
inline bool SaveGeneratedSift(const char* path, const GeneratedData& d) {
  const std::string tmp = std::string(path) + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return false;
  const std::int32_t header[2] = {d.frames_per_lap, static_cast<std::int32_t>(d.frames.size())};
  bool ok = std::fwrite(kGeneratedSiftMagic, 1, 8, f) == 8 &&
            std::fwrite(header, sizeof header, 1, f) == 1;
  for (std::size_t i = 0; ok && i < d.frames.size(); ++i) {
    const std::int32_t n = static_cast<std::int32_t>(d.frames[i].size());
    ok = std::fwrite(&n, sizeof n, 1, f) == 1 &&
         std::fwrite(d.frames[i].data(), sizeof(Descriptor), d.frames[i].size(), f) ==
             d.frames[i].size() &&
         std::fwrite(d.points[i].data(), sizeof(ImagePoint), d.points[i].size(), f) ==
             d.points[i].size();
  }
  ok = std::fclose(f) == 0 && ok;
  return ok && std::rename(tmp.c_str(), path) == 0;
}

}  // namespace pirfnav::test
