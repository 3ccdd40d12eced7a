// PGM/PPM decoding by hand: the formats are simple enough that a library
// would only add a dependency, and doing it here lets the header be checked
// against the limits before the raster is touched.
#include <cstdint>

#include "pirfnav/port/image_decoder.h"
#include "pirfnav/port/luma.h"

namespace pirfnav {
namespace {

// Values above this are clamped while parsing so a 30-digit number cannot
// overflow; anything this big fails the limit checks anyway.
constexpr std::uint64_t kNumberClamp = std::uint64_t{1} << 40;

bool IsSpace(std::uint8_t c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
         c == '\f';
}
bool IsDigit(std::uint8_t c) { return c >= '0' && c <= '9'; }

class Cursor {
 public:
  Cursor(const std::uint8_t* begin, const std::uint8_t* end)
      : p_(begin), end_(end) {}

  // Whitespace and '#'-to-end-of-line comments. Netpbm allows comments only
  // in the header; skipping them in plain rasters too is harmless leniency.
  void SkipSpaceAndComments() {
    while (p_ < end_) {
      if (IsSpace(*p_)) {
        ++p_;
      } else if (*p_ == '#') {
        while (p_ < end_ && *p_ != '\n' && *p_ != '\r') ++p_;
      } else {
        break;
      }
    }
  }

  // Decimal number after optional space/comments; false when none is there.
  bool ReadNumber(std::uint64_t* value) {
    SkipSpaceAndComments();
    if (p_ >= end_ || !IsDigit(*p_)) return false;
    std::uint64_t v = 0;
    while (p_ < end_ && IsDigit(*p_)) {
      if (v < kNumberClamp) v = v * 10 + (*p_ - '0');
      ++p_;
    }
    *value = v < kNumberClamp ? v : kNumberClamp;
    return true;
  }

  bool at_end() const { return p_ >= end_; }
  const std::uint8_t* pos() const { return p_; }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  void Advance() { ++p_; }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

// Maps a sample in 0..maxval to 0..255, rounding; out-of-range samples are
// clamped rather than rejected (they only come from sloppy writers).
std::uint8_t To8Bit(std::uint32_t v, std::uint32_t maxval) {
  if (v >= maxval) return 255;
  if (maxval == 255) return static_cast<std::uint8_t>(v);
  return static_cast<std::uint8_t>((v * 255u + maxval / 2) / maxval);
}

// DecodePnm, or with `rgb` set DecodePnmRgb: a colour file then fills
// rgb->data with its samples instead of out->data with their luma (the
// capacity is then in bytes of RGB), and a gray file only sets *colour.
Status DecodePnmImpl(const std::uint8_t* file, std::size_t size, const char* name,
                     const DecodeLimits& limits, std::size_t capacity,
                     GrayImageSpan* out, RgbImageSpan* rgb, bool* colour) {
  if (size < 2 || file[0] != 'P') {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: not a PGM/PPM file", name);
  }
  const char kind = static_cast<char>(file[1]);
  if (kind != '2' && kind != '3' && kind != '5' && kind != '6') {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: unsupported PNM variant P%c (need P2/P3/P5/P6)",
                         name, kind);
  }
  const bool color = kind == '3' || kind == '6';
  const bool binary = kind == '5' || kind == '6';
  if (colour != nullptr) *colour = color;
  if (rgb != nullptr && !color) return Status::Ok();
  const bool to_rgb = rgb != nullptr;

