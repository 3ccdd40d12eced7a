// Format dispatch plus the JPEG (TurboJPEG) and PNG (libpng simplified API)
// decoders.
//
// Allocation: our code allocates nothing per image. TurboJPEG keeps its
// decompressor in the handle made once in Init(), but libjpeg still
// allocates per-image working memory from its pool inside tjDecompress2.
// libpng's simplified API has no persistent handle: every image creates and
// frees its png_struct. Both are bounded by the size checks done first.
//
// libpng reports errors by longjmp; png_image_* catch that internally
// (png_safe_execute), so no setjmp appears here and -fno-exceptions is fine.
#include "pirfnav/port/image_decoder.h"

#include <png.h>
#include <turbojpeg.h>

#include <cstring>

namespace pirfnav {
namespace {

Status CheckSize(const char* name, const char* format, std::uint64_t width,
                 std::uint64_t height, const DecodeLimits& limits,
                 std::size_t capacity) {
  if (width == 0 || height == 0) {
    return Status::Error(StatusCode::kDataLoss, "%s: %s header gives empty size",
                         name, format);
  }
  if (width > static_cast<std::uint64_t>(limits.max_width) ||
      height > static_cast<std::uint64_t>(limits.max_height)) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: %s image %llux%llu exceeds limit %dx%d", name,
                         format, static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height),
                         limits.max_width, limits.max_height);
  }
  if (width * height > capacity) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: %s image %llux%llu exceeds buffer of %zu bytes",
                         name, format, static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height), capacity);
  }
  return Status::Ok();
}

Status DecodeJpeg(tjhandle handle, const std::uint8_t* file, std::size_t size,
                  const char* name, const DecodeLimits& limits,
                  std::size_t capacity, GrayImageSpan* out) {
  int width = 0, height = 0, subsampling = 0, colorspace = 0;
  if (tjDecompressHeader3(handle, file, static_cast<unsigned long>(size),
                          &width, &height, &subsampling, &colorspace) != 0) {
    return Status::Error(StatusCode::kDataLoss, "%s: bad JPEG header (%s)",
                         name, tjGetErrorStr2(handle));
  }
  if (width <= 0 || height <= 0) {
    // libjpeg fakes an EOI on a short stream, so a header cut off before
    // the frame marker "succeeds" with no size.
    return Status::Error(StatusCode::kDataLoss,
                         "%s: truncated JPEG header (no frame size)", name);
  }
  PIRFNAV_TRY(CheckSize(name, "JPEG", static_cast<std::uint64_t>(width),
                        static_cast<std::uint64_t>(height), limits, capacity));
  if (colorspace == TJCS_CMYK || colorspace == TJCS_YCCK) {
    // libjpeg has no CMYK -> gray conversion.
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: CMYK JPEG not supported", name);
  }
  // STOPONWARNING: a truncated or damaged stream is only a libjpeg warning
  // (it pads with gray and carries on); a half-gray frame must not reach the
  // map, so stop at once. LIMITSCANS guards against progressive-scan bombs.
  const int flags = TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS;
  if (tjDecompress2(handle, file, static_cast<unsigned long>(size), out->data,
                    width, /*pitch=*/width, height, TJPF_GRAY, flags) != 0) {
    const bool fatal = tjGetErrorCode(handle) == TJERR_FATAL;
    return Status::Error(StatusCode::kDataLoss, "%s: %s JPEG data (%s)", name,
                         fatal ? "corrupt" : "truncated or damaged",
                         tjGetErrorStr2(handle));
  }
  out->width = width;
  out->height = height;
  out->stride = width;
  return Status::Ok();
}

