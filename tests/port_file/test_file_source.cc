// Tests for port/file: decoders, resampling, listing, pairing and the
// skip-and-continue contract for bad files. All inputs are generated here
// into a fresh temp folder, so the suite needs no data files.
#include <doctest/doctest.h>
#include <png.h>
#include <stdlib.h>
#include <turbojpeg.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "pirfnav/port/file_source.h"
#include "pirfnav/port/image_decoder.h"
#include "jpeg_encode.h"
#include "temp_dir.h"

namespace {

using pirfnav::BoxResample;
using pirfnav::DecodeLimits;
using pirfnav::FileSource;
using pirfnav::FileSourceOptions;
using pirfnav::Frame;
using pirfnav::GrayImageSpan;
using pirfnav::GrayImageView;
using pirfnav::ImageDecoder;
using pirfnav::Status;
using pirfnav::StatusCode;
using Bytes = std::vector<std::uint8_t>;
using pirfnav_test::TempDir;
using pirfnav_test::WriteFile;

void WriteText(const std::string& path, const std::string& text) {
  WriteFile(path, Bytes(text.begin(), text.end()));
}

Bytes Concat(const std::string& header, const Bytes& body) {
  Bytes out(header.begin(), header.end());
  out.insert(out.end(), body.begin(), body.end());
  return out;
}

Bytes MakePgm(int w, int h, const Bytes& pixels) {
  REQUIRE(pixels.size() == static_cast<std::size_t>(w * h));
  return Concat("P5\n# made by the test\n" + std::to_string(w) + " " +
                    std::to_string(h) + "\n255\n",
                pixels);
}

Bytes MakePpm(int w, int h, const Bytes& rgb) {
  REQUIRE(rgb.size() == static_cast<std::size_t>(3 * w * h));
  return Concat("P6 " + std::to_string(w) + " " + std::to_string(h) + " 255\n",
                rgb);
}

// A w x h image whose pixel (x, y) is seed + x + 7y (mod 256).
Bytes Pattern(int w, int h, int seed) {
  Bytes p(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      p[static_cast<std::size_t>(y * w + x)] =
          static_cast<std::uint8_t>((seed + x + 7 * y) & 0xFF);
    }
  }
  return p;
}

// Smooth content so lossy JPEG stays close to it.
Bytes Gradient(int w, int h) {
  Bytes p(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      p[static_cast<std::size_t>(y * w + x)] =
          static_cast<std::uint8_t>(20 + (x * 200) / w + (y * 30) / h);
    }
  }
  return p;
}

// Deterministic noise (LCG): incompressible, so PNG data is long.
Bytes Noise(std::size_t n, std::uint32_t seed) {
  Bytes p(n);
  for (auto& b : p) {
    seed = seed * 1664525u + 1013904223u;
    b = static_cast<std::uint8_t>(seed >> 24);
  }
  return p;
}

Bytes MakeJpeg(int w, int h, const Bytes& gray, int flags = 0) {
  tjhandle tj = tjInitCompress();
  REQUIRE(tj != nullptr);
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const int rc = tjCompress2(tj, gray.data(), w, w, h, TJPF_GRAY, &buf, &size,
                             TJSAMP_GRAY, 95, flags);
  Bytes out;
  if (rc == 0) out.assign(buf, buf + size);
  tjFree(buf);
  tjDestroy(tj);
  REQUIRE(rc == 0);
  return out;
}

Bytes MakePng(int w, int h, const Bytes& gray) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(w);
  image.height = static_cast<png_uint_32>(h);
  image.format = PNG_FORMAT_GRAY;
  png_alloc_size_t size = 0;
  REQUIRE(png_image_write_get_memory_size(image, size, 0, gray.data(), 0,
                                          nullptr));
  Bytes out(size);
  REQUIRE(png_image_write_to_memory(&image, out.data(), &size, 0, gray.data(),
                                    0, nullptr));
  out.resize(size);
  return out;
}

std::uint32_t Crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void PutBe32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

// Offset of the first JPEG marker `code` (the byte after 0xFF).
std::size_t FindMarker(const Bytes& jpeg, std::uint8_t code) {
  for (std::size_t i = 2; i + 1 < jpeg.size(); ++i) {
    if (jpeg[i] == 0xFF && jpeg[i + 1] == code) return i;
  }
  FAIL("marker not found");
  return 0;
}

Bytes Pixels(const GrayImageView& v) {
  Bytes out;
  for (int y = 0; y < v.height; ++y) {
    out.insert(out.end(), v.row(y), v.row(y) + v.width);
  }
  return out;
}

bool Contains(const Status& s, const std::string& needle) {
  return std::strstr(s.message(), needle.c_str()) != nullptr;
}

// Decodes one in-memory file with a fresh decoder into a local buffer.
struct Decoded {
  Status status;
  GrayImageView view;
  Bytes storage;
};
Decoded DecodeBytes(const Bytes& file, DecodeLimits limits = {},
                    std::size_t capacity = 1u << 20) {
  static ImageDecoder decoder;
  Decoded d;
  d.storage.resize(capacity);
  REQUIRE(decoder.Init().ok());
  GrayImageSpan span{d.storage.data(), 0, 0, 0};
  d.status =
      decoder.Decode(file.data(), file.size(), "mem.img", limits, capacity, &span);
  d.view = span.view();
  return d;
}

