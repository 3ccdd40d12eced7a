// One JSON object on one line, built in a fixed buffer with snprintf: what
// pirfnav-onboard writes for every event. Never allocates.
//
//   JsonLine j("loop_closure");
//   j.Int("frame", 130).Int("matched_frame", 3).Num("score", 4.21, 3);
//   Emit(stdout, j);   // {"event":"loop_closure","frame":130,...}\n
//
// If the fields do not fit, the ones that do not are left out (a string
// value is cut short) and the line ends with "truncated":true; it is valid
// JSON either way. Non-finite numbers are written as null.
#pragma once

#include <cstddef>
#include <cstdio>

namespace pirfnav {

class JsonLine {
 public:
  static constexpr std::size_t kCapacity = 1024;

  explicit JsonLine(const char* event);

  JsonLine& Int(const char* key, long long value);
  JsonLine& UInt(const char* key, unsigned long long value);
  JsonLine& Num(const char* key, double value, int decimals);
  JsonLine& Bool(const char* key, bool value);
  JsonLine& Str(const char* key, const char* value);  // escaped
  // Nested object: BeginObject("core").UInt("window", ...).EndObject().
  JsonLine& BeginObject(const char* key);
  JsonLine& EndObject();

  // The finished line, "\n" included. Further calls change nothing.
  const char* Finish();
  std::size_t size() const { return len_; }
  bool truncated() const { return truncated_; }

 private:
  // Reserved at the end for closing braces, the truncation mark and "\n".
  static constexpr std::size_t kReserve = 48;
  static constexpr int kMaxDepth = 4;

  bool Key(const char* key);  // writes ,"key": ; false if it does not fit
  bool Append(const char* text, std::size_t n);
  void Printf(const char* format, ...) __attribute__((format(printf, 2, 3)));

  char buf_[kCapacity];
  std::size_t len_ = 0;
  int depth_ = 0;          // open nested objects
  bool first_[kMaxDepth + 1] = {};  // no field yet at this depth
  bool truncated_ = false;
  bool finished_ = false;
};

// Writes the finished line and flushes (one event, one write). False on an
// output error (e.g. stdout closed).
bool Emit(std::FILE* out, JsonLine& line);

}  // namespace pirfnav
