#include "pirfnav/core/text_lines.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace pirfnav {

char* TrimBlanks(char* s) {
  auto blank = [](char ch) {
    return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r';
  };
  while (blank(*s)) ++s;
  char* e = s + std::strlen(s);
  while (e > s && blank(e[-1])) *--e = '\0';
  return s;
}

Status ForEachTextLine(const char* path, const char* what,
                       TextLineVisitor visit, void* context) {
  // Room for the longest line, its CR LF and the NUL.
  char line[kMaxTextLine + 3];
  return ForEachTextLine(path, what, visit, context, line, kMaxTextLine);
}

Status ForEachTextLine(const char* path, const char* what,
                       TextLineVisitor visit, void* context, char* line,
                       int max_line) {
  std::FILE* f = std::fopen(path, "r");
  if (f == nullptr) {
    return Status::Error(StatusCode::kNotFound, "%s %s: %s", what, path,
                         std::strerror(errno));
  }
  const int size = max_line + 3;
  int line_no = 0;
  Status status;
  while (status.ok() && std::fgets(line, size, f) != nullptr) {
    ++line_no;
    // fgets also stops at a full buffer: then the line end is missing (and
    // the file goes on). A line that did fit is still too long when its
    // content (without CR LF) exceeds the limit.
    std::size_t n = std::strlen(line);
    const bool ended = n > 0 && line[n - 1] == '\n';
    while (n > 0 && (line[n - 1] == '\n' || line[n - 1] == '\r')) --n;
    if ((!ended && !std::feof(f)) || n > static_cast<std::size_t>(max_line)) {
      status = Status::Error(StatusCode::kDataLoss,
                             "%s %s:%d: line longer than %d characters", what,
                             path, line_no, max_line);
      break;
    }
    if (char* hash = std::strchr(line, '#')) *hash = '\0';
    char* text = TrimBlanks(line);
    if (*text == '\0') continue;
    status = visit(context, line_no, text);
  }
  if (status.ok() && std::ferror(f)) {
    status = Status::Error(StatusCode::kDataLoss, "%s %s: read error", what, path);
  }
  std::fclose(f);
  return status;
}

}  // namespace pirfnav
