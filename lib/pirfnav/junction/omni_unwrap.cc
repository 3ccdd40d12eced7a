#include "pirfnav/junction/omni_unwrap.h"

#include <cmath>

namespace pirfnav {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

Status Validate(const UnwrapParams& p) {
  if (!Finite(p.cx) || !Finite(p.cy)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap.cx/cy must be finite (%g, %g)", p.cx, p.cy);
  }
  if (!Finite(p.inner_radius) || p.inner_radius < 0.0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap.inner_radius = %g must be finite and >= 0",
                         p.inner_radius);
  }
  if (!Finite(p.outer_radius) || p.outer_radius < 0.0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap.outer_radius = %g must be finite and >= 0",
                         p.outer_radius);
  }
  if (p.inner_radius == p.outer_radius) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap.inner_radius and outer_radius are equal (%g)",
                         p.inner_radius);
  }
  if (!Finite(p.start_deg)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap.start_deg must be finite");
  }
  return Status::Ok();
}

Status UnwrapOmnidirectional(const RgbImageView& omni, const UnwrapParams& p,
                             const RgbImageSpan& out) {
  PIRFNAV_TRY(Validate(p));
  if (omni.empty() || omni.stride < 3 * static_cast<std::ptrdiff_t>(omni.width)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap: empty omnidirectional frame or stride below 3 * width");
  }
  if (out.data == nullptr || out.width <= 0 || out.height <= 0 ||
      out.stride < 3 * static_cast<std::ptrdiff_t>(out.width)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "unwrap: empty panorama or stride below 3 * width");
  }
  const double sign = p.clockwise ? 1.0 : -1.0;  // image y grows downwards
  const double dr = (p.outer_radius - p.inner_radius) / out.height;
  const double max_x = omni.width - 1;
  const double max_y = omni.height - 1;
  for (int x = 0; x < out.width; ++x) {
    const double a = (p.start_deg + 360.0 * (x + 0.5) / out.width) * kPi / 180.0;
    const double ca = std::cos(a);
    const double sa = sign * std::sin(a);
    for (int y = 0; y < out.height; ++y) {
      const double r = p.outer_radius - dr * (y + 0.5);
      const double sx = p.cx + r * ca;
      const double sy = p.cy + r * sa;
      std::uint8_t* d = out.row(y) + 3 * x;
      if (!p.bilinear) {
        const double nx = std::floor(sx + 0.5);
        const double ny = std::floor(sy + 0.5);
        if (nx < 0.0 || ny < 0.0 || nx > max_x || ny > max_y) {
          d[0] = d[1] = d[2] = 0;
          continue;
        }
        const std::uint8_t* s = omni.row(static_cast<int>(ny)) + 3 * static_cast<int>(nx);
        d[0] = s[0];
        d[1] = s[1];
        d[2] = s[2];
        continue;
      }
      // Pixel centres at integer coordinates; a point up to half a pixel
      // outside is clamped to the edge, beyond that it is black.
      if (sx < -0.5 || sy < -0.5 || sx > max_x + 0.5 || sy > max_y + 0.5) {
        d[0] = d[1] = d[2] = 0;
        continue;
      }
      const double cx = sx < 0.0 ? 0.0 : (sx > max_x ? max_x : sx);
      const double cy = sy < 0.0 ? 0.0 : (sy > max_y ? max_y : sy);
      const int x0 = static_cast<int>(cx);
      const int y0 = static_cast<int>(cy);
      const int x1 = x0 < omni.width - 1 ? x0 + 1 : x0;
      const int y1 = y0 < omni.height - 1 ? y0 + 1 : y0;
      const double fx = cx - x0;
      const double fy = cy - y0;
      const std::uint8_t* r0 = omni.row(y0);
      const std::uint8_t* r1 = omni.row(y1);
      for (int c = 0; c < 3; ++c) {
        const double top = r0[3 * x0 + c] + fx * (r0[3 * x1 + c] - r0[3 * x0 + c]);
        const double bottom = r1[3 * x0 + c] + fx * (r1[3 * x1 + c] - r1[3 * x0 + c]);
        d[c] = static_cast<std::uint8_t>(top + fy * (bottom - top) + 0.5);
      }
    }
  }
  return Status::Ok();
}

}  // namespace pirfnav
