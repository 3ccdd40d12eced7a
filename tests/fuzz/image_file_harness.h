// One libFuzzer harness body for the file port's decoders: the fuzz input is
// an image file plus three trailing option bytes, and it goes through the
// path a real file takes, FileSource::Open + Next (read, size limits, decode,
// area scaling, left/right pairing), then straight into
// ImageDecoder::Decode with a buffer of exactly `capacity` bytes.
//
// Input layout (the options sit at the end so that a seed is a valid file
// with three bytes appended, which every decoder ignores after its end
// marker):
//   [0, size-3)  the file
//   size-3       max_width  = 1 + b  (1..256: small buffers keep ASan's
//   size-2       max_height = 1 + b   allocator off mmap, ~3x the exec/s)
//   size-1       bits 0-2 scale (kScales), bit 3 paired (the file is its
//                own right image), bits 5-6 capacity shift for the direct
//                decode (max_width*max_height >> shift)
//
// Besides ASan/UBSan, the harness traps when a decoder breaks its contract:
// success with a size beyond the limits or the buffer, an error without a
// message, a frame of the wrong shape, a "decoded" image that still
// depends on what the buffer held before (pixels left unwritten), or a
// failure that leaves the decoder unable to decode the last good input.
#pragma once

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "pirfnav/port/file_source.h"
#include "pirfnav/port/image_decoder.h"

namespace pirfnav_fuzz {

// Each option byte is part of the input, so the mutator explores them too.
struct HarnessOptions {
  int max_width = 0;
  int max_height = 0;
  double scale = 1.0;
  bool paired = false;
  int capacity_shift = 0;
};

constexpr std::size_t kOptionBytes = 3;
constexpr double kScales[8] = {1.0, 0.5, 0.25, 0.75, 1.0 / 3.0, 0.1, 0.9, 0.01};

inline HarnessOptions ParseOptions(const std::uint8_t* tail) {
  HarnessOptions o;
  o.max_width = 1 + tail[0];
  o.max_height = 1 + tail[1];
  o.scale = kScales[tail[2] & 7];
  o.paired = (tail[2] & 8) != 0;
  o.capacity_shift = (tail[2] >> 5) & 3;
  return o;
}

// A contract violation: crash so libFuzzer saves the input.
[[noreturn]] inline void Violation(const char* what) {
  std::fprintf(stderr, "harness: %s\n", what);
  std::abort();
}

class ImageFileHarness {
 public:
  // `extension` makes FileSource take the path as a single image (it
  // lists by extension; decoding goes by magic bytes).
  explicit ImageFileHarness(const char* extension) {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base != nullptr ? base : "/tmp") +
                       "/pirfnav_fuzz_XXXXXX";
    dir_ = tmpl;
    if (::mkdtemp(&dir_[0]) == nullptr) Violation("mkdtemp failed");
    path_ = dir_ + "/input." + extension;
    if (!decoder_.Init().ok()) Violation("ImageDecoder::Init failed");
  }
  ~ImageFileHarness() {
    ::unlink(path_.c_str());
    ::rmdir(dir_.c_str());
  }

  // libFuzzer's return convention: 0 keep, -1 reject (not `format`).
  int Run(const std::uint8_t* data, std::size_t size,
          pirfnav::ImageFormat format) {
    if (size < kOptionBytes + 1) return -1;
    const std::size_t file_size = size - kOptionBytes;
    if (pirfnav::DetectImageFormat(data, file_size) != format) return -1;
    const HarnessOptions o = ParseOptions(data + file_size);
    WriteInput(data, file_size);
    RunFileSource(o);
    RunDirect(data, file_size, o);
    return 0;
  }

