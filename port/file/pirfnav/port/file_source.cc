#include "pirfnav/port/file_source.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstring>
#include <new>

namespace pirfnav {
namespace {

// Paths in messages are cut to their tail so the reason still fits in
// Status::kMessageCapacity; the file name is always kept.
const char* MessageName(const char* path, std::size_t max_len = 96) {
  const std::size_t len = std::strlen(path);
  if (len <= max_len) return path;
  const char* tail = path + (len - max_len);
  const char* slash = std::strchr(tail, '/');
  return slash != nullptr && slash[1] != '\0' ? slash + 1 : tail;
}

const char* BaseName(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return path.c_str() + (slash == std::string::npos ? 0 : slash + 1);
}

bool HasImageExtension(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0) return false;
  std::string ext = name.substr(dot + 1);
  for (char& c : ext) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return ext == "pgm" || ext == "ppm" || ext == "pnm" || ext == "jpg" ||
         ext == "jpeg" || ext == "png";
}

std::string JoinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  if (dir.back() == '/') return dir + name;
  return dir + '/' + name;
}

// Closes a descriptor on every return path.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

Status ListDirectory(const char* dir, std::vector<std::string>* out) {
  DIR* d = ::opendir(dir);
  if (d == nullptr) {
    return Status::Error(StatusCode::kNotFound, "%s: cannot list folder (%s)",
                         MessageName(dir), std::strerror(errno));
  }
  std::vector<std::string> names;
  while (const dirent* e = ::readdir(d)) {
    std::string name = e->d_name;
    // Dot-files: ".", "..", and junk such as macOS "._x.jpg" forks.
    if (name.empty() || name[0] == '.' || !HasImageExtension(name)) continue;
    struct stat st;
    // stat, not d_type: follows symlinks and works where d_type is unknown.
    if (::stat(JoinPath(dir, name).c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
      continue;
    }
    names.push_back(std::move(name));
  }
  ::closedir(d);
  std::sort(names.begin(), names.end(),
            [](const std::string& a, const std::string& b) {
              return NaturalLess(a.c_str(), b.c_str());
            });
  for (const std::string& name : names) out->push_back(JoinPath(dir, name));
  return Status::Ok();
}

Status ReadTextFile(const char* path, std::string* text) {
  Fd f{::open(path, O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) {
    return Status::Error(StatusCode::kNotFound, "%s: cannot open list (%s)",
                         MessageName(path), std::strerror(errno));
  }
  char chunk[4096];
  for (;;) {
    const ssize_t n = ::read(f.fd, chunk, sizeof(chunk));
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      return Status::Error(StatusCode::kDataLoss, "%s: cannot read list (%s)",
                           MessageName(path), std::strerror(errno));
    }
    text->append(chunk, static_cast<std::size_t>(n));
  }
  return Status::Ok();
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && IsBlank(s[b])) ++b;
  while (e > b && IsBlank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// Splits one list line into one or two paths. A '#' at the start of the
// line or after a blank starts a comment, so "a#1.png" is still a name.
Status ParseListLine(const char* list, int line_no, std::string line,
                     std::vector<std::string>* paths) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '#' && (i == 0 || IsBlank(line[i - 1]))) {
      line.resize(i);
      break;
    }
  }
  line = Trim(line);
  if (line.empty()) return Status::Ok();
  const std::size_t comma = line.find(',');
  if (comma != std::string::npos) {
    paths->push_back(Trim(line.substr(0, comma)));
    paths->push_back(Trim(line.substr(comma + 1)));
  } else {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && IsBlank(line[i])) ++i;
      std::size_t j = i;
      while (j < line.size() && !IsBlank(line[j])) ++j;
      if (j > i) paths->push_back(line.substr(i, j - i));
      i = j;
    }
  }
  const bool bad = paths->size() > 2 ||
                   std::any_of(paths->begin(), paths->end(),
                               [](const std::string& p) {
                                 return p.empty() || p.find(',') != std::string::npos;
                               });
  if (bad) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s:%d: expected one path or a left,right pair",
                         MessageName(list), line_no);
  }
  return Status::Ok();
}

