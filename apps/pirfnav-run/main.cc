// pirfnav-run: PIRF-Nav loop-closure detection over recorded frames.
//
// Reads a folder or list of images (or, with no FRAMES, a generated
// sequence with known revisits), decides for every frame whether it closes
// a loop, writes one CSV line per input frame and, given ground truth,
// prints precision, recall, the score sweep and per-stage median times.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "app_args.h"
#include "evaluation.h"
#include "map_export.h"
#include "output_files.h"
#include "run_plots.h"
#include "sequences.h"
#include "pirfnav/core/config.h"
#include "pirfnav/persist/map_file.h"
#include "pirfnav/pipeline.h"
#include "pirfnav/port/feature_stage.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace {

using namespace pirfnav;

// Exit codes (also in --help and docs/cli.md).
constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;  // could not init or write output
constexpr int kExitUsage = 2;    // bad command line or config value
constexpr int kExitInput = 3;    // FRAMES, ground truth or config not readable
constexpr int kExitMap = 4;      // --load-map refused (missing, corrupt, foreign, other config)

// Frames after a jump whose closures are scored apart ("across the jump").
constexpr int kJumpWindow = 20;

void PrintHelp() {
  std::printf(
      "usage: pirfnav-run [FRAMES ...] [options] [--PARAM VALUE ...]\n"
      "\n"
      "FRAMES  a folder of images (.pgm .ppm .jpg .png, natural order) or a\n"
      "        list file (one path a line, or 'left right' pairs). Without\n"
      "        FRAMES a GENERATED sequence with known revisits is used.\n"
      "        Several FRAMES run as one stream, numbered on continuously;\n"
      "        the core is not told where one ends (a kidnapped robot;\n"
      "        docs/kidnapped.md).\n"
      "\n"
      "options:\n"
      "  --out FILE            per-frame CSV (default: none)\n"
      "  --ground-truth FILE   'query,reference' pairs (0-based; CSV, TSV or\n"
      "                        blanks; optional header; # comments) or an\n"
      "                        N x N 0/1 matrix (row = query). With several\n"
      "                        sequences: once (stream numbering) or once per\n"
      "                        sequence, in order, each shifted by its\n"
      "                        sequence's first frame ('-' = none)\n"
      "  --tolerance K         a reported frame within K of a reference is\n"
      "                        correct (default 0)\n"
      "  --near-miss FILE      a looser ground truth (same format): a reported\n"
      "                        frame that is not correct but within K of one of\n"
      "                        its references is a near miss, neither true nor\n"
      "                        false positive (needs ground truth; several\n"
      "                        sequences: as --ground-truth)\n"
      "  --profile NAME        starting parameters: thesis (default) or\n"
      "                        realtime (SIFT at half size, PIRF index; docs/speed.md)\n"
      "  --config FILE         'name = value' lines for any parameter below\n"
      "  --scale S             resize frames by S in (0,1] (default 1)\n"
      "  --right FRAMES        right images, paired side by side with FRAMES\n"
      "  --threads N           cores to use (default: every online core). N >= 2:\n"
      "                        N workers read and describe the next frames, a\n"
      "                        frame each, beside the core's work on this one;\n"
      "                        1: one thread, frame after frame. The same\n"
      "                        decisions for any N\n"
      "  --generated-laps N    laps of the generated sequence (default 2)\n"
      "  --generated-start LIST  generated sequences over one world, one after\n"
      "                        another: each entry a start place in [0,120) or\n"
      "                        'random' (drawn from the seed and the entry's\n"
      "                        position); entry k >= 1 is a later visit (session\n"
      "                        k). Default 0: the one sequence as always\n"
      "  --range START:END     process only frames START..END (inclusive, 0-based,\n"
      "                        indices kept; END may be omitted: to the end)\n"
      "  --load-map FILE       start from a saved map (same config); without\n"
      "                        --range, frames after the map's last one (with\n"
      "                        several sequences: the next sequence, a new session)\n"
      "  --save-map FILE       save the map at the end (atomically)\n"
      "  --write-generated-gt FILE  write the generated sequence's ground truth\n"
      "  --write-generated DIR write the generated sequence as DIR/NNNN.pgm and\n"
      "                        DIR/ground_truth.csv (labelled generated), then exit\n"
      "  --export-map DIR      write the topological map: DIR/map.json, DIR/map.dot\n"
      "  --plot DIR            write SVG pictures: DIR/score_trace.svg,\n"
      "                        DIR/stored_pirfs.svg, with ground truth also\n"
      "                        DIR/precision_recall.svg\n"
      "  --quiet               no progress on stderr\n"
      "  --print-config        print the effective parameters and exit\n"
      "  --help                this text\n"
      "\n"
      "parameters (--NAME VALUE; thesis defaults, see docs/parameters.md):\n");
  PrintConfigFields(stdout, false);
  std::printf(
      "\nexit codes: 0 ok; 1 runtime failure (init, output, --save-map); 2 bad\n"
      "command line or parameter; 3 input (FRAMES, ground truth, config)\n"
      "unreadable; 4 --load-map refused (missing, truncated, corrupt, foreign\n"
      "version, or saved with another config: the message says which).\n"
      "Unreadable or corrupt frames are skipped, reported and counted; they\n"
      "do not change the exit code.\n");
}