// The core contract for bad input: a folder holds a_good.pgm, the bad file
// (its name must sort between "a" and "z") and z_good.pgm; the bad one
// fails with the given code(s) and its name, at index 1, and the source
// goes on to deliver z_good.pgm as index 2.
void ExpectSkippedBetweenGoodFiles(const std::string& bad_name,
                                   const Bytes& bad_bytes,
                                   std::initializer_list<StatusCode> codes,
                                   FileSourceOptions options = {}) {
  TempDir dir;
  const Bytes good_a = Pattern(4, 3, 10);
  const Bytes good_z = Pattern(5, 2, 90);
  WriteFile(dir / "a_good.pgm", MakePgm(4, 3, good_a));
  WriteFile(dir / bad_name, bad_bytes);
  WriteFile(dir / "z_good.pgm", MakePgm(5, 2, good_z));

  FileSource source;
  const Status open = source.Open(dir.path().c_str(), options);
  INFO(open.message());
  REQUIRE(open.ok());
  REQUIRE(source.size() == 3);

  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 0);
  CHECK(Pixels(frame.image) == good_a);

  const Status bad = source.Next(&frame);
  INFO("bad file status: ", pirfnav::StatusCodeName(bad.code()), " ",
       bad.message());
  CHECK_FALSE(bad.ok());
  bool code_ok = false;
  for (StatusCode c : codes) code_ok = code_ok || bad.code() == c;
  CHECK(code_ok);
  CHECK(Contains(bad, bad_name));
  CHECK(frame.index == 1);
  CHECK(frame.image.empty());

  const Status next = source.Next(&frame);
  INFO(next.message());
  REQUIRE(next.ok());
  CHECK(frame.index == 2);
  CHECK(std::string(frame.name) == "z_good.pgm");
  CHECK(frame.image.width == 5);
  CHECK(frame.image.height == 2);
  CHECK(Pixels(frame.image) == good_z);

  CHECK(source.Next(&frame).code() == StatusCode::kOutOfRange);
}

}  // namespace

// ---- decoders -------------------------------------------------------------

TEST_CASE("PGM P5 decodes exact pixels") {
  const Bytes pixels = Noise(13 * 7, 1);
  const Decoded d = DecodeBytes(MakePgm(13, 7, pixels));
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(d.view.width == 13);
  CHECK(d.view.height == 7);
  CHECK(d.view.stride == 13);
  CHECK(Pixels(d.view) == pixels);
}

TEST_CASE("PGM plain P2 and maxval rescaling") {
  // maxval 15: 0 -> 0, 15 -> 255, 7 -> round(7*255/15) = 119.
  const std::string text = "P2\n# plain\n3 2\n15\n0 7 15\n 15 7\n0\n";
  const Decoded d = DecodeBytes(Bytes(text.begin(), text.end()));
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(Pixels(d.view) == Bytes{0, 119, 255, 255, 119, 0});
}

TEST_CASE("PGM 16-bit maxval is rescaled to 8 bits") {
  // Big-endian samples, maxval 65535: 0x0000 -> 0, 0xFFFF -> 255,
  // 0x8080 (32896) -> round(32896*255/65535) = 128.
  const Bytes d16 = Concat("P5 3 1 65535\n", Bytes{0x00, 0x00, 0xFF, 0xFF, 0x80, 0x80});
  const Decoded d = DecodeBytes(d16);
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(Pixels(d.view) == Bytes{0, 255, 128});
}

TEST_CASE("PPM P6 converts to gray with integer BT.601 luma") {
  const Bytes rgb = {255, 0, 0,   0, 255, 0,     0,  0,  255,
                     255, 255, 255, 10, 20, 30, 0, 0, 0};
  const Decoded d = DecodeBytes(MakePpm(3, 2, rgb));
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(d.view.width == 3);
  CHECK(d.view.height == 2);
  // (77 R + 150 G + 29 B + 128) >> 8
  CHECK(Pixels(d.view) == Bytes{77, 149, 29, 255, 18, 0});
}

TEST_CASE("PPM plain P3 converts to gray") {
  const std::string text = "P3 2 1 255\n255 0 0  10 20 30\n";
  const Decoded d = DecodeBytes(Bytes(text.begin(), text.end()));
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(Pixels(d.view) == Bytes{77, 18});
}

TEST_CASE("JPEG decodes with right size and pixels close to the source") {
  const int w = 64, h = 48;
  const Bytes src = Gradient(w, h);
  const Decoded d = DecodeBytes(MakeJpeg(w, h, src));
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(d.view.width == w);
  CHECK(d.view.height == h);
  const Bytes got = Pixels(d.view);
  REQUIRE(got.size() == src.size());
  int max_diff = 0;
  long total = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const int diff = std::abs(int{got[i]} - int{src[i]});
    max_diff = std::max(max_diff, diff);
    total += diff;
  }
  CHECK(max_diff <= 12);
  CHECK(static_cast<double>(total) / static_cast<double>(got.size()) < 2.0);
}

TEST_CASE("PNG decodes exact pixels") {
  const Bytes pixels = Noise(17 * 9, 7);
  const Decoded d = DecodeBytes(MakePng(17, 9, pixels));
  INFO(d.status.message());
  REQUIRE(d.status.ok());
  CHECK(d.view.width == 17);
  CHECK(d.view.height == 9);
  CHECK(Pixels(d.view) == pixels);
}

TEST_CASE("format is detected by magic bytes not extension") {
  using pirfnav::DetectImageFormat;
  using pirfnav::ImageFormat;
  const Bytes png = MakePng(2, 2, Bytes{1, 2, 3, 4});
  const Bytes jpeg = MakeJpeg(8, 8, Gradient(8, 8));
  const Bytes pgm = MakePgm(1, 1, Bytes{5});
  const std::string text = "just some text";
  CHECK(DetectImageFormat(png.data(), png.size()) == ImageFormat::kPng);
  CHECK(DetectImageFormat(jpeg.data(), jpeg.size()) == ImageFormat::kJpeg);
  CHECK(DetectImageFormat(pgm.data(), pgm.size()) == ImageFormat::kPnm);
  CHECK(DetectImageFormat(reinterpret_cast<const std::uint8_t*>(text.data()),
                          text.size()) == ImageFormat::kUnknown);
  // A PNG saved as "x.jpg" still decodes as PNG.
  TempDir dir;
  WriteFile(dir / "x.jpg", png);
  FileSource source;
  REQUIRE(source.Open((dir / "x.jpg").c_str(), {}).ok());
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(Pixels(frame.image) == Bytes{1, 2, 3, 4});
}

