#include "output_files.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace pirfnav {

Status MakeDirectory(const std::string& dir) {
  std::error_code ec;  // the non-throwing overloads (we build without exceptions)
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir, ec)) {
    return Status::Error(StatusCode::kInvalidArgument, "cannot create folder %s: %s",
                         dir.c_str(), ec ? ec.message().c_str() : "not a folder");
  }
  return Status::Ok();
}

Status WriteTextFile(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument, "cannot write %s: %s",
                         path.c_str(), std::strerror(errno));
  }
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    return Status::Error(StatusCode::kInvalidArgument, "cannot write %s: %s",
                         path.c_str(), std::strerror(written ? errno : write_errno));
  }
  return Status::Ok();
}

std::string JoinPath(const std::string& dir, const char* name) {
  if (dir.empty()) return name;
  return dir.back() == '/' ? dir + name : dir + "/" + name;
}

}  // namespace pirfnav
