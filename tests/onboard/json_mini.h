// A small, strict JSON reader for the tests: enough to check that every
// line pirfnav-onboard writes is one well-formed object, and to read its
// fields. Test code: allocates and throws freely.
#pragma once

#include <cctype>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace json_mini {

struct Value {
  enum Type { kNull, kBool, kNumber, kString, kObject, kArray } type = kNull;
  bool b = false;
  double num = 0;
  std::string str;
  std::map<std::string, Value> obj;
  std::vector<Value> arr;

  bool has(const std::string& key) const { return type == kObject && obj.count(key) != 0; }
  const Value& at(const std::string& key) const {
    auto it = obj.find(key);
    if (type != kObject || it == obj.end()) throw std::runtime_error("no key " + key);
    return it->second;
  }
  double number(const std::string& key) const {
    const Value& v = at(key);
    if (v.type != kNumber) throw std::runtime_error(key + " is not a number");
    return v.num;
  }
  std::string string(const std::string& key) const {
    const Value& v = at(key);
    if (v.type != kString) throw std::runtime_error(key + " is not a string");
    return v.str;
  }
};

class Parser {
 public:
  explicit Parser(const std::string& text) : s_(text) {}

  // The whole text must be exactly one value (whitespace around allowed).
  Value ParseDocument() {
    Value v = ParseValue();
    SkipSpace();
    if (i_ != s_.size()) Fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void Fail(const std::string& why) {
    throw std::runtime_error("JSON: " + why + " at offset " + std::to_string(i_) + " in: " + s_);
  }
  void SkipSpace() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  char Peek() {
    SkipSpace();
    if (i_ >= s_.size()) Fail("unexpected end");
    return s_[i_];
  }
  void Expect(char c) {
    if (Peek() != c) Fail(std::string("expected '") + c + "'");
    ++i_;
  }
  bool Literal(const char* word) {
    const std::string w(word);
    if (s_.compare(i_, w.size(), w) == 0) {
      i_ += w.size();
      return true;
    }
    return false;
  }
  Value ParseValue() {
    const char c = Peek();
    Value v;
    if (c == '{') {
      v.type = Value::kObject;
      ++i_;
      if (Peek() == '}') {
        ++i_;
        return v;
      }
      for (;;) {
        if (Peek() != '"') Fail("expected a key");
        const std::string key = ParseString();
        if (v.obj.count(key)) Fail("duplicate key " + key);
        Expect(':');
        v.obj[key] = ParseValue();
        if (Peek() == ',') {
          ++i_;
          continue;
        }
        Expect('}');
        return v;
      }
    }
    if (c == '[') {
      v.type = Value::kArray;
      ++i_;
      if (Peek() == ']') {
        ++i_;
        return v;
      }
      for (;;) {
        v.arr.push_back(ParseValue());
        if (Peek() == ',') {
          ++i_;
          continue;
        }
        Expect(']');
        return v;
      }
    }
    if (c == '"') {
      v.type = Value::kString;
      v.str = ParseString();
      return v;
    }
    if (Literal("true")) { v.type = Value::kBool; v.b = true; return v; }
    if (Literal("false")) { v.type = Value::kBool; return v; }
    if (Literal("null")) return v;
    // Number, JSON grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
    const std::size_t start = i_;
    if (s_[i_] == '-') ++i_;
    if (i_ < s_.size() && s_[i_] == '0') {
      ++i_;
    } else if (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) {
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    } else {
      Fail("bad value");
    }
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_]))) Fail("bad fraction");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_]))) Fail("bad exponent");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    v.type = Value::kNumber;
    v.num = std::strtod(s_.substr(start, i_ - start).c_str(), nullptr);
    return v;
  }
  std::string ParseString() {
    Expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      const unsigned char c = static_cast<unsigned char>(s_[i_++]);
      if (c < 0x20) Fail("control character in a string");
      if (c != '\\') {
        out += static_cast<char>(c);
        continue;
      }
      if (i_ >= s_.size()) Fail("unfinished escape");
      const char e = s_[i_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (i_ + 4 > s_.size()) Fail("short \\u escape");
          const long cp = std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16);
          i_ += 4;
          if (cp < 0x80) out += static_cast<char>(cp);
          else out += '?';  // the tests only need ASCII
          break;
        }
        default: Fail("bad escape");
      }
    }
    if (i_ >= s_.size()) Fail("unterminated string");
    ++i_;
    return out;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

inline Value Parse(const std::string& text) { return Parser(text).ParseDocument(); }

}  // namespace json_mini