TEST_CASE("decoder checks limits and capacity before decoding") {
  const Bytes pgm = MakePgm(10, 10, Pattern(10, 10, 0));
  const Decoded too_wide = DecodeBytes(pgm, DecodeLimits{8, 100});
  CHECK(too_wide.status.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(too_wide.status, "mem.img"));
  const Decoded too_small_buffer = DecodeBytes(pgm, DecodeLimits{}, 99);
  CHECK(too_small_buffer.status.code() == StatusCode::kResourceExhausted);
  const Decoded jpeg =
      DecodeBytes(MakeJpeg(16, 16, Gradient(16, 16)), DecodeLimits{8, 8});
  CHECK(jpeg.status.code() == StatusCode::kResourceExhausted);
  const Decoded png = DecodeBytes(MakePng(4, 9, Bytes(36, 0)), DecodeLimits{8, 8});
  CHECK(png.status.code() == StatusCode::kResourceExhausted);
  const Bytes pbm = Concat("P4 8 1\n", Bytes{0xAA});
  CHECK(DecodeBytes(pbm).status.code() == StatusCode::kInvalidArgument);
}

// ---- listing --------------------------------------------------------------

TEST_CASE("NaturalLess orders digit runs by value") {
  using pirfnav::NaturalLess;
  CHECK(NaturalLess("f2", "f10"));
  CHECK_FALSE(NaturalLess("f10", "f2"));
  CHECK(NaturalLess("f1", "f1a"));
  CHECK(NaturalLess("a9b", "a10a"));
  CHECK(NaturalLess("img_0009.png", "img_10.png"));
  CHECK(NaturalLess("f01", "f1"));  // equal value: strcmp decides
  CHECK_FALSE(NaturalLess("f1", "f01"));
  CHECK_FALSE(NaturalLess("f7", "f7"));
}

TEST_CASE("folder is listed in natural order with image extensions only") {
  TempDir dir;
  const Bytes px = {0};
  for (const char* name : {"f10.pgm", "f2.PGM", "f1.pgm", "f100.Png"}) {
    WriteFile(dir / name, MakePgm(1, 1, px));  // content by magic, not name
  }
  WriteText(dir / "notes.txt", "not an image");
  WriteFile(dir / ".hidden.pgm", MakePgm(1, 1, px));
  std::filesystem::create_directory(dir / "sub.pgm");  // a folder, not a file

  FileSource source;
  REQUIRE(source.Open(dir.path().c_str(), {}).ok());
  REQUIRE(source.size() == 4);
  CHECK(std::string(source.path(0)) == dir / "f1.pgm");
  CHECK(std::string(source.path(1)) == dir / "f2.PGM");
  CHECK(std::string(source.path(2)) == dir / "f10.pgm");
  CHECK(std::string(source.path(3)) == dir / "f100.Png");
  CHECK(source.path(4) == nullptr);
  CHECK(source.path(-1) == nullptr);
  CHECK_FALSE(source.paired());

  Frame frame;
  for (int i = 0; i < 4; ++i) {
    REQUIRE(source.Next(&frame).ok());
    CHECK(frame.index == i);
    CHECK(frame.decode_ms >= 0.0);
  }
  CHECK(std::string(frame.name) == "f100.Png");
  CHECK(source.Next(&frame).code() == StatusCode::kOutOfRange);
  source.Rewind();
  REQUIRE(source.Next(&frame).ok());
  CHECK(std::string(frame.name) == "f1.pgm");
}

TEST_CASE("list file with comments relative paths and pairs") {
  TempDir dir;
  const Bytes l0 = Pattern(3, 2, 0), r0 = Pattern(2, 2, 100);
  const Bytes l1 = Pattern(2, 2, 50), r1 = Pattern(1, 2, 200);
  const Bytes l2 = Pattern(1, 1, 9), r2 = Pattern(1, 1, 8);
  WriteFile(dir / "img/l0.pgm", MakePgm(3, 2, l0));
  WriteFile(dir / "img/r0.png", MakePng(2, 2, r0));
  WriteFile(dir / "abs/l 1.pgm", MakePgm(2, 2, l1));  // space: comma line
  WriteFile(dir / "img/r1.pgm", MakePgm(1, 2, r1));
  WriteFile(dir / "img/l2.pgm", MakePgm(1, 1, l2));
  WriteFile(dir / "img/r2.pgm", MakePgm(1, 1, r2));
  WriteText(dir / "pairs.txt",
            "# left right\n"
            "\n"
            "img/l0.pgm   img/r0.png\n"
            "  " + (dir / "abs/l 1.pgm") + " , img/r1.pgm   # trailing comment\n"
            "\t\n"
            "img/l2.pgm,img/r2.pgm\r\n"
            "#img/never.pgm img/never.pgm\n");

  FileSource source;
  const Status open = source.Open((dir / "pairs.txt").c_str(), {});
  INFO(open.message());
  REQUIRE(open.ok());
  REQUIRE(source.size() == 3);
  CHECK(source.paired());
  CHECK(std::string(source.path(0)) == dir / "img/l0.pgm");
  CHECK(std::string(source.right_path(0)) == dir / "img/r0.png");
  CHECK(std::string(source.path(1)) == dir / "abs/l 1.pgm");
  CHECK(std::string(source.right_path(1)) == dir / "img/r1.pgm");
  CHECK(std::string(source.right_path(2)) == dir / "img/r2.pgm");

  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.image.width == 5);
  CHECK(frame.image.height == 2);
  CHECK(Pixels(frame.image) == Bytes{l0[0], l0[1], l0[2], r0[0], r0[1],
                                     l0[3], l0[4], l0[5], r0[2], r0[3]});
  REQUIRE(source.Next(&frame).ok());
  CHECK(std::string(frame.name) == "l 1.pgm");
  CHECK(Pixels(frame.image) == Bytes{l1[0], l1[1], r1[0], l1[2], l1[3], r1[1]});
  REQUIRE(source.Next(&frame).ok());
  CHECK(Pixels(frame.image) == Bytes{l2[0], r2[0]});
  CHECK(source.Next(&frame).code() == StatusCode::kOutOfRange);
}

