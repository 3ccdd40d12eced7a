// Format dispatch plus the JPEG (TurboJPEG) and PNG (libpng simplified API)
// decoders.
//
// Allocation: our code allocates nothing per image. TurboJPEG keeps its
// decompressor in the handle made once in Init(), but libjpeg still
// allocates per-image working memory from its pool inside tjDecompress2.
// The handle is remade (one allocation) only after a failed JPEG and before
// a JPEG that does not define its own tables (DefinesItsOwnTables).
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

// libjpeg keeps quantization and Huffman tables in the decompressor from one
// image to the next (abbreviated datastreams, libjpeg.txt), and TurboJPEG
// does not clear them. So a file that uses a table it never defines decodes
// with whatever the previous file left: a JPEG without DQT "succeeds" after
// a good JPEG but fails on a fresh handle, and one without DHT gets the last
// file's Huffman tables instead of libjpeg's defaults (found by
// fuzz_jpeg_decoder). This walks the markers and answers whether every
// table a scan refers to was defined earlier in this file; when not (or
// when the stream is too odd to tell), the caller decodes on a fresh handle,
// so the result never depends on earlier files. Errs towards "no": that only
// costs an allocation on unusual frames.
bool DefinesItsOwnTables(const std::uint8_t* file, std::size_t size) {
  if (size < 2 || file[0] != 0xFF || file[1] != 0xD8) return false;
  unsigned quant = 0, dc = 0, ac = 0;  // bit t: table t defined so far
  bool huffman = false, progressive = false, have_frame = false;
  std::uint8_t component_id[4] = {}, component_quant[4] = {};
  int components = 0;
  std::size_t i = 2;
  for (;;) {
    if (i >= size || file[i] != 0xFF) return false;
    while (i < size && file[i] == 0xFF) ++i;  // fill bytes
    if (i >= size) return false;
    const std::uint8_t marker = file[i++];
    if (marker == 0xD9) return true;  // EOI
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;
    if (i + 2 > size) return false;
    const std::size_t length = (std::size_t{file[i]} << 8) | file[i + 1];
    if (length < 2 || i + length > size) return false;
    const std::uint8_t* p = file + i + 2;
    const std::uint8_t* const end = file + i + length;
    i += length;
    if (marker == 0xDB) {  // DQT: one or more tables
      while (p < end) {
        const std::size_t bytes = (*p >> 4) != 0 ? 128 : 64;
        if (static_cast<std::size_t>(end - p) < 1 + bytes) return false;
        if ((*p & 0x0F) > 3) return false;
        quant |= 1u << (*p & 0x0F);
        p += 1 + bytes;
      }
    } else if (marker == 0xC4) {  // DHT: one or more tables
      while (p < end) {
        if (end - p < 17 || (*p & 0x0F) > 3) return false;
        std::size_t count = 0;
        for (int k = 1; k <= 16; ++k) count += p[k];
        if (static_cast<std::size_t>(end - p) < 17 + count) return false;
        ((*p >> 4) != 0 ? ac : dc) |= 1u << (*p & 3);
        p += 17 + count;
      }
    } else if ((marker >= 0xC0 && marker <= 0xCF) && marker != 0xC4 &&
               marker != 0xC8 && marker != 0xCC) {  // SOFn
      if (end - p < 6) return false;
      components = p[5];
      if (components < 1 || components > 4 || end - p < 6 + 3 * components) {
        return false;
      }
      for (int c = 0; c < components; ++c) {
        component_id[c] = p[6 + 3 * c];
        component_quant[c] = p[6 + 3 * c + 2];
      }
      huffman = marker < 0xC8;  // SOF9..15 are arithmetic coded
      progressive = marker == 0xC2 || marker == 0xC6 || marker == 0xCA ||
                    marker == 0xCE;
      have_frame = true;
    } else if (marker == 0xDA) {  // SOS, then entropy-coded data
      if (!have_frame || end - p < 1) return false;
      const int in_scan = p[0];
      if (in_scan < 1 || end - p < 4 + 2 * in_scan) return false;
      // Which tables the scan decodes with: sequential scans use both;
      // progressive ones the DC table in a first DC scan (Ss 0, Ah 0),
      // none in a DC refinement, the AC table in an AC scan (Ss > 0).
      const std::uint8_t spectral_start = p[1 + 2 * in_scan];
      const bool dc_refine = (p[3 + 2 * in_scan] >> 4) != 0;
      const bool uses_dc = !progressive || (spectral_start == 0 && !dc_refine);
      const bool uses_ac = !progressive || spectral_start != 0;
      for (int s = 0; s < in_scan; ++s) {
        const std::uint8_t id = p[1 + 2 * s], tables = p[2 + 2 * s];
        int c = 0;
        while (c < components && component_id[c] != id) ++c;
        if (c == components || component_quant[c] > 3 ||
            (quant & (1u << component_quant[c])) == 0) {
          return false;
        }
        const int dc_table = tables >> 4, ac_table = tables & 0x0F;
        if (huffman && uses_dc &&
            (dc_table > 3 || (dc & (1u << dc_table)) == 0)) {
          return false;
        }
        if (huffman && uses_ac &&
            (ac_table > 3 || (ac & (1u << ac_table)) == 0)) {
          return false;
        }
      }
      // Skip to the next marker: 0xFF 0x00 is a stuffed byte, RSTn sits
      // inside the data, 0xFF 0xFF is fill before a marker.
      for (;;) {
        const void* ff = std::memchr(file + i, 0xFF, size - i);
        if (ff == nullptr) return false;
        i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(ff) - file);
        if (i + 1 >= size) return false;
        const std::uint8_t next = file[i + 1];
        if (next != 0x00 && !(next >= 0xD0 && next <= 0xD7) && next != 0xFF) break;
        i += (next == 0xFF) ? 1 : 2;
      }
    }
  }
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
      if (!DefinesItsOwnTables(file, size)) {
        tjDestroy(static_cast<tjhandle>(jpeg_));
        jpeg_ = tjInitDecompress();
        if (jpeg_ == nullptr) {
          return Status::Error(StatusCode::kResourceExhausted,
                               "%s: cannot make a fresh TurboJPEG handle",
                               name);
        }
      }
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