  Cursor in(file + 2, file + size);
  std::uint64_t width = 0, height = 0, maxval = 0;
  if (!in.ReadNumber(&width) || !in.ReadNumber(&height)) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: PNM header truncated or malformed (size)", name);
  }
  if (width >= kNumberClamp || height >= kNumberClamp) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: PNM size beyond any limit", name);
  }
  if (width == 0 || height == 0) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: PNM header gives empty size %llux%llu", name,
                         static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height));
  }
  // Before maxval and the raster: an absurd size must fail here.
  if (width > static_cast<std::uint64_t>(limits.max_width) ||
      height > static_cast<std::uint64_t>(limits.max_height)) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: image %llux%llu exceeds limit %dx%d", name,
                         static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height),
                         limits.max_width, limits.max_height);
  }
  const std::uint64_t pixels = width * height;
  if (pixels * (to_rgb ? 3u : 1u) > capacity) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: image %llux%llu exceeds buffer of %zu bytes",
                         name, static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height), capacity);
  }
  if (!in.ReadNumber(&maxval)) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: PNM header truncated or malformed (maxval)",
                         name);
  }
  if (maxval == 0 || maxval > 65535) {
    return Status::Error(StatusCode::kDataLoss, "%s: invalid PNM maxval %llu",
                         name, static_cast<unsigned long long>(maxval));
  }
  const auto max = static_cast<std::uint32_t>(maxval);

  const int w = static_cast<int>(width);
  const int h = static_cast<int>(height);
  const int channels = color ? 3 : 1;
  const std::uint64_t samples = pixels * static_cast<std::uint64_t>(channels);

  if (binary) {
    // Exactly one whitespace byte separates maxval from the raster.
    if (in.at_end() || !IsSpace(*in.pos())) {
      return Status::Error(StatusCode::kDataLoss,
                           "%s: PNM header not followed by raster", name);
    }
    in.Advance();
    const std::uint64_t bytes_per_sample = max > 255 ? 2 : 1;
    const std::uint64_t need = samples * bytes_per_sample;
    if (in.remaining() < need) {
      return Status::Error(StatusCode::kDataLoss,
                           "%s: truncated PNM raster (%zu of %llu bytes)",
                           name, in.remaining(),
                           static_cast<unsigned long long>(need));
    }
    const std::uint8_t* src = in.pos();
    auto next = [&]() -> std::uint32_t {
      std::uint32_t v = *src++;
      if (bytes_per_sample == 2) v = (v << 8) | *src++;  // big-endian
      return To8Bit(v, max);
    };
    for (int y = 0; y < h && to_rgb; ++y) {
      std::uint8_t* dst = rgb->data + static_cast<std::ptrdiff_t>(y) * 3 * w;
      for (int x = 0; x < 3 * w; ++x) dst[x] = static_cast<std::uint8_t>(next());
    }
    for (int y = 0; y < h && !to_rgb; ++y) {
      std::uint8_t* dst = out->data + static_cast<std::ptrdiff_t>(y) * w;
      for (int x = 0; x < w; ++x) {
        if (color) {
          const std::uint32_t r = next(), g = next(), b = next();
          dst[x] = Luma(r, g, b);
        } else {
          dst[x] = static_cast<std::uint8_t>(next());
        }
      }
    }
  } else {
    std::uint8_t* dst = to_rgb ? rgb->data : out->data;
    std::uint32_t sample[3] = {};
    for (std::uint64_t i = 0; i < samples; ++i) {
      std::uint64_t v = 0;
      if (!in.ReadNumber(&v)) {
        return Status::Error(
            StatusCode::kDataLoss,
            in.at_end() ? "%s: truncated plain PNM raster (%llu of %llu samples)"
                        : "%s: bad sample in plain PNM raster (%llu of %llu)",
            name, static_cast<unsigned long long>(i),
            static_cast<unsigned long long>(samples));
      }
      const std::uint8_t s =
          To8Bit(v > max ? max : static_cast<std::uint32_t>(v), max);
      if (!color || to_rgb) {
        *dst++ = s;
      } else {
        sample[i % 3] = s;
        if (i % 3 == 2) *dst++ = Luma(sample[0], sample[1], sample[2]);
      }
    }
  }
  if (to_rgb) {
    rgb->width = w;
    rgb->height = h;
    rgb->stride = 3 * static_cast<std::ptrdiff_t>(w);
    return Status::Ok();
  }
  out->width = w;
  out->height = h;
  out->stride = w;
  return Status::Ok();
}

}  // namespace

Status DecodePnm(const std::uint8_t* file, std::size_t size, const char* name,
                 const DecodeLimits& limits, std::size_t capacity,
                 GrayImageSpan* out) {
  return DecodePnmImpl(file, size, name, limits, capacity, out, nullptr, nullptr);
}

Status DecodePnmRgb(const std::uint8_t* file, std::size_t size, const char* name,
                    const DecodeLimits& limits, std::size_t capacity,
                    RgbImageSpan* out, bool* colour) {
  bool is_colour = false;
  const Status s =
      DecodePnmImpl(file, size, name, limits, capacity, nullptr, out, &is_colour);
  if (colour != nullptr) *colour = is_colour && s.ok();
  return s;
}

}  // namespace pirfnav