TEST_CASE("list file of single paths resolves against its folder") {
  TempDir dir;
  WriteFile(dir / "seq/a.pgm", MakePgm(1, 1, Bytes{1}));
  WriteFile(dir / "seq/b.pgm", MakePgm(1, 1, Bytes{2}));
  WriteText(dir / "seq/list.txt", "\xEF\xBB\xBF# frames\nb.pgm\n\na.pgm\n");
  FileSource source;
  REQUIRE(source.Open((dir / "seq/list.txt").c_str(), {}).ok());
  REQUIRE(source.size() == 2);
  CHECK_FALSE(source.paired());
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.image.data[0] == 2);  // list order, not sorted
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.image.data[0] == 1);
}

TEST_CASE("malformed list files fail Open naming the list") {
  TempDir dir;
  WriteText(dir / "three.txt", "a.pgm b.pgm c.pgm\n");
  WriteText(dir / "mixed.txt", "a.pgm b.pgm\nc.pgm\n");
  WriteText(dir / "empty.txt", "# nothing\n\n");
  FileSource source;
  Status s = source.Open((dir / "three.txt").c_str(), {});
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(s, "three.txt:1"));
  s = source.Open((dir / "mixed.txt").c_str(), {});
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(s, "mixed.txt:2"));
  s = source.Open((dir / "empty.txt").c_str(), {});
  CHECK(s.code() == StatusCode::kNotFound);
  CHECK(source.size() == 0);
  s = source.Open((dir / "missing_dir").c_str(), {});
  CHECK(s.code() == StatusCode::kNotFound);
  CHECK(Contains(s, "missing_dir"));
  Frame frame;
  CHECK(source.Next(&frame).code() == StatusCode::kFailedPrecondition);
}

TEST_CASE("Open rejects bad options") {
  TempDir dir;
  WriteFile(dir / "a.pgm", MakePgm(1, 1, Bytes{1}));
  FileSource source;
  for (double scale : {0.0, -0.5, 1.5}) {
    FileSourceOptions o;
    o.scale = scale;
    CHECK(source.Open(dir.path().c_str(), o).code() ==
          StatusCode::kInvalidArgument);
  }
  FileSourceOptions o;
  o.max_width = 0;
  CHECK(source.Open(dir.path().c_str(), o).code() == StatusCode::kInvalidArgument);
}

// ---- scaling --------------------------------------------------------------

TEST_CASE("scale 0.5 is an exact box average") {
  // 2x2 blocks with means 1.5, 25.25, 100.25 and 254.75; ties round up.
  const Bytes px = {0,   1,   10,  20,   //
                    2,   3,   30,  41,   //
                    100, 100, 255, 255,  //
                    100, 101, 255, 254};
  TempDir dir;
  WriteFile(dir / "p.pgm", MakePgm(4, 4, px));
  FileSourceOptions o;
  o.scale = 0.5;
  FileSource source;
  REQUIRE(source.Open(dir.path().c_str(), o).ok());
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.image.width == 2);
  CHECK(frame.image.height == 2);
  CHECK(Pixels(frame.image) == Bytes{2, 25, 100, 255});
}

TEST_CASE("box resampling weights partial pixels by overlap") {
  // 3 -> 2 columns: out0 = (2*p0 + p1) / 3, out1 = (p1 + 2*p2) / 3.
  Bytes src = {0, 90, 180};
  Bytes dst(2);
  std::uint64_t acc[2];
  BoxResample(GrayImageView{src.data(), 3, 1, 3}, GrayImageSpan{dst.data(), 2, 1, 2},
              acc);
  CHECK(dst == Bytes{30, 150});

  // A constant image stays constant at any size; strides are honored.
  Bytes flat(7 * 5 * 2, 77);
  Bytes small(3 * 2 * 4, 0);
  std::uint64_t acc3[3];
  BoxResample(GrayImageView{flat.data(), 7, 5, 14},
              GrayImageSpan{small.data(), 3, 2, 12}, acc3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) CHECK(small[static_cast<std::size_t>(y * 12 + x)] == 77);
  }
  CHECK(pirfnav::ScaledLength(5, 0.5) == 3);  // round half away from zero
  CHECK(pirfnav::ScaledLength(3, 0.5) == 2);
  CHECK(pirfnav::ScaledLength(3, 0.1) == 1);  // never 0
  CHECK(pirfnav::ScaledLength(640, 0.25) == 160);
}

TEST_CASE("scale 1 returns the decoded pixels unchanged") {
  TempDir dir;
  const Bytes px = Pattern(6, 4, 3);
  WriteFile(dir / "a.pgm", MakePgm(6, 4, px));
  FileSource source;
  REQUIRE(source.Open(dir.path().c_str(), {}).ok());
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(Pixels(frame.image) == px);
}

// ---- pairing --------------------------------------------------------------

TEST_CASE("pairing places left and right side by side") {
  TempDir dir;
  const Bytes l0 = Pattern(3, 2, 1), r0 = Pattern(2, 2, 101);
  const Bytes l2 = Pattern(2, 4, 7), r2 = Pattern(4, 4, 70);
  WriteFile(dir / "L/0.pgm", MakePgm(3, 2, l0));
  WriteFile(dir / "R/0.pgm", MakePgm(2, 2, r0));
  WriteFile(dir / "L/1.pgm", MakePgm(2, 2, Pattern(2, 2, 0)));
  WriteFile(dir / "R/1.pgm", MakePgm(2, 3, Pattern(2, 3, 0)));  // taller
  WriteFile(dir / "L/2.pgm", MakePgm(2, 4, l2));
  WriteFile(dir / "R/2.png", MakePng(4, 4, r2));

  const std::string right = dir / "R";
  FileSourceOptions o;
  o.right = right.c_str();
  FileSource source;
  const Status open = source.Open((dir / "L").c_str(), o);
  INFO(open.message());
  REQUIRE(open.ok());
  REQUIRE(source.size() == 3);
  CHECK(source.paired());

  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 0);
  CHECK(frame.image.width == 5);
  CHECK(frame.image.height == 2);
  CHECK(frame.image.stride == 5);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      CHECK(frame.image.row(y)[x] == l0[static_cast<std::size_t>(y * 3 + x)]);
    }
    for (int x = 0; x < 2; ++x) {
      CHECK(frame.image.row(y)[3 + x] == r0[static_cast<std::size_t>(y * 2 + x)]);
    }
  }

  const Status mismatch = source.Next(&frame);
  INFO(mismatch.message());
  CHECK(mismatch.code() == StatusCode::kInvalidArgument);
  CHECK(frame.index == 1);
  CHECK(Contains(mismatch, "L/1.pgm"));
  CHECK(Contains(mismatch, "R/1.pgm"));

  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 2);
  CHECK(frame.image.width == 6);
  CHECK(frame.image.height == 4);
  for (int y = 0; y < 4; ++y) {
    CHECK(frame.image.row(y)[0] == l2[static_cast<std::size_t>(y * 2)]);
    CHECK(frame.image.row(y)[2] == r2[static_cast<std::size_t>(y * 4)]);
    CHECK(frame.image.row(y)[5] == r2[static_cast<std::size_t>(y * 4 + 3)]);
  }
  CHECK(source.Next(&frame).code() == StatusCode::kOutOfRange);
}

