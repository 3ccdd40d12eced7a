// The SIFT edge's feature_max_width: a wide frame is reduced by the core's
// BoxResample before SIFT, exactly as if the caller had reduced it; a frame
// no wider than the limit is untouched.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "pirfnav/core/box_resample.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/features/sift_extractor.h"

namespace pirfnav {
namespace {

// Blurred random blocks: corners and blobs at several scales for SIFT.
std::vector<std::uint8_t> Texture(int w, int h, std::uint64_t seed) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(w) * h);
  Rng rng(seed);
  const int cell = 12;
  const int cw = (w + cell - 1) / cell, ch = (h + cell - 1) / cell;
  std::vector<std::uint8_t> cells(static_cast<std::size_t>(cw) * ch);
  for (auto& c : cells) c = static_cast<std::uint8_t>(rng.Below(256));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      img[static_cast<std::size_t>(y) * w + x] = cells[(y / cell) * cw + x / cell];
    }
  }
  return img;
}

std::vector<Descriptor> Extract(const Config& c, const GrayImageView& view) {
  SiftExtractor sift;
  REQUIRE(sift.Init(c).ok());
  std::vector<Descriptor> out(static_cast<std::size_t>(c.max_keypoints));
  Result<int> n = sift.Extract(view, out.data());
  REQUIRE(n.ok());
  out.resize(static_cast<std::size_t>(n.value()));
  return out;
}

bool Same(const std::vector<Descriptor>& a, const std::vector<Descriptor>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(a[i].v, b[i].v, sizeof a[i].v) != 0) return false;
  }
  return true;
}

TEST_CASE("feature_max_width: a wide frame gives what its reduced copy gives") {
  const std::vector<std::uint8_t> wide = Texture(640, 480, 7);
  const GrayImageView wide_view{wide.data(), 640, 480, 640};
  std::vector<std::uint8_t> half(320 * 240);
  std::vector<std::uint64_t> acc(320);
  BoxResample(wide_view, GrayImageSpan{half.data(), 320, 240, 320}, acc.data());

  Config limited;
  limited.feature_max_width = 320;
  const std::vector<Descriptor> from_wide = Extract(limited, wide_view);
  const std::vector<Descriptor> from_half =
      Extract(Config{}, GrayImageView{half.data(), 320, 240, 320});
  const std::vector<Descriptor> full = Extract(Config{}, wide_view);
  CHECK(from_wide.size() > 50);
  CHECK(Same(from_wide, from_half));
  CHECK(!Same(from_wide, full));  // the limit did something
}

TEST_CASE("feature_max_width: a frame no wider than the limit is untouched") {
  const std::vector<std::uint8_t> img = Texture(300, 200, 9);
  const GrayImageView view{img.data(), 300, 200, 300};
  Config limited;
  limited.feature_max_width = 320;
  CHECK(Same(Extract(limited, view), Extract(Config{}, view)));
  limited.feature_max_width = 300;
  CHECK(Same(Extract(limited, view), Extract(Config{}, view)));
}

}  // namespace
}  // namespace pirfnav
