// Test helper: JPEGs with chosen sampling factors, restart interval,
// progressive or arithmetic coding, written with libjpeg's compressor
// (TurboJPEG's tjCompress2 offers neither arbitrary sampling nor restart
// markers). Link PkgConfig::JPEG. An encoder error aborts the test binary
// (libjpeg's default error_exit), which only a bad test can cause.
#pragma once

#include <cstdio>  // jpeglib.h needs FILE and size_t declared first
#include <cstdint>
#include <cstdlib>
#include <vector>

#include <jpeglib.h>

namespace pirfnav_test {

struct JpegSpec {
  int width = 64;
  int height = 64;
  int components = 3;  // 1 gray, 3 RGB input
  // h, v sampling factor per component (1..4; at most 10 blocks per MCU)
  int sampling[3][2] = {{2, 1}, {1, 1}, {1, 1}};
  int restart_interval = 0;  // MCUs between RSTn markers; 0 none
  bool progressive = false;
  bool arithmetic = false;
  bool rgb_colorspace = false;  // store RGB, not YCbCr (Adobe marker)
  int quality = 90;
};

// `pixels`: width * height * components bytes, rows packed.
inline std::vector<std::uint8_t> EncodeJpeg(const JpegSpec& s,
                                            const std::uint8_t* pixels) {
  jpeg_compress_struct c;
  jpeg_error_mgr err;
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* out = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &out, &size);
  c.image_width = static_cast<JDIMENSION>(s.width);
  c.image_height = static_cast<JDIMENSION>(s.height);
  c.input_components = s.components;
  c.in_color_space = s.components == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&c);
  if (s.rgb_colorspace) jpeg_set_colorspace(&c, JCS_RGB);
  jpeg_set_quality(&c, s.quality, TRUE);
  for (int i = 0; i < s.components; ++i) {
    c.comp_info[i].h_samp_factor = s.sampling[i][0];
    c.comp_info[i].v_samp_factor = s.sampling[i][1];
  }
  if (s.progressive) jpeg_simple_progression(&c);
  c.arith_code = s.arithmetic ? TRUE : FALSE;
  c.restart_interval = static_cast<unsigned int>(s.restart_interval);
  jpeg_start_compress(&c, TRUE);
  const std::size_t row_bytes =
      static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.components);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(pixels + c.next_scanline * row_bytes);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  std::vector<std::uint8_t> jpeg(out, out + size);
  std::free(out);
  return jpeg;
}

// A smooth pattern with some texture, `components` bytes a pixel.
inline std::vector<std::uint8_t> TestPattern(int width, int height,
                                             int components, int seed) {
  std::vector<std::uint8_t> p(static_cast<std::size_t>(width) * height *
                              components);
  std::size_t i = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int k = 0; k < components; ++k) {
        p[i++] = static_cast<std::uint8_t>(
            (x * (3 + k) + y * (5 - k) + seed * 40 + ((x ^ y) & 15)) & 0xFF);
      }
    }
  }
  return p;
}

}  // namespace pirfnav_test