TEST_CASE("pairing with scaling halves each side") {
  TempDir dir;
  Bytes left(4 * 2, 10), right_px(2 * 2, 200);
  WriteFile(dir / "L/0.pgm", MakePgm(4, 2, left));
  WriteFile(dir / "R/0.pgm", MakePgm(2, 2, right_px));
  const std::string right = dir / "R";
  FileSourceOptions o;
  o.right = right.c_str();
  o.scale = 0.5;
  FileSource source;
  REQUIRE(source.Open((dir / "L").c_str(), o).ok());
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.image.width == 3);
  CHECK(frame.image.height == 1);
  CHECK(Pixels(frame.image) == Bytes{10, 10, 200});
}

TEST_CASE("pairing with different counts fails Open") {
  TempDir dir;
  WriteFile(dir / "L/0.pgm", MakePgm(1, 1, Bytes{1}));
  WriteFile(dir / "L/1.pgm", MakePgm(1, 1, Bytes{1}));
  WriteFile(dir / "R/0.pgm", MakePgm(1, 1, Bytes{1}));
  const std::string right = dir / "R";
  FileSourceOptions o;
  o.right = right.c_str();
  FileSource source;
  const Status s = source.Open((dir / "L").c_str(), o);
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(source.size() == 0);
}

// ---- bad input: error naming the file, then the next good file ------------

TEST_CASE("corrupt JPEG (garbage after a valid header) is skipped") {
  Bytes jpeg = MakeJpeg(64, 64, Gradient(64, 64));
  const std::size_t sos = FindMarker(jpeg, 0xDA);
  const std::size_t data = sos + 2 + ((jpeg[sos + 2] << 8) | jpeg[sos + 3]);
  jpeg.resize(data);
  Bytes garbage = Noise(600, 99);
  for (auto& b : garbage) {
    if (b == 0xFF) b = 0x5A;  // no accidental markers
  }
  jpeg.insert(jpeg.end(), garbage.begin(), garbage.end());
  jpeg.push_back(0xFF);
  jpeg.push_back(0xD9);
  ExpectSkippedBetweenGoodFiles("m_corrupt.jpg", jpeg, {StatusCode::kDataLoss});
}

// Webcam MJPEG frames are often padded between the scan and EOI; libjpeg
// warns "N extraneous bytes before marker 0xd9". The image is whole.
TEST_CASE("JPEG padded before its end marker decodes, the same pixels as unpadded") {
  const int w = 64, h = 48;
  const Bytes plain = MakeJpeg(w, h, Gradient(w, h));
  REQUIRE(plain[plain.size() - 2] == 0xFF);
  REQUIRE(plain[plain.size() - 1] == 0xD9);
  Bytes padded(plain.begin(), plain.end() - 2);
  for (int k = 0; k < 40; ++k) padded.push_back(static_cast<std::uint8_t>(k * 7 + 1));
  padded.push_back(0xFF);
  padded.push_back(0xD9);
  const Decoded a = DecodeBytes(plain);
  const Decoded b = DecodeBytes(padded);
  INFO(b.status.message());
  REQUIRE(a.status.ok());
  REQUIRE(b.status.ok());
  CHECK(Pixels(a.view) == Pixels(b.view));
}

// The same bytes before a restart marker are inside the image data.
TEST_CASE("JPEG with bytes before a restart marker is skipped") {
  pirfnav_test::JpegSpec spec;
  spec.width = 64;
  spec.height = 64;
  spec.components = 1;
  spec.sampling[0][0] = spec.sampling[0][1] = 1;
  spec.restart_interval = 4;
  const Bytes gray = Gradient(64, 64);
  Bytes jpeg = pirfnav_test::EncodeJpeg(spec, gray.data());
  REQUIRE(DecodeBytes(jpeg).status.ok());
  const std::size_t rst = FindMarker(jpeg, 0xD0);
  const Bytes extra = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x01, 0x02, 0x03, 0x04, 0x05};
  jpeg.insert(jpeg.begin() + static_cast<std::ptrdiff_t>(rst), extra.begin(), extra.end());
  ExpectSkippedBetweenGoodFiles("m_rst.jpg", jpeg, {StatusCode::kDataLoss});
}

TEST_CASE("truncated JPEG is skipped") {
  Bytes jpeg = MakeJpeg(64, 64, Gradient(64, 64));
  jpeg.resize(jpeg.size() * 6 / 10);
  ExpectSkippedBetweenGoodFiles("m_truncated.jpeg", jpeg, {StatusCode::kDataLoss});
}

TEST_CASE("JPEG header claiming a huge size is skipped before decoding") {
  Bytes jpeg = MakeJpeg(16, 16, Gradient(16, 16));
  const std::size_t sof = FindMarker(jpeg, 0xC0);
  // SOF0: marker, length(2), precision(1), height(2), width(2).
  jpeg[sof + 5] = 0xEA;
  jpeg[sof + 6] = 0x60;  // 60000
  jpeg[sof + 7] = 0xEA;
  jpeg[sof + 8] = 0x60;
  ExpectSkippedBetweenGoodFiles("m_huge.jpg", jpeg,
                                {StatusCode::kResourceExhausted});
}