Status ReadListFile(const char* list, std::vector<std::string>* left,
                    std::vector<std::string>* right) {
  std::string text;
  PIRFNAV_TRY(ReadTextFile(list, &text));
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // editors' UTF-8 BOM
  const std::string list_str = list;
  const std::size_t slash = list_str.rfind('/');
  const std::string base = slash == std::string::npos ? std::string()
                                                      : list_str.substr(0, slash + 1);
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++line_no;
    std::vector<std::string> paths;
    PIRFNAV_TRY(ParseListLine(list, line_no, text.substr(pos, end - pos), &paths));
    pos = end + 1;
    if (paths.empty()) continue;
    for (std::string& p : paths) {
      if (p[0] != '/') p = base + p;
    }
    // All lines single or all pairs: a mixture is almost surely a typo.
    const bool pair = paths.size() == 2;
    if (!left->empty() && pair != !right->empty()) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s:%d: mixes single paths and pairs",
                           MessageName(list), line_no);
    }
    left->push_back(paths[0]);
    if (pair) right->push_back(paths[1]);
  }
  return Status::Ok();
}

// Fills `left` (and `right` when a list file holds pairs) from `path`.
Status ListInput(const char* path, std::vector<std::string>* left,
                 std::vector<std::string>* right) {
  struct stat st;
  if (::stat(path, &st) != 0) {
    return Status::Error(StatusCode::kNotFound, "%s: %s", MessageName(path),
                         std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) return ListDirectory(path, left);
  if (HasImageExtension(path)) {
    left->push_back(path);
    return Status::Ok();
  }
  return ReadListFile(path, left, right);
}

// Largest regular file among `paths`; missing ones count as 0 and will fail
// in Next().
std::size_t LargestFile(const std::vector<std::string>& paths) {
  std::size_t largest = 0;
  for (const std::string& p : paths) {
    struct stat st;
    if (::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      largest = std::max(largest, static_cast<std::size_t>(st.st_size));
    }
  }
  return largest;
}

template <typename T>
Status Allocate(std::size_t count, const char* what,
                std::unique_ptr<T[]>* buffer) {
  buffer->reset();  // free the old one first: no 2x peak on re-Open
  buffer->reset(new (std::nothrow) T[count]);
  if (*buffer == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "cannot allocate %zu-byte %s buffer", count * sizeof(T),
                         what);
  }
  return Status::Ok();
}

}  // namespace

bool NaturalLess(const char* a, const char* b) {
  const char* pa = a;
  const char* pb = b;
  auto digit = [](char c) { return c >= '0' && c <= '9'; };
  while (*pa != '\0' && *pb != '\0') {
    if (digit(*pa) && digit(*pb)) {
      while (*pa == '0') ++pa;
      while (*pb == '0') ++pb;
      const char* ea = pa;
      const char* eb = pb;
      while (digit(*ea)) ++ea;
      while (digit(*eb)) ++eb;
      // Without leading zeros, the longer run is the larger number.
      if (ea - pa != eb - pb) return ea - pa < eb - pb;
      const int c = std::memcmp(pa, pb, static_cast<std::size_t>(ea - pa));
      if (c != 0) return c < 0;
      pa = ea;
      pb = eb;
      continue;
    }
    if (*pa != *pb) {
      return static_cast<unsigned char>(*pa) < static_cast<unsigned char>(*pb);
    }
    ++pa;
    ++pb;
  }
  if (*pa != *pb) return *pa == '\0';  // the prefix comes first
  return std::strcmp(a, b) < 0;
}

FileSource::FileSource() = default;
FileSource::~FileSource() = default;

const char* FileSource::path(int i) const {
  if (i < 0 || i >= static_cast<int>(left_.size())) return nullptr;
  return left_[static_cast<std::size_t>(i)].c_str();
}

const char* FileSource::right_path(int i) const {
  if (i < 0 || i >= static_cast<int>(right_.size())) return nullptr;
  return right_[static_cast<std::size_t>(i)].c_str();
}

Status FileSource::Open(const char* path, const FileSourceOptions& options) {
  open_ = false;
  next_ = 0;
  left_.clear();
  right_.clear();
  Status s = OpenImpl(path, options);
  if (!s.ok()) {
    // A failed Open leaves an empty source, not a half-listed one.
    left_.clear();
    right_.clear();
    return s;
  }
  open_ = true;
  return Status::Ok();
}