struct Options {
  static constexpr int kMaxSequences = 64;
  const char* frames[kMaxSequences] = {};
  const char* out = nullptr;
  std::vector<const char*> ground_truth;  // one, or one per sequence
  std::vector<const char*> near_miss;
  std::vector<int> generated_starts;       // empty: the default sequence
  const char* right = nullptr;
  const char* write_generated_gt = nullptr;
  const char* write_generated = nullptr;
  const char* export_map = nullptr;
  const char* plot = nullptr;
  const char* load_map = nullptr;
  const char* save_map = nullptr;
  int range_begin = -1;  // -1: from the start (or after the loaded map)
  int range_end = -1;    // -1: to the end
  int tolerance = 0;
  int threads = 0;  // 0: every online core
  int generated_laps = 2;
  double scale = 1.0;
  bool quiet = false;
  bool print_config = false;
};

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

constexpr int kMaxIndex = 1000000000;

// "START:END", "START:" or "START" (one frame).
bool ParseRange(const char* s, int* begin, int* end) {
  const char* colon = std::strchr(s, ':');
  std::string first = colon ? std::string(s, colon) : std::string(s);
  if (!ParseIntArg(first.c_str(), 0, kMaxIndex, begin)) return false;
  if (colon == nullptr) {
    *end = *begin;
    return true;
  }
  if (colon[1] == '\0') {
    *end = -1;
    return true;
  }
  return ParseIntArg(colon + 1, 0, kMaxIndex, end) && *end >= *begin;
}

// "0,57,random": start places of generated sequences (kRandomStartPlace
// for random); at most max entries.
bool ParseStarts(const char* s, std::size_t max, std::vector<int>* starts) {
  starts->clear();
  const char* p = s;
  for (;;) {
    const char* comma = std::strchr(p, ',');
    const std::string entry = comma ? std::string(p, comma) : std::string(p);
    int start = 0;
    if (entry == "random") {
      start = kRandomStartPlace;
    } else if (!ParseIntArg(entry.c_str(), 0, kMaxIndex, &start)) {
      return false;
    }
    if (starts->size() == max) return false;
    starts->push_back(start);
    if (comma == nullptr) return true;
    p = comma + 1;
  }
}

// Returns -1 to continue, or an exit code.
int ParseArgs(int argc, char** argv, Options* o, Config* config) {
  bool params_markdown = false;  // docs/parameters.md's table
  const AppFlag flags[] = {{"--quiet", &o->quiet},
                           {"--print-config", &o->print_config},
                           {"--params-markdown", &params_markdown}};
  AppArgsSpec spec;
  spec.app = "pirfnav-run";
  spec.default_profile = "thesis";
  spec.print_help = [](std::FILE*) { PrintHelp(); };
  spec.flags = flags;
  spec.flag_count = 3;
  spec.positional = o->frames;
  spec.positional_max = Options::kMaxSequences;
  const ArgsOutcome outcome = WalkAppArgs(spec, argc, argv, config,
                                          [o](const char* a, const char* v) {
    auto take = [](bool ok) { return ok ? ArgUse::kTaken : ArgUse::kBadValue; };
    if (!std::strcmp(a, "--out")) o->out = v;
    else if (!std::strcmp(a, "--ground-truth")) o->ground_truth.push_back(v);
    else if (!std::strcmp(a, "--near-miss")) o->near_miss.push_back(v);
    else if (!std::strcmp(a, "--right")) o->right = v;
    else if (!std::strcmp(a, "--write-generated-gt")) o->write_generated_gt = v;
    else if (!std::strcmp(a, "--write-generated")) o->write_generated = v;
    else if (!std::strcmp(a, "--export-map")) o->export_map = v;
    else if (!std::strcmp(a, "--plot")) o->plot = v;
    else if (!std::strcmp(a, "--load-map")) o->load_map = v;
    else if (!std::strcmp(a, "--save-map")) o->save_map = v;
    else if (!std::strcmp(a, "--range")) return take(ParseRange(v, &o->range_begin, &o->range_end));
    else if (!std::strcmp(a, "--tolerance")) return take(ParseIntArg(v, 0, kMaxIndex, &o->tolerance));
    else if (!std::strcmp(a, "--threads")) return take(ParseIntArg(v, 1, 64, &o->threads));
    else if (!std::strcmp(a, "--generated-laps")) return take(ParseIntArg(v, 1, kMaxIndex, &o->generated_laps));
    else if (!std::strcmp(a, "--generated-start")) {
      return take(ParseStarts(v, Options::kMaxSequences, &o->generated_starts));
    }
    else if (!std::strcmp(a, "--scale")) return take(ParseDoubleArg(v, 1e-6, 1.0, &o->scale));
    else return ArgUse::kUnknown;
    return ArgUse::kTaken;
  });
  switch (outcome) {
    case ArgsOutcome::kContinue: break;
    case ArgsOutcome::kHelpShown: return kExitOk;
    case ArgsOutcome::kUsageError: return kExitUsage;
    case ArgsOutcome::kConfigMissing: return kExitInput;
  }
  if (params_markdown) {
    PrintConfigFields(stdout, true);
    return kExitOk;
  }
  return -1;
}