TEST_CASE("truncated PNG is skipped") {
  Bytes png = MakePng(64, 64, Noise(64 * 64, 3));
  REQUIRE(png.size() > 1000);
  png.resize(png.size() * 6 / 10);
  ExpectSkippedBetweenGoodFiles("m_truncated.png", png, {StatusCode::kDataLoss});
}

TEST_CASE("PNG header claiming a huge size is skipped before decoding") {
  Bytes png = MakePng(4, 4, Bytes(16, 9));
  // IHDR data at 16..23 (width, height), CRC over type+data at 29..32.
  PutBe32(&png[16], 100000);
  PutBe32(&png[20], 100000);
  PutBe32(&png[29], Crc32(&png[12], 17));
  ExpectSkippedBetweenGoodFiles("m_huge.png", png,
                                {StatusCode::kResourceExhausted});
}

TEST_CASE("truncated PGM is skipped") {
  const Bytes pgm = Concat("P5\n4 4\n255\n", Bytes(10, 5));
  ExpectSkippedBetweenGoodFiles("m_truncated.pgm", pgm, {StatusCode::kDataLoss});
}

TEST_CASE("text file named .jpg is skipped as wrong format") {
  const std::string text = "this is not an image at all\n";
  ExpectSkippedBetweenGoodFiles("m_text.jpg", Bytes(text.begin(), text.end()),
                                {StatusCode::kInvalidArgument});
}

TEST_CASE("zero-size file is skipped") {
  ExpectSkippedBetweenGoodFiles("m_empty.pgm", Bytes{}, {StatusCode::kDataLoss});
}

TEST_CASE("PGM header claiming 100000x100000 fails before allocation") {
  const Bytes pgm = Concat("P5\n100000 100000\n255\n", Bytes(64, 1));
  ExpectSkippedBetweenGoodFiles(
      "m_absurd.pgm", pgm,
      {StatusCode::kResourceExhausted, StatusCode::kInvalidArgument});
  // Digits beyond any integer type are clamped, not overflowed.
  const Bytes overflow =
      Concat("P5 99999999999999999999999999 1 255\n", Bytes(64, 1));
  ExpectSkippedBetweenGoodFiles("m_overflow.pgm", overflow,
                                {StatusCode::kResourceExhausted});
}

TEST_CASE("file larger than max_file_bytes is skipped") {
  FileSourceOptions o;
  o.max_file_bytes = 200;  // the good files are ~40 bytes
  ExpectSkippedBetweenGoodFiles("m_big.pgm", MakePgm(20, 20, Pattern(20, 20, 0)),
                                {StatusCode::kResourceExhausted}, o);
}

TEST_CASE("missing file in a list is skipped") {
  TempDir dir;
  WriteFile(dir / "a.pgm", MakePgm(1, 1, Bytes{1}));
  WriteFile(dir / "c.pgm", MakePgm(1, 1, Bytes{3}));
  WriteText(dir / "list.txt", "a.pgm\nb_missing.pgm\nc.pgm\n");
  FileSource source;
  REQUIRE(source.Open((dir / "list.txt").c_str(), {}).ok());
  Frame frame;
  REQUIRE(source.Next(&frame).ok());
  const Status s = source.Next(&frame);
  CHECK(s.code() == StatusCode::kNotFound);
  CHECK(Contains(s, "b_missing.pgm"));
  CHECK(frame.index == 1);
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 2);
  CHECK(frame.image.data[0] == 3);
}

TEST_CASE("file that grew past the buffer sized at Open is skipped") {
  TempDir dir;
  WriteFile(dir / "a.pgm", MakePgm(2, 2, Bytes(4, 1)));
  WriteFile(dir / "b.pgm", MakePgm(2, 2, Bytes(4, 2)));
  FileSource source;
  REQUIRE(source.Open(dir.path().c_str(), {}).ok());
  WriteFile(dir / "a.pgm", MakePgm(30, 30, Bytes(900, 1)));
  Frame frame;
  const Status s = source.Next(&frame);
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(s, "a.pgm"));
  CHECK(frame.index == 0);
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 1);
  CHECK(frame.image.data[0] == 2);
}

// The fuzzers' committed corpora (tests/fuzz/corpus: what the long runs
// kept, and every crash once fixed) decoded by the everyday build too, so a
// regression shows up without clang and libFuzzer, and under .ci/sanitize's
// ASan/UBSan build. Each input is a file plus three option bytes
// (tests/fuzz/image_file_harness.h); here only the file part is decoded,
// under limits the corpus was fuzzed with.
TEST_CASE("fuzz corpora: every saved input decodes or fails with a message") {
  ImageDecoder decoder;
  REQUIRE(decoder.Init().ok());
  const DecodeLimits limits{256, 256};
  const std::size_t capacity = 256 * 256;
  std::vector<std::uint8_t> buffer(capacity);
  int inputs = 0, decoded = 0;
  for (const auto& dir :
       std::filesystem::directory_iterator(PIRFNAV_FUZZ_CORPUS_DIR)) {
    for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
      std::ifstream in(entry.path(), std::ios::binary);
      Bytes bytes((std::istreambuf_iterator<char>(in)),
                  std::istreambuf_iterator<char>());
      if (bytes.size() < 4) continue;
      bytes.resize(bytes.size() - 3);  // the harness's option bytes
      ++inputs;
      GrayImageSpan image;
      image.data = buffer.data();
      const Status s = decoder.Decode(bytes.data(), bytes.size(), "corpus",
                                      limits, capacity, &image);
      INFO(entry.path().string());
      if (s.ok()) {
        ++decoded;
        CHECK(image.width >= 1);
        CHECK(image.height >= 1);
        CHECK(image.width <= limits.max_width);
        CHECK(image.height <= limits.max_height);
      } else {
        CHECK(s.message()[0] != '\0');
      }
    }
  }
  MESSAGE(inputs << " corpus inputs, " << decoded << " decoded");
  CHECK(inputs > 0);
}

