// The small text inputs (config files, ground truth, place labels) share one
// reader, so that they agree on what a line is: '#' starts a comment, blanks
// and the line end around the content are trimmed, empty lines are skipped,
// and a line too long for the fixed buffer is an error (not silently split
// into two lines). Reads with stdio into a stack buffer: no allocation.
#pragma once

#include <type_traits>

#include "pirfnav/core/status.h"

namespace pirfnav {

// Longest accepted line, in characters, without its line end.
constexpr int kMaxTextLine = 510;

// Called once per non-empty line with its 1-based number and the trimmed
// text (writable, NUL-terminated). A non-ok Status stops the reading and is
// returned as it is, so the visitor words its own "FILE:LINE: ..." message.
using TextLineVisitor = Status (*)(void* context, int line_no, char* text);

// Errors of its own: kNotFound when `path` cannot be opened, kDataLoss for
// an over-long line or a read error; `what` ("config file", "labels", ...)
// starts those messages.
Status ForEachTextLine(const char* path, const char* what,
                       TextLineVisitor visit, void* context);
// The same with lines up to max_line characters read into the caller's
// buffer (max_line + 3 chars: room for CR LF and the NUL), for inputs
// whose lines are long by nature (a ground-truth matrix row).
Status ForEachTextLine(const char* path, const char* what,
                       TextLineVisitor visit, void* context, char* buffer,
                       int max_line);

// The same with any callable `Status(int line_no, char* text)`, lines up
// to max_line characters in the caller's buffer (max_line + 3 chars).
template <typename Visit>
Status ForEachLongTextLine(const char* path, const char* what, char* buffer,
                           int max_line, Visit&& visit) {
  using V = std::remove_reference_t<Visit>;
  return ForEachTextLine(
      path, what,
      [](void* context, int line_no, char* text) {
        return (*static_cast<V*>(context))(line_no, text);
      },
      &visit, buffer, max_line);
}

// ... and up to kMaxTextLine characters in a stack buffer.
template <typename Visit>
Status ForEachTextLine(const char* path, const char* what, Visit&& visit) {
  char line[kMaxTextLine + 3];
  return ForEachLongTextLine(path, what, line, kMaxTextLine, visit);
}

// Trims blanks (space, tab) and line ends (CR, LF) at both ends, in place.
char* TrimBlanks(char* s);

}  // namespace pirfnav
