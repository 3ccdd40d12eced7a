// Little-endian bytes in and out of a map file, through fixed buffers.
//
// The format is little-endian on every host: integers are assembled from
// bytes with shifts (no host-order dependence at all), and float arrays -
// the bulk of a map - are copied as they are on little-endian hosts and
// byte-swapped per element on big-endian ones.
//
// Reading goes through ByteSource (pread on a file descriptor, or a block
// of memory) so the loader's checks are the same for files and for the
// fuzzer; writing goes through FileWriter (POSIX write on a descriptor).
// Nothing here allocates: the buffers belong to the caller (MapFile).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "pirfnav/core/status.h"

namespace pirfnav::persist {

static_assert(std::endian::native == std::endian::little ||
                  std::endian::native == std::endian::big,
              "map files support little- and big-endian hosts only");
inline constexpr bool kHostLittleEndian = std::endian::native == std::endian::little;

inline void StoreLe16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void StoreLe32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void StoreLe64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t LoadLe16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t LoadLe32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline std::uint64_t LoadLe64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
// In place: 4-byte words between host order and little-endian (a no-op on
// little-endian hosts).
void SwapWordsIfBigEndian(void* words, std::size_t n_words);

// CRC-32 (zlib's; the polynomial of gzip and PNG) of n bytes, continued
// from crc (0 to start).
std::uint32_t Crc32(std::uint32_t crc, const void* data, std::size_t n);

// Random access to the bytes of a map.
class ByteSource {
 public:
  // Exactly n bytes at offset, or DataLoss (the source is shorter) /
  // Internal (I/O error).
  virtual Status ReadAt(std::uint64_t offset, void* out, std::size_t n) const = 0;
  virtual std::uint64_t size() const = 0;

 protected:
  ~ByteSource() = default;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(const void* data, std::size_t n)
      : data_(static_cast<const std::uint8_t*>(data)), size_(n) {}
  Status ReadAt(std::uint64_t offset, void* out, std::size_t n) const override;
  std::uint64_t size() const override { return size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
};

// A file descriptor the caller owns; size taken with fstat at construction.
class FdSource final : public ByteSource {
 public:
  explicit FdSource(int fd);
  Status ReadAt(std::uint64_t offset, void* out, std::size_t n) const override;
  std::uint64_t size() const override { return size_; }

 private:
  int fd_;
  std::uint64_t size_ = 0;
};

// Sequential reads of [begin, end) of a source through a buffer. Read()
// fails (false) past end or on an I/O error; the first failure sticks.
class RangeReader {
 public:
  RangeReader(const ByteSource& source, std::uint64_t begin, std::uint64_t end,
              std::uint8_t* buffer, std::size_t capacity)
      : source_(source), pos_(begin), end_(end), buffer_(buffer), capacity_(capacity) {}

  bool Read(void* out, std::size_t n);
  bool U8(std::uint8_t* v);
  bool U16(std::uint16_t* v);
  bool U32(std::uint32_t* v);
  bool I32(std::int32_t* v);
  bool U64(std::uint64_t* v);
  // n 4-byte little-endian words into out, in host order.
  bool F32s(float* out, std::size_t n) { return Words(out, n); }
  bool I32s(std::int32_t* out, std::size_t n) { return Words(out, n); }
  bool Words(void* out, std::size_t n);
  std::uint64_t remaining() const { return end_ - pos_ + (fill_ - next_); }
  bool failed() const { return failed_; }
  const Status& io_status() const { return io_; }

 private:
  const ByteSource& source_;
  std::uint64_t pos_;  // next byte of the source not yet in the buffer
  std::uint64_t end_;
  std::uint8_t* buffer_;
  std::size_t capacity_;
  std::size_t next_ = 0;  // buffer_[next_, fill_) is unread
  std::size_t fill_ = 0;
  bool failed_ = false;
  Status io_;
};

// Buffered writes to a descriptor with one open section at a time: a
// section header (tag, version, flags, payload length, payload CRC, header
// CRC) is written as a placeholder and completed when the section ends.
class FileWriter {
 public:
  FileWriter(int fd, std::uint8_t* buffer, std::size_t capacity)
      : fd_(fd), buffer_(buffer), capacity_(capacity) {}

  void Put(const void* data, std::size_t n);
  void U8(std::uint8_t v) { Put(&v, 1); }
  void U16(std::uint16_t v);
  void U32(std::uint32_t v);
  void I32(std::int32_t v) { U32(static_cast<std::uint32_t>(v)); }
  void U64(std::uint64_t v);
  void F32s(const float* v, std::size_t n) { Words(v, n); }
  void I32s(const std::int32_t* v, std::size_t n) { Words(v, n); }
  // n host-order 4-byte words, little-endian.
  void Words(const void* v, std::size_t n);

  void BeginSection(std::uint32_t tag, std::uint16_t version, std::uint16_t flags);
  void EndSection();
  // Flushes; the first error of any write so far.
  Status Finish();
  std::uint64_t offset() const { return offset_; }
  // Overwrites bytes already written at `at` (flushes first).
  void PatchAt(std::uint64_t at, const void* data, std::size_t n);

 private:
  void Flush();
  void Fail(const char* what);

  int fd_;
  std::uint8_t* buffer_;
  std::size_t capacity_;
  std::size_t used_ = 0;
  std::uint64_t offset_ = 0;  // bytes written or buffered
  Status status_;
  // The open section.
  std::uint64_t section_at_ = 0;
  std::uint32_t section_tag_ = 0;
  std::uint16_t section_version_ = 0;
  std::uint16_t section_flags_ = 0;
  std::uint32_t section_crc_ = 0;
  bool in_section_ = false;
};

// Section header layout (24 bytes): tag u32, version u16, flags u16,
// payload bytes u64, payload CRC u32, CRC of the preceding 20 bytes u32.
inline constexpr std::size_t kSectionHeaderBytes = 24;
void EncodeSectionHeader(std::uint32_t tag, std::uint16_t version, std::uint16_t flags,
                         std::uint64_t payload_bytes, std::uint32_t payload_crc,
                         std::uint8_t* out);

}  // namespace pirfnav::persist
