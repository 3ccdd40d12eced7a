#include "pirfnav/core/descriptor.h"

#include <cmath>

namespace pirfnav {

bool Descriptor::Normalize() {
  const float n2 = Dot(*this);
  if (!(n2 > 0.f)) {
    for (float& x : v) x = 0.f;
    return false;
  }
  const float inv = 1.f / std::sqrt(n2);
  for (float& x : v) x *= inv;
  return true;
}

}  // namespace pirfnav
