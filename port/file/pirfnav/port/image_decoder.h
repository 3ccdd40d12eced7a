// Image decoding and resampling for the file port: PGM/PPM, JPEG and PNG
// files held in memory become 8-bit grayscale in a buffer the caller set up
// once. Nothing here allocates per image (TurboJPEG and libpng do allocate
// internally; see image_decoder.cc).
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirfnav/core/box_resample.h"  // ScaledLength, BoxResample (its --scale)
#include "pirfnav/core/image.h"
#include "pirfnav/core/status.h"

namespace pirfnav {

enum class ImageFormat : unsigned char { kUnknown, kPnm, kJpeg, kPng };

// Decided by magic bytes only: a file's extension says nothing reliable.
ImageFormat DetectImageFormat(const std::uint8_t* data, std::size_t size);

// Checked against the header before a single pixel is decoded, so a file
// claiming 100000x100000 costs nothing.
struct DecodeLimits {
  int max_width = 4096;
  int max_height = 4096;
};

// Decodes `size` bytes of a binary (P5/P6) or plain (P2/P3) PGM/PPM into
// out->data, which must hold `capacity` bytes. Sets out->width/height and
// out->stride = width. maxval up to 65535 is rescaled to 0..255; PPM becomes
// gray with integer BT.601 luma. `name` only goes into error messages.
Status DecodePnm(const std::uint8_t* file, std::size_t size, const char* name,
                 const DecodeLimits& limits, std::size_t capacity,
                 GrayImageSpan* out);

// Dispatches on the magic bytes. Holds the TurboJPEG handle so that it is
// created once, not per image.
class ImageDecoder {
 public:
  ImageDecoder() = default;
  ~ImageDecoder();
  ImageDecoder(const ImageDecoder&) = delete;
  ImageDecoder& operator=(const ImageDecoder&) = delete;

  // Creates the TurboJPEG handle; idempotent. Decode() fails before this.
  Status Init();

  // Same contract as DecodePnm, for any supported format. Errors:
  // kDataLoss corrupt/truncated, kInvalidArgument unknown or unsupported
  // format, kResourceExhausted beyond `limits` or `capacity`.
  Status Decode(const std::uint8_t* file, std::size_t size, const char* name,
                const DecodeLimits& limits, std::size_t capacity,
                GrayImageSpan* out);

 private:
  void* jpeg_ = nullptr;  // tjhandle; opaque so users need no turbojpeg.h
};

}  // namespace pirfnav
