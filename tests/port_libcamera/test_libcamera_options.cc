// The libcamera backend's camera-free parts: camera selector, format names,
// option ranges, and the calls that must fail cleanly before Open().
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "pirfnav/port/libcamera_source.h"

using namespace pirfnav;

TEST_CASE("camera selector: empty is camera 0, digits an index, anything else an id") {
  LibcameraCameraSelector s;
  REQUIRE(ParseLibcameraCamera("", &s).ok());
  CHECK(s.by_index);
  CHECK(s.index == 0);
  REQUIRE(ParseLibcameraCamera(nullptr, &s).ok());
  CHECK(s.by_index);
  REQUIRE(ParseLibcameraCamera("2", &s).ok());
  CHECK(s.by_index);
  CHECK(s.index == 2);
  REQUIRE(ParseLibcameraCamera("/base/soc/i2c0mux/i2c@1/imx219@10", &s).ok());
  CHECK_FALSE(s.by_index);
  CHECK(std::string(s.id) == "/base/soc/i2c0mux/i2c@1/imx219@10");
  // A UVC id starts with a digit but is not all digits.
  REQUIRE(ParseLibcameraCamera("2-1.2:1.0-046d:0825", &s).ok());
  CHECK_FALSE(s.by_index);
  CHECK(std::string(s.id) == "2-1.2:1.0-046d:0825");
}

TEST_CASE("camera selector: out-of-range index and over-long id are named errors") {
  LibcameraCameraSelector s;
  Status st = ParseLibcameraCamera("1001", &s);
  CHECK(st.code() == StatusCode::kInvalidArgument);
  CHECK(std::strstr(st.message(), "index") != nullptr);
  CHECK(ParseLibcameraCamera("99999999999999999999", &s).code() == StatusCode::kInvalidArgument);
  const std::string long_id(LibcameraCameraSelector::kMaxId, 'x');
  st = ParseLibcameraCamera(long_id.c_str(), &s);
  CHECK(st.code() == StatusCode::kInvalidArgument);
  CHECK(std::strstr(st.message(), "id") != nullptr);
  const std::string max_id(LibcameraCameraSelector::kMaxId - 1, 'x');
  CHECK(ParseLibcameraCamera(max_id.c_str(), &s).ok());
}

TEST_CASE("format names round-trip, any case") {
  for (int i = 0; i < kLibcameraGrayFormatCount; ++i) {
    const auto f = static_cast<LibcameraGrayFormat>(i);
    LibcameraGrayFormat back = LibcameraGrayFormat::kR8;
    REQUIRE(ParseLibcameraGrayFormat(LibcameraGrayFormatName(f), &back));
    CHECK(back == f);
  }
  LibcameraGrayFormat f;
  CHECK(ParseLibcameraGrayFormat("nv12", &f));
  CHECK(f == LibcameraGrayFormat::kNv12);
  CHECK_FALSE(ParseLibcameraGrayFormat("YUYV", &f));  // no Y plane of its own
  CHECK_FALSE(ParseLibcameraGrayFormat("MJPEG", &f));
  CHECK_FALSE(ParseLibcameraGrayFormat(nullptr, &f));
}

