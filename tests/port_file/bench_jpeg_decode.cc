// JPEG decode benchmark and cross-check, not a test: ImageDecoder (libjpeg
// API, arena) against TurboJPEG's tjDecompress2 to gray with the flags the
// decoder used before (TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS).
//
//   bench_jpeg_decode [--runs N] [FILE.jpg ...]
//
// Without files it encodes 640x480 4:2:2 and 4:2:0 frames (tjCompress2,
// quality 90) as a webcam would send them. For every input it prints the
// median time per decode of each path over N runs (default 300) and how
// many decoded pixels differ between the two; exits 1 if any differ or a
// decode fails. Also prints ImageDecoder::memory_bytes() for the size.
#include <turbojpeg.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "pirfnav/port/image_decoder.h"

namespace {

using Bytes = std::vector<unsigned char>;
using Clock = std::chrono::steady_clock;

struct Input {
  std::string name;
  Bytes jpeg;
};

Bytes Encode640(int subsampling) {
  const int w = 640, h = 480;
  Bytes rgb(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      unsigned char* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = static_cast<unsigned char>((x + 2 * y + ((x * y) >> 7)) & 0xFF);
      p[1] = static_cast<unsigned char>((3 * x + y) & 0xFF);
      p[2] = static_cast<unsigned char>(((x ^ y) * 5) & 0xFF);
    }
  }
  tjhandle tj = tjInitCompress();
  unsigned char* out = nullptr;
  unsigned long size = 0;
  if (tj == nullptr || tjCompress2(tj, rgb.data(), w, 3 * w, h, TJPF_RGB, &out,
                                   &size, subsampling, 90, 0) != 0) {
    std::fprintf(stderr, "tjCompress2 failed\n");
    std::exit(2);
  }
  Bytes jpeg(out, out + size);
  tjFree(out);
  tjDestroy(tj);
  return jpeg;
}

double MedianMs(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 300;
  std::vector<Input> inputs;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
      continue;
    }
    std::ifstream in(argv[i], std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "%s: cannot read\n", argv[i]);
      return 2;
    }
    inputs.push_back({argv[i], Bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>())});
  }
  if (inputs.empty()) {
    inputs.push_back({"generated 640x480 4:2:2", Encode640(TJSAMP_422)});
    inputs.push_back({"generated 640x480 4:2:0", Encode640(TJSAMP_420)});
  }
  tjhandle tj = tjInitDecompress();
  if (tj == nullptr) return 2;
  int bad = 0;
  long differing_total = 0;
  for (const Input& input : inputs) {
    int w = 0, h = 0, sub = 0, cs = 0;
    if (tjDecompressHeader3(tj, input.jpeg.data(), input.jpeg.size(), &w, &h,
                            &sub, &cs) != 0) {
      std::fprintf(stderr, "%s: %s\n", input.name.c_str(), tjGetErrorStr2(tj));
      ++bad;
      continue;
    }
    const pirfnav::DecodeLimits limits{w, h};
    pirfnav::ImageDecoder decoder;
    if (!decoder.Init(limits).ok()) return 2;
    const std::size_t pixels = static_cast<std::size_t>(w) * h;
    Bytes ours(pixels), theirs(pixels);
    std::vector<double> ours_ms, theirs_ms;
    bool ok = true;
    for (int r = 0; r < runs && ok; ++r) {
      pirfnav::GrayImageSpan span{ours.data(), 0, 0, 0};
      const auto t0 = Clock::now();
      const pirfnav::Status s = decoder.Decode(input.jpeg.data(), input.jpeg.size(),
                                               input.name.c_str(), limits, pixels, &span);
      const auto t1 = Clock::now();
      const int rc = tjDecompress2(tj, input.jpeg.data(), input.jpeg.size(),
                                   theirs.data(), w, w, h, TJPF_GRAY,
                                   TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS);
      const auto t2 = Clock::now();
      if (!s.ok() || rc != 0) {
        std::fprintf(stderr, "%s: ImageDecoder %s, TurboJPEG %s\n",
                     input.name.c_str(), s.ok() ? "ok" : s.message(),
                     rc == 0 ? "ok" : tjGetErrorStr2(tj));
        ok = false;
        break;
      }
      ours_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      theirs_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
    if (!ok) {
      ++bad;
      continue;
    }
    long differing = 0;
    for (std::size_t i = 0; i < pixels; ++i) differing += ours[i] != theirs[i];
    differing_total += differing;
    std::printf("%s: %dx%d, ImageDecoder %.3f ms, TurboJPEG %.3f ms (median of "
                "%d), %ld pixels differ, decoder memory %zu B\n",
                input.name.c_str(), w, h, MedianMs(ours_ms), MedianMs(theirs_ms),
                runs, differing, decoder.memory_bytes());
  }
  tjDestroy(tj);
  std::printf("%zu inputs, %d failed, %ld pixels differ in all\n", inputs.size(),
              bad, differing_total);
  return bad == 0 && differing_total == 0 ? 0 : 1;
}
