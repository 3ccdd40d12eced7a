// Helpers of the map-file tests: descriptor sequences (synthetic route,
// generated images, the real sample), runs of the core over them, the
// decisions they give, and a map as bytes.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/persist/byte_io.h"
#include "pirfnav/persist/map_file.h"
#include "pirfnav/pirfnav.h"
#include "pirfnav/port/frame_source.h"
#include "../core/test_util.h"

namespace pirfnav::test {

// The descriptors of every frame of a sequence (index = frame).
using Sequence = std::vector<std::vector<Descriptor>>;

// Two laps of a synthetic route with a detour between them, noise per
// observation: revisits, new places and (with small capacities) M_0
// replacement and rebuilds. non_negative folds every descriptor into the
// positive orthant, as SIFT's are (the compact store clamps negatives).
inline Sequence RouteSequence(bool non_negative = false, int laps = 2) {
  Route route;
  route.per_frame = 80;
  Route detour = route;
  detour.world = 100000;
  Sequence seq;
  std::uint64_t seed = 7;
  for (int lap = 0; lap < laps; ++lap) {
    for (int p = 0; p < route.length(); ++p) {
      seq.emplace_back(static_cast<std::size_t>(route.per_frame));
      route.Frame(p, ++seed, seq.back().data());
    }
    for (int p = 0; lap == 0 && p < 15; ++p) {
      seq.emplace_back(static_cast<std::size_t>(detour.per_frame));
      detour.Frame(p, ++seed, seq.back().data());
    }
  }
  for (std::vector<Descriptor>& frame : seq) {
    for (Descriptor& d : frame) {
      if (!non_negative) break;
      for (float& x : d.v) x = std::fabs(x);
      d.Normalize();
    }
  }
  return seq;
}

// SIFT descriptors of every frame of `source` (a frame the source cannot
// deliver is an empty frame).
inline Status ExtractSequence(FrameSource* source, const Config& config, Sequence* out) {
  SiftExtractor sift;
  PIRFNAV_TRY(sift.Init(config));
  std::vector<Descriptor> buffer(static_cast<std::size_t>(config.max_keypoints));
  for (;;) {
    Frame frame;
    Status s = source->Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) return Status::Ok();
    if (static_cast<int>(out->size()) <= frame.index) {
      out->resize(static_cast<std::size_t>(frame.index) + 1);
    }
    if (!s.ok()) continue;
    Result<int> n = sift.Extract(frame.image, buffer.data());
    if (!n.ok()) continue;
    (*out)[static_cast<std::size_t>(frame.index)].assign(buffer.begin(),
                                                          buffer.begin() + n.value());
  }
}

// Frames [begin, end) of seq through nav; appends one result per frame.
inline Status Run(PirfNav* nav, const Sequence& seq, int begin, int end,
                  std::vector<FrameResult>* results) {
  for (int f = begin; f < end; ++f) {
    const std::vector<Descriptor>& d = seq[static_cast<std::size_t>(f)];
    FrameResult r;
    PIRFNAV_TRY(nav->ProcessFrame(f, d.data(), static_cast<int>(d.size()), &r));
    results->push_back(r);
  }
  return Status::Ok();
}

// What a frame decided, timing aside; equal means the same decision.
inline std::string DecisionLine(const FrameResult& r) {
  char line[360];
  std::snprintf(line, sizeof line,
                "%d %s %s %s m%d c%d s%.17g b%.17g v%.17g bm%d p%d w%d n%d l%d %u f%d r%u g%d",
                r.frame, DecisionName(r.decision), ReasonName(r.reason),
                StoreOutcomeName(r.store), r.matched_frame, r.candidate_frame, r.score,
                r.best_step1_score, r.virtual_step1_score, r.best_step1_matches, r.n_pirf,
                r.window, r.n_candidates, r.n_locations, r.n_stored_pirfs,
                r.forgotten_locations, static_cast<unsigned>(r.removed_pirfs), r.merged_pirfs);
  return line;
}

// A fresh folder under $TMPDIR (or /tmp) for map files.
inline std::string TempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string path = std::string(base != nullptr ? base : "/tmp") + "/pirfnav-persist-XXXXXX";
  if (::mkdtemp(path.data()) == nullptr) return "/tmp";
  return path;
}

inline std::vector<std::uint8_t> ReadAll(const std::string& path) {
  std::vector<std::uint8_t> bytes;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return bytes;
  std::uint8_t chunk[65536];
  for (std::size_t n; (n = std::fread(chunk, 1, sizeof chunk, f)) > 0;) {
    bytes.insert(bytes.end(), chunk, chunk + n);
  }
  std::fclose(f);
  return bytes;
}

inline bool WriteAll(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

// The whole state of nav as map-file bytes (empty on failure): two PirfNavs
// with equal bytes are in the same state.
inline std::vector<std::uint8_t> StateBytes(const PirfNav& nav, const std::string& dir) {
  static MapFile file;  // 64 KiB: not on the stack
  const std::string path = dir + "/state.map";
  if (!file.Save(nav, path.c_str()).ok()) return {};
  return ReadAll(path);
}

// The sections of a map file as laid out, and CRCs made right again after
// a test changed bytes (so that the content checks, not the CRCs, refuse).
struct SectionAt {
  std::size_t header = 0;   // offset of its 24-byte header
  std::size_t payload = 0;  // offset of its payload
  std::size_t bytes = 0;
  std::string tag;
};

inline std::vector<SectionAt> Sections(const std::vector<std::uint8_t>& f) {
  std::vector<SectionAt> out;
  std::size_t pos = 40;
  const std::uint32_t n = persist::LoadLe32(f.data() + 16);
  for (std::uint32_t i = 0; i < n; ++i) {
    SectionAt s;
    s.header = pos;
    s.payload = pos + 24;
    s.bytes = static_cast<std::size_t>(persist::LoadLe64(f.data() + pos + 8));
    s.tag.assign(reinterpret_cast<const char*>(f.data() + pos), 4);
    out.push_back(s);
    pos = s.payload + s.bytes;
  }
  return out;
}

inline void FixHeaderCrc(std::vector<std::uint8_t>* f) {
  persist::StoreLe32(f->data() + 36, persist::Crc32(0, f->data(), 36));
}
inline void FixSectionCrcs(std::vector<std::uint8_t>* f, const SectionAt& s) {
  std::uint8_t* h = f->data() + s.header;
  persist::StoreLe32(h + 16, persist::Crc32(0, f->data() + s.payload, s.bytes));
  persist::StoreLe32(h + 20, persist::Crc32(0, h, 20));
}

// Where the real sample's frames are, or "" (the test then skips).
inline std::string SampleFrames() {
  const char* env = std::getenv("PIRFNAV_DATA_DIR");
#ifdef PIRFNAV_DEFAULT_DATA_DIR
  const std::string root = env != nullptr ? env : PIRFNAV_DEFAULT_DATA_DIR;
#else
  const std::string root = env != nullptr ? env : "";
#endif
  const std::string frames = root + "/rtabmap-samples/frames";
  struct stat st;
  return stat(frames.c_str(), &st) == 0 ? frames : std::string();
}

}  // namespace pirfnav::test
