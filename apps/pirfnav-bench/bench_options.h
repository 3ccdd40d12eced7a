// pirfnav-bench's command line: what the tables are run on and how long.
// Read by the apps' shared walker (app_args.h); the bench has no run-time
// config on its command line (every table sets the Config it measures), so
// --profile, --config and --PARAM are unknown options here.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace pirfnav::bench {

struct Options {
  std::string data_dir;
  bool have_data_dir_arg = false;
  int callgrind_frames = 0;
  bool quick = false;
  bool geometry_only = false;  // --geometry: table (g) alone
  std::vector<int> sizes = {1000, 10000, 50000, 100000, 200000};
  int generated_frames = -1;  // -1: the whole default sequence
  double noise = 0.05;        // sigma per component of the perturbation
  int pirfs_per_location = 100;
  int query_frames = 44;
  int repeats = 3;            // step-1 timing: repeats per query, median
  std::uint64_t seed = 7;
  std::string variant = "index";  // for --callgrind
  // --chance DIR: table (h) alone on DIR (--chance-profile, --chance-pairs).
  std::string chance_dir;
  std::string chance_profile = "realtime";
  int chance_pairs = 2000;
  int chance_gap = 50;  // --chance-gap: frames a pair is apart at least
  std::string sequence_dir;  // --sequence DIR: table (i) alone
  bool throughput = false;   // --throughput: table (j) alone
  std::vector<std::string> throughput_dirs;  // --throughput-dir DIR (repeatable)
};

void PrintBenchHelp(std::FILE* out);

// Returns -1 to run, or the exit code (0 after --help, 2 for a usage error).
// --set values go to g_index_overrides (bench_common.h).
int ParseBenchArgs(int argc, char** argv, Options* o);

}  // namespace pirfnav::bench
