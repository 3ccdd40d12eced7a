// The libcamera backend on a real camera: starts the camera manager and
// exits 77 (skipped) when it lists no camera. With one: opens camera 0 (or
// $PIRFNAV_LIBCAMERA_CAMERA, an index or id), captures 30 frames twice with
// a stop/start between, and checks sizes, strides and frame indices.
#include <cstdio>
#include <cstdlib>

#include "pirfnav/port/libcamera_source.h"

using namespace pirfnav;

namespace {

int Fail(const char* what, const Status& s) {
  std::fprintf(stderr, "FAIL: %s: %s\n", what, s.message());
  return 1;
}

int Capture(LibcameraSource* src, int frames, int* last_index) {
  int got = 0, bad = 0, waits = 0;
  while (got < frames) {
    Frame f;
    Status s = src->Next(&f);
    if (s.code() == StatusCode::kDataLoss) {
      ++bad;
      continue;
    }
    if (s.code() == StatusCode::kUnavailable && !src->device_lost() && ++waits < 10) continue;
    if (!s.ok()) return Fail("Next", s);
    if (f.image.width != src->width() || f.image.height != src->height() ||
        f.image.stride < f.image.width || f.index <= *last_index) {
      std::fprintf(stderr, "FAIL: frame %d: %dx%d stride %td (stream %dx%d), previous index %d\n",
                   f.index, f.image.width, f.image.height, f.image.stride, src->width(),
                   src->height(), *last_index);
      return 1;
    }
    *last_index = f.index;
    ++got;
  }
  std::printf("captured %d frames (%d bad), last index %d, dropped so far %llu\n", got, bad,
              *last_index, static_cast<unsigned long long>(src->dropped()));
  return 0;
}

}  // namespace

int main() {
  LibcameraSource src;
  Status s = src.StartManager();
  if (!s.ok()) return Fail("CameraManager::start", s);
  if (src.camera_count() == 0) {
    std::printf("no camera: the libcamera camera manager lists 0 cameras; skipped\n");
    return 77;
  }
  for (int i = 0; i < src.camera_count(); ++i) std::printf("camera %d: %s\n", i, src.camera_id_at(i));
  LibcameraCameraSelector camera;
  const char* env = std::getenv("PIRFNAV_LIBCAMERA_CAMERA");
  s = ParseLibcameraCamera(env, &camera);
  if (!s.ok()) return Fail("PIRFNAV_LIBCAMERA_CAMERA", s);
  LibcameraSourceOptions options;
  int last = -1;
  // Open/Start/capture/Stop twice (Stop releases the camera), then once
  // more through Reopen(), the path back after an unplug.
  for (int round = 0; round < 3; ++round) {
    s = round < 2 ? src.Open(camera, options) : src.Reopen();
    if (!s.ok()) return Fail(round < 2 ? "Open" : "Reopen", s);
    if (round < 2) s = src.Start();
    if (!s.ok()) return Fail("Start", s);
    std::printf("%s: %s %dx%d stride %zu, %d buffers, %zu bytes mapped\n", src.camera_id(),
                LibcameraGrayFormatName(src.format()), src.width(), src.height(), src.stride(),
                src.buffer_count(), src.buffer_bytes());
    if (int rc = Capture(&src, 30, &last)) return rc;
    if (round < 2) src.Stop();
  }
  src.Stop();
  std::printf("PASS\n");
  return 0;
}
