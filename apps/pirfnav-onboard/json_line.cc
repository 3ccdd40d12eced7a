#include "json_line.h"

#include <cmath>
#include <cstdarg>
#include <cstring>

namespace pirfnav {

JsonLine::JsonLine(const char* event) {
  buf_[0] = '\0';
  first_[0] = true;
  Append("{", 1);
  Str("event", event);
}

bool JsonLine::Append(const char* text, std::size_t n) {
  if (truncated_ || len_ + n + kReserve > kCapacity) {
    truncated_ = true;
    return false;
  }
  std::memcpy(buf_ + len_, text, n);
  len_ += n;
  buf_[len_] = '\0';
  return true;
}

void JsonLine::Printf(const char* format, ...) {
  if (truncated_) return;
  char tmp[64];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(tmp, sizeof tmp, format, args);
  va_end(args);
  if (n < 0 || static_cast<std::size_t>(n) >= sizeof tmp) {
    truncated_ = true;
    return;
  }
  Append(tmp, static_cast<std::size_t>(n));
}

bool JsonLine::Key(const char* key) {
  if (truncated_ || finished_) return false;
  // Key and separator in one piece, so a field is written whole or not at
  // all (the value may still be cut, for strings only).
  char tmp[80];
  const int n = std::snprintf(tmp, sizeof tmp, "%s\"%s\":", first_[depth_] ? "" : ",", key);
  if (n < 0 || static_cast<std::size_t>(n) >= sizeof tmp) {
    truncated_ = true;
    return false;
  }
  // Room for the key and any number (Printf's values are under 64 bytes),
  // so that a key is never left without its value.
  if (len_ + static_cast<std::size_t>(n) + 64 + kReserve > kCapacity) {
    truncated_ = true;
    return false;
  }
  Append(tmp, static_cast<std::size_t>(n));
  first_[depth_] = false;
  return true;
}

JsonLine& JsonLine::Int(const char* key, long long value) {
  if (Key(key)) Printf("%lld", value);
  return *this;
}

JsonLine& JsonLine::UInt(const char* key, unsigned long long value) {
  if (Key(key)) Printf("%llu", value);
  return *this;
}

JsonLine& JsonLine::Num(const char* key, double value, int decimals) {
  if (!Key(key)) return *this;
  if (!std::isfinite(value)) {
    Append("null", 4);
  } else if (std::fabs(value) < 1e15) {
    Printf("%.*f", decimals < 0 ? 0 : (decimals > 9 ? 9 : decimals), value);
  } else {
    Printf("%.6e", value);  // keeps the text short
  }
  return *this;
}

JsonLine& JsonLine::Bool(const char* key, bool value) {
  if (Key(key)) Append(value ? "true" : "false", value ? 4 : 5);
  return *this;
}

JsonLine& JsonLine::Str(const char* key, const char* value) {
  if (!Key(key)) return *this;
  // The opening quote was counted in Key()'s slack; the closing one is
  // always written, also when the text is cut.
  buf_[len_++] = '"';
  const std::size_t limit = kCapacity - kReserve;  // last byte usable for text
  for (const unsigned char* p = reinterpret_cast<const unsigned char*>(value ? value : "");
       *p != '\0'; ++p) {
    char esc[8];
    std::size_t n = 0;
    switch (*p) {
      case '"': esc[0] = '\\'; esc[1] = '"'; n = 2; break;
      case '\\': esc[0] = '\\'; esc[1] = '\\'; n = 2; break;
      case '\n': esc[0] = '\\'; esc[1] = 'n'; n = 2; break;
      case '\r': esc[0] = '\\'; esc[1] = 'r'; n = 2; break;
      case '\t': esc[0] = '\\'; esc[1] = 't'; n = 2; break;
      default:
        if (*p < 0x20 || *p == 0x7f) {
          n = static_cast<std::size_t>(std::snprintf(esc, sizeof esc, "\\u%04x", *p));
        } else {
          esc[0] = static_cast<char>(*p);
          n = 1;
        }
    }
    if (len_ + n + 1 > limit) {  // + closing quote
      truncated_ = true;
      break;
    }
    std::memcpy(buf_ + len_, esc, n);
    len_ += n;
  }
  buf_[len_++] = '"';
  buf_[len_] = '\0';
  return *this;
}

JsonLine& JsonLine::BeginObject(const char* key) {
  if (depth_ >= kMaxDepth) {
    truncated_ = true;
    return *this;
  }
  if (Key(key) && Append("{", 1)) {
    ++depth_;
    first_[depth_] = true;
  }
  return *this;
}

JsonLine& JsonLine::EndObject() {
  if (depth_ > 0 && !finished_) {
    // Closing braces always fit: kReserve keeps room for them.
    buf_[len_++] = '}';
    buf_[len_] = '\0';
    --depth_;
  }
  return *this;
}

const char* JsonLine::Finish() {
  if (finished_) return buf_;
  while (depth_ > 0) {
    buf_[len_++] = '}';
    --depth_;
  }
  if (truncated_) {
    static constexpr char kMark[] = ",\"truncated\":true";
    std::memcpy(buf_ + len_, kMark, sizeof kMark - 1);
    len_ += sizeof kMark - 1;
  }
  buf_[len_++] = '}';
  buf_[len_++] = '\n';
  buf_[len_] = '\0';
  finished_ = true;
  return buf_;
}

bool Emit(std::FILE* out, JsonLine& line) {
  const char* text = line.Finish();
  if (std::fwrite(text, 1, line.size(), out) != line.size()) return false;
  return std::fflush(out) == 0;
}

}  // namespace pirfnav
