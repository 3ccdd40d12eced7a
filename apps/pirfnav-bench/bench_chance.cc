#include "bench_chance.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "bench_common.h"
#include "evaluation.h"
#include "pirfnav/core/arena.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/geometry/keypoint_matcher.h"
#include "pirfnav/geometry/two_view.h"
#include "pirfnav/index/compact.h"
#include "pirfnav/map/verification_sets.h"
#include "pirfnav/port/file_source.h"

namespace pirfnav::bench {
namespace {

struct FrameFeatures {
  std::vector<Descriptor> d;
  std::vector<ImagePoint> p;
};

bool Related(const GroundTruth& gt, int a, int b, int within) {
  auto near = [&](int q, int r) {
    if (q > gt.max_frame()) return false;
    for (int ref : gt.references(q)) {
      if (ref >= r - within && ref <= r + within) return true;
    }
    return false;
  };
  for (int d = -within; d <= within; ++d) {
    if (near(a + d, b) || near(b + d, a)) return true;
  }
  return false;
}

int Percentile(std::vector<int> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

int ChanceTable(const ChanceOptions& o) {
  Config config;
  if (!ApplyProfile(&config, o.profile.c_str()).ok()) {
    std::fprintf(stderr, "pirfnav-bench: --chance-profile %s is unknown\n", o.profile.c_str());
    return 1;
  }
  // --set: the floor under other parameters (e.g. geom_keypoints=300).
  for (const auto& [name, value] : g_index_overrides) {
    if (!SetField(&config, name.c_str(), value.c_str()).ok()) {
      std::fprintf(stderr, "pirfnav-bench: --set %s=%s: not a valid parameter value\n",
                   name.c_str(), value.c_str());
      return 1;
    }
  }
  GroundTruth gt;
  const std::string loose = o.dir + "/ground_truth_loose.csv";
  const std::string strict = o.dir + "/ground_truth.csv";
  Status s = gt.Load(loose.c_str());
  if (!s.ok()) s = gt.Load(strict.c_str());
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-bench: %s: %s\n", o.dir.c_str(), s.message());
    return 1;
  }
  FileSource files;
  s = files.Open((o.dir + "/frames").c_str(), {});
  // The keypoints verification sees: those of its own detection where the
  // profile describes frames finer than geom_feature_max_width (the thesis
  // profile on a wide frame), else the frame's own. Frames narrower than
  // that width are described alike either way, and only the strongest
  // geom_query_keypoints / geom_keypoints are read below.
  Config detect = config;
  Config verify;
  if (VerificationSiftConfig(config, &verify)) detect = verify;
  SiftExtractor sift;
  if (s.ok()) s = sift.Init(detect);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-bench: %s: %s\n", o.dir.c_str(), s.message());
    return 1;
  }
  std::vector<FrameFeatures> frames;
  std::vector<Descriptor> d(static_cast<std::size_t>(detect.max_keypoints));
  std::vector<ImagePoint> p(d.size());
  int width = 0, height = 0;
  for (;;) {
    Frame frame;
    s = files.Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) break;
    FrameFeatures f;
    if (s.ok()) {
      width = frame.image.width;
      height = frame.image.height;
      Result<int> n = sift.Extract(frame.image, d.data(), p.data());
      if (n.ok()) {
        f.d.assign(d.begin(), d.begin() + n.value());
        f.p.assign(p.begin(), p.begin() + n.value());
      }
    }
    frames.push_back(std::move(f));
  }
  const int n_frames = static_cast<int>(frames.size());

  Arena arena;
  KeypointMatcher matcher;
  TwoViewVerifier verifier;
  const int max_pairs = std::min(config.geom_keypoints, config.geom_query_keypoints);
  auto carve = [&](Arena* a) {
    bool ok = matcher.Init(a, config.geom_query_keypoints, config.geom_keypoints);
    return verifier.Init(a, std::max(max_pairs, 1)) && ok;
  };
  arena.BeginSizing();
  carve(&arena);
  if (!arena.Allocate(arena.used()).ok() || !carve(&arena)) {
    std::fprintf(stderr, "pirfnav-bench: chance: out of memory\n");
    return 1;
  }
  std::vector<CompactDescriptor> set(static_cast<std::size_t>(config.geom_keypoints));
  std::vector<StoredPoint> set_points(set.size());
  std::vector<PointPair> pairs(static_cast<std::size_t>(std::max(max_pairs, 1)));
  GeometryParams params;
  params.max_error_px = config.geom_max_error_px;
  params.max_iterations = config.geom_max_iterations;
  params.confidence = config.geom_confidence;
  params.homography_ratio = config.geom_homography_ratio;

