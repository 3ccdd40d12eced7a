// Frames from a libcamera camera (Raspberry Pi / i.MX / Rockchip CSI
// sensors, UVC webcams through libcamera's uvcvideo pipeline), against
// Debian 12's libcamera 0.0.3.
//
// Life cycle:
//   Open()   start the camera manager (once: libcamera allows one per
//            process), pick a camera by index or id, acquire it, configure
//            one stream for a format the grayscale image comes from: one
//            whose first plane is the luma (Y) plane (YUV420, NV12, NV21,
//            YVU420, R8: handed out in place) or packed RGB (RGB888,
//            BGR888: converted to luma), in the order of
//            LibcameraSourceOptions::formats, each checked with validate()
//            before configure();
//   Start()  allocate the frame buffers (FrameBufferAllocator), map their
//            first planes, create one Request per buffer (and, for packed
//            RGB, one luma image), start the camera and queue every request;
//   Next()   take the newest completed frame and hand out a view of its Y
//            plane, or of the luma image it was converted into (valid until
//            the next Next());
//   Stop()   stop the camera, unmap, free the buffers and requests, release
//            the camera (the destructor does this too).
//
// Threads: libcamera completes requests on its own thread. The completion
// callback publishes the request's slot into a LatestFrameHandoff and
// requeues, right there, whatever slot the handoff gives back: a frame the
// consumer never took (dropped, counted) or the one the consumer finished
// with. The consumer (the thread calling Next()) holds at most one slot and
// the handoff at most one more, so with N >= 3 requests at least N - 2 are
// always queued in the camera, and a slow consumer only ever costs drops,
// never a growing queue or a stalled camera.
//
// What Next() returns:
//   OK            a frame; frame->index counts the frames the camera
//                 completed over the life of the object (Reopen() goes on
//                 counting), so gaps
//                 are frames dropped for a slow consumer.
//   kDataLoss     the frame is bad (the camera flagged an error, or its Y
//                 plane is short); it occupies its index; call Next() again.
//   kUnavailable  no frame within timeout_ms (device_lost() false): call
//                 Next() again; or the camera was unplugged (device_lost()
//                 true): the source has already torn everything down; call
//                 Reopen() with a backoff until it returns OK.
//   kFailedPrecondition  Next() before Start().
//
// Allocation: Open() and Start() allocate (libcamera objects, requests,
// mappings). After Start(), our code allocates nothing per frame: the
// callback and Next() only move slot indices (and convert packed RGB into
// the luma image allocated at Start()). libcamera's own request path
// (Request::reuse(), queueRequest() posting to the pipeline thread) is
// libcamera's and not under our control.
//
// Tested: without a camera (tests/port_libcamera: selector, formats,
// options, the RGB-to-luma conversion, the handoff), and on a real
// pipeline - libcamera's vimc pipeline handler and the kernel's vimc
// driver in a qemu guest (tests/port_libcamera/vimc, port_libcamera.vimc):
// format fall-through to RGB888, both RGB byte orders, four Open/Start/
// Stop cycles and a Reopen(), frame sizes and accounting, zero allocations
// in Next(); libcamera's threads allocate ~44 times a completed frame
// there; and pirfnav-onboard on it. Not met a real camera yet: the Y-plane
// formats, unplugging.
//
// libcamera types stay out of this header (its users need not see
// <libcamera/...>, and the app is built the same with or without it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "pirfnav/core/status.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav {

// Formats the grayscale image comes from: the first five have the 8-bit
// luma plane first (handed out in place); the packed RGB ones are
// converted to BT.601 luma (pirfnav/port/luma.h) in Next(). libcamera's
// names are DRM fourccs, little-endian: RGB888 is B, G, R in memory.
enum class LibcameraGrayFormat : unsigned char {
  kYuv420,  // I420: Y, then U and V planes
  kNv12,    // Y, then interleaved UV
  kNv21,    // Y, then interleaved VU
  kYvu420,  // YV12: Y, then V and U planes
  kR8,      // 8-bit greyscale (monochrome sensors)
  kRgb888,  // packed B, G, R bytes (all libcamera's vimc pipeline offers,
  kBgr888,  // packed R, G, B bytes  with BGR888)
};
inline constexpr int kLibcameraGrayFormatCount = 7;

// "YUV420", "NV12", "NV21", "YVU420", "R8", "RGB888", "BGR888".
const char* LibcameraGrayFormatName(LibcameraGrayFormat format);
// Inverse of LibcameraGrayFormatName, any case.
bool ParseLibcameraGrayFormat(const char* name, LibcameraGrayFormat* format);

