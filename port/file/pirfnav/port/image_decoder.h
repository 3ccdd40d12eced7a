// Image decoding and resampling for the file port: PGM/PPM, JPEG and PNG
// files held in memory become 8-bit grayscale in a buffer the caller set up
// once. Nothing here allocates per image. JPEG (libjpeg-turbo's libjpeg
// API) takes all its working memory from an arena ImageDecoder::Init()
// sets up, so a sequential JPEG -- every webcam MJPEG frame -- decodes with
// no heap allocation at all; progressive JPEGs and libpng still allocate
// inside the library per image (see image_decoder.cc).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "pirfnav/core/box_resample.h"  // ScaledLength, BoxResample (its --scale)
#include "pirfnav/core/image.h"
#include "pirfnav/core/rgb_image.h"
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

// The colour view of the same file (for the steps that need colour, e.g.
// junction detection; the loop-closure core keeps reading luma): a P6/P3
// PPM's samples (rescaled to 0..255 like DecodePnm) as packed RGB in
// out->data, which must hold `capacity` bytes (3 per pixel); out->stride =
// 3 * width. A grayscale file (P5/P2) sets *colour = false, leaves `out`
// alone and returns Ok.
Status DecodePnmRgb(const std::uint8_t* file, std::size_t size, const char* name,
                    const DecodeLimits& limits, std::size_t capacity,
                    RgbImageSpan* out, bool* colour);

// libjpeg's decompressor and the arena (image_decoder.cc); opaque so users
// need no jpeglib.h.
struct JpegDecoderState;

// Dispatches on the magic bytes. Holds libjpeg's decompressor and its
// working-memory arena, both made once in Init(), not per image.
class ImageDecoder {
 public:
  ImageDecoder();
  ~ImageDecoder();
  ImageDecoder(const ImageDecoder&) = delete;
  ImageDecoder& operator=(const ImageDecoder&) = delete;

  // Creates the JPEG decompressor and sizes its arena for JPEGs up to
  // `jpeg_limits.max_width` wide (the arena does not depend on the height;
  // formula in image_decoder.cc). Again with a wider limit: the arena is
  // remade larger; with the same or a narrower one: nothing happens.
  // Decode() fails before this.
  // rgb = true also sizes the arena for DecodeRgb's colour output (the
  // YCbCr->RGB tables and chroma upsampling rows: kRgbArena* in
  // image_decoder.cc); DecodeRgb of a JPEG fails with ResourceExhausted
  // on an arena sized without it.
  Status Init(const DecodeLimits& jpeg_limits = DecodeLimits{}, bool rgb = false);

  // Same contract as DecodePnm, for any supported format. Errors:
  // kDataLoss corrupt/truncated, kInvalidArgument unknown or unsupported
  // format, kResourceExhausted beyond `limits` or `capacity`, or a JPEG
  // whose working memory does not fit the arena (wider than Init's limit).
  Status Decode(const std::uint8_t* file, std::size_t size, const char* name,
                const DecodeLimits& limits, std::size_t capacity,
                GrayImageSpan* out);

  // The colour view, same contract as DecodePnmRgb, for any supported
  // format: colour JPEGs (YCbCr or RGB; libjpeg's own YCbCr->RGB
  // conversion and fancy upsampling) and colour PNGs (libpng's RGB output,
  // alpha composited on black). Grayscale files: *colour = false, Ok.
  Status DecodeRgb(const std::uint8_t* file, std::size_t size, const char* name,
                   const DecodeLimits& limits, std::size_t capacity,
                   RgbImageSpan* out, bool* colour);

  // Bytes Init() took (the JPEG arena and the decompressor state), for
  // memory budgets; 0 before Init(). libjpeg's own permanent objects (its
  // memory manager, marker reader: about 2 KB, malloc'd once at Init) are
  // not included.
  std::size_t memory_bytes() const;

 private:
  std::unique_ptr<JpegDecoderState> jpeg_;
};

}  // namespace pirfnav