Status FileSource::OpenImpl(const char* path, const FileSourceOptions& options) {
  if (path == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument, "FileSource: no path");
  }
  if (!(options.scale > 0.0 && options.scale <= 1.0)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "FileSource: scale %g outside (0, 1]", options.scale);
  }
  // 65535 is also the JPEG format's limit and keeps w*h far from overflow.
  if (options.max_width < 1 || options.max_width > 65535 ||
      options.max_height < 1 || options.max_height > 65535) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "FileSource: max size %dx%d outside 1..65535",
                         options.max_width, options.max_height);
  }
  if (options.colour && (options.scale != 1.0 || options.right != nullptr)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "FileSource: colour needs scale 1 and no right= pairing");
  }
  if (options.max_file_bytes == 0) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "FileSource: max_file_bytes is 0");
  }
  options_ = options;
  options_.right = nullptr;  // not kept: the caller's string may go away

  PIRFNAV_TRY(ListInput(path, &left_, &right_));
  if (options.right != nullptr) {
    if (!right_.empty()) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s: list already holds pairs, but right= is set",
                           MessageName(path));
    }
    std::vector<std::string> extra;
    PIRFNAV_TRY(ListInput(options.right, &right_, &extra));
    if (!extra.empty()) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s: right list must hold single paths",
                           MessageName(options.right));
    }
    if (right_.size() != left_.size()) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "left has %zu images, right has %zu: %s",
                           left_.size(), right_.size(),
                           MessageName(options.right, 80));
    }
  }
  if (left_.empty()) {
    return Status::Error(StatusCode::kNotFound, "%s: no images",
                         MessageName(path));
  }
  if (left_.size() > static_cast<std::size_t>(INT_MAX)) {
    return Status::Error(StatusCode::kInvalidArgument, "too many images");
  }

  // Sized to the largest file now; one that grows past it later fails its
  // own frame rather than reallocating.
  file_capacity_ = std::min(options_.max_file_bytes,
                            std::max(LargestFile(left_), LargestFile(right_)));
  file_capacity_ = std::max<std::size_t>(file_capacity_, 1);
  decode_capacity_ = static_cast<std::size_t>(options_.max_width) *
                     static_cast<std::size_t>(options_.max_height);
  scaled_max_width_ = ScaledLength(options_.max_width, options_.scale);
  const int scaled_max_height = ScaledLength(options_.max_height, options_.scale);
  // Pairs need room for both sides; a single frame needs its own buffer
  // only if it is scaled (scale 1 hands out the decode buffer).
  const std::size_t out_width =
      static_cast<std::size_t>(scaled_max_width_) * (paired() ? 2 : 1);
  const bool scaling = options_.scale < 1.0;
  PIRFNAV_TRY(Allocate(file_capacity_, "file", &file_buf_));
  PIRFNAV_TRY(Allocate(decode_capacity_, "decode", &decode_buf_));
  out_buf_.reset();
  acc_.reset();
  buffer_bytes_ = file_capacity_ + decode_capacity_;
  if (paired() || scaling) {
    const std::size_t out_bytes = out_width * static_cast<std::size_t>(scaled_max_height);
    PIRFNAV_TRY(Allocate(out_bytes, "output", &out_buf_));
    buffer_bytes_ += out_bytes;
  }
  if (scaling) {
    PIRFNAV_TRY(Allocate(static_cast<std::size_t>(scaled_max_width_), "scaling",
                         &acc_));
    buffer_bytes_ += sizeof(std::uint64_t) * static_cast<std::size_t>(scaled_max_width_);
  }
  rgb_buf_.reset();
  rgb_view_ = RgbImageView{};
  if (options_.colour) {
    if (paired()) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "%s: colour needs single images, the list holds pairs",
                           MessageName(path));
    }
    PIRFNAV_TRY(Allocate(3 * decode_capacity_, "colour", &rgb_buf_));
    buffer_bytes_ += 3 * decode_capacity_;
  }
  // The JPEG arena is sized from the same limits as the decode buffer.
  PIRFNAV_TRY(decoder_.Init(DecodeLimits{options_.max_width, options_.max_height},
                            options_.colour));
  buffer_bytes_ += decoder_.memory_bytes();
  return Status::Ok();
}

Status FileSource::ReadFile(const char* path, std::size_t* size) {
  const char* name = MessageName(path);
  Fd f{::open(path, O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) {
    return Status::Error(StatusCode::kNotFound, "%s: cannot open (%s)", name,
                         std::strerror(errno));
  }
  struct stat st;
  if (::fstat(f.fd, &st) != 0) {
    return Status::Error(StatusCode::kDataLoss, "%s: cannot stat (%s)", name,
                         std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: not a regular file", name);
  }
  const auto bytes = static_cast<unsigned long long>(st.st_size);
  if (bytes == 0) {
    return Status::Error(StatusCode::kDataLoss, "%s: empty file", name);
  }
  if (bytes > options_.max_file_bytes) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: %llu bytes exceeds max_file_bytes %zu", name,
                         bytes, options_.max_file_bytes);
  }
  if (bytes > file_capacity_) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: %llu bytes, grew past the %zu-byte buffer sized "
                         "at Open",
                         name, bytes, file_capacity_);
  }
  // Read what fstat promised; if the file shrank meanwhile, the decoder
  // reports the truncation.
  const auto want = static_cast<std::size_t>(bytes);
  std::size_t got = 0;
  while (got < want) {
    const ssize_t n = ::read(f.fd, file_buf_.get() + got, want - got);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      return Status::Error(StatusCode::kDataLoss, "%s: read failed (%s)", name,
                           std::strerror(errno));
    }
    got += static_cast<std::size_t>(n);
  }
  if (got == 0) {
    return Status::Error(StatusCode::kDataLoss, "%s: empty file", name);
  }
  *size = got;
  return Status::Ok();
}