// Bytes a pixel of the format's first plane: 1, or 3 for packed RGB.
int LibcameraFirstPlaneBytesPerPixel(LibcameraGrayFormat format);
// The grayscale image of a frame whose first plane starts at `plane` with
// `stride` bytes a row: for the Y-plane formats a view of the plane itself
// (`luma` unused), for packed RGB the plane converted into `luma`
// (width x height, stride width) and a view of that.
GrayImageView LibcameraFrameLuma(LibcameraGrayFormat format, const std::uint8_t* plane,
                                 std::size_t stride, int width, int height,
                                 std::uint8_t* luma);

// Which camera: by position in CameraManager::cameras(), or by id
// (e.g. "/base/soc/i2c0mux/i2c@1/imx219@10").
struct LibcameraCameraSelector {
  static constexpr std::size_t kMaxId = 256;
  bool by_index = true;
  int index = 0;
  char id[kMaxId] = {};
};

// The text after "libcamera:" in a source spec: empty (camera 0), a
// decimal index, or a camera id (anything else). kInvalidArgument for an id
// longer than kMaxId - 1 or an index out of [0, 1000].
Status ParseLibcameraCamera(const char* text, LibcameraCameraSelector* out);

struct LibcameraSourceOptions {
  // Requested size; the pipeline may adjust it (width()/height() tell).
  // [16, 16384].
  int width = 640;
  int height = 480;
  // Requests (and buffers) asked for, [3, LibcameraSource::kMaxBuffers]:
  // one held by the consumer, one in the handoff, the rest in the camera.
  int buffer_count = 4;
  // How long Next() waits for a frame, ms. [1, 3600000].
  int timeout_ms = 1000;
  // Formats tried in this order: by default the Y-plane formats (no
  // conversion) before packed RGB.
  LibcameraGrayFormat formats[kLibcameraGrayFormatCount] = {
      LibcameraGrayFormat::kYuv420, LibcameraGrayFormat::kNv12,
      LibcameraGrayFormat::kNv21,   LibcameraGrayFormat::kYvu420,
      LibcameraGrayFormat::kR8,     LibcameraGrayFormat::kRgb888,
      LibcameraGrayFormat::kBgr888};
  int format_count = kLibcameraGrayFormatCount;
};

// kInvalidArgument naming the field.
Status ValidateLibcameraOptions(const LibcameraSourceOptions& options);

class LibcameraSource final : public FrameSource {
 public:
  static constexpr int kMaxBuffers = 16;

  LibcameraSource();
  ~LibcameraSource() override;
  LibcameraSource(const LibcameraSource&) = delete;
  LibcameraSource& operator=(const LibcameraSource&) = delete;

  // Starts the camera manager if it is not running (Open() does it too).
  // kUnavailable if it cannot start, kFailedPrecondition if another
  // CameraManager exists in this process.
  Status StartManager();
  // Cameras the manager lists (0 before StartManager()).
  int camera_count() const;
  // Id of camera i, or "" out of range. Valid until the next call.
  const char* camera_id_at(int i) const;

  // Picks, acquires and configures the camera. Stops whatever was running.
  // kNotFound (no such camera), kUnavailable (acquired by another process),
  // kInvalidArgument (bad option, or no gray-capable format: the message
  // names what the camera offers), kInternal.
  Status Open(const LibcameraCameraSelector& camera,
              const LibcameraSourceOptions& options);
  // Buffers, mappings, requests; starts the camera and queues everything.
  // OK if already streaming.
  Status Start();
  // Stops and frees everything but the camera manager. Idempotent.
  void Stop();
  // Stop(), then Open() (the same camera, by the id it had) and Start():
  // the way back after device_lost(). kNotFound while it is still gone.
  Status Reopen();

  // The camera was disconnected since the last successful Open().
  bool device_lost() const;
  bool streaming() const;

  // The configured stream, valid after Open().
  LibcameraGrayFormat format() const;
  int width() const;
  int height() const;
  std::size_t stride() const;  // bytes per row of the first plane (Y or RGB)
  const char* camera_id() const;
  // Buffers allocated at Start() and the bytes mapped for them (the whole
  // frame buffer of each: Y plane and chroma).
  int buffer_count() const;
  std::size_t buffer_bytes() const;
  // The source's own memory, allocated at Start(): the luma image packed
  // RGB is converted into (width x height bytes), 0 for Y-plane formats.
  std::size_t luma_bytes() const;

  // Over the life of the object (Reopen() included): frames the camera
  // completed, and those dropped because the consumer had not taken the
  // previous one yet.
  std::uint64_t completed() const;
  std::uint64_t dropped() const;

 private:
  Status DoNext(Frame* frame) override;

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pirfnav