// Regression (fuzz_jpeg_decoder, tests/fuzz/corpus/fuzz_jpeg_decoder/
// 5f7e2aaa...): after this file's "Unsupported marker type" TurboJPEG's
// handle failed every later JPEG with the same error, so one bad file in a
// folder cost all the good JPEGs after it.
TEST_CASE("a JPEG with an unsupported marker does not fail the JPEGs after it") {
  const Bytes bad = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 0x4A, 0x46, 0x49, 0x46, 0xFF, 0xD8, 0x05, 0x05, 0x06, 0x07, 0x0C, 0x08, 0x07, 0x4E, 0x31, 0x30, 0x5F, 0x5F, 0x0B, 0x63, 0x78, 0x78, 0x61, 0x62, 0x69, 0x76, 0xFF, 0xFF, 0xFF, 0xFF, 0x07, 0x07, 0x07, 0x0F, 0x0B, 0x0B, 0x09};
  TempDir dir;
  WriteFile(dir / "a.jpg", bad);
  WriteFile(dir / "b.jpg", MakeJpeg(8, 8, Bytes(64, 200)));
  WriteFile(dir / "c.jpg", bad);
  WriteFile(dir / "d.jpg", MakeJpeg(8, 8, Bytes(64, 100)));
  FileSource source;
  REQUIRE(source.Open(dir.path().c_str(), {}).ok());
  Frame frame;
  const Status s = source.Next(&frame);
  CHECK(s.code() == StatusCode::kDataLoss);
  CHECK(Contains(s, "a.jpg"));
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 1);
  CHECK(frame.image.width == 8);
  CHECK(std::abs(frame.image.data[0] - 200) <= 2);
  CHECK(!source.Next(&frame).ok());
  REQUIRE(source.Next(&frame).ok());
  CHECK(frame.index == 3);
  CHECK(std::abs(frame.image.data[0] - 100) <= 2);
}

// Regression (fuzz_jpeg_decoder, corpus regression-jpeg-without-dqt-*):
// libjpeg keeps quantization and Huffman tables in the decompressor from
// one image to the next, so a JPEG that lacks its own tables decoded with
// the previous file's. Without DQT it "succeeded" after a good JPEG yet
// failed alone; without DHT it got the previous file's Huffman tables
// instead of the defaults. Every JPEG must decode as on a fresh decoder.
namespace {

// `jpeg` without its segments of `marker` (only before the first SOS, where
// tjCompress2 puts its tables).
Bytes WithoutSegments(const Bytes& jpeg, std::uint8_t marker) {
  Bytes out(jpeg.begin(), jpeg.begin() + 2);
  std::size_t i = 2;
  while (i + 4 <= jpeg.size() && jpeg[i] == 0xFF) {
    const std::size_t length = (std::size_t{jpeg[i + 2]} << 8) | jpeg[i + 3];
    if (jpeg[i + 1] == 0xDA) break;
    if (jpeg[i + 1] != marker) {
      out.insert(out.end(), jpeg.begin() + i, jpeg.begin() + i + 2 + length);
    }
    i += 2 + length;
  }
  out.insert(out.end(), jpeg.begin() + i, jpeg.end());
  return out;
}

struct DecodedBy {
  Status status;
  Bytes pixels;
};
DecodedBy DecodeWith(ImageDecoder* decoder, const Bytes& file) {
  Bytes storage(1u << 16);
  GrayImageSpan span{storage.data(), 0, 0, 0};
  DecodedBy d;
  d.status = decoder->Decode(file.data(), file.size(), "mem.jpg", {},
                             storage.size(), &span);
  if (d.status.ok()) d.pixels = Pixels(span.view());
  return d;
}

}  // namespace

TEST_CASE("a JPEG without quantization tables fails also after a good JPEG") {
  const Bytes good = MakeJpeg(16, 16, Gradient(16, 16));
  const Bytes no_dqt = WithoutSegments(good, 0xDB);
  REQUIRE(no_dqt.size() < good.size());
  ImageDecoder fresh;
  REQUIRE(fresh.Init().ok());
  const Status alone = DecodeWith(&fresh, no_dqt).status;
  CHECK(alone.code() == StatusCode::kDataLoss);

  ImageDecoder used;
  REQUIRE(used.Init().ok());
  REQUIRE(DecodeWith(&used, good).status.ok());
  const Status after_good = DecodeWith(&used, no_dqt).status;
  INFO(after_good.message());
  CHECK(after_good.code() == StatusCode::kDataLoss);
  // The good file is unaffected either way.
  CHECK(DecodeWith(&used, good).status.ok());
}

TEST_CASE("a JPEG without Huffman tables decodes the same after other JPEGs") {
  // Progressive files carry optimized Huffman tables; a baseline file
  // without DHT must still get libjpeg's default tables, as when alone.
  const Bytes progressive =
      MakeJpeg(16, 16, Noise(256, 7), TJFLAG_PROGRESSIVE);
  const Bytes no_dht = WithoutSegments(MakeJpeg(16, 16, Gradient(16, 16)), 0xC4);
  ImageDecoder fresh;
  REQUIRE(fresh.Init().ok());
  const DecodedBy alone = DecodeWith(&fresh, no_dht);
  INFO(alone.status.message());
  REQUIRE(alone.status.ok());

  ImageDecoder used;
  REQUIRE(used.Init().ok());
  REQUIRE(DecodeWith(&used, progressive).status.ok());
  const DecodedBy after = DecodeWith(&used, no_dht);
  INFO(after.status.message());
  REQUIRE(after.status.ok());
  CHECK(after.pixels == alone.pixels);
}

// ---- JPEG working memory: the decoder's arena -----------------------------

