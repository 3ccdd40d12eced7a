// The file port's colour view (FileSourceOptions::colour, FileSource::rgb(),
// ImageDecoder::DecodeRgb): colour files give their RGB, grayscale files
// none, and the luma every other part of pirfnav reads is unchanged.
#include <doctest/doctest.h>
#include <png.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "jpeg_encode.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/image_decoder.h"
#include "temp_dir.h"

namespace {

using pirfnav::DecodeLimits;
using pirfnav::FileSource;
using pirfnav::FileSourceOptions;
using pirfnav::Frame;
using pirfnav::ImageDecoder;
using pirfnav::RgbImageSpan;
using pirfnav::RgbImageView;
using pirfnav::StatusCode;
using Bytes = std::vector<std::uint8_t>;
using pirfnav_test::TempDir;
using pirfnav_test::WriteFile;

// A colourful test pattern: 8x8 blocks of distinct flat colours (so a JPEG
// keeps them close).
Bytes Pattern(int w, int h) {
  Bytes px(static_cast<std::size_t>(3 * w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &px[static_cast<std::size_t>(3 * (y * w + x))];
      const int bx = x / 16, by = y / 16;
      p[0] = static_cast<std::uint8_t>(40 + (bx * 70) % 180);
      p[1] = static_cast<std::uint8_t>(40 + (by * 90) % 180);
      p[2] = static_cast<std::uint8_t>(40 + ((bx + by) * 50) % 180);
    }
  }
  return px;
}

Bytes MakePpm(int w, int h, const Bytes& rgb) {
  const std::string header = "P6\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  Bytes out(header.begin(), header.end());
  out.insert(out.end(), rgb.begin(), rgb.end());
  return out;
}

Bytes MakePlainPpm(int w, int h, const Bytes& rgb) {
  std::string text = "P3\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  for (std::uint8_t v : rgb) text += std::to_string(v) + " ";
  return Bytes(text.begin(), text.end());
}

Bytes MakePng(int w, int h, const Bytes& px, bool colour) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(w);
  image.height = static_cast<png_uint_32>(h);
  image.format = colour ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  png_alloc_size_t size = 0;
  REQUIRE(png_image_write_get_memory_size(image, size, 0, px.data(), 0, nullptr));
  Bytes out(size);
  REQUIRE(png_image_write_to_memory(&image, out.data(), &size, 0, px.data(), 0, nullptr));
  out.resize(size);
  return out;
}

// Opens `path` with and without colour and checks the luma is the same;
// returns the colour view of the first frame (copied).
Bytes FirstFrameColour(const std::string& path, int* w, int* h, FileSourceOptions o = {}) {
  FileSource plain, colour;
  REQUIRE(plain.Open(path.c_str(), o).ok());
  o.colour = true;
  REQUIRE(colour.Open(path.c_str(), o).ok());
  Frame a, b;
  REQUIRE(plain.Next(&a).ok());
  const auto s = colour.Next(&b);
  REQUIRE_MESSAGE(s.ok(), s.message());
  REQUIRE(a.image.width == b.image.width);
  REQUIRE(a.image.height == b.image.height);
  for (int y = 0; y < a.image.height; ++y) {
    REQUIRE(std::memcmp(a.image.row(y), b.image.row(y), static_cast<std::size_t>(a.image.width)) == 0);
  }
  CHECK(plain.rgb().empty());
  const RgbImageView v = colour.rgb();
  *w = v.width;
  *h = v.height;
  Bytes out;
  for (int y = 0; y < v.height; ++y) out.insert(out.end(), v.row(y), v.row(y) + 3 * v.width);
  return out;
}

