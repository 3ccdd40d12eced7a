// Helpers of the map-file tests: descriptor sequences with their keypoint
// positions (synthetic route, generated images, the real sample), runs of
// the core over them, the decisions they give, and a map as bytes.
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

// One frame's features: descriptors and, index for index, their keypoint
// positions (empty: unknown; with geom_verify no closure is then accepted).
struct FrameFeatures {
  std::vector<Descriptor> descriptors;
  std::vector<ImagePoint> points;
  std::size_t size() const { return descriptors.size(); }
  void resize(std::size_t n) {
    descriptors.resize(n);
    if (!points.empty()) points.resize(n);
  }
};
// The features of every frame of a sequence (index = frame).
using Sequence = std::vector<FrameFeatures>;

// Keypoint positions of route frame `pos` (Route::Points: one homography
// between any two views of a place, so true revisits verify), except that
// every 29th world feature is at an unknown position (outside the image):
// maps then hold unknown positions too.
inline void RoutePoints(const Route& route, int pos, std::uint64_t seed,
                        std::vector<ImagePoint>* out) {
  out->resize(static_cast<std::size_t>(route.per_frame));
  route.Points(pos, seed, out->data());
  for (int i = 0; i < route.per_frame; ++i) {
    const std::uint64_t f = route.world +
        static_cast<std::uint64_t>((pos * route.shift + i) % route.pool_size);
    if (f % 29 == 3) (*out)[static_cast<std::size_t>(i)] = ImagePoint{-1.f, -1.f};
  }
}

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
      seq.emplace_back();
      seq.back().descriptors.resize(static_cast<std::size_t>(route.per_frame));
      route.Frame(p, ++seed, seq.back().descriptors.data());
      RoutePoints(route, p, seed, &seq.back().points);
    }
    for (int p = 0; lap == 0 && p < 15; ++p) {
      seq.emplace_back();
      seq.back().descriptors.resize(static_cast<std::size_t>(detour.per_frame));
      detour.Frame(p, ++seed, seq.back().descriptors.data());
      RoutePoints(detour, p, seed, &seq.back().points);
    }
  }
  for (FrameFeatures& frame : seq) {
    for (Descriptor& d : frame.descriptors) {
      if (!non_negative) break;
      for (float& x : d.v) x = std::fabs(x);
      d.Normalize();
    }
  }
  return seq;
}

// SIFT descriptors and keypoint positions of every frame of `source` (a
// frame the source cannot deliver is an empty frame).
inline Status ExtractSequence(FrameSource* source, const Config& config, Sequence* out) {
  SiftExtractor sift;
  PIRFNAV_TRY(sift.Init(config));
  std::vector<Descriptor> buffer(static_cast<std::size_t>(config.max_keypoints));
  std::vector<ImagePoint> points(buffer.size());
  for (;;) {
    Frame frame;
    Status s = source->Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) return Status::Ok();
    if (static_cast<int>(out->size()) <= frame.index) {
      out->resize(static_cast<std::size_t>(frame.index) + 1);
    }
    if (!s.ok()) continue;
    Result<int> n = sift.Extract(frame.image, buffer.data(), points.data());
    if (!n.ok()) continue;
    FrameFeatures& features = (*out)[static_cast<std::size_t>(frame.index)];
    features.descriptors.assign(buffer.begin(), buffer.begin() + n.value());
    features.points.assign(points.begin(), points.begin() + n.value());
  }
}

// Frames [begin, end) of seq through nav (with their keypoint positions
// when the sequence has them); appends one result per frame.
inline Status Run(PirfNav* nav, const Sequence& seq, int begin, int end,
                  std::vector<FrameResult>* results) {
  for (int f = begin; f < end; ++f) {
    const FrameFeatures& d = seq[static_cast<std::size_t>(f)];
    const ImagePoint* points = d.points.size() == d.size() ? d.points.data() : nullptr;
    FrameResult r;
    PIRFNAV_TRY(nav->ProcessFrame(f, d.descriptors.data(), points,
                                  static_cast<int>(d.size()), &r));
    results->push_back(r);
  }
  return Status::Ok();
}

// What a frame decided, timing aside; equal means the same decision
// (geometric verification's outcome included).
inline std::string DecisionLine(const FrameResult& r) {
  char line[480];
  std::snprintf(line, sizeof line,
                "%d %s %s %s m%d c%d s%.17g t%.17g b%.17g v%.17g bm%d p%d w%d n%d l%d %u f%d "
                "r%u g%d | %s%d gl%d gc%d gi%d %s %s",
                r.frame, DecisionName(r.decision), ReasonName(r.reason),
                StoreOutcomeName(r.store), r.matched_frame, r.candidate_frame, r.score,
                r.tau2_margin, r.best_step1_score, r.virtual_step1_score, r.best_step1_matches,
                r.n_pirf, r.window, r.n_candidates, r.n_locations, r.n_stored_pirfs,
                r.forgotten_locations, static_cast<unsigned>(r.removed_pirfs), r.merged_pirfs,
                r.verified ? "verified" : "unverified", r.in_sweep ? 1 : 0, r.geom_locations,
                r.geom_correspondences, r.geom_inliers, GeometryModelName(r.geom_model),
                GeometryReasonName(r.geom_reason));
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