  Rng rng(o.seed);
  std::vector<int> inliers, correspondences;
  int tried = 0;
  while (static_cast<int>(inliers.size()) < o.pairs && tried < 100 * o.pairs && n_frames > o.min_gap) {
    ++tried;
    const int a = static_cast<int>(rng.Below(static_cast<std::uint32_t>(n_frames)));
    const int b = static_cast<int>(rng.Below(static_cast<std::uint32_t>(n_frames)));
    const int query = std::max(a, b), stored = std::min(a, b);
    if (query - stored < o.min_gap || Related(gt, query, stored, o.related_within)) continue;
    const FrameFeatures& q = frames[static_cast<std::size_t>(query)];
    const FrameFeatures& st = frames[static_cast<std::size_t>(stored)];
    const int k = EncodeSet(st.d.data(), st.p.data(), static_cast<int>(st.d.size()),
                            config.geom_keypoints, set.data(), set_points.data());
    matcher.SetQuery(q.d.data(), q.p.data(), static_cast<int>(q.d.size()));
    const int m = matcher.Match(set.data(), set_points.data(), k, config.geom_keypoint_ratio,
                                pairs.data());
    params.seed = static_cast<std::uint64_t>(query) << 20 ^ static_cast<std::uint64_t>(stored);
    const GeometryResult fit = verifier.Verify(pairs.data(), m, params);
    inliers.push_back(fit.inliers);
    correspondences.push_back(m);
  }
  std::printf("\n(h) chance: %s, %d frames %dx%d, profile %s, %zu unrelated pairs "
              "(>= %d apart, no reference within %d)\n",
              o.dir.c_str(), n_frames, width, height, o.profile.c_str(), inliers.size(),
              o.min_gap, o.related_within);
  std::printf("  %-16s %7s %7s %7s %7s %7s\n", "", "median", "p90", "p99", "p99.9", "max");
  std::printf("  %-16s %7d %7d %7d %7d %7d\n", "correspondences", Percentile(correspondences, 0.5),
              Percentile(correspondences, 0.9), Percentile(correspondences, 0.99),
              Percentile(correspondences, 0.999), Percentile(correspondences, 1.0));
  std::printf("  %-16s %7d %7d %7d %7d %7d\n", "inliers", Percentile(inliers, 0.5),
              Percentile(inliers, 0.9), Percentile(inliers, 0.99), Percentile(inliers, 0.999),
              Percentile(inliers, 1.0));
  std::printf("chance: dir=%s profile=%s pairs=%zu max_inliers=%d p999_inliers=%d\n",
              o.dir.c_str(), o.profile.c_str(), inliers.size(), Percentile(inliers, 1.0),
              Percentile(inliers, 0.999));
  return 0;
}

int SequenceTable(const std::string& dir, const std::string& profile) {
  Config config;
  if (!ApplyProfile(&config, profile.c_str()).ok()) {
    std::fprintf(stderr, "pirfnav-bench: profile %s is unknown\n", profile.c_str());
    return 1;
  }
  std::printf("\n(i) per-stage medians on %s, profile %s, one thread\n", dir.c_str(),
              profile.c_str());
  double total[2] = {};
  for (int sets = 1; sets >= 0; --sets) {
    Config c = config;
    if (sets == 0) c.geom_keypoints = 0;
    FileSource files;
    SequenceRun run;
    Status s = files.Open((dir + "/frames").c_str(), {});
    if (s.ok()) s = RunSequence(&files, c, false, 0, -1, &run);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: %s: %s\n", dir.c_str(), s.message());
      return 1;
    }
    const StageMedians m = Medians(run.results);
    PrintMedians(sets ? "verification sets (default)" : "geom_keypoints 0 (PIRF matches)", m);
    total[sets] = m.total;
  }
  std::printf("sequence: dir=%s profile=%s total_ms=%.2f total_ms_pirf_only=%.2f "
              "increase=%.1f%%\n",
              dir.c_str(), profile.c_str(), total[1], total[0],
              total[0] > 0 ? 100.0 * (total[1] - total[0]) / total[0] : 0.0);
  return 0;
}

}  // namespace pirfnav::bench