TEST_CASE("frame luma: Y-plane formats in place, packed RGB converted in its byte order") {
  // Two rows of two pixels, stride 8 (2 bytes of padding a row): pure red,
  // pure blue / white, black, in libcamera's RGB888 memory order (B, G, R).
  const std::uint8_t rgb888[16] = {0, 0, 255, 255, 0, 0, 9, 9,
                                   255, 255, 255, 0, 0, 0, 9, 9};
  std::uint8_t luma[4] = {};
  GrayImageView v =
      LibcameraFrameLuma(LibcameraGrayFormat::kRgb888, rgb888, 8, 2, 2, luma);
  REQUIRE(v.data == luma);
  CHECK(v.width == 2);
  CHECK(v.height == 2);
  CHECK(v.stride == 2);
  CHECK(luma[0] == 77);   // red: 0.299 of full scale
  CHECK(luma[1] == 29);   // blue: 0.114
  CHECK(luma[2] == 255);  // white stays white
  CHECK(luma[3] == 0);
  // The same bytes read as BGR888 (R, G, B in memory) swap red and blue.
  v = LibcameraFrameLuma(LibcameraGrayFormat::kBgr888, rgb888, 8, 2, 2, luma);
  CHECK(luma[0] == 29);
  CHECK(luma[1] == 77);
  CHECK(LibcameraFirstPlaneBytesPerPixel(LibcameraGrayFormat::kRgb888) == 3);
  CHECK(LibcameraFirstPlaneBytesPerPixel(LibcameraGrayFormat::kBgr888) == 3);
  // A Y plane is handed out as it is, stride included; `luma` untouched.
  const std::uint8_t y[8] = {1, 2, 0, 0, 3, 4, 0, 0};
  for (LibcameraGrayFormat f : {LibcameraGrayFormat::kYuv420, LibcameraGrayFormat::kNv12,
                                LibcameraGrayFormat::kNv21, LibcameraGrayFormat::kYvu420,
                                LibcameraGrayFormat::kR8}) {
    CHECK(LibcameraFirstPlaneBytesPerPixel(f) == 1);
    v = LibcameraFrameLuma(f, y, 4, 2, 2, nullptr);
    CHECK(v.data == y);
    CHECK(v.stride == 4);
    CHECK(v.row(1)[1] == 4);
  }
}

TEST_CASE("options: defaults valid, each out-of-range field named") {
  LibcameraSourceOptions o;
  CHECK(ValidateLibcameraOptions(o).ok());
  struct Case {
    const char* field;
    void (*set)(LibcameraSourceOptions*);
  };
  const Case cases[] = {
      {"width", [](LibcameraSourceOptions* p) { p->width = 8; }},
      {"height", [](LibcameraSourceOptions* p) { p->height = 20000; }},
      {"buffer_count", [](LibcameraSourceOptions* p) { p->buffer_count = 2; }},
      {"buffer_count", [](LibcameraSourceOptions* p) {
         p->buffer_count = LibcameraSource::kMaxBuffers + 1;
       }},
      {"timeout_ms", [](LibcameraSourceOptions* p) { p->timeout_ms = 0; }},
      {"format_count", [](LibcameraSourceOptions* p) { p->format_count = 0; }},
      {"formats[1]", [](LibcameraSourceOptions* p) {
         p->formats[1] = static_cast<LibcameraGrayFormat>(17);
       }},
  };
  for (const Case& c : cases) {
    LibcameraSourceOptions bad;
    c.set(&bad);
    const Status s = ValidateLibcameraOptions(bad);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK_MESSAGE(std::strstr(s.message(), c.field) != nullptr, s.message());
  }
  o.buffer_count = 3;  // the minimum the handoff needs
  CHECK(ValidateLibcameraOptions(o).ok());
}

TEST_CASE("before Open(): Start, Next and Reopen fail cleanly, no manager started") {
  LibcameraSource src;
  CHECK(src.camera_count() == 0);
  CHECK(std::string(src.camera_id_at(0)).empty());
  CHECK(src.Start().code() == StatusCode::kFailedPrecondition);
  CHECK(src.Reopen().code() == StatusCode::kFailedPrecondition);
  Frame f;
  CHECK(src.Next(&f).code() == StatusCode::kFailedPrecondition);
  CHECK_FALSE(src.device_lost());
  CHECK_FALSE(src.streaming());
  CHECK(src.dropped() == 0);
  CHECK(src.buffer_bytes() == 0);
  CHECK(src.luma_bytes() == 0);
  src.Stop();  // idempotent, harmless
  LibcameraSourceOptions bad;
  bad.buffer_count = 1;
  CHECK(src.Open(LibcameraCameraSelector{}, bad).code() == StatusCode::kInvalidArgument);
}