void WriteCsvHeader(std::FILE* f) {
  std::fputs(
      "frame,match,candidate,score,decision,reason,store,matched_location,"
      "candidate_location,n_keypoints,n_seq_matches,n_pirf,window,"
      "n_candidates,n_locations,n_stored_pirfs,s_best,s_virtual,m_best,"
      "decode_ms,features_ms,sequential_ms,pirf_ms,step1_ms,steps24_ms,"
      "tau2_margin,verified,geom_locations,correspondences,inliers,model,"
      "geom_reason,geometry_ms,share,raw_query,zoom,zoom_spread,on_track,shift,"
      "fit_keypoints,set_keypoints,model_00,model_01,model_02,model_10,model_11,"
      "model_12,model_20,model_21,model_22,coverage,steps_reason,model_frame,"
      "held_keypoints,zoom_bracket\n",
      f);
}

void WriteCsvRow(std::FILE* f, const FrameResult& r) {
  std::fprintf(f,
               "%d,%d,%d,%.4f,%s,%s,%s,%d,%d,%d,%d,%d,%d,%d,%d,%u,%.4f,%.4f,%d,"
               "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%d,%d,%d,%d,%s,%s,%.3f,%.4f,%d,%.3f,%.3f,%d,%.3f,"
               "%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.3f,%s,%d,%d,%d\n",
               r.frame,
               r.decision == Decision::kLoopClosure ? r.matched_frame : -1,
               r.candidate_frame, r.has_score ? r.score : 0.0,
               DecisionName(r.decision), ReasonName(r.reason),
               StoreOutcomeName(r.store), r.matched_location,
               r.candidate_location, r.n_keypoints, r.n_sequential_matches,
               r.n_pirf, r.window, r.n_candidates, r.n_locations,
               r.n_stored_pirfs, r.best_step1_score, r.virtual_step1_score,
               r.best_step1_matches, r.time.decode_ms, r.time.features_ms,
               r.time.sequential_ms, r.time.pirf_ms, r.time.step1_ms,
               r.time.steps24_ms, r.has_score ? r.tau2_margin : 0.0,
               r.verified ? 1 : 0, r.geom_locations, r.geom_correspondences,
               r.geom_inliers, GeometryModelName(r.geom_model),
               r.verified ? GeometryReasonName(r.geom_reason) : "-",
               r.time.geometry_ms, r.geom_share, r.raw_query ? 1 : 0, r.geom_zoom,
               r.geom_zoom_spread, r.geom_on_track ? 1 : 0, r.geom_shift,
               r.geom_keypoints ? 1 : 0, r.set_keypoints, r.geom_matrix[0], r.geom_matrix[1],
               r.geom_matrix[2], r.geom_matrix[3], r.geom_matrix[4], r.geom_matrix[5],
               r.geom_matrix[6], r.geom_matrix[7], r.geom_matrix[8], r.geom_coverage,
               ReasonName(r.steps_reason), r.geom_model_frame, r.held_keypoints,
               r.geom_zoom_bracket ? 1 : 0);
}

