// Text for the files the apps write for people and other tools: printf
// into a std::string, and escaping for JSON strings, Graphviz DOT quoted
// strings and XML (SVG) text/attributes.
//
// Input is treated as UTF-8 (file names usually are); a byte that does not
// start a valid UTF-8 sequence becomes U+FFFD, so the output is always valid
// UTF-8 whatever a file system hands us. Offline tooling: allocates.
#pragma once

#include <string>

namespace pirfnav {

// printf-style formatting into a string (any length).
std::string StrFormat(const char* format, ...) __attribute__((format(printf, 1, 2)));

// The text between the quotes of a JSON string: " \ and control characters
// escaped (\n \t ..., others \u00XX); everything else as UTF-8.
std::string JsonEscape(const std::string& text);

// The text between the quotes of a DOT string ("..."): " and \ escaped
// (a backslash would otherwise start a DOT escape such as \N), control
// characters (newline included) replaced by a space, so a label stays on
// one line and a name cannot end the statement.
std::string DotEscape(const std::string& text);

// XML character data and attribute values: & < > " ' as entities; control
// characters other than tab/newline (not allowed in XML 1.0) as a space.
std::string XmlEscape(const std::string& text);

}  // namespace pirfnav
