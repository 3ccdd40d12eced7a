// Frames from image files: a folder or a list file, optionally paired with a
// second (right) sequence composed side by side, as in the City Centre and
// New College datasets.
//
// Open() does all allocation (file list, read/decode/output buffers);
// Next() reads with POSIX open/read into those buffers and allocates
// nothing in our code.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pirfnav/port/frame_source.h"
#include "pirfnav/port/image_decoder.h"

namespace pirfnav {

struct FileSourceOptions {
  double scale = 1.0;   // (0, 1]; area-average downsampling after decoding
  int max_width = 4096;   // per image (one side of a pair), before scaling;
  int max_height = 4096;  // sets the decode buffer, so keep it tight
  std::size_t max_file_bytes = 32u << 20;
  // Folder or list file of right images, paired with the left ones by
  // position; counts must match. A list file with two paths a line is the
  // other way to pair.
  const char* right = nullptr;
  // Also decode each frame's colour (rgb()) when the file has colour: for
  // the steps that need it, such as junction detection; Frame::image stays
  // the same luma as without. Costs a 3 x max_width x max_height buffer
  // and a second decode of each colour file (the luma is decoded exactly
  // as before, so it cannot change). Needs scale 1 and no pairing
  // (InvalidArgument otherwise).
  bool colour = false;
};

class FileSource final : public FrameSource {
 public:
  FileSource();
  ~FileSource() override;
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  // `path` is one of:
  //  - a folder: its regular files ending .pgm .ppm .pnm .jpg .jpeg .png
  //    (any case, dot-files skipped), in natural order (f2 before f10);
  //  - a list file: one path a line, or two ("left right" or "left,right";
  //    with a comma the paths may contain spaces); relative paths are
  //    relative to the list's folder; '#' starts a comment; blank lines are
  //    ignored;
  //  - a single image file (by extension).
  // Files are only stat()ed here; a bad file fails its own Next().
  Status Open(const char* path, const FileSourceOptions& options);

  // Left image of frame i, or nullptr out of range.
  const char* path(int i) const;
  // Right image of frame i, or nullptr out of range or without pairing.
  const char* right_path(int i) const;
  bool paired() const { return !right_.empty(); }
  // The colour view of the frame the last Next() returned, at the file's
  // size: packed RGB, valid until the next Next(). Empty when `colour` is
  // off, the file is grayscale (PGM, gray JPEG or PNG), or Next() failed.
  RgbImageView rgb() const { return rgb_view_; }
  // Starts again from frame 0 (buffers are kept).
  void Rewind() { next_ = 0; }
  // Bytes of the frame buffers Open() took (file, decode, output, scaling
  // scratch) plus the JPEG decoder's arena and state
  // (ImageDecoder::memory_bytes); the file list not included.
  std::size_t buffer_bytes() const { return buffer_bytes_; }

 private:
  Status DoNext(Frame* frame) override;
  int DoSize() const override { return static_cast<int>(left_.size()); }

  Status OpenImpl(const char* path, const FileSourceOptions& options);

  // Reads `path` whole into file_buf_.
  Status ReadFile(const char* path, std::size_t* size);
  // Reads and decodes into decode_buf_ (and, with options.colour, the
  // colour view into rgb_buf_).
  Status Load(const char* path, GrayImageSpan* image);

  FileSourceOptions options_;
  std::vector<std::string> left_;
  std::vector<std::string> right_;
  // unique_ptr<T[]> rather than vector: no zero-fill, so untouched pages of
  // a generous max_width x max_height buffer are never made resident.
  std::unique_ptr<std::uint8_t[]> file_buf_;
  std::unique_ptr<std::uint8_t[]> decode_buf_;
  std::unique_ptr<std::uint8_t[]> out_buf_;  // scaled and/or paired frame
  std::unique_ptr<std::uint64_t[]> acc_;     // BoxResample scratch
  std::unique_ptr<std::uint8_t[]> rgb_buf_;  // colour view (options.colour)
  RgbImageView rgb_view_;
  std::size_t file_capacity_ = 0;
  std::size_t decode_capacity_ = 0;
  std::size_t buffer_bytes_ = 0;
  int scaled_max_width_ = 0;  // ScaledLength(max_width): one side's bound
  ImageDecoder decoder_;
  int next_ = 0;
  bool open_ = false;
};

// Natural order: digit runs compare by value ("f2" < "f10"), the rest
// bytewise; ties (e.g. "f01" vs "f1") fall back to plain strcmp.
bool NaturalLess(const char* a, const char* b);

}  // namespace pirfnav