void WriteSkippedRow(std::FILE* f, int frame, double decode_ms) {
  std::fprintf(f,
               "%d,-1,-1,0.0000,skipped,decode_error,not_stored,-1,-1,0,0,0,0,"
               "0,0,0,0,0,0,%.3f,0,0,0,0,0,0.0000,0,0,0,0,none,-,0,0,0,0,0,0,0,"
               "0,0,0,0,0,0,0,0,0,0,0,0,decode_error,-1,0,0\n",
               frame, decode_ms);
}

// With ground truth, the last line is one machine-readable line (tools/
// eval-suite reads it; keep its keys):
//   eval: precision=P recall=R sweep_recall_p1=S sweep_threshold=T pr_auc=A
//         tp=N fp=N near=N queries=N frames=N skipped=N tolerance=K median_ms=M
// (one line; fp = wrong places, near = near misses, 0 without --near-miss;
// median_ms = median total ms per processed frame).
void PrintSummary(const std::vector<FrameResult>& results,
                  const std::vector<int>& skipped_frames,
                  const GroundTruth* gt, int tolerance,
                  const GroundTruth* near_miss) {
  const int skipped = static_cast<int>(skipped_frames.size());
  int loops = 0, bad = 0, new_places = 0, full = 0;
  int reasons[kReasonCount] = {};
  constexpr int kStages = 8;
  std::vector<double> stage[kStages];
  for (const FrameResult& r : results) {
    loops += r.decision == Decision::kLoopClosure;
    bad += r.decision == Decision::kBadImage;
    new_places += r.decision == Decision::kNewPlace;
    full += r.store == StoreOutcome::kStoreFull;
    ++reasons[static_cast<int>(r.reason)];
    const double t[kStages] = {r.time.decode_ms,   r.time.features_ms,
                               r.time.sequential_ms, r.time.pirf_ms,
                               r.time.step1_ms,    r.time.steps24_ms,
                               r.time.geometry_ms, r.time.total()};
    for (int i = 0; i < kStages; ++i) stage[i].push_back(t[i]);
  }
  std::printf("frames: %zu processed, %d skipped (unreadable)\n",
              results.size(), skipped);
  std::printf("decisions: %d loop closures, %d new places, %d bad images, "
              "%d not stored (store full)\n",
              loops, new_places, bad, full);
  std::printf("reasons:");
  for (int i = 0; i < kReasonCount; ++i) {
    if (reasons[i]) std::printf(" %s=%d", ReasonName(static_cast<Reason>(i)), reasons[i]);
  }
  std::printf("\n");
  if (!results.empty()) {
    std::printf("map: %d locations, %u PIRFs stored\n",
                results.back().n_locations, results.back().n_stored_pirfs);
  }
  const char* names[kStages] = {"decode", "features", "sequential", "pirf",
                                "step1", "steps2-4", "geometry", "total"};
  std::printf("median ms/frame:");
  for (int i = 0; i < kStages; ++i) std::printf(" %s %.2f", names[i], Median(stage[i]));
  std::printf("\n");
  if (gt == nullptr) return;

  const std::vector<Outcome> outcomes = OutcomesOf(results, skipped_frames);
  const Metrics m = Evaluate(outcomes, *gt, tolerance, near_miss);
  std::printf("ground truth (tolerance %d): %d queries, %d true positives, "
              "%d false positives\n",
              tolerance, m.queries, m.true_positives, m.false_positives);
  if (near_miss != nullptr) {
    std::printf("near misses (loose ground truth): %d, counted as neither; "
                "the false positives above are wrong places\n",
                m.near_misses);
  }
  std::printf("precision %.3f  recall %.3f\n", m.precision(), m.recall());
  const std::vector<SweepPoint> sweep = SweepScore(outcomes, *gt, tolerance, near_miss);
  double threshold = 0.0;
  const double best = BestRecallAtFullPrecision(sweep, &threshold);
  const double auc = PrecisionRecallAuc(sweep);
  std::printf("sweep over score (frames past step 1): best recall at "
              "precision 1.00 = %.3f (score >= %.3f)\n",
              best, threshold);
  std::printf("sweep: PR-AUC (average precision) %.3f over %zu thresholds\n",
              auc, sweep.size());
  std::printf("sweep: threshold precision recall\n");
  const std::size_t stride = sweep.size() > 12 ? sweep.size() / 12 : 1;
  for (std::size_t i = 0; i < sweep.size(); i += stride) {
    std::printf("  %8.3f %.3f %.3f\n", sweep[i].threshold,
                sweep[i].metrics.precision(), sweep[i].metrics.recall());
  }
  std::printf("eval: precision=%.4f recall=%.4f sweep_recall_p1=%.4f "
              "sweep_threshold=%.4f pr_auc=%.4f tp=%d fp=%d near=%d queries=%d "
              "frames=%zu skipped=%d tolerance=%d median_ms=%.3f\n",
              m.precision(), m.recall(), best, threshold, auc, m.true_positives,
              m.false_positives, m.near_misses, m.queries, results.size(),
              skipped, tolerance, Median(stage[kStages - 1]));
}

