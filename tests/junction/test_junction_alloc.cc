// JunctionDetector::Detect and the panoramic route's Next() allocate
// nothing after Init / Open.
#include <doctest/doctest.h>

#include "../alloc_count.h"  // malloc & co. and operator new, counted
#include "pirfnav/junction/junction_detector.h"
#include "pirfnav/port/panorama_route.h"

namespace pirfnav {
namespace {

TEST_CASE("junction detection allocates nothing after Init") {
  PanoramaRouteOptions ro;
  ro.frames = 30;
  PanoramaRouteSource source;
  REQUIRE(source.Open(ro).ok());
  JunctionOptions jo;
  jo.max_width = ro.width;
  jo.max_height = ro.height;
  JunctionDetector detector;
  REQUIRE(detector.Init(jo).ok());
  Frame frame;
  JunctionResult result;
  int detected = 0;
  const long before = pirfnav_test::Allocations();
  for (int i = 0; i < ro.frames; ++i) {
    if (!source.Next(&frame).ok()) break;
    if (detector.Detect(source.rgb(), &result).ok()) ++detected;
  }
  const long after = pirfnav_test::Allocations();
  CHECK(after == before);
  CHECK(detected == ro.frames);
}

}  // namespace
}  // namespace pirfnav
