#include "pirfnav/persist/byte_io.h"

#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>

namespace pirfnav::persist {

void SwapWordsIfBigEndian(void* words, std::size_t n_words) {
  if constexpr (!kHostLittleEndian) {
    auto* p = static_cast<std::uint8_t*>(words);
    for (std::size_t i = 0; i < n_words; ++i, p += 4) {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      StoreLe32(p, v);
    }
  } else {
    (void)words;
    (void)n_words;
  }
}

std::uint32_t Crc32(std::uint32_t crc, const void* data, std::size_t n) {
  return static_cast<std::uint32_t>(
      crc32_z(crc, static_cast<const Bytef*>(data), static_cast<z_size_t>(n)));
}

Status MemorySource::ReadAt(std::uint64_t offset, void* out, std::size_t n) const {
  if (offset > size_ || n > size_ - offset) {
    return Status::Error(StatusCode::kDataLoss, "read of %zu bytes at %llu past the end (%zu)",
                         n, static_cast<unsigned long long>(offset), size_);
  }
  if (n > 0) std::memcpy(out, data_ + offset, n);
  return Status::Ok();
}

FdSource::FdSource(int fd) : fd_(fd) {
  struct stat st;
  if (fd >= 0 && ::fstat(fd, &st) == 0 && st.st_size > 0) {
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
}

Status FdSource::ReadAt(std::uint64_t offset, void* out, std::size_t n) const {
  auto* p = static_cast<std::uint8_t*>(out);
  while (n > 0) {
    const ssize_t got = ::pread(fd_, p, n, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      return Status::Error(StatusCode::kInternal, "read at %llu: %s",
                           static_cast<unsigned long long>(offset), std::strerror(errno));
    }
    if (got == 0) {
      return Status::Error(StatusCode::kDataLoss, "file ends at %llu (shrank while read?)",
                           static_cast<unsigned long long>(offset));
    }
    p += got;
    n -= static_cast<std::size_t>(got);
    offset += static_cast<std::uint64_t>(got);
  }
  return Status::Ok();
}

bool RangeReader::Read(void* out, std::size_t n) {
  if (failed_) return false;
  if (n > remaining()) {
    failed_ = true;
    return false;
  }
  auto* dst = static_cast<std::uint8_t*>(out);
  const std::size_t buffered = fill_ - next_;
  const std::size_t first = n < buffered ? n : buffered;
  std::memcpy(dst, buffer_ + next_, first);
  next_ += first;
  dst += first;
  n -= first;
  if (n == 0) return true;
  if (n >= capacity_) {  // bulk: straight into the destination
    io_ = source_.ReadAt(pos_, dst, n);
    pos_ += n;
    failed_ = !io_.ok();
    return !failed_;
  }
  const std::uint64_t left = end_ - pos_;
  fill_ = static_cast<std::size_t>(left < capacity_ ? left : capacity_);
  io_ = source_.ReadAt(pos_, buffer_, fill_);
  pos_ += fill_;
  if (!io_.ok()) {
    failed_ = true;
    return false;
  }
  std::memcpy(dst, buffer_, n);
  next_ = n;
  return true;
}

bool RangeReader::U8(std::uint8_t* v) { return Read(v, 1); }
bool RangeReader::U16(std::uint16_t* v) {
  std::uint8_t b[2];
  if (!Read(b, 2)) return false;
  *v = LoadLe16(b);
  return true;
}
bool RangeReader::U32(std::uint32_t* v) {
  std::uint8_t b[4];
  if (!Read(b, 4)) return false;
  *v = LoadLe32(b);
  return true;
}
bool RangeReader::I32(std::int32_t* v) {
  std::uint32_t u;
  if (!U32(&u)) return false;
  *v = static_cast<std::int32_t>(u);
  return true;
}
bool RangeReader::U64(std::uint64_t* v) {
  std::uint8_t b[8];
  if (!Read(b, 8)) return false;
  *v = LoadLe64(b);
  return true;
}
bool RangeReader::Words(void* out, std::size_t n) {
  static_assert(sizeof(float) == 4, "IEEE-754 binary32 floats");
  if (!Read(out, n * 4)) return false;
  SwapWordsIfBigEndian(out, n);  // LE on disk -> host
  return true;
}

void FileWriter::Fail(const char* what) {
  if (status_.ok()) {
    status_ = Status::Error(errno == ENOSPC ? StatusCode::kResourceExhausted
                                            : StatusCode::kInternal,
                            "%s: %s", what, std::strerror(errno));
  }
}

void FileWriter::Flush() {
  std::size_t done = 0;
  while (status_.ok() && done < used_) {
    const ssize_t n = ::write(fd_, buffer_ + done, used_ - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      Fail("write");
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  used_ = 0;
}

void FileWriter::Put(const void* data, std::size_t n) {
  if (in_section_) section_crc_ = Crc32(section_crc_, data, n);
  offset_ += n;
  const auto* src = static_cast<const std::uint8_t*>(data);
  while (n > 0 && status_.ok()) {
    if (used_ == capacity_) Flush();
    const std::size_t room = capacity_ - used_;
    const std::size_t k = n < room ? n : room;
    std::memcpy(buffer_ + used_, src, k);
    used_ += k;
    src += k;
    n -= k;
  }
}

void FileWriter::U16(std::uint16_t v) {
  std::uint8_t b[2];
  StoreLe16(b, v);
  Put(b, 2);
}
void FileWriter::U32(std::uint32_t v) {
  std::uint8_t b[4];
  StoreLe32(b, v);
  Put(b, 4);
}
void FileWriter::U64(std::uint64_t v) {
  std::uint8_t b[8];
  StoreLe64(b, v);
  Put(b, 8);
}

void FileWriter::Words(const void* v, std::size_t n) {
  if constexpr (kHostLittleEndian) {
    Put(v, n * 4);
  } else {
    const auto* p = static_cast<const std::uint8_t*>(v);
    for (std::size_t i = 0; i < n; ++i, p += 4) {
      std::uint32_t bits;
      std::memcpy(&bits, p, 4);
      U32(bits);
    }
  }
}

void FileWriter::PatchAt(std::uint64_t at, const void* data, std::size_t n) {
  Flush();
  if (!status_.ok()) return;
  if (::pwrite(fd_, data, n, static_cast<off_t>(at)) != static_cast<ssize_t>(n)) {
    Fail("pwrite");
  }
}

void EncodeSectionHeader(std::uint32_t tag, std::uint16_t version, std::uint16_t flags,
                         std::uint64_t payload_bytes, std::uint32_t payload_crc,
                         std::uint8_t* out) {
  StoreLe32(out, tag);
  StoreLe16(out + 4, version);
  StoreLe16(out + 6, flags);
  StoreLe64(out + 8, payload_bytes);
  StoreLe32(out + 16, payload_crc);
  StoreLe32(out + 20, Crc32(0, out, 20));
}

void FileWriter::BeginSection(std::uint32_t tag, std::uint16_t version, std::uint16_t flags) {
  section_at_ = offset_;
  section_tag_ = tag;
  section_version_ = version;
  section_flags_ = flags;
  std::uint8_t placeholder[kSectionHeaderBytes] = {};
  Put(placeholder, sizeof placeholder);
  section_crc_ = 0;
  in_section_ = true;
}

void FileWriter::EndSection() {
  in_section_ = false;
  const std::uint64_t payload = offset_ - section_at_ - kSectionHeaderBytes;
  std::uint8_t header[kSectionHeaderBytes];
  EncodeSectionHeader(section_tag_, section_version_, section_flags_, payload, section_crc_,
                      header);
  PatchAt(section_at_, header, sizeof header);
}

Status FileWriter::Finish() {
  Flush();
  return status_;
}

}  // namespace pirfnav::persist