// --write-generated: the generated sequence as files, so that the file
// port (and pirfnav-onboard --source file:DIR, whose speed docs/speed.md
// reports at 640x480) can be run on it without ../shared. Binary PGM, one
// file per frame, names that sort naturally; the ground truth beside them.
// Several sequences (--generated-start LIST): all their frames, numbered
// on as the stream, and the stream's ground truth.
Status WriteGeneratedFrames(const std::vector<const GeneratedSource*>& sequences,
                            const std::vector<int>& offsets, const char* dir) {
  PIRFNAV_TRY(MakeDirectory(dir));
  const GeneratedSequenceOptions& go = sequences[0]->options();
  char header[64];
  const int header_len = std::snprintf(header, sizeof header, "P5\n%d %d\n255\n",
                                       go.width, go.height);
  std::string file(static_cast<std::size_t>(header_len) +
                       static_cast<std::size_t>(go.width) * go.height, '\0');
  std::memcpy(&file[0], header, static_cast<std::size_t>(header_len));
  GrayImageSpan pixels;
  pixels.data = reinterpret_cast<std::uint8_t*>(&file[static_cast<std::size_t>(header_len)]);
  pixels.width = go.width;
  pixels.height = go.height;
  pixels.stride = go.width;
  for (std::size_t k = 0; k < sequences.size(); ++k) {
    for (int i = 0; i < sequences[k]->size(); ++i) {
      PIRFNAV_TRY(sequences[k]->RenderTo(i, pixels));
      char name[32];
      std::snprintf(name, sizeof name, "%04d.pgm", offsets[k] + i);
      PIRFNAV_TRY(WriteTextFile(JoinPath(dir, name), file));
    }
  }
  const std::string gt_path = JoinPath(dir, "ground_truth.csv");
  std::FILE* f = std::fopen(gt_path.c_str(), "w");
  if (f == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument, "cannot write %s: %s",
                         gt_path.c_str(), std::strerror(errno));
  }
  Status s = WriteGeneratedTruthCsv(f, sequences, offsets,
                                    sequences[0]->half_view_tolerance_px());
  if (std::fclose(f) != 0 && s.ok()) {
    s = Status::Error(StatusCode::kInvalidArgument, "cannot write %s", gt_path.c_str());
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  Config config;
  int code = ParseArgs(argc, argv, &o, &config);
  if (code >= 0) return code;
  Status valid = Validate(config);
  if (!valid.ok()) {
    std::fprintf(stderr, "pirfnav-run: %s\n", valid.message());
    return kExitUsage;
  }
  if (o.print_config) {
    PrintConfig(stdout, config);
    return kExitOk;
  }
  if (o.threads <= 0) o.threads = OnlineCores();
  // Cores are shared by whole frames (port/stage), not inside one SIFT.
  SetFeatureThreads(1);
  RetainFeatureWorkingMemory();  // see its header: no per-frame page faults

  // The input: one or more sequences (FRAMES, or generated ones) read as
  // one stream; each boundary is an unannounced jump.
  int sequence_count = 0;
  while (sequence_count < Options::kMaxSequences && o.frames[sequence_count] != nullptr) {
    ++sequence_count;
  }
  const bool from_files = sequence_count > 0;
  if (from_files && o.write_generated != nullptr) {
    std::fprintf(stderr, "pirfnav-run: --write-generated writes the generated sequence: "
                 "give no FRAMES\n");
    return kExitUsage;
  }
  if (from_files && !o.generated_starts.empty()) {
    std::fprintf(stderr, "pirfnav-run: --generated-start is for the generated sequence: "
                 "give no FRAMES\n");
    return kExitUsage;
  }
  if (sequence_count > 1 && o.right != nullptr) {
    std::fprintf(stderr, "pirfnav-run: --right pairs one FRAMES; with several, give list "
                 "files of 'left right' pairs\n");
    return kExitUsage;
  }
  std::vector<std::unique_ptr<FileSource>> files;
  std::vector<std::unique_ptr<GeneratedSource>> generated;
  std::vector<const GeneratedSource*> generated_view;
  std::vector<int> offsets;
  SequenceChain chain;
  GroundTruth gt;
  bool have_gt = false;
  if (from_files) {
    for (int k = 0; k < sequence_count; ++k) {
      FileSourceOptions fo;
      fo.scale = o.scale;
      fo.right = o.right;
      files.push_back(std::make_unique<FileSource>());
      Status s = files.back()->Open(o.frames[k], fo);
      if (s.ok()) s = chain.Add(files.back().get(), o.frames[k]);
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-run: %s\n", s.message());
        return kExitInput;
      }
    }
  } else {
    if (o.generated_starts.empty()) o.generated_starts.push_back(0);
    sequence_count = static_cast<int>(o.generated_starts.size());
    for (int k = 0; k < sequence_count; ++k) {
      GeneratedSequenceOptions go;
      go.laps = o.generated_laps;
      go.start_place = o.generated_starts[static_cast<std::size_t>(k)];
      go.session = k;
      if (go.start_place >= go.frames_per_lap) {
        std::fprintf(stderr, "pirfnav-run: --generated-start: %d is not a place of the route "
                     "[0, %d) (or 'random')\n", go.start_place, go.frames_per_lap);
        return kExitUsage;
      }
      generated.push_back(std::make_unique<GeneratedSource>());
      Status s = generated.back()->Open(go);
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-run: generated sequence: %s\n", s.message());
        return kExitRuntime;
      }
      generated_view.push_back(generated.back().get());
      char label[96];
      std::snprintf(label, sizeof label, "GENERATED start_place=%d%s session=%d",
                    generated.back()->start_place(),
                    go.start_place == kRandomStartPlace ? " (random)" : "", k);
      s = chain.Add(generated.back().get(), label);
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-run: %s\n", s.message());
        return kExitRuntime;
      }
    }
    const GeneratedSequenceOptions& go = generated[0]->options();
    if (sequence_count == 1) {
      std::printf("input: GENERATED sequence (no FRAMES given): %d frames %dx%d, "
                  "%d per lap, %d laps, %d new-territory frames; revisits known\n",
                  generated[0]->size(), go.width, go.height, go.frames_per_lap,
                  go.laps, go.new_territory_frames);
      if (generated[0]->start_place() != 0) {
        std::printf("input: laps start at place %d of the route\n", generated[0]->start_place());
      }
    } else {
      std::printf("input: GENERATED stream (no FRAMES given): %d sequences over one world, "
                  "%d frames %dx%d, each %d per lap, %d laps, %d new-territory frames; "
                  "revisits known across sequences\n",
                  sequence_count, chain.size(), go.width, go.height, go.frames_per_lap,
                  go.laps, go.new_territory_frames);
    }
  }
  for (int k = 0; k < chain.count(); ++k) offsets.push_back(chain.offset(k));
  if (sequence_count > 1) {
    if (from_files) {
      std::printf("input: %d sequences, %d frames, one stream (numbered on; the core is not "
                  "told where one ends):\n", sequence_count, chain.size());
    }
    chain.PrintTable(stdout);
  }
  if (!from_files) {
    const double tolerance_px = generated[0]->half_view_tolerance_px();
    if (o.ground_truth.empty()) {
      // Its own ground truth, from the camera poses (across sequences too).
      Status s = AddGeneratedTruth(generated_view, offsets, tolerance_px, &gt);
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-run: generated ground truth: %s\n", s.message());
        return kExitRuntime;
      }
      have_gt = true;
    }
    if (o.write_generated_gt != nullptr) {
      std::FILE* f = std::fopen(o.write_generated_gt, "w");
      if (f == nullptr ||
          !WriteGeneratedTruthCsv(f, generated_view, offsets, tolerance_px).ok()) {
        std::fprintf(stderr, "pirfnav-run: cannot write %s\n", o.write_generated_gt);
        if (f) std::fclose(f);
        return kExitRuntime;
      }
      std::fclose(f);
    }
    if (o.write_generated != nullptr) {
      Status w = WriteGeneratedFrames(generated_view, offsets, o.write_generated);
      if (!w.ok()) {
        std::fprintf(stderr, "pirfnav-run: --write-generated: %s\n", w.message());
        return kExitRuntime;
      }
      std::printf("wrote %d GENERATED frames and ground_truth.csv to %s\n", chain.size(),
                  o.write_generated);
      return kExitOk;
    }
  }
  FrameSource* source = &chain;
  // Ground truth files: one in stream numbering, or one per sequence.
  auto load_truth = [&](const std::vector<const char*>& paths, const char* option,
                        GroundTruth* into) -> int {
    if (paths.size() != 1 && paths.size() != static_cast<std::size_t>(sequence_count)) {
      std::fprintf(stderr, "pirfnav-run: %s: give it once (stream numbering) or once per "
                   "sequence (%d), got %zu\n", option, sequence_count, paths.size());
      return kExitUsage;
    }
    for (std::size_t k = 0; k < paths.size(); ++k) {
      Status s;
      if (paths.size() == 1) {  // as it is: stream numbering
        s = into->Load(paths[k]);
      } else if (std::strcmp(paths[k], "-") != 0) {
        GroundTruth part;
        s = part.Load(paths[k]);
        const int n = static_cast<int>(k);
        if (s.ok()) s = AddShiftedTruth(part, chain.offset(n), chain.length(n), paths[k], into);
      }
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-run: %s%s\n",
                     std::strcmp(option, "--near-miss") == 0 ? "--near-miss: " : "",
                     s.message());
        return kExitInput;
      }
    }
    return -1;
  };
  if (!o.ground_truth.empty()) {
    gt = GroundTruth();
    code = load_truth(o.ground_truth, "--ground-truth", &gt);
    if (code >= 0) return code;
    have_gt = true;
  }
  GroundTruth near_miss;
  if (!o.near_miss.empty()) {
    if (!have_gt) {
      std::fprintf(stderr, "pirfnav-run: --near-miss needs ground truth (--ground-truth)\n");
      return kExitUsage;
    }
    code = load_truth(o.near_miss, "--near-miss", &near_miss);
    if (code >= 0) return code;
  }

  PirfNav core;
  FeatureStage stage;
  Status init = core.Init(config);
  if (init.ok()) init = stage.Init(config, o.threads);
  if (!init.ok()) {
    std::fprintf(stderr, "pirfnav-run: %s\n", init.message());
    return init.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitRuntime;
  }
  if (!o.quiet) {
    core.budget().Print(stderr);
    if (o.threads > 1) {
      std::fprintf(stderr, "threads: %d (%d feature workers, a frame each, beside the core)\n",
                   o.threads, stage.workers());
    } else {
      std::fprintf(stderr, "threads: 1 (one thread, frame after frame)\n");
    }
  }

  static MapFile map_file;  // 64 KiB of I/O buffer: not on the stack
  if (o.load_map != nullptr) {
    const auto t0 = std::chrono::steady_clock::now();
    Status s = map_file.Load(o.load_map, &core);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-run: --load-map %s: %s\n", o.load_map, s.message());
      return kExitMap;
    }
    const int last = core.last_frame();
    if (!o.quiet) {
      std::fprintf(stderr, "map: loaded %s (%llu bytes, %d locations, %u PIRFs, frames up to %d) "
                   "in %.1f ms\n", o.load_map,
                   static_cast<unsigned long long>(map_file.stats().bytes),
                   map_file.stats().locations, map_file.stats().pirfs, last, MsSince(t0));
    }
    if (o.range_begin < 0) {
      o.range_begin = last + 1;
      // Several sequences: the map is an earlier session, and the run goes
      // on with the sequence after it (a resume inside one needs --range).
      if (sequence_count > 1) {
        const int next = last + 1;
        if (next >= chain.size()) {
          std::fprintf(stderr, "pirfnav-run: --load-map: the map already holds frames up to %d "
                       "and the %d sequences end at frame %d: nothing to run\n",
                       last, sequence_count, chain.size() - 1);
          return kExitUsage;
        }
        const int k = chain.SequenceOf(next);
        if (chain.offset(k) != next) {
          std::fprintf(stderr, "pirfnav-run: --load-map: the map ends at frame %d, inside "
                       "sequence %d (frames %d..%d): a new session starts where a sequence "
                       "starts; to resume inside this one, give --range %d:\n",
                       last, k, chain.offset(k), chain.offset(k) + chain.length(k) - 1, next);
          return kExitUsage;
        }
        std::printf("session: the loaded map holds frames up to %d; the run goes on with "
                    "sequence %d (frames %d..%d)\n",
                    last, k, next, chain.offset(k) + chain.length(k) - 1);
      }
    } else if (o.range_begin <= last) {
      std::fprintf(stderr, "pirfnav-run: --range starts at frame %d but the map already holds "
                   "frames up to %d\n", o.range_begin, last);
      return kExitUsage;
    }
  }
  if (o.range_begin > 0) chain.SkipSequencesBefore(o.range_begin);

  std::FILE* out = nullptr;
  if (o.out != nullptr) {
    out = std::fopen(o.out, "w");
    if (out == nullptr) {
      std::fprintf(stderr, "pirfnav-run: cannot write %s: %s\n", o.out, std::strerror(errno));
      return kExitRuntime;
    }
    WriteCsvHeader(out);
  }

  std::vector<FrameResult> results;
  results.reserve(source->size() > 0 ? static_cast<std::size_t>(source->size()) : 1024);
  std::vector<int> skipped;
  std::vector<std::string> frame_names;  // by frame index, for --export-map
  Status started = stage.Start(source, std::max(o.range_begin, 0), o.range_end);
  if (!started.ok()) {
    std::fprintf(stderr, "pirfnav-run: %s\n", started.message());
    return kExitRuntime;
  }
  for (;;) {
    const FeatureSlot* frame = nullptr;
    Status s = stage.Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (frame->index < o.range_begin) continue;
    if (!frame->read.ok()) {
      skipped.push_back(frame->index);
      std::fprintf(stderr, "pirfnav-run: skipping frame %d: %s\n", frame->index,
                   frame->read.message());
      if (out) WriteSkippedRow(out, frame->index, frame->decode_ms);
      continue;
    }
    FrameResult r;
    Status p = ProcessFeatures(&core, frame->index, frame->descriptors, frame->points,
                               frame->count, frame->width, frame->verify(), frame->features,
                               frame->features_ms, &r);
    r.time.decode_ms = frame->decode_ms;
    if (!p.ok()) {
      std::fprintf(stderr, "pirfnav-run: frame %d (%s): %s\n", frame->index, frame->name,
                   p.message());
    }
    results.push_back(r);
    if (o.export_map != nullptr && frame->index >= 0) {
      frame_names.resize(std::max<std::size_t>(frame_names.size(), frame->index + 1));
      frame_names[frame->index] = frame->name;
    }
    if (out) WriteCsvRow(out, r);
    if (!o.quiet) {
      if (r.decision == Decision::kLoopClosure) {
        std::fprintf(stderr, "frame %d: loop closure with frame %d (score %.2f)\n",
                     r.frame, r.matched_frame, r.score);
      } else if (r.frame % 25 == 0) {
        std::fprintf(stderr, "frame %d/%d: %s (%s), %d locations\n", r.frame,
                     source->size(), DecisionName(r.decision), ReasonName(r.reason),
                     r.n_locations);
      }
    }
  }
  if (out) std::fclose(out);
  PrintSummary(results, skipped, have_gt ? &gt : nullptr, o.tolerance,
               !o.near_miss.empty() ? &near_miss : nullptr);
  if (sequence_count > 1 && have_gt) {
    const std::vector<JumpReport> jumps =
        ReportJumps(chain, results, gt, o.tolerance,
                    !o.near_miss.empty() ? &near_miss : nullptr, kJumpWindow);
    PrintJumps(stdout, jumps, kJumpWindow);
  }
  if (o.save_map != nullptr) {
    const auto t0 = std::chrono::steady_clock::now();
    Status s = map_file.Save(core, o.save_map);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-run: --save-map %s: %s\n", o.save_map, s.message());
      return kExitRuntime;
    }
    std::printf("map: saved %s (%llu bytes, %d locations, %u PIRFs) in %.1f ms\n", o.save_map,
                static_cast<unsigned long long>(map_file.stats().bytes),
                map_file.stats().locations, map_file.stats().pirfs, MsSince(t0));
  }
  if (o.export_map != nullptr) {
    Result<TopologicalMap> map =
        BuildTopologicalMap(NodesOfMap(core.map()), results, frame_names);
    Status s = map.ok() ? WriteMapFiles(o.export_map, map.value()) : map.status();
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-run: %s\n", s.message());
      return kExitRuntime;
    }
    std::printf("map files: %s/map.json, %s/map.dot\n", o.export_map, o.export_map);
  }
  if (o.plot != nullptr) {
    RunPlotInput in;
    in.results = &results;
    in.skipped_frames = &skipped;
    in.ground_truth = have_gt ? &gt : nullptr;
    in.tolerance = o.tolerance;
    in.tau2 = config.tau2;
    in.pirf_capacity = static_cast<std::uint32_t>(config.max_stored_pirfs);
    std::vector<std::string> written;
    Status s = WritePlotFiles(o.plot, in, &written);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-run: %s\n", s.message());
      return kExitRuntime;
    }
    std::printf("plot files:");
    for (const std::string& w : written) std::printf(" %s", w.c_str());
    std::printf("%s\n", have_gt ? "" : " (no ground truth: no precision-recall curve)");
  }
  return kExitOk;
}
