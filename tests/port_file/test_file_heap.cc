// Heap use of the file port's JPEG path: FileSource::Next() over JPEG files
// after Open(), counting every malloc-family call and operator new
// (tests/alloc_count.h) from the very first frame.
//
// Its own executable because it replaces the global allocation functions.
#include <doctest/doctest.h>

#include "alloc_count.h"

#include <string>
#include <vector>

#include "jpeg_encode.h"
#include "pirfnav/port/file_source.h"
#include "temp_dir.h"

namespace {

using pirfnav::FileSource;
using pirfnav::FileSourceOptions;
using pirfnav::Frame;
using pirfnav::Status;
using pirfnav::StatusCode;
using pirfnav_test::EncodeJpeg;
using pirfnav_test::JpegSpec;
using pirfnav_test::TempDir;
using pirfnav_test::WriteFile;

constexpr int kFrames = 1000;

JpegSpec Spec640(int luma_h, int luma_v, int components = 3) {
  JpegSpec s;
  s.width = 640;
  s.height = 480;
  s.components = components;
  s.sampling[0][0] = luma_h;
  s.sampling[0][1] = luma_v;
  return s;
}

std::vector<std::uint8_t> Encode(const JpegSpec& s, int seed) {
  return EncodeJpeg(s, pirfnav_test::TestPattern(s.width, s.height,
                                                 s.components, seed).data());
}

struct Run {
  int ok = 0;
  int lost = 0;
  long allocations = 0;
};

// kFrames calls of Next() over the folder, rewinding at its end.
Run Stream(FileSource* source) {
  Run run;
  Frame frame;
  const long before = pirfnav_test::Allocations();
  for (int i = 0; i < kFrames; ++i) {
    Status s = source->Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) {
      source->Rewind();
      s = source->Next(&frame);
    }
    if (s.ok()) {
      ++run.ok;
    } else if (s.code() == StatusCode::kDataLoss) {
      ++run.lost;
    }
  }
  run.allocations = pirfnav_test::Allocations() - before;
  return run;
}

// The folder as a file source sized for 640x480 frames, streamed.
Run Stream640(const TempDir& dir, FileSource* source) {
  FileSourceOptions options;
  options.max_width = 640;
  options.max_height = 480;
  REQUIRE(source->Open(dir.path().c_str(), options).ok());
  return Stream(source);
}

}  // namespace

TEST_CASE("heap: the counter sees allocations") {
  const long before = pirfnav_test::Allocations();
  auto* v = new std::vector<int>(10);
  delete v;
  CHECK(pirfnav_test::Allocations() - before >= 2);
}

TEST_CASE("heap: JPEG files make no allocation from the first frame") {
  TempDir dir;
  // 640x480 4:2:0, 4:2:2, 4:2:0 with restart markers, gray, and a truncated
  // one (the error path: kDataLoss, also without allocating).
  JpegSpec restarts = Spec640(2, 2);
  restarts.restart_interval = 4;
  const std::vector<std::uint8_t> truncated = [] {
    std::vector<std::uint8_t> j = Encode(Spec640(2, 2), 9);
    j.resize(j.size() / 2);
    return j;
  }();
  WriteFile(dir / "a_420.jpg", Encode(Spec640(2, 2), 1));
  WriteFile(dir / "b_422.jpg", Encode(Spec640(2, 1), 2));
  WriteFile(dir / "c_restarts.jpg", Encode(restarts, 3));
  WriteFile(dir / "d_gray.jpg", Encode(Spec640(1, 1, 1), 4));
  WriteFile(dir / "e_truncated.jpg", truncated);
  FileSource source;
  const Run run = Stream640(dir, &source);
  CHECK(run.ok == kFrames * 4 / 5);
  CHECK(run.lost == kFrames / 5);
  MESSAGE("allocations per JPEG file frame: "
          << static_cast<double>(run.allocations) / kFrames);
  CHECK(run.allocations == 0);
}

// The documented exception (image_decoder.cc): libjpeg allocates the
// whole-image coefficient arrays of a progressive JPEG itself. Counted here
// so the README's statement stays true; if this starts failing, progressive
// decoding stopped allocating and the README should say so.
TEST_CASE("heap: progressive JPEG files still allocate inside libjpeg") {
  TempDir dir;
  JpegSpec progressive = Spec640(2, 2);
  progressive.progressive = true;
  WriteFile(dir / "p.jpg", Encode(progressive, 5));
  FileSource source;
  const Run run = Stream640(dir, &source);
  CHECK(run.ok == kFrames);
  MESSAGE("allocations per progressive JPEG frame: "
          << static_cast<double>(run.allocations) / kFrames);
  CHECK(run.allocations > 0);
}