Status FileSource::Load(const char* path, GrayImageSpan* image) {
  std::size_t size = 0;
  PIRFNAV_TRY(ReadFile(path, &size));
  image->data = decode_buf_.get();
  const DecodeLimits limits{options_.max_width, options_.max_height};
  PIRFNAV_TRY(decoder_.Decode(file_buf_.get(), size, MessageName(path), limits,
                              decode_capacity_, image));
  if (!options_.colour) return Status::Ok();
  RgbImageSpan rgb{rgb_buf_.get(), 0, 0, 0};
  bool colour = false;
  PIRFNAV_TRY(decoder_.DecodeRgb(file_buf_.get(), size, MessageName(path), limits,
                                 3 * decode_capacity_, &rgb, &colour));
  if (colour) rgb_view_ = rgb.view();
  return Status::Ok();
}

Status FileSource::DoNext(Frame* frame) {
  if (!open_) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "FileSource: Next() before a successful Open()");
  }
  frame->image = GrayImageView{};
  frame->decode_ms = 0.0;
  rgb_view_ = RgbImageView{};
  if (next_ >= DoSize()) {
    frame->index = next_;
    frame->name = "";
    return Status::Error(StatusCode::kOutOfRange, "end of %d images", next_);
  }
  const auto start = std::chrono::steady_clock::now();
  const int index = next_++;
  const auto i = static_cast<std::size_t>(index);
  frame->index = index;
  frame->name = BaseName(left_[i]);
  auto finish = [&](const GrayImageView& image) {
    frame->image = image;
    frame->decode_ms = std::chrono::duration<double, std::milli>(
                           std::chrono::steady_clock::now() - start)
                           .count();
  };

  GrayImageSpan left;
  Status s = Load(left_[i].c_str(), &left);
  if (!s.ok()) {
    finish(GrayImageView{});
    return s;
  }
  const int lw = ScaledLength(left.width, options_.scale);
  const int lh = ScaledLength(left.height, options_.scale);
  if (!paired()) {
    if (lw == left.width && lh == left.height) {
      finish(left.view());  // no copy
    } else {
      const GrayImageSpan out{out_buf_.get(), lw, lh, lw};
      BoxResample(left.view(), out, acc_.get());
      finish(out.view());
    }
    return Status::Ok();
  }

  // Pair: the left half goes into out_buf_ first (rows spaced for the
  // widest possible pair) because decode_buf_ is reused for the right image.
  const std::ptrdiff_t wide = 2 * static_cast<std::ptrdiff_t>(scaled_max_width_);
  BoxResample(left.view(), GrayImageSpan{out_buf_.get(), lw, lh, wide}, acc_.get());
  const int left_height = left.height;
  GrayImageSpan right;
  s = Load(right_[i].c_str(), &right);
  if (s.ok() && right.height != left_height) {
    s = Status::Error(StatusCode::kInvalidArgument,
                      "pair heights differ: %s is %d, %s is %d",
                      MessageName(left_[i].c_str(), 80), left_height,
                      MessageName(right_[i].c_str(), 80), right.height);
  }
  if (!s.ok()) {
    finish(GrayImageView{});
    return s;
  }
  const int rw = ScaledLength(right.width, options_.scale);
  BoxResample(right.view(), GrayImageSpan{out_buf_.get() + lw, rw, lh, wide},
              acc_.get());
  // Close the gaps so the frame is contiguous (stride == width): users may
  // reasonably assume that of a file frame. Rows only move towards the
  // front, in order, so memmove never clobbers an unread row.
  const int width = lw + rw;
  for (int y = 1; y < lh; ++y) {
    std::memmove(out_buf_.get() + static_cast<std::ptrdiff_t>(y) * width,
                 out_buf_.get() + y * wide, static_cast<std::size_t>(width));
  }
  finish(GrayImageView{out_buf_.get(), width, lh, width});
  return Status::Ok();
}

}  // namespace pirfnav