Status DecodePng(const std::uint8_t* file, std::size_t size, const char* name,
                 const DecodeLimits& limits, std::size_t capacity,
                 GrayImageSpan* out) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, file, size)) {
    // On failure libpng has already freed image.opaque.
    return Status::Error(StatusCode::kDataLoss, "%s: bad PNG header (%s)", name,
                         image.message);
  }
  Status size_ok = CheckSize(name, "PNG", image.width, image.height, limits,
                             capacity);
  if (!size_ok.ok()) {
    png_image_free(&image);
    return size_ok;
  }
  // Color PNGs are reduced to gray by libpng (gamma-correct, so slightly
  // different from the PPM path's BT.601 on encoded values).
  image.format = PNG_FORMAT_GRAY;
  // Without a background libpng composites alpha onto whatever the buffer
  // held before; black keeps transparent pixels deterministic.
  const png_color background = {0, 0, 0};
  const auto width = static_cast<int>(image.width);
  const auto height = static_cast<int>(image.height);
  if (!png_image_finish_read(&image, &background, out->data,
                             static_cast<png_int_32>(width), nullptr)) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: corrupt or truncated PNG (%s)", name,
                         image.message);
  }
  out->width = width;
  out->height = height;
  out->stride = width;
  return Status::Ok();
}

}  // namespace

ImageFormat DetectImageFormat(const std::uint8_t* data, std::size_t size) {
  static constexpr std::uint8_t kPngMagic[8] = {0x89, 'P',  'N',  'G',
                                                0x0D, 0x0A, 0x1A, 0x0A};
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) {
    return ImageFormat::kJpeg;
  }
  if (size >= 8 && std::memcmp(data, kPngMagic, 8) == 0) {
    return ImageFormat::kPng;
  }
  // "P1".."P7" then whitespace; a text file starting with "P" plus a digit
  // and a space would pass here and fail in DecodePnm, which is fine.
  if (size >= 3 && data[0] == 'P' && data[1] >= '1' && data[1] <= '7' &&
      (data[2] == ' ' || data[2] == '\t' || data[2] == '\n' ||
       data[2] == '\r' || data[2] == '#')) {
    return ImageFormat::kPnm;
  }
  return ImageFormat::kUnknown;
}

ImageDecoder::~ImageDecoder() {
  if (jpeg_ != nullptr) tjDestroy(static_cast<tjhandle>(jpeg_));
}

Status ImageDecoder::Init() {
  if (jpeg_ != nullptr) return Status::Ok();
  jpeg_ = tjInitDecompress();
  if (jpeg_ == nullptr) {
    return Status::Error(StatusCode::kInternal, "tjInitDecompress failed: %s",
                         tjGetErrorStr2(nullptr));
  }
  return Status::Ok();
}

Status ImageDecoder::Decode(const std::uint8_t* file, std::size_t size,
                            const char* name, const DecodeLimits& limits,
                            std::size_t capacity, GrayImageSpan* out) {
  switch (DetectImageFormat(file, size)) {
    case ImageFormat::kPnm:
      return DecodePnm(file, size, name, limits, capacity, out);
    case ImageFormat::kJpeg:
      if (jpeg_ == nullptr) {
        return Status::Error(StatusCode::kFailedPrecondition,
                             "%s: ImageDecoder::Init() not called", name);
      }
    {
      const Status s = DecodeJpeg(static_cast<tjhandle>(jpeg_), file, size,
                                  name, limits, capacity, out);
      // A failed decode can leave libjpeg's decompressor mid-stream: with
      // TurboJPEG 2.1, after "Unsupported marker type" every later header
      // fails with the same error, so one bad file would fail all the good
      // JPEGs after it (found by fuzz_jpeg_decoder). A fresh handle starts
      // clean; it costs an allocation on bad frames only.
      if (!s.ok()) {
        tjDestroy(static_cast<tjhandle>(jpeg_));
        jpeg_ = tjInitDecompress();  // null: the next JPEG fails, named
      }
      return s;
    }
    case ImageFormat::kPng:
      return DecodePng(file, size, name, limits, capacity, out);
    case ImageFormat::kUnknown:
      break;
  }
  return Status::Error(StatusCode::kInvalidArgument,
                       "%s: not a PGM/PPM, JPEG or PNG file", name);
}

}  // namespace pirfnav