namespace {

using pirfnav_test::EncodeJpeg;
using pirfnav_test::JpegSpec;

// What TurboJPEG -- the decoder's path before the arena, the same libjpeg
// underneath -- decodes `jpeg` to as gray.
Bytes TurboJpegGray(const Bytes& jpeg, int width, int height) {
  tjhandle tj = tjInitDecompress();
  REQUIRE(tj != nullptr);
  Bytes out(static_cast<std::size_t>(width) * height);
  const int rc = tjDecompress2(tj, jpeg.data(), jpeg.size(), out.data(), width,
                               width, height, TJPF_GRAY, 0);
  tjDestroy(tj);
  REQUIRE(rc == 0);
  return out;
}

JpegSpec Spec(int width, int height, int components,
              std::initializer_list<std::pair<int, int>> sampling) {
  JpegSpec s;
  s.width = width;
  s.height = height;
  s.components = components;
  int i = 0;
  for (const auto& f : sampling) {
    s.sampling[i][0] = f.first;
    s.sampling[i][1] = f.second;
    ++i;
  }
  return s;
}

// Every sampling libjpeg accepts that needs the most memory, plus the
// other coding options; at most 10 blocks per MCU.
std::vector<JpegSpec> ArenaSpecs(int width, int height) {
  std::vector<JpegSpec> specs;
  for (auto luma : {std::pair<int, int>{1, 1}, {2, 1}, {2, 2}, {1, 2}, {4, 1},
                    {1, 4}, {4, 2}, {2, 4}}) {
    specs.push_back(Spec(width, height, 3, {luma, {1, 1}, {1, 1}}));
  }
  for (auto chroma : {std::pair<int, int>{1, 4}, {4, 1}, {2, 2}, {1, 2}}) {
    specs.push_back(Spec(width, height, 3, {{1, 1}, chroma, chroma}));
  }
  specs.push_back(Spec(width, height, 3, {{1, 2}, {1, 4}, {1, 4}}));  // the worst
  specs.push_back(Spec(width, height, 3, {{2, 1}, {4, 1}, {4, 1}}));
  for (auto gray : {std::pair<int, int>{1, 1}, {1, 4}, {4, 4}}) {
    specs.push_back(Spec(width, height, 1, {gray}));
  }
  JpegSpec rgb = Spec(width, height, 3, {{1, 1}, {1, 1}, {1, 1}});
  rgb.rgb_colorspace = true;  // RGB -> gray tables
  specs.push_back(rgb);
  JpegSpec arithmetic = Spec(width, height, 3, {{1, 2}, {1, 4}, {1, 4}});
  arithmetic.arithmetic = true;
  specs.push_back(arithmetic);
  JpegSpec restarts = Spec(width, height, 3, {{2, 2}, {1, 1}, {1, 1}});
  restarts.restart_interval = 3;
  specs.push_back(restarts);
  JpegSpec progressive = Spec(width, height, 3, {{2, 2}, {1, 1}, {1, 1}});
  progressive.progressive = true;
  specs.push_back(progressive);
  return specs;
}

}  // namespace

TEST_CASE("JPEG working memory fits the arena at its width for any sampling, "
          "and the pixels are TurboJPEG's") {
  // 4095: odd, so MCU rounding adds to the widest case too.
  for (int width : {16, 640, 4095}) {
    const int height = 24;
    CAPTURE(width);
    ImageDecoder decoder;
    const DecodeLimits limits{width, height};
    REQUIRE(decoder.Init(limits).ok());
    int n = 0;
    for (const JpegSpec& spec : ArenaSpecs(width, height)) {
      CAPTURE(n++);
      const Bytes jpeg = EncodeJpeg(
          spec, pirfnav_test::TestPattern(width, height, spec.components, n).data());
      Bytes buffer(static_cast<std::size_t>(width) * height);
      GrayImageSpan span{buffer.data(), 0, 0, 0};
      const Status s = decoder.Decode(jpeg.data(), jpeg.size(), "arena.jpg",
                                      limits, buffer.size(), &span);
      INFO(s.message());
      REQUIRE(s.ok());
      CHECK(span.width == width);
      CHECK(span.height == height);
      CHECK(buffer == TurboJpegGray(jpeg, width, height));
    }
  }
}

TEST_CASE("a JPEG wider than the decoder's Init limit fails cleanly, naming it") {
  ImageDecoder decoder;
  REQUIRE(decoder.Init(DecodeLimits{64, 64}).ok());
  const std::size_t small_arena = decoder.memory_bytes();
  const int w = 2048, h = 16;
  const Bytes wide = EncodeJpeg(Spec(w, h, 3, {{2, 2}, {1, 1}, {1, 1}}),
                                pirfnav_test::TestPattern(w, h, 3, 1).data());
  Bytes buffer(static_cast<std::size_t>(w) * h);
  GrayImageSpan span{buffer.data(), 0, 0, 0};
  const DecodeLimits limits{4096, 4096};  // the size checks pass
  const Status s = decoder.Decode(wide.data(), wide.size(), "wide.jpg", limits,
                                  buffer.size(), &span);
  INFO(s.message());
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(Contains(s, "wide.jpg"));
  CHECK(Contains(s, "arena"));
  // The decoder goes on: a JPEG within the limit decodes, as on a fresh one.
  const Bytes small = MakeJpeg(64, 64, Gradient(64, 64));
  GrayImageSpan ok_span{buffer.data(), 0, 0, 0};
  REQUIRE(decoder.Decode(small.data(), small.size(), "small.jpg", limits,
                         buffer.size(), &ok_span).ok());
  CHECK(ok_span.width == 64);
  // Init with the wider limit grows the arena, and then it fits.
  REQUIRE(decoder.Init(DecodeLimits{w, h}).ok());
  CHECK(decoder.memory_bytes() > small_arena);
  const Status again = decoder.Decode(wide.data(), wide.size(), "wide.jpg",
                                      limits, buffer.size(), &span);
  INFO(again.message());
  CHECK(again.ok());
  CHECK(buffer == TurboJpegGray(wide, w, h));
}

TEST_CASE("FileSource::buffer_bytes includes the JPEG decoder's arena") {
  TempDir dir;
  const Bytes jpeg = MakeJpeg(32, 24, Gradient(32, 24));
  WriteFile(dir / "a.jpg", jpeg);
  FileSourceOptions options;
  options.max_width = 640;
  options.max_height = 480;
  FileSource source;
  REQUIRE(source.Open(dir.path().c_str(), options).ok());
  ImageDecoder same;
  REQUIRE(same.Init(DecodeLimits{640, 480}).ok());
  CHECK(same.memory_bytes() > 640 * 112);  // kArenaBytesPerColumn * width
  // file buffer (the largest file) + decode buffer + the decoder
  CHECK(source.buffer_bytes() == jpeg.size() + 640 * 480 + same.memory_bytes());
}
