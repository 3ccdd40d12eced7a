#include "pirfnav/core/config.h"

#include "pirfnav/core/text_lines.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace pirfnav {
namespace {

const char* TypeName(const int*) { return "int"; }
const char* TypeName(const double*) { return "double"; }
const char* TypeName(const bool*) { return "bool"; }

Status CheckRange(const char* name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {  // also rejects NaN
    return Status::Error(StatusCode::kInvalidArgument,
                         "config.%s = %g is out of range [%g, %g]", name,
                         value, lo, hi);
  }
  return Status::Ok();
}

Status Parse(const char* name, const char* text, int* out) {
  char* end = nullptr;
  errno = 0;
  long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || errno != 0 || v < -2147483647L ||
      v > 2147483647L) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "config.%s: '%s' is not an integer", name, text);
  }
  *out = static_cast<int>(v);
  return Status::Ok();
}

Status Parse(const char* name, const char* text, double* out) {
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno != 0 || !std::isfinite(v)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "config.%s: '%s' is not a number", name, text);
  }
  *out = v;
  return Status::Ok();
}

Status Parse(const char* name, const char* text, bool* out) {
  if (!std::strcmp(text, "true") || !std::strcmp(text, "1") ||
      !std::strcmp(text, "on") || !std::strcmp(text, "yes")) {
    *out = true;
  } else if (!std::strcmp(text, "false") || !std::strcmp(text, "0") ||
             !std::strcmp(text, "off") || !std::strcmp(text, "no")) {
    *out = false;
  } else {
    return Status::Error(StatusCode::kInvalidArgument,
                         "config.%s: '%s' is not a boolean (true/false)",
                         name, text);
  }
  return Status::Ok();
}

void PrintValue(std::FILE* out, int v) { std::fprintf(out, "%d", v); }
void PrintValue(std::FILE* out, double v) { std::fprintf(out, "%g", v); }
void PrintValue(std::FILE* out, bool v) {
  std::fputs(v ? "true" : "false", out);
}

Status Relation(bool holds, const char* what) {
  if (holds) return Status::Ok();
  return Status::Error(StatusCode::kInvalidArgument, "config: %s", what);
}

}  // namespace

Status ApplyProfile(Config* config, const char* name) {
  if (!std::strcmp(name, "thesis")) {
    *config = Config{};
  } else if (!std::strcmp(name, "realtime")) {
    *config = Config{};
    config->feature_max_width = 320;
    config->pirf_index = true;
    config->compact_store = true;
    config->compact_sequential = true;
  } else {
    return Status::Error(StatusCode::kInvalidArgument,
                         "profile '%s' is unknown (known: %s)", name,
                         kProfileNames);
  }
  return Status::Ok();
}

Status ReadConfigArgs(Config* config, int argc, char** argv,
                      const char* default_profile) {
  const char* profile = default_profile;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--profile") != 0) continue;
    if (i + 1 >= argc) {
      return Status::Error(StatusCode::kInvalidArgument, "--profile needs a value (%s)",
                           kProfileNames);
    }
    profile = argv[++i];
  }
  Config staged = *config;
  PIRFNAV_TRY(ApplyProfile(&staged, profile));
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--config") != 0) continue;
    if (i + 1 >= argc) {
      return Status::Error(StatusCode::kInvalidArgument, "--config needs a value");
    }
    PIRFNAV_TRY(LoadConfigFile(&staged, argv[++i]));
  }
  *config = staged;
  return Status::Ok();
}

