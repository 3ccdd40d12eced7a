// A small, strict XML reader for the tests: checks that an SVG pirfnav
// writes is well-formed (one root, tags nested and closed, attributes
// quoted and unique, '&' only in the five entities or character references,
// no '<' in text or attribute values) and gives its element tree. No DTDs,
// CDATA or namespaces beyond reading xmlns as an attribute. Test code:
// allocates and throws freely.
#pragma once

#include <cctype>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace xml_mini {

struct Element {
  std::string name;
  std::map<std::string, std::string> attrs;  // entities decoded
  std::vector<std::unique_ptr<Element>> children;
  std::string text;  // character data directly inside, entities decoded

  std::string attr(const std::string& key) const {
    auto it = attrs.find(key);
    if (it == attrs.end()) throw std::runtime_error("<" + name + "> has no attribute " + key);
    return it->second;
  }
  bool has_class(const std::string& c) const {
    auto it = attrs.find("class");
    return it != attrs.end() && it->second == c;
  }
  // Every element below (and including) this one that satisfies pred.
  template <typename Pred>
  void Collect(Pred pred, std::vector<const Element*>* out) const {
    if (pred(*this)) out->push_back(this);
    for (const auto& c : children) c->Collect(pred, out);
  }
  std::vector<const Element*> ByClass(const std::string& c) const {
    std::vector<const Element*> out;
    Collect([&](const Element& e) { return e.has_class(c); }, &out);
    return out;
  }
  std::vector<const Element*> ByName(const std::string& n) const {
    std::vector<const Element*> out;
    Collect([&](const Element& e) { return e.name == n; }, &out);
    return out;
  }
};

class Parser {
 public:
  explicit Parser(const std::string& text) : s_(text) {}

  std::unique_ptr<Element> ParseDocument() {
    if (s_.compare(0, 5, "<?xml") == 0) {
      const std::size_t end = s_.find("?>");
      if (end == std::string::npos) Fail("unterminated XML declaration");
      i_ = end + 2;
    }
    SkipMisc();
    if (i_ >= s_.size() || s_[i_] != '<') Fail("no root element");
    auto root = ParseElement();
    SkipMisc();
    if (i_ != s_.size()) Fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void Fail(const std::string& why) {
    throw std::runtime_error("XML: " + why + " at offset " + std::to_string(i_));
  }
  void SkipSpace() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void SkipMisc() {  // whitespace and comments around the root
    for (;;) {
      SkipSpace();
      if (s_.compare(i_, 4, "<!--") != 0) return;
      SkipComment();
    }
  }
  void SkipComment() {
    const std::size_t end = s_.find("-->", i_ + 4);
    if (end == std::string::npos) Fail("unterminated comment");
    i_ = end + 3;
  }
  static bool NameChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == ':' ||
           c == '.';
  }
  std::string ParseName() {
    const std::size_t start = i_;
    if (i_ >= s_.size() || !(std::isalpha(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_'))
      Fail("bad name");
    while (i_ < s_.size() && NameChar(s_[i_])) ++i_;
    return s_.substr(start, i_ - start);
  }
  // Decodes character data up to (not including) `stop`; '<' is an error
  // inside attribute values (stop is the quote there).
  std::string ParseChars(char stop, bool in_attribute) {
    std::string out;
    while (i_ < s_.size() && s_[i_] != stop) {
      const char c = s_[i_];
      if (c == '<') {
        if (in_attribute) Fail("'<' in an attribute value");
        break;
      }
      if (c == '&') {
        const std::size_t semi = s_.find(';', i_);
        if (semi == std::string::npos) Fail("unterminated entity");
        const std::string ent = s_.substr(i_ + 1, semi - i_ - 1);
        if (ent == "amp") out += '&';
        else if (ent == "lt") out += '<';
        else if (ent == "gt") out += '>';
        else if (ent == "quot") out += '"';
        else if (ent == "apos") out += '\'';
        else if (ent.size() > 1 && ent[0] == '#') {
          const bool hex = ent[1] == 'x';
          const std::string digits = ent.substr(hex ? 2 : 1);
          if (digits.empty()) Fail("empty character reference");
          for (char d : digits) {
            if (!(hex ? std::isxdigit(static_cast<unsigned char>(d))
                      : std::isdigit(static_cast<unsigned char>(d))))
              Fail("bad character reference");
          }
          out += '?';  // the tests do not need the character itself
        } else {
          Fail("unknown entity &" + ent + ";");
        }
        i_ = semi + 1;
        continue;
      }
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r')
        Fail("control character");
      out += c;
      ++i_;
    }
    return out;
  }
  std::unique_ptr<Element> ParseElement() {
    auto e = std::make_unique<Element>();
    ++i_;  // '<'
    e->name = ParseName();
    for (;;) {
      const std::size_t before = i_;
      SkipSpace();
      if (i_ >= s_.size()) Fail("unterminated tag");
      if (s_[i_] == '/') {
        if (s_.compare(i_, 2, "/>") != 0) Fail("bad empty-element tag");
        i_ += 2;
        return e;
      }
      if (s_[i_] == '>') {
        ++i_;
        break;
      }
      if (i_ == before) Fail("attributes must be separated by space");
      const std::string key = ParseName();
      SkipSpace();
      if (i_ >= s_.size() || s_[i_] != '=') Fail("expected '=' after " + key);
      ++i_;
      SkipSpace();
      if (i_ >= s_.size() || (s_[i_] != '"' && s_[i_] != '\'')) Fail("unquoted value of " + key);
      const char quote = s_[i_++];
      std::string value = ParseChars(quote, true);
      if (i_ >= s_.size()) Fail("unterminated value of " + key);
      ++i_;
      if (!e->attrs.emplace(key, value).second) Fail("duplicate attribute " + key);
    }
    // Content until the matching end tag.
    for (;;) {
      e->text += ParseChars('<', false);
      if (i_ >= s_.size()) Fail("<" + e->name + "> not closed");
      if (s_.compare(i_, 4, "<!--") == 0) {
        SkipComment();
      } else if (s_.compare(i_, 2, "</") == 0) {
        i_ += 2;
        const std::string name = ParseName();
        if (name != e->name) Fail("</" + name + "> closes <" + e->name + ">");
        SkipSpace();
        if (i_ >= s_.size() || s_[i_] != '>') Fail("bad end tag");
        ++i_;
        return e;
      } else {
        e->children.push_back(ParseElement());
      }
    }
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

inline std::unique_ptr<Element> Parse(const std::string& text) {
  return Parser(text).ParseDocument();
}

}  // namespace xml_mini