 private:
  void WriteInput(const std::uint8_t* data, std::size_t size) {
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) Violation("cannot write the input file");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd, data + done, size - done);
      if (n <= 0) Violation("short write of the input file");
      done += static_cast<std::size_t>(n);
    }
    ::close(fd);
  }

  void RunFileSource(const HarnessOptions& o) {
    pirfnav::FileSourceOptions options;
    options.scale = o.scale;
    options.max_width = o.max_width;
    options.max_height = o.max_height;
    options.right = o.paired ? path_.c_str() : nullptr;
    // One source for the whole run: re-Open is part of the real API.
    if (!source_.Open(path_.c_str(), options).ok()) Violation("Open failed");
    pirfnav::Frame frame;
    const pirfnav::Status s = source_.Next(&frame);
    if (!s.ok()) {
      if (s.message()[0] == '\0') Violation("error without a message");
      if (frame.image.data != nullptr) Violation("failed frame has an image");
      return;
    }
    const pirfnav::GrayImageView& im = frame.image;
    const int side_w = pirfnav::ScaledLength(o.max_width, o.scale);
    const int max_w = o.paired ? 2 * side_w : side_w;
    if (im.data == nullptr || im.width < 1 || im.height < 1 ||
        im.width > max_w ||
        im.height > pirfnav::ScaledLength(o.max_height, o.scale) ||
        im.stride != im.width) {
      Violation("frame shape outside the options");
    }
    // Reading every pixel lets ASan check that the view is all real memory.
    unsigned sum = 0;
    for (int y = 0; y < im.height; ++y) {
      for (int x = 0; x < im.width; ++x) sum += im.row(y)[x];
    }
    sink_ = sink_ + sum;
    if (source_.Next(&frame).code() != pirfnav::StatusCode::kOutOfRange) {
      Violation("a second frame from one file");
    }
  }

  // Decodes into a heap block of exactly `capacity` bytes (ASan redzones
  // right after it), twice with different prior contents.
  void RunDirect(const std::uint8_t* data, std::size_t size,
                 const HarnessOptions& o) {
    const std::size_t capacity =
        (static_cast<std::size_t>(o.max_width) * o.max_height) >> o.capacity_shift;
    if (capacity == 0) return;
    const pirfnav::DecodeLimits limits{o.max_width, o.max_height};
    std::unique_ptr<std::uint8_t[]> a(new std::uint8_t[capacity]);
    std::unique_ptr<std::uint8_t[]> b(new std::uint8_t[capacity]);
    std::memset(a.get(), 0x00, capacity);
    std::memset(b.get(), 0xFF, capacity);
    pirfnav::GrayImageSpan ia, ib;
    ia.data = a.get();
    ib.data = b.get();
    const pirfnav::Status sa =
        decoder_.Decode(data, size, "fuzz", limits, capacity, &ia);
    const pirfnav::Status sb =
        decoder_.Decode(data, size, "fuzz", limits, capacity, &ib);
    if (sa.ok() != sb.ok() || sa.code() != sb.code()) {
      Violation("same bytes, different outcome");
    }
    if (!sa.ok()) {
      if (sa.message()[0] == '\0') Violation("error without a message");
      // A bad file must not spoil the decoder for the next good one (a
      // TurboJPEG handle once did): the last input that decoded must still.
      if (!good_.empty()) {
        pirfnav::GrayImageSpan ig;
        ig.data = a.get();
        if (!decoder_.Decode(good_.data(), good_.size(), "fuzz", good_limits_,
                             capacity, &ig).ok() &&
            good_capacity_ <= capacity) {
          Violation("a failed decode spoiled the decoder for a good file");
        }
      }
      return;
    }
    if (ia.width != ib.width || ia.height != ib.height) {
      Violation("same bytes, different size");
    }
    if (ia.width < 1 || ia.height < 1 || ia.width > o.max_width ||
        ia.height > o.max_height || ia.stride != ia.width ||
        static_cast<std::size_t>(ia.width) * ia.height > capacity) {
      Violation("decoded size outside the limits or the buffer");
    }
    const std::size_t pixels = static_cast<std::size_t>(ia.width) * ia.height;
    if (std::memcmp(a.get(), b.get(), pixels) != 0) {
      Violation("decoded image depends on the buffer's old contents");
    }
    good_.assign(data, data + size);
    good_limits_ = limits;
    good_capacity_ = pixels;
  }

  std::string dir_;
  std::string path_;
  std::vector<std::uint8_t> good_;  // the last input that decoded
  pirfnav::DecodeLimits good_limits_;
  std::size_t good_capacity_ = 0;
  pirfnav::FileSource source_;
  pirfnav::ImageDecoder decoder_;
  volatile unsigned sink_ = 0;
};

}  // namespace pirfnav_fuzz

// One harness per format: `extension` for FileSource's listing, `format`
// for the inputs it keeps.
#define PIRFNAV_IMAGE_FUZZER(extension, format)                               \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,            \
                                        std::size_t size) {                  \
    static pirfnav_fuzz::ImageFileHarness harness(extension);                \
    return harness.Run(data, size, format);                                  \
  }
