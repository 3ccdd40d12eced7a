// pirfnav-bench's options (see bench_options.h), on the shared walker.
#include "bench_options.h"

#include <cstdlib>
#include <cstring>
#include <limits>

#include "app_args.h"
#include "bench_common.h"
#include "pirfnav/core/config.h"

namespace pirfnav::bench {

void PrintBenchHelp(std::FILE* out) {
  std::fprintf(
      out,
      "usage: pirfnav-bench [options]\n"
      "  --data DIR         folder holding rtabmap-samples/ (default\n"
      "                     $PIRFNAV_DATA_DIR, else ../shared/data)\n"
      "  --sizes A,B,...    stored-map sizes for the step-1 table\n"
      "                     (default 1000,10000,50000,100000,200000)\n"
      "  --generated-frames N  frames of the generated 640x480 sequence\n"
      "                     (default: all 250)\n"
      "  --noise S          perturbation sigma per component (default 0.05)\n"
      "  --queries N        query frames for the step-1 table (default 44)\n"
      "  --repeats N        timing repeats per query (default 3)\n"
      "  --quick            sizes 1000,10000,100000, 60 generated frames\n"
      "  --geometry         only table (g), geometric verification alone\n"
      "  --chance DIR       only table (h): inliers of unrelated frame pairs of DIR\n"
      "                     (DIR/frames, its ground truth) under keypoint verification\n"
      "  --chance-profile P the profile tables (h) and (i) run (default realtime)\n"
      "  --sequence DIR     only table (i): per-stage medians on DIR/frames with that\n"
      "                     profile, with and without verification sets\n"
      "  --throughput       only table (j): throughput and latency of the two-stage\n"
      "                     pipeline at 1, 2 and all cores (generated 640x480 and\n"
      "                     240x192, the sample where found; --chance-profile)\n"
      "  --throughput-dir DIR  table (j) on DIR/frames too (repeatable)\n"
      "  --chance-pairs N   unrelated pairs table (h) fits (default 2000)\n"
      "  --chance-gap N     frames apart a pair of table (h) is at least (default 50;\n"
      "                     the sample's exclusion window is 10)\n"
      "  --set NAME=VALUE   override a parameter of the index variant and of\n"
      "                     table (h)\n"
      "                     (e.g. --set index_probes=16)\n"
      "  --callgrind N      only run N frames through the core against a\n"
      "                     100k map, instrumented; use with\n"
      "                     valgrind --tool=callgrind --instr-atstart=no\n"
      "  --variant V        exact, compact, index (default) or index+cseq for\n"
      "                     --callgrind\n");
}

namespace {

constexpr int kIntMax = std::numeric_limits<int>::max();

bool ParseSizes(const char* s, std::vector<int>* out) {
  out->clear();
  while (*s) {
    char* end = nullptr;
    const long v = std::strtol(s, &end, 10);
    if (end == s || v < 100 || v > 20000000) return false;
    out->push_back(static_cast<int>(v));
    s = *end == ',' ? end + 1 : end;
    if (*end != ',' && *end != '\0') return false;
  }
  return !out->empty();
}

}  // namespace

int ParseBenchArgs(int argc, char** argv, Options* o) {
  const char* env = std::getenv("PIRFNAV_DATA_DIR");
  o->data_dir = env != nullptr && *env ? env : "../shared/data";
  // --quick is a preset of --sizes and --generated-frames: whichever comes
  // last on the command line wins. The walker only raises the flag, in
  // order, so a raised flag is applied before the next option is read.
  bool quick_pending = false;
  auto apply_quick = [&] {
    if (!quick_pending) return;
    quick_pending = false;
    o->quick = true;
    o->sizes = {1000, 10000, 100000};
    o->generated_frames = 60;
  };
  const AppFlag flags[] = {{"--geometry", &o->geometry_only},
                           {"--quick", &quick_pending},
                           {"--throughput", &o->throughput}};
  AppArgsSpec spec;
  spec.app = "pirfnav-bench";
  spec.default_profile = "thesis";
  spec.print_help = PrintBenchHelp;
  spec.flags = flags;
  spec.flag_count = static_cast<int>(sizeof flags / sizeof flags[0]);
  spec.config_args = false;
  const ArgsOutcome outcome = WalkAppArgs(spec, argc, argv, nullptr,
                                          [&](const char* a, const char* v) {
    apply_quick();
    bool ok = true;
    if (!std::strcmp(a, "--data")) {
      o->data_dir = v;
    } else if (!std::strcmp(a, "--sizes")) {
      ok = ParseSizes(v, &o->sizes);
    } else if (!std::strcmp(a, "--generated-frames")) {
      ok = ParseIntArg(v, 10, kIntMax, &o->generated_frames);
    } else if (!std::strcmp(a, "--noise")) {
      ok = ParseDoubleArg(v, 0.0, 1.0, &o->noise) && o->noise < 1.0;
    } else if (!std::strcmp(a, "--queries")) {
      ok = ParseIntArg(v, 1, kIntMax, &o->query_frames);
    } else if (!std::strcmp(a, "--repeats")) {
      ok = ParseIntArg(v, 1, kIntMax, &o->repeats);
    } else if (!std::strcmp(a, "--set")) {
      const char* eq = std::strchr(v, '=');
      Config probe;
      ok = eq != nullptr &&
           SetField(&probe, std::string(v, eq).c_str(), eq + 1).ok() &&
           Validate(probe).ok();
      if (ok) g_index_overrides.emplace_back(std::string(v, eq), std::string(eq + 1));
    } else if (!std::strcmp(a, "--variant")) {
      o->variant = v;
      ok = o->variant == "exact" || o->variant == "compact" ||
           o->variant == "index" || o->variant == "index+cseq";
    } else if (!std::strcmp(a, "--chance")) {
      o->chance_dir = v;
    } else if (!std::strcmp(a, "--chance-profile")) {
      o->chance_profile = v;
    } else if (!std::strcmp(a, "--sequence")) {
      o->sequence_dir = v;
    } else if (!std::strcmp(a, "--throughput-dir")) {
      o->throughput = true;
      o->throughput_dirs.emplace_back(v);
    } else if (!std::strcmp(a, "--chance-gap")) {
      ok = ParseIntArg(v, 1, kIntMax, &o->chance_gap);
    } else if (!std::strcmp(a, "--chance-pairs")) {
      ok = ParseIntArg(v, 1, kIntMax, &o->chance_pairs);
    } else if (!std::strcmp(a, "--callgrind")) {
      ok = ParseIntArg(v, 1, kIntMax, &o->callgrind_frames);
    } else {
      return ArgUse::kUnknown;
    }
    return ok ? ArgUse::kTaken : ArgUse::kBadValue;
  });
  switch (outcome) {
    case ArgsOutcome::kContinue: break;
    case ArgsOutcome::kHelpShown: return 0;
    case ArgsOutcome::kUsageError:
    case ArgsOutcome::kConfigMissing: return 2;
  }
  apply_quick();
  return -1;
}

}  // namespace pirfnav::bench
