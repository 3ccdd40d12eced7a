// The fixture entry index.sift_cache: SIFT of the index tests' generated
// sequence, written once per ctest run to $PIRFNAV_SIFT_CACHE and read back
// (what the readers get is what was computed). See generated_sift.h.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "generated_sift.h"

int main() {
  using namespace pirfnav;
  using namespace pirfnav::test;
  const char* path = std::getenv("PIRFNAV_SIFT_CACHE");
  if (path == nullptr) {
    std::fprintf(stderr, "index_sift_cache: set PIRFNAV_SIFT_CACHE to the cache file\n");
    return 2;
  }
  GeneratedData d;
  const Status s = ComputeGeneratedSift(&d);
  if (!s.ok()) return std::fprintf(stderr, "index_sift_cache: %s\n", s.message()), 1;
  if (!SaveGeneratedSift(path, d)) {
    return std::fprintf(stderr, "index_sift_cache: cannot write %s\n", path), 1;
  }
  GeneratedData back;
  bool same = LoadGeneratedSift(path, &back) && back.frames_per_lap == d.frames_per_lap &&
              back.frames.size() == d.frames.size();
  std::size_t features = 0;
  for (std::size_t i = 0; same && i < d.frames.size(); ++i) {
    same = back.frames[i].size() == d.frames[i].size() &&
           std::memcmp(back.frames[i].data(), d.frames[i].data(),
                       d.frames[i].size() * sizeof(Descriptor)) == 0 &&
           std::memcmp(back.points[i].data(), d.points[i].data(),
                       d.points[i].size() * sizeof(ImagePoint)) == 0;
    features += d.frames[i].size();
  }
  if (!same) return std::fprintf(stderr, "index_sift_cache: %s reads back different\n", path), 1;
  std::printf("index_sift_cache: %zu frames, %zu features -> %s\n", d.frames.size(), features,
              path);
  return 0;
}
