// Writes the seed corpus of one image harness at build time: small valid
// files of every variant the decoder handles (PNM kinds and bit depths; JPEG
// subsamplings, progressive, gray, CMYK; PNG colour types, 16-bit,
// palette, alpha, interlaced), each with the harness's three option bytes
// appended (image_file_harness.h). Generated rather than copied, so the
// corpus needs no data files and covers variants a camera never writes.
//
//   make_image_seeds pnm|jpeg|png OUTDIR
#include <png.h>
#include <turbojpeg.h>

#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

using Bytes = std::vector<std::uint8_t>;

// Deterministic pattern with edges and gradients, so that DCT blocks and
// PNG filters are not trivial.
Bytes Pattern(int width, int height, int channels, int bytes_per_sample = 1) {
  Bytes out;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < channels; ++c) {
        const unsigned v = static_cast<unsigned>(
            (x * 37 + y * 11 + c * 80 + ((x / 4 + y / 4) % 2) * 100) % 256);
        for (int b = 0; b < bytes_per_sample; ++b) {
          out.push_back(static_cast<std::uint8_t>(b == 0 ? v : 255 - v));
        }
      }
    }
  }
  return out;
}

// Option bytes (image_file_harness.h): limits 256x256, or at the image's
// size; scale index; paired bit; capacity shift.
struct Tail {
  std::uint8_t max_w = 255, max_h = 255, flags = 0;
};

int g_count = 0;

void Write(const std::string& dir, const std::string& stem, Bytes file,
           Tail tail) {
  file.push_back(tail.max_w);
  file.push_back(tail.max_h);
  file.push_back(tail.flags);
  const std::string path = dir + "/" + stem;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || std::fwrite(file.data(), 1, file.size(), f) != file.size() ||
      std::fclose(f) != 0) {
    std::fprintf(stderr, "make_image_seeds: cannot write %s\n", path.c_str());
    std::exit(1);
  }
  ++g_count;
}

// The same file under a few option sets: plain, scaled and paired, and
// limits on both sides of the size check (the image's own size, and one
// pixel short).
void WriteVariants(const std::string& dir, const std::string& stem,
                   const Bytes& file, int width, int height) {
  Write(dir, stem + "_plain", file, Tail{});
  Write(dir, stem + "_half_paired", file, Tail{255, 255, 1 | 8});
  Write(dir, stem + "_third", file, Tail{255, 255, 4 | (2 << 5)});
  const auto w = static_cast<std::uint8_t>(width - 1);  // limit = 1 + b
  const auto h = static_cast<std::uint8_t>(height - 1);
  Write(dir, stem + "_exact_limits", file, Tail{w, h, 3});
  Write(dir, stem + "_width_over", file,
        Tail{static_cast<std::uint8_t>(w - 1), h, 0});
}

Bytes Pnm(char kind, int width, int height, int maxval, bool comment) {
  const bool color = kind == '3' || kind == '6';
  const bool binary = kind == '5' || kind == '6';
  const int channels = color ? 3 : 1;
  std::string header = std::string("P") + kind + "\n";
  if (comment) header += "# made by make_image_seeds\n";
  header += std::to_string(width) + " " + std::to_string(height) + "\n" +
            std::to_string(maxval) + "\n";
  Bytes out(header.begin(), header.end());
  const Bytes pixels = Pattern(width, height, channels);
  if (binary) {
    for (std::uint8_t p : pixels) {
      const unsigned v = p * static_cast<unsigned>(maxval) / 255;
      if (maxval > 255) out.push_back(static_cast<std::uint8_t>(v >> 8));
      out.push_back(static_cast<std::uint8_t>(v & 0xFF));
    }
  } else {
    int n = 0;
    for (std::uint8_t p : pixels) {
      const std::string s = std::to_string(p * static_cast<unsigned>(maxval) / 255);
      out.insert(out.end(), s.begin(), s.end());
      out.push_back(++n % 12 == 0 ? '\n' : ' ');
    }
  }
  return out;
}

void MakePnm(const std::string& dir) {
  WriteVariants(dir, "p5_8bit", Pnm('5', 12, 9, 255, false), 12, 9);
  WriteVariants(dir, "p5_16bit", Pnm('5', 7, 5, 65535, true), 7, 5);
  WriteVariants(dir, "p5_maxval100", Pnm('5', 6, 6, 100, false), 6, 6);
  WriteVariants(dir, "p6_8bit", Pnm('6', 10, 7, 255, true), 10, 7);
  WriteVariants(dir, "p6_16bit", Pnm('6', 5, 3, 1023, false), 5, 3);
  WriteVariants(dir, "p2_plain", Pnm('2', 6, 4, 255, true), 6, 4);
  WriteVariants(dir, "p3_plain", Pnm('3', 4, 3, 15, false), 4, 3);
}

