// Omnidirectional (catadioptric / fisheye) frame -> 360 degree panorama.
//
// Thesis 3.4: the junction module "takes an omnidirectional image as input,
// unwraps it into a panoramic image". The unwrap is the polar-to-
// rectangular map around the mirror's centre:
//
//   column x (0 .. width-1)  -> azimuth  a = start_deg + 360 * (x + 0.5) / width
//                               (counter-clockwise in image coordinates
//                               when clockwise = false: x right, y down,
//                               a = 0 points to +x, a = 90 to -y)
//   row y (0 = top .. height-1) -> radius r = outer - (outer - inner) * (y + 0.5) / height
//
// so the top row is the outer ring and the bottom row the inner one. With
// the usual upward-looking mirror the inner ring sees the ground next to
// the robot and the outer ring the horizon and above: the panorama comes
// out with the road at the bottom, as the junction detector expects. Use
// inner > outer for a camera whose inner ring sees the sky.
//
// A panorama point falls on image point (cx + r cos a, cy - r sin a)
// (clockwise = false) or (cx + r cos a, cy + r sin a) (clockwise = true).
// Points outside the frame become black (0, 0, 0), which the detector
// ignores (below its min_intensity).
#pragma once

#include "pirfnav/core/rgb_image.h"
#include "pirfnav/core/status.h"

namespace pirfnav {

struct UnwrapParams {
  double cx = 0.0;            // mirror centre in the omni frame, px
  double cy = 0.0;
  double inner_radius = 0.0;  // px; the bottom row of the panorama
  double outer_radius = 0.0;  // px; the top row
  double start_deg = 0.0;     // azimuth of the left edge of column 0
  bool clockwise = false;     // see the header comment
  bool bilinear = true;       // else nearest neighbour
};

// InvalidArgument naming the field: radii not finite or equal, negative
// radius, centre not finite.
Status Validate(const UnwrapParams& params);

// Fills out (its width/height give the panorama size) from `omni`.
// InvalidArgument for an empty frame or panorama, a panorama stride below
// 3 * width, or bad params. Allocates nothing.
Status UnwrapOmnidirectional(const RgbImageView& omni, const UnwrapParams& params,
                             const RgbImageSpan& out);

}  // namespace pirfnav
