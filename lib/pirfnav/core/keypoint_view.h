// A frame's keypoints as their holder keeps them (not copied): `count`
// unit-length descriptors, strongest first, and each one's position in
// pixels, index for index.
#pragma once

#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"

namespace pirfnav {

struct KeypointView {
  const Descriptor* descriptors = nullptr;
  const ImagePoint* points = nullptr;
  int count = 0;
};

}  // namespace pirfnav