Bytes Jpeg(int width, int height, int pixel_format, int subsampling, int flags) {
  tjhandle tj = tjInitCompress();
  if (tj == nullptr) std::exit(1);
  const Bytes pixels = Pattern(width, height, tjPixelSize[pixel_format]);
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  if (tjCompress2(tj, pixels.data(), width, 0, height, pixel_format, &jpeg,
                  &size, subsampling, 85, flags) != 0) {
    std::fprintf(stderr, "make_image_seeds: tjCompress2: %s\n",
                 tjGetErrorStr2(tj));
    std::exit(1);
  }
  Bytes out(jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(tj);
  return out;
}

void MakeJpeg(const std::string& dir) {
  WriteVariants(dir, "gray", Jpeg(16, 16, TJPF_GRAY, TJSAMP_GRAY, 0), 16, 16);
  WriteVariants(dir, "rgb420", Jpeg(33, 17, TJPF_RGB, TJSAMP_420, 0), 33, 17);
  WriteVariants(dir, "rgb444", Jpeg(9, 8, TJPF_RGB, TJSAMP_444, 0), 9, 8);
  WriteVariants(dir, "rgb422", Jpeg(20, 10, TJPF_RGB, TJSAMP_422, 0), 20, 10);
  WriteVariants(dir, "rgb440", Jpeg(8, 20, TJPF_RGB, TJSAMP_440, 0), 8, 20);
  WriteVariants(dir, "rgb411", Jpeg(32, 8, TJPF_RGB, TJSAMP_411, 0), 32, 8);
  WriteVariants(dir, "progressive", Jpeg(24, 18, TJPF_RGB, TJSAMP_420,
                                         TJFLAG_PROGRESSIVE), 24, 18);
  WriteVariants(dir, "gray_progressive", Jpeg(17, 9, TJPF_GRAY, TJSAMP_GRAY,
                                              TJFLAG_PROGRESSIVE), 17, 9);
  WriteVariants(dir, "cmyk", Jpeg(8, 8, TJPF_CMYK, TJSAMP_444, 0), 8, 8);
}

// libpng's simplified writer: colour types from the format alone.
Bytes PngSimple(int width, int height, png_uint_32 format) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = format;
  const bool colormap = (format & PNG_FORMAT_FLAG_COLORMAP) != 0;
  const int channels = static_cast<int>(PNG_IMAGE_SAMPLE_CHANNELS(format));
  const int sample_bytes = static_cast<int>(PNG_IMAGE_SAMPLE_COMPONENT_SIZE(format));
  Bytes pixels;
  Bytes palette;
  if (colormap) {
    image.colormap_entries = 16;
    palette = Pattern(16, 1, channels);
    for (int i = 0; i < width * height; ++i) {
      pixels.push_back(static_cast<std::uint8_t>((i * 7 + i / width) % 16));
    }
  } else {
    pixels = Pattern(width, height, channels, sample_bytes);
  }
  png_alloc_size_t size = 0;
  const void* cmap = colormap ? palette.data() : nullptr;
  if (!png_image_write_get_memory_size(image, size, 0, pixels.data(), 0, cmap)) {
    std::fprintf(stderr, "make_image_seeds: png size: %s\n", image.message);
    std::exit(1);
  }
  Bytes out(size);
  if (!png_image_write_to_memory(&image, out.data(), &size, 0, pixels.data(), 0,
                                 cmap)) {
    std::fprintf(stderr, "make_image_seeds: png write: %s\n", image.message);
    std::exit(1);
  }
  out.resize(size);
  return out;
}

void AppendBytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<Bytes*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

// The low-level writer for what the simplified one cannot make: Adam7
// interlacing and low bit depths.
Bytes PngInterlaced(int width, int height, int bit_depth, int color_type) {
  Bytes out;
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    std::fprintf(stderr, "make_image_seeds: png low-level write failed\n");
    std::exit(1);
  }
  png_set_write_fn(png, &out, AppendBytes, nullptr);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width),
               static_cast<png_uint_32>(height), bit_depth, color_type,
               PNG_INTERLACE_ADAM7, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int channels = color_type == PNG_COLOR_TYPE_RGB ? 3 : 1;
  const std::size_t row_bytes =
      (static_cast<std::size_t>(width) * channels * bit_depth + 7) / 8;
  Bytes pixels = Pattern(static_cast<int>(row_bytes), height, 1);
  std::vector<png_bytep> rows;
  for (int y = 0; y < height; ++y) rows.push_back(pixels.data() + y * row_bytes);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

void MakePng(const std::string& dir) {
  WriteVariants(dir, "gray", PngSimple(13, 9, PNG_FORMAT_GRAY), 13, 9);
  WriteVariants(dir, "gray16", PngSimple(6, 5, PNG_FORMAT_LINEAR_Y), 6, 5);
  WriteVariants(dir, "ga", PngSimple(7, 7, PNG_FORMAT_GA), 7, 7);
  WriteVariants(dir, "rgb", PngSimple(11, 6, PNG_FORMAT_RGB), 11, 6);
  WriteVariants(dir, "rgba", PngSimple(5, 8, PNG_FORMAT_RGBA), 5, 8);
  WriteVariants(dir, "palette", PngSimple(9, 9, PNG_FORMAT_RGB_COLORMAP), 9, 9);
  WriteVariants(dir, "interlaced_gray",
                PngInterlaced(10, 9, 8, PNG_COLOR_TYPE_GRAY), 10, 9);
  WriteVariants(dir, "interlaced_gray2",
                PngInterlaced(15, 4, 2, PNG_COLOR_TYPE_GRAY), 15, 4);
  WriteVariants(dir, "interlaced_rgb16",
                PngInterlaced(5, 6, 16, PNG_COLOR_TYPE_RGB), 5, 6);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_image_seeds pnm|jpeg|png OUTDIR\n");
    return 2;
  }
  const std::string kind = argv[1];
  const std::string dir = argv[2];
  if (kind == "pnm") {
    MakePnm(dir);
  } else if (kind == "jpeg") {
    MakeJpeg(dir);
  } else if (kind == "png") {
    MakePng(dir);
  } else {
    std::fprintf(stderr, "make_image_seeds: unknown kind %s\n", kind.c_str());
    return 2;
  }
  std::printf("make_image_seeds: %d %s seeds in %s\n", g_count, kind.c_str(),
              dir.c_str());
  return 0;
}