Status Validate(const Config& c) {
#define PIRFNAV_CHECK_FIELD(type, name, def, lo, hi, stage, help) \
  PIRFNAV_TRY(CheckRange(#name, static_cast<double>(c.name), lo, hi));
  PIRFNAV_CONFIG_FIELDS(PIRFNAV_CHECK_FIELD)
#undef PIRFNAV_CHECK_FIELD
  PIRFNAV_TRY(Relation(c.window_initial <= c.window_max,
                       "config.window_initial must be <= config.window_max"));
  PIRFNAV_TRY(Relation(c.n_pirf_min <= c.n_pirf_max,
                       "config.n_pirf_min must be <= config.n_pirf_max"));
  PIRFNAV_TRY(Relation(
      c.max_pirfs_per_image >= c.n_pirf_min,
      "config.max_pirfs_per_image must be >= config.n_pirf_min"));
  PIRFNAV_TRY(Relation(
      c.max_stored_pirfs >= c.max_pirfs_per_image,
      "config.max_stored_pirfs must hold at least one image's PIRFs"));
  PIRFNAV_TRY(Relation(
      c.virtual_samples_per_model <= c.virtual_capacity,
      "config.virtual_samples_per_model must be <= config.virtual_capacity"));
  PIRFNAV_TRY(Relation(
      c.place_max_stored_pirfs >= c.place_max_pirfs_per_place,
      "config.place_max_stored_pirfs must be >= config.place_max_pirfs_per_place"));
  PIRFNAV_TRY(Relation(
      c.place_vote_rule == 0 || c.place_tau <= 1.0,
      "config.place_tau must be <= 1 for a ratio test (config.place_vote_rule 1, 2)"));
  return Status::Ok();
}

Status SetField(Config* c, const char* name, const char* value) {
#define PIRFNAV_SET_FIELD(type, field, def, lo, hi, stage, help) \
  if (!std::strcmp(name, #field)) return Parse(#field, value, &c->field);
  PIRFNAV_CONFIG_FIELDS(PIRFNAV_SET_FIELD)
#undef PIRFNAV_SET_FIELD
  return Status::Error(StatusCode::kNotFound, "config: unknown parameter '%s'",
                       name);
}

Status LoadConfigFile(Config* c, const char* path) {
  return ForEachTextLine(path, "config file", [&](int line_no, char* text) {
    char* eq = std::strchr(text, '=');
    if (eq == nullptr) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "config file %s:%d: expected 'name = value'", path,
                           line_no);
    }
    *eq = '\0';
    Status s = SetField(c, TrimBlanks(text), TrimBlanks(eq + 1));
    if (!s.ok()) {
      return Status::Error(s.code(), "config file %s:%d: %s", path, line_no,
                           s.message());
    }
    return Status::Ok();
  });
}

void PrintConfigFields(std::FILE* out, bool markdown) {
  const Config defaults;
  if (markdown) {
    std::fputs("| parameter | stage | type | default | range | meaning |\n"
               "|---|---|---|---|---|---|\n", out);
  }
#define PIRFNAV_PRINT_FIELD(type, name, def, lo, hi, stage, help)        \
  if (markdown) {                                                        \
    std::fprintf(out, "| `%s` | %s | %s | ", #name, stage,               \
                 TypeName(&defaults.name));                              \
    PrintValue(out, defaults.name);                                      \
    std::fprintf(out, " | [%.10g, %.10g] | %s |\n", static_cast<double>(lo),   \
                 static_cast<double>(hi), help);                         \
  } else {                                                               \
    std::fprintf(out, "  --%-26s %-6s default ", #name,                  \
                 TypeName(&defaults.name));                              \
    PrintValue(out, defaults.name);                                      \
    std::fprintf(out, "\n      %s\n", help);                             \
  }
  PIRFNAV_CONFIG_FIELDS(PIRFNAV_PRINT_FIELD)
#undef PIRFNAV_PRINT_FIELD
}

void PrintConfig(std::FILE* out, const Config& c) {
#define PIRFNAV_ECHO_FIELD(type, name, def, lo, hi, stage, help) \
  std::fprintf(out, "%s=", #name);                               \
  PrintValue(out, c.name);                                       \
  std::fputc('\n', out);
  PIRFNAV_CONFIG_FIELDS(PIRFNAV_ECHO_FIELD)
#undef PIRFNAV_ECHO_FIELD
}

}  // namespace pirfnav
