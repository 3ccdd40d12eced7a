#include "app_args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace pirfnav {

ArgsOutcome WalkAppArgs(const AppArgsSpec& spec, int argc, char** argv,
                        Config* config, AppOptionVisitor option, void* context) {
  // --help wins wherever it stands (even after a bad option).
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      spec.print_help(stdout);
      return ArgsOutcome::kHelpShown;
    }
  }
  if (spec.config_args) {
    const Status s = ReadConfigArgs(config, argc, argv, spec.default_profile);
    if (!s.ok()) {
      std::fprintf(spec.err, "%s: %s\n", spec.app, s.message());
      return s.code() == StatusCode::kNotFound ? ArgsOutcome::kConfigMissing
                                               : ArgsOutcome::kUsageError;
    }
  }
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    bool is_flag = false;
    for (int f = 0; f < spec.flag_count; ++f) {
      if (!std::strcmp(a, spec.flags[f].name)) {
        *spec.flags[f].value = true;
        is_flag = true;
      }
    }
    if (is_flag) continue;
    if (a[0] != '-' || a[1] != '-' || a[2] == '\0') {
      if (spec.positional == nullptr) {
        std::fprintf(spec.err, "%s: unexpected argument '%s' (see --help)\n", spec.app, a);
        return ArgsOutcome::kUsageError;
      }
      int slot = 0;
      while (slot < spec.positional_max && spec.positional[slot] != nullptr) ++slot;
      if (slot >= spec.positional_max) {
        if (spec.positional_max <= 1) {
          std::fprintf(spec.err, "%s: more than one %s argument: %s\n", spec.app,
                       spec.positional_name, a);
        } else {
          std::fprintf(spec.err, "%s: more than %d %s arguments: %s\n", spec.app,
                       spec.positional_max, spec.positional_name, a);
        }
        return ArgsOutcome::kUsageError;
      }
      spec.positional[slot] = a;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(spec.err, "%s: %s needs a value (see --help)\n", spec.app, a);
      return ArgsOutcome::kUsageError;
    }
    const char* v = argv[++i];
    if (spec.config_args && (!std::strcmp(a, "--config") || !std::strcmp(a, "--profile"))) {
      continue;  // read above
    }
    switch (option(context, a, v)) {
      case ArgUse::kTaken:
        continue;
      case ArgUse::kBadValue:
        std::fprintf(spec.err, "%s: bad value '%s' for %s (see --help)\n", spec.app, v, a);
        return ArgsOutcome::kUsageError;
      case ArgUse::kFailed:
        return ArgsOutcome::kUsageError;
      case ArgUse::kUnknown:
        break;
    }
    if (!spec.config_args) {
      std::fprintf(spec.err, "%s: unknown option %s (see --help)\n", spec.app, a);
      return ArgsOutcome::kUsageError;
    }
    const Status s = SetField(config, a + 2, v);
    if (!s.ok()) {
      std::fprintf(spec.err, "%s: %s\n", spec.app, s.message());
      return ArgsOutcome::kUsageError;
    }
  }
  return ArgsOutcome::kContinue;
}

bool ParseIntArg(const char* s, long long lo, long long hi, long long* out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s, &end, 10);
  if (errno != 0 || *end != '\0' || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool ParseIntArg(const char* s, int lo, int hi, int* out) {
  long long v = 0;
  if (!ParseIntArg(s, static_cast<long long>(lo), static_cast<long long>(hi), &v)) return false;
  *out = static_cast<int>(v);
  return true;
}

bool ParseDoubleArg(const char* s, double lo, double hi, double* out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (errno != 0 || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) return false;
  *out = v;
  return true;
}

}  // namespace pirfnav
