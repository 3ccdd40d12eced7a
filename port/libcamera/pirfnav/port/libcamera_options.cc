// The parts of the libcamera backend that need no camera: names, the
// camera selector and option checks (unit-tested without hardware).
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <strings.h>

#include "pirfnav/port/libcamera_source.h"
#include "pirfnav/port/luma.h"

namespace pirfnav {
namespace {

constexpr const char* kFormatNames[kLibcameraGrayFormatCount] = {
    "YUV420", "NV12", "NV21", "YVU420", "R8", "RGB888", "BGR888"};

Status Range(const char* field, long long value, long long lo, long long hi) {
  if (value < lo || value > hi) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "libcamera: %s = %lld is out of range [%lld, %lld]",
                         field, value, lo, hi);
  }
  return Status::Ok();
}

}  // namespace

const char* LibcameraGrayFormatName(LibcameraGrayFormat format) {
  const int i = static_cast<int>(format);
  return i >= 0 && i < kLibcameraGrayFormatCount ? kFormatNames[i] : "?";
}

bool ParseLibcameraGrayFormat(const char* name, LibcameraGrayFormat* format) {
  if (name == nullptr) return false;
  for (int i = 0; i < kLibcameraGrayFormatCount; ++i) {
    if (::strcasecmp(name, kFormatNames[i]) == 0) {
      *format = static_cast<LibcameraGrayFormat>(i);
      return true;
    }
  }
  return false;
}

int LibcameraFirstPlaneBytesPerPixel(LibcameraGrayFormat format) {
  return format == LibcameraGrayFormat::kRgb888 || format == LibcameraGrayFormat::kBgr888 ? 3 : 1;
}

GrayImageView LibcameraFrameLuma(LibcameraGrayFormat format, const std::uint8_t* plane,
                                 std::size_t stride, int width, int height,
                                 std::uint8_t* luma) {
  if (LibcameraFirstPlaneBytesPerPixel(format) == 1) {
    return GrayImageView{plane, width, height, static_cast<std::ptrdiff_t>(stride)};
  }
  // RGB888 is DRM_FORMAT_RGB888: a little-endian R:G:B word, so blue comes
  // first in memory; BGR888 the other way round.
  const int red_byte = format == LibcameraGrayFormat::kRgb888 ? 2 : 0;
  PackedRgbToLuma(plane, static_cast<std::ptrdiff_t>(stride), red_byte, width, height, luma,
                  width);
  return GrayImageView{luma, width, height, width};
}

Status ParseLibcameraCamera(const char* text, LibcameraCameraSelector* out) {
  *out = LibcameraCameraSelector{};
  if (text == nullptr || *text == '\0') return Status::Ok();  // camera 0
  bool digits = true;
  for (const char* p = text; *p != '\0'; ++p) {
    digits = digits && std::isdigit(static_cast<unsigned char>(*p)) != 0;
  }
  if (digits) {
    if (std::strlen(text) > 4 || std::atoi(text) > 1000) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "libcamera: camera index %.16s is out of range [0, 1000]",
                           text);
    }
    out->index = std::atoi(text);
    return Status::Ok();
  }
  const std::size_t n = std::strlen(text);
  if (n >= LibcameraCameraSelector::kMaxId) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "libcamera: camera id is %zu characters long (at most %zu)",
                         n, LibcameraCameraSelector::kMaxId - 1);
  }
  out->by_index = false;
  std::memcpy(out->id, text, n + 1);
  return Status::Ok();
}

Status ValidateLibcameraOptions(const LibcameraSourceOptions& o) {
  PIRFNAV_TRY(Range("width", o.width, 16, 16384));
  PIRFNAV_TRY(Range("height", o.height, 16, 16384));
  PIRFNAV_TRY(Range("buffer_count", o.buffer_count, 3, LibcameraSource::kMaxBuffers));
  PIRFNAV_TRY(Range("timeout_ms", o.timeout_ms, 1, 3600000));
  PIRFNAV_TRY(Range("format_count", o.format_count, 1, kLibcameraGrayFormatCount));
  for (int i = 0; i < o.format_count; ++i) {
    const int f = static_cast<int>(o.formats[i]);
    if (f < 0 || f >= kLibcameraGrayFormatCount) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "libcamera: formats[%d] = %d is not a gray-capable format",
                           i, f);
    }
  }
  return Status::Ok();
}

}  // namespace pirfnav
