#include "text_format.h"

#include <cstdarg>
#include <cstdio>

namespace pirfnav {
namespace {

// Length of the valid UTF-8 sequence starting at s[i], or 0 if invalid
// (overlong forms, surrogates and code points above U+10FFFF are invalid).
std::size_t Utf8Length(const std::string& s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;  // overlong
    if (c == 0xED) hi = 0x9F;  // surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;  // overlong
    if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  }
  return n;
}

// Calls on_ascii(c) for each ASCII byte and appends every valid multi-byte
// sequence (or U+FFFD for an invalid byte) as is.
template <typename OnAscii>
std::string Escape(const std::string& text, OnAscii on_ascii) {
  std::string out;
  out.reserve(text.size() + 8);
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = Utf8Length(text, i);
    if (n == 1) {
      on_ascii(static_cast<unsigned char>(text[i]), &out);
    } else if (n == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD REPLACEMENT CHARACTER, for one byte
      ++i;
      continue;
    } else {
      out.append(text, i, n);
    }
    i += n;
  }
  return out;
}

}  // namespace

std::string StrFormat(const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, again);
  va_end(again);
  return out;
}

std::string JsonEscape(const std::string& text) {
  return Escape(text, [](unsigned char c, std::string* out) {
    switch (c) {
      case '"': *out += "\\\""; return;
      case '\\': *out += "\\\\"; return;
      case '\n': *out += "\\n"; return;
      case '\r': *out += "\\r"; return;
      case '\t': *out += "\\t"; return;
      case '\b': *out += "\\b"; return;
      case '\f': *out += "\\f"; return;
      default: break;
    }
    if (c < 0x20 || c == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      *out += buf;
    } else {
      *out += static_cast<char>(c);
    }
  });
}

std::string DotEscape(const std::string& text) {
  return Escape(text, [](unsigned char c, std::string* out) {
    if (c == '"' || c == '\\') {
      *out += '\\';
      *out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7F) {
      *out += ' ';
    } else {
      *out += static_cast<char>(c);
    }
  });
}

std::string XmlEscape(const std::string& text) {
  return Escape(text, [](unsigned char c, std::string* out) {
    switch (c) {
      case '&': *out += "&amp;"; return;
      case '<': *out += "&lt;"; return;
      case '>': *out += "&gt;"; return;
      case '"': *out += "&quot;"; return;
      case '\'': *out += "&apos;"; return;
      default: break;
    }
    if ((c < 0x20 && c != '\t' && c != '\n') || c == 0x7F) {
      *out += ' ';
    } else {
      *out += static_cast<char>(c);
    }
  });
}

}  // namespace pirfnav
