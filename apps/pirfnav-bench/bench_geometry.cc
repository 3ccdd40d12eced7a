// Table (g): geometric verification alone (see bench_geometry.h).
#include "bench_geometry.h"

#include <cstdio>
#include <vector>

#include "bench_common.h"
#include "bench_distractors.h"
#include "pirfnav/core/arena.h"
#include "pirfnav/core/rng.h"

namespace pirfnav::bench {

// Table (g): TwoViewVerifier on kMaxPirfsPerImageCap correspondences, a
// planar view pair (x2 = H x1, 0.3 px noise) with a share of outliers
// (uniform pairs); 100 % outliers is the worst case (both models run to
// geom_max_iterations). Median thread-CPU ms over 101 sets per row.
void GeometryTable(const Config& config, double* ms_at_half) {
  std::printf("\n(g) geometric verification, %d correspondences, 640x480, "
              "max %d iterations per model: median ms per Verify\n",
              kMaxPirfsPerImageCap, config.geom_max_iterations);
  std::printf("  %9s %9s %9s %9s %11s\n", "outliers", "ms", "inliers", "samples", "model");
  Arena arena;
  TwoViewVerifier verifier;
  arena.BeginSizing();
  verifier.Init(&arena, kMaxPirfsPerImageCap);
  if (!arena.Allocate(arena.used()).ok() || !verifier.Init(&arena, kMaxPirfsPerImageCap)) return;
  GeometryParams params;
  params.max_error_px = config.geom_max_error_px;
  params.max_iterations = config.geom_max_iterations;
  params.confidence = config.geom_confidence;
  params.homography_ratio = config.geom_homography_ratio;
  // A wall seen from two places: a mild projective map.
  const double h[9] = {0.92, 0.05, 30.0, -0.04, 0.97, 12.0, 1.5e-4, -0.8e-4, 1.0};
  Rng rng(2024);
  std::vector<PointPair> pairs(kMaxPirfsPerImageCap);
  const int shares[] = {0, 30, 50, 70, 100};
  for (int share : shares) {
    std::vector<double> ms;
    GeometryResult last;
    for (int trial = 0; trial < 101; ++trial) {
      for (int i = 0; i < kMaxPirfsPerImageCap; ++i) {
        const float x = static_cast<float>(rng.Below(640)), y = static_cast<float>(rng.Below(480));
        PointPair& p = pairs[static_cast<std::size_t>(i)];
        p.x1 = x;
        p.y1 = y;
        if (static_cast<int>(rng.Below(100)) < share) {
          p.x2 = static_cast<float>(rng.Below(640));
          p.y2 = static_cast<float>(rng.Below(480));
          continue;
        }
        const double w = h[6] * x + h[7] * y + h[8];
        p.x2 = static_cast<float>((h[0] * x + h[1] * y + h[2]) / w + 0.3 * Normal(&rng));
        p.y2 = static_cast<float>((h[3] * x + h[4] * y + h[5]) / w + 0.3 * Normal(&rng));
      }
      params.seed = static_cast<std::uint64_t>(trial) + 1;
      const double c0 = ThreadCpuMs();  // CPU time: fair on a shared machine
      last = verifier.Verify(pairs.data(), kMaxPirfsPerImageCap, params);
      ms.push_back(ThreadCpuMs() - c0);
    }
    const double median = Median(ms);
    std::printf("  %8d%% %9.3f %9d %9d %11s\n", share, median, last.inliers,
                last.iterations, GeometryModelName(last.model));
    if (share == 50) *ms_at_half = median;
  }
}

}  // namespace pirfnav::bench
