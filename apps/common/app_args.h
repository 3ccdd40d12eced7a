// The command line as every pirfnav app reads it: --help, then --profile and
// --config (ReadConfigArgs: profile, then file, so that --PARAM overrides
// both), then the app's own flags and options, positional arguments (at
// most one unless the app takes more), and --PARAM VALUE for every config
// field. One walker, so that the apps agree on precedence, on what a
// missing value is and on how an error is worded ("APP: --x needs a value
// (see --help)").
#pragma once

#include <cstdio>
#include <type_traits>

#include "pirfnav/core/config.h"

namespace pirfnav {

// What an app's option callback made of NAME VALUE.
enum class ArgUse : unsigned char {
  kUnknown,   // not one of the app's options: tried as a config field
  kTaken,
  kBadValue,  // the walker reports "bad value 'V' for NAME"
  kFailed,    // the callback printed its own message; a usage error
};

// How the walk ended. The apps map these to their documented exit codes.
enum class ArgsOutcome : unsigned char {
  kContinue,    // all read: run
  kHelpShown,   // --help / -h printed: exit 0
  kUsageError,  // bad option, value or config field (message printed)
  kConfigMissing,  // a --config file could not be opened (message printed)
};

struct AppFlag {
  const char* name;  // "--quiet"
  bool* value;       // set to true when present
};

struct AppArgsSpec {
  const char* app;              // starts every message
  const char* default_profile;  // "thesis" or "realtime"
  void (*print_help)(std::FILE* out);
  const AppFlag* flags = nullptr;
  int flag_count = 0;
  // Where positional arguments go, in order: positional[0 ..
  // positional_max) (start them as nullptr; the first unset one takes the
  // next argument, one too many is an error). nullptr: the app takes none.
  const char** positional = nullptr;
  int positional_max = 1;
  const char* positional_name = "FRAMES";
  std::FILE* err = stderr;
  // false: the app reads no run-time config from its command line (no
  // --profile, --config or --PARAM): the walker leaves config alone (it may
  // be nullptr), and an option the callback does not know is an error,
  // "APP: unknown option NAME (see --help)".
  bool config_args = true;
};

using AppOptionVisitor = ArgUse (*)(void* context, const char* name,
                                    const char* value);

ArgsOutcome WalkAppArgs(const AppArgsSpec& spec, int argc, char** argv,
                        Config* config, AppOptionVisitor option, void* context);

// The same with any callable `ArgUse(const char* name, const char* value)`.
template <typename Option>
ArgsOutcome WalkAppArgs(const AppArgsSpec& spec, int argc, char** argv,
                        Config* config, Option&& option) {
  using O = std::remove_reference_t<Option>;
  return WalkAppArgs(
      spec, argc, argv, config,
      [](void* context, const char* name, const char* value) {
        return (*static_cast<O*>(context))(name, value);
      },
      &option);
}

// Whole-string numbers in [lo, hi]; false for anything else (trailing
// characters, overflow, NaN/inf).
bool ParseIntArg(const char* s, long long lo, long long hi, long long* out);
bool ParseIntArg(const char* s, int lo, int hi, int* out);
bool ParseDoubleArg(const char* s, double lo, double hi, double* out);

}  // namespace pirfnav