int MaxDifference(const Bytes& a, const Bytes& b) {
  REQUIRE(a.size() == b.size());
  int worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

TEST_CASE("colour PPM (P6, P3) and PNG frames give their RGB, luma unchanged") {
  TempDir dir;
  const Bytes px = Pattern(37, 21);
  WriteFile(dir / "a.ppm", MakePpm(37, 21, px));
  WriteFile(dir / "b.ppm", MakePlainPpm(37, 21, px));
  WriteFile(dir / "c.png", MakePng(37, 21, px, true));
  for (const char* name : {"a.ppm", "b.ppm", "c.png"}) {
    CAPTURE(name);
    int w = 0, h = 0;
    const Bytes rgb = FirstFrameColour(dir / name, &w, &h);
    CHECK(w == 37);
    CHECK(h == 21);
    CHECK(rgb == px);
  }
}

TEST_CASE("colour JPEG frames give their RGB, luma unchanged") {
  TempDir dir;
  const int w = 64, h = 48;
  const Bytes px = Pattern(w, h);
  pirfnav_test::JpegSpec spec;
  spec.width = w;
  spec.height = h;
  spec.quality = 95;
  const int samplings[3][3][2] = {{{1, 1}, {1, 1}, {1, 1}},   // 4:4:4
                                  {{2, 2}, {1, 1}, {1, 1}},   // 4:2:0
                                  {{2, 1}, {1, 1}, {1, 1}}};  // 4:2:2
  for (int k = 0; k < 3; ++k) {
    CAPTURE(k);
    std::memcpy(spec.sampling, samplings[k], sizeof(spec.sampling));
    const char* const names[3] = {"f0.jpg", "f1.jpg", "f2.jpg"};
    const std::string path = dir / names[k];
    WriteFile(path, pirfnav_test::EncodeJpeg(spec, px.data()));
    int ow = 0, oh = 0;
    const Bytes rgb = FirstFrameColour(path, &ow, &oh);
    CHECK(ow == w);
    CHECK(oh == h);
    // Lossy, and chroma subsampled at the block edges: close on average.
    long total = 0;
    for (std::size_t i = 0; i < rgb.size(); ++i) total += std::abs(rgb[i] - px[i]);
    CHECK(static_cast<double>(total) / static_cast<double>(rgb.size()) < 6.0);
  }
  spec.rgb_colorspace = true;  // stored as RGB (Adobe marker)
  std::memcpy(spec.sampling, samplings[0], sizeof(spec.sampling));
  WriteFile(dir / "rgb.jpg", pirfnav_test::EncodeJpeg(spec, px.data()));
  int ow = 0, oh = 0;
  CHECK(MaxDifference(FirstFrameColour(dir / "rgb.jpg", &ow, &oh), px) < 40);
}

TEST_CASE("the widest colour JPEG fits the arena sized for colour") {
  // The worst sampling for the arena (luma 1x2, chroma 1x4: 10 blocks an
  // MCU) at the limit's width.
  const int w = 4096, h = 32;
  const Bytes px = Pattern(w, h);
  pirfnav_test::JpegSpec spec;
  spec.width = w;
  spec.height = h;
  const int worst[3][2] = {{1, 2}, {1, 4}, {1, 4}};
  std::memcpy(spec.sampling, worst, sizeof(spec.sampling));
  const Bytes jpeg = pirfnav_test::EncodeJpeg(spec, px.data());
  ImageDecoder decoder;
  REQUIRE(decoder.Init(DecodeLimits{w, h}, true).ok());
  Bytes out(static_cast<std::size_t>(3 * w * h));
  RgbImageSpan rgb{out.data(), 0, 0, 0};
  bool colour = false;
  const auto s = decoder.DecodeRgb(jpeg.data(), jpeg.size(), "wide.jpg", DecodeLimits{w, h},
                                   out.size(), &rgb, &colour);
  CHECK_MESSAGE(s.ok(), s.message());
  CHECK(colour);
  CHECK(rgb.width == w);
  // 4:2:0 too.
  const int yuv420[3][2] = {{2, 2}, {1, 1}, {1, 1}};
  std::memcpy(spec.sampling, yuv420, sizeof(spec.sampling));
  const Bytes jpeg420 = pirfnav_test::EncodeJpeg(spec, px.data());
  CHECK(decoder.DecodeRgb(jpeg420.data(), jpeg420.size(), "wide420.jpg", DecodeLimits{w, h},
                          out.size(), &rgb, &colour).ok());
  // The narrowest too (the arena's fixed part).
  ImageDecoder narrow;
  REQUIRE(narrow.Init(DecodeLimits{16, h}, true).ok());
  spec.width = 16;
  std::memcpy(spec.sampling, worst, sizeof(spec.sampling));
  const Bytes small_px = Pattern(16, h);
  const Bytes jpeg16 = pirfnav_test::EncodeJpeg(spec, small_px.data());
  const auto s16 = narrow.DecodeRgb(jpeg16.data(), jpeg16.size(), "narrow.jpg",
                                    DecodeLimits{16, h}, out.size(), &rgb, &colour);
  CHECK_MESSAGE(s16.ok(), s16.message());
  CHECK(rgb.width == 16);
  // Too small a buffer for colour: refused before decoding.
  CHECK(decoder.DecodeRgb(jpeg420.data(), jpeg420.size(), "small.jpg", DecodeLimits{w, h},
                          out.size() - 1, &rgb, &colour).code() == StatusCode::kResourceExhausted);
}

TEST_CASE("grayscale files have no colour view") {
  TempDir dir;
  const Bytes gray(static_cast<std::size_t>(20 * 10), 90);
  static const char kHeader[] = "P5\n20 10\n255\n";
  Bytes file(sizeof(kHeader) - 1 + gray.size(), 90);  // the raster is all 90
  std::memcpy(file.data(), kHeader, sizeof(kHeader) - 1);
  WriteFile(dir / "g.pgm", file);
  WriteFile(dir / "g.png", MakePng(20, 10, gray, false));
  pirfnav_test::JpegSpec spec;
  spec.width = 20;
  spec.height = 10;
  spec.components = 1;
  spec.sampling[0][0] = 1;
  WriteFile(dir / "g.jpg", pirfnav_test::EncodeJpeg(spec, gray.data()));
  for (const char* name : {"g.pgm", "g.png", "g.jpg"}) {
    CAPTURE(name);
    int w = -1, h = -1;
    const Bytes rgb = FirstFrameColour(dir / name, &w, &h);
    CHECK(rgb.empty());
    CHECK(w == 0);
  }
}

TEST_CASE("colour needs scale 1 and single images") {
  TempDir dir;
  WriteFile(dir / "a.ppm", MakePpm(4, 4, Pattern(4, 4)));
  FileSource s;
  FileSourceOptions o;
  o.colour = true;
  o.scale = 0.5;
  CHECK(s.Open((dir / "a.ppm").c_str(), o).code() == StatusCode::kInvalidArgument);
  o.scale = 1.0;
  const std::string right = dir / "a.ppm";
  o.right = right.c_str();
  CHECK(s.Open((dir / "a.ppm").c_str(), o).code() == StatusCode::kInvalidArgument);
  o.right = nullptr;
  REQUIRE(s.Open((dir / "a.ppm").c_str(), o).ok());
  Frame f;
  REQUIRE(s.Next(&f).ok());
  CHECK(s.rgb().width == 4);
  CHECK(s.Next(&f).code() == StatusCode::kOutOfRange);
  CHECK(s.rgb().empty());
}

}  // namespace
