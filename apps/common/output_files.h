// Writing the text files of --export-map and --plot: a folder made if it
// is missing, whole files written at once with errors as Status.
#pragma once

#include <string>

#include "pirfnav/core/status.h"

namespace pirfnav {

// Creates `dir` (and missing parents); Ok if it already is a directory.
Status MakeDirectory(const std::string& dir);

// Writes `text` to `path` (replacing it). Reports the path and errno.
Status WriteTextFile(const std::string& path, const std::string& text);

// dir + "/" + name (no doubled slash).
std::string JoinPath(const std::string& dir, const char* name);

}  // namespace pirfnav
