// pirfnav-places: place recognition with PIRF dictionaries (thesis ch. 3).
//
// Trains one dictionary per labelled place from FRAMES, recognises the test
// frames one by one (majority voting, eq. 3.3-3.4) and in robot mode
// (steps of n images, eqs. 3.5-3.7), then repeats both after batch PIRF
// reduction at each rate R (3.3.4.1: re-test on the training images, drop
// the lowest-scored fraction R). Prints accuracy, the confusion matrix,
// per-image confidence and the median time of one recognition.
//
// --make-labels GT writes train.csv and test.csv from a loop-closure
// ground truth (see place_labels.h for the rule).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "evaluation.h"
#include "app_args.h"
#include "place_labels.h"
#include "pirfnav/core/config.h"
#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/junction/junction_detector.h"
#include "pirfnav/places/place_recogniser.h"
#include "pirfnav/port/file_source.h"

namespace {

using namespace pirfnav;

constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInput = 3;

void PrintHelp() {
  std::printf(
      "usage: pirfnav-places FRAMES --train LABELS --test LABELS [options]\n"
      "       pirfnav-places --make-labels GT --out-dir DIR [--train-frames K]\n"
      "                      [--frames-per-place L]\n"
      "\n"
      "FRAMES  a folder or list of images (as pirfnav-run); LABELS are CSV\n"
      "        'frame,place' lines, frame = 0-based index into FRAMES.\n"
      "\n"
      "options:\n"
      "  --step N            robot-mode step: N images decided together\n"
      "                      (default 5; steps never cross a place change)\n"
      "  --reduce LIST       reduction rates R, comma separated\n"
      "                      (default 0.25,0.5,0.75; 'none' for none)\n"
      "  --quiet-images      no per-image and per-step lines\n"
      "  --timing-repeats K  time each single-image recognition K times after\n"
      "                      an untimed one; the median is over all (default 5)\n"
      "  --profile NAME      starting parameters: thesis (default) or realtime\n"
      "  --config FILE       'name = value' lines for any parameter\n"
      "  --scale S           resize frames by S in (0,1] (default 1)\n"
      "  --threads N         OpenCV threads (default 1)\n"
      "  --help              this text\n"
      "make-labels:\n"
      "  --make-labels GT    ground truth (as pirfnav-run --ground-truth)\n"
      "  --out-dir DIR       writes DIR/train.csv and DIR/test.csv\n"
      "  --train-frames K    frames [0,K) are the training traverse (default:\n"
      "                      the first frame with a reference)\n"
      "  --frames-per-place L  training frames per place (default 5)\n"
      "  --partition P       fixed (default: --frames-per-place) or junctions:\n"
      "                      cut the training frames at detected junctions\n"
      "                      (thesis 3.4; needs FRAMES in colour, panoramic,\n"
      "                      road at the bottom: docs/junctions.md)\n"
      "\n"
      "parameters: --NAME VALUE for any field of pirfnav-run --help; the\n"
      "place_* fields are this program's (docs/places.md).\n"
      "exit codes: 0 ok; 1 runtime failure; 2 bad command line or parameter;\n"
      "3 input unreadable (FRAMES, LABELS, GT, config).\n");
}

struct Options {
  const char* frames = nullptr;
  const char* train = nullptr;
  const char* test = nullptr;
  const char* make_labels = nullptr;
  const char* out_dir = nullptr;
  int train_frames = -1;
  int frames_per_place = 5;
  bool partition_junctions = false;
  int step = 5;
  int threads = 1;
  int timing_repeats = 5;
  double scale = 1.0;
  bool quiet_images = false;
  std::vector<double> rates = {0.25, 0.5, 0.75};
};

bool ParseRates(const char* s, std::vector<double>* out) {
  out->clear();
  if (!std::strcmp(s, "none")) return true;
  while (*s) {
    char* end = nullptr;
    const double r = std::strtod(s, &end);
    if (end == s || !(r >= 0.0 && r <= 1.0)) return false;
    out->push_back(r);
    s = end;
    if (*s == ',') ++s;
    else if (*s != '\0') return false;
  }
  return true;
}

// Returns -1 to continue, or an exit code.
int ParseArgs(int argc, char** argv, Options* o, Config* config) {
  const AppFlag flags[] = {{"--quiet-images", &o->quiet_images}};
  AppArgsSpec spec;
  spec.app = "pirfnav-places";
  spec.default_profile = "thesis";
  spec.print_help = [](std::FILE*) { PrintHelp(); };
  spec.flags = flags;
  spec.flag_count = 1;
  spec.positional = &o->frames;
  constexpr int kMax = 1000000000;
  const ArgsOutcome outcome = WalkAppArgs(spec, argc, argv, config,
                                          [o](const char* a, const char* v) {
    auto take = [](bool ok) { return ok ? ArgUse::kTaken : ArgUse::kBadValue; };
    if (!std::strcmp(a, "--train")) o->train = v;
    else if (!std::strcmp(a, "--test")) o->test = v;
    else if (!std::strcmp(a, "--make-labels")) o->make_labels = v;
    else if (!std::strcmp(a, "--out-dir")) o->out_dir = v;
    else if (!std::strcmp(a, "--train-frames")) return take(ParseIntArg(v, 0, kMax, &o->train_frames));
    else if (!std::strcmp(a, "--frames-per-place")) return take(ParseIntArg(v, 0, kMax, &o->frames_per_place));
    else if (!std::strcmp(a, "--partition")) {
      if (!std::strcmp(v, "junctions")) o->partition_junctions = true;
      else if (!std::strcmp(v, "fixed")) o->partition_junctions = false;
      else return ArgUse::kBadValue;
    }
    else if (!std::strcmp(a, "--step")) return take(ParseIntArg(v, 2, kMax, &o->step));
    else if (!std::strcmp(a, "--threads")) return take(ParseIntArg(v, 1, 64, &o->threads));
    else if (!std::strcmp(a, "--timing-repeats")) return take(ParseIntArg(v, 1, kMax, &o->timing_repeats));
    else if (!std::strcmp(a, "--reduce")) return take(ParseRates(v, &o->rates));
    else if (!std::strcmp(a, "--scale")) return take(ParseDoubleArg(v, 1e-6, 1.0, &o->scale));
    else return ArgUse::kUnknown;
    return ArgUse::kTaken;
  });
  switch (outcome) {
    case ArgsOutcome::kContinue: return -1;
    case ArgsOutcome::kHelpShown: return kExitOk;
    case ArgsOutcome::kUsageError: return kExitUsage;
    case ArgsOutcome::kConfigMissing: return kExitInput;
  }
  return kExitUsage;
}

// Thesis 3.4: the training frames [0, train_frames) cut into places at
// detected junctions (PartitionAtJunctions). The detector is sized from
// the first frame; a frame that cannot be read or detected counts as no
// junction (and is reported).
int JunctionPartition(const Options& o, int train_frames, std::vector<int>* place_of,
                      int* junction_frames) {
  if (o.frames == nullptr) {
    std::fprintf(stderr, "pirfnav-places: --partition junctions needs FRAMES\n");
    return kExitUsage;
  }
  if (train_frames < 2) {
    std::fprintf(stderr, "pirfnav-places: need at least 2 training frames (got %d; "
                 "see --train-frames)\n", train_frames);
    return kExitUsage;
  }
  FileSource files;
  FileSourceOptions fo;
  fo.colour = true;
  Status s = files.Open(o.frames, fo);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return kExitInput;
  }
  if (files.size() < train_frames) {
    std::fprintf(stderr, "pirfnav-places: %d training frames, FRAMES has %d\n", train_frames,
                 files.size());
    return kExitInput;
  }
  JunctionDetector detector;
  std::vector<bool> junction(static_cast<std::size_t>(train_frames), false);
  *junction_frames = 0;
  for (int i = 0; i < train_frames; ++i) {
    Frame frame;
    s = files.Next(&frame);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-places: frame %d: %s (no junction)\n", frame.index, s.message());
      continue;
    }
    const RgbImageView rgb = files.rgb();
    if (rgb.empty()) {
      std::fprintf(stderr, "pirfnav-places: frame %d (%s) has no colour: --partition "
                   "junctions needs colour frames\n", frame.index, frame.name);
      return kExitInput;
    }
    if (detector.memory_bytes() == 0) {
      JunctionOptions jo;
      jo.max_width = rgb.width;
      jo.max_height = rgb.height;
      s = detector.Init(jo);
      if (!s.ok()) {
        std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
        return kExitRuntime;
      }
    }
    JunctionResult r;
    s = detector.Detect(rgb, &r);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-places: frame %d: %s (no junction)\n", frame.index, s.message());
      continue;
    }
    junction[static_cast<std::size_t>(i)] = r.junction;
    *junction_frames += r.junction ? 1 : 0;
  }
  *place_of = PartitionAtJunctions(junction, 2);
  return kExitOk;
}

int MakeLabels(const Options& o) {
  if (o.out_dir == nullptr) {
    std::fprintf(stderr, "pirfnav-places: --make-labels needs --out-dir\n");
    return kExitUsage;
  }
  GroundTruth gt;
  Status s = gt.Load(o.make_labels);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return kExitInput;
  }
  int train_frames = o.train_frames;
  for (int q = 0; train_frames < 0 && q <= gt.max_frame(); ++q) {
    if (gt.has_references(q)) train_frames = q;
  }
  std::vector<LabelledFrame> train, test;
  char comment[256];
  if (o.partition_junctions) {
    std::vector<int> place_of;
    int junction_frames = 0;
    const int code = JunctionPartition(o, train_frames, &place_of, &junction_frames);
    if (code != kExitOk) return code;
    s = LabelsFromPartition(gt, place_of, &train, &test);
    std::snprintf(comment, sizeof comment,
                  "from %s: frames 0..%d cut at detected junctions (%d junction frames, "
                  "%d places)", o.make_labels, train_frames - 1, junction_frames,
                  place_of.empty() ? 0 : place_of.back() + 1);
  } else {
    s = LabelsFromGroundTruth(gt, train_frames, o.frames_per_place, &train, &test);
    std::snprintf(comment, sizeof comment,
                  "from %s: frames 0..%d, %d frames per place", o.make_labels,
                  train_frames - 1, o.frames_per_place);
  }
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return kExitUsage;
  }
  const std::string train_path = std::string(o.out_dir) + "/train.csv";
  const std::string test_path = std::string(o.out_dir) + "/test.csv";
  s = WriteLabels(train_path.c_str(), train, comment);
  if (s.ok()) {
    std::snprintf(comment, sizeof comment,
                  "from %s: frames >= %d with a reference in 0..%d; place = "
                  "majority of the references' places", o.make_labels,
                  train_frames, train_frames - 1);
    s = WriteLabels(test_path.c_str(), test, comment);
  }
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return kExitRuntime;
  }
  std::printf("wrote %s (%zu frames, places 0..%s) and %s (%zu frames)\n",
              train_path.c_str(), train.size(), train.back().place.c_str(),
              test_path.c_str(), test.size());
  return kExitOk;
}

// SIFT of every labelled frame, read once (the app, not the core, holds
// them: the batch re-test needs the training images again).
struct FrameFeatures {
  std::vector<Descriptor> descriptors;
  bool ok = false;
};

int ExtractAll(const Options& o, const Config& config, int max_frame,
               std::vector<FrameFeatures>* out, double* median_sift_ms) {
  FileSource files;
  FileSourceOptions fo;
  fo.scale = o.scale;
  Status s = files.Open(o.frames, fo);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return kExitInput;
  }
  if (files.size() <= max_frame) {
    std::fprintf(stderr, "pirfnav-places: labels name frame %d, FRAMES has %d\n",
                 max_frame, files.size());
    return kExitInput;
  }
  SiftExtractor sift;
  s = sift.Init(config);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return kExitRuntime;
  }
  out->assign(static_cast<std::size_t>(max_frame) + 1, FrameFeatures{});
  std::vector<Descriptor> buffer(static_cast<std::size_t>(config.max_keypoints));
  std::vector<double> ms;
  for (;;) {
    Frame frame;
    s = files.Next(&frame);
    if (s.code() == StatusCode::kOutOfRange || frame.index > max_frame) break;
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-places: skipping frame %d: %s\n", frame.index, s.message());
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    Result<int> n = sift.Extract(frame.image, buffer.data());
    ms.push_back(std::chrono::duration<double, std::milli>(
                     std::chrono::steady_clock::now() - t0).count());
    if (!n.ok()) {
      std::fprintf(stderr, "pirfnav-places: frame %d: %s\n", frame.index, n.status().message());
      continue;
    }
    FrameFeatures& f = (*out)[static_cast<std::size_t>(frame.index)];
    f.descriptors.assign(buffer.begin(), buffer.begin() + n.value());
    f.ok = true;
  }
  *median_sift_ms = Median(ms);
  return kExitOk;
}

// Training places in order of first appearance; a place's images are its
// frames in frame order.
struct Places {
  std::vector<std::string> names;
  std::map<std::string, int> id;
  std::vector<std::vector<int>> frames;  // per place
};

Places GroupPlaces(const std::vector<LabelledFrame>& train) {
  Places p;
  for (const LabelledFrame& l : train) {
    auto it = p.id.find(l.place);
    if (it == p.id.end()) {
      it = p.id.emplace(l.place, static_cast<int>(p.names.size())).first;
      p.names.push_back(l.place);
      p.frames.emplace_back();
    }
    p.frames[static_cast<std::size_t>(it->second)].push_back(l.frame);
  }
  return p;
}

const Descriptor* Data(const FrameFeatures& f) { return f.descriptors.data(); }
int Count(const FrameFeatures& f) { return static_cast<int>(f.descriptors.size()); }

Status Train(PlaceRecogniser* rec, const Places& places,
             const std::vector<FrameFeatures>& features, bool verbose) {
  rec->Reset();
  for (std::size_t p = 0; p < places.frames.size(); ++p) {
    PIRFNAV_TRY(rec->BeginPlace());
    for (int f : places.frames[p]) {
      PIRFNAV_TRY(rec->AddPlaceImage(Data(features[f]), Count(features[f])));
    }
    Result<int> id = rec->EndPlace();
    if (!id.ok()) {
      return Status::Error(id.status().code(), "place %s: %s",
                           places.names[p].c_str(), id.status().message());
    }
    if (verbose) {
      std::printf("  place %s: %zu images, %u PIRFs\n", places.names[p].c_str(),
                  places.frames[p].size(), rec->store().place_size(id.value()));
    }
  }
  return Status::Ok();
}

struct RunFigures {
  double rate = 0.0;
  std::uint32_t pirfs = 0;
  int single_correct = 0, single_total = 0;
  int steps_correct = 0, steps_total = 0, new_places = 0;
  int step_images_correct = 0, step_images_total = 0;
  double median_ms = 0.0;
  double median_step_ms = 0.0;
};

std::string Name(const Places& places, int id) {
  if (id < 0) return "-";
  if (id < static_cast<int>(places.names.size())) return places.names[static_cast<std::size_t>(id)];
  std::string name = "new";
  name += std::to_string(id - static_cast<int>(places.names.size()));
  return name;
}

int TrueId(const Places& places, const std::string& name) {
  auto it = places.id.find(name);
  return it == places.id.end() ? -1 : it->second;
}

Status SingleImage(PlaceRecogniser* rec, const Places& places,
                   const std::vector<LabelledFrame>& test,
                   const std::vector<FrameFeatures>& features, bool print_images,
                   int timing_repeats, RunFigures* fig) {
  const int n_places = static_cast<int>(places.names.size());
  // rows: true place (last row: not a training place); columns: recognised
  // place (last column: none).
  std::vector<std::vector<int>> confusion(static_cast<std::size_t>(n_places) + 1,
                                          std::vector<int>(static_cast<std::size_t>(n_places) + 1));
  std::vector<double> ms;
  if (print_images) std::printf("  frame true recognised confidence S_win S_others ms\n");
  for (const LabelledFrame& l : test) {
    const FrameFeatures& f = features[static_cast<std::size_t>(l.frame)];
    ImageRecognition r;
    // Recognise has no side effect: a first untimed call warms the caches,
    // then it is timed timing_repeats times so that one time slice lost to
    // another process does not decide the median.
    for (int k = 0; k <= timing_repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      PIRFNAV_TRY(rec->Recognise(Data(f), Count(f), &r));
      if (k == 0) continue;
      ms.push_back(std::chrono::duration<double, std::milli>(
                       std::chrono::steady_clock::now() - t0).count());
    }
    const int truth = TrueId(places, l.place);
    fig->single_correct += r.place >= 0 && r.place == truth;
    ++fig->single_total;
    ++confusion[truth < 0 ? n_places : truth][r.place < 0 ? n_places : r.place];
    if (print_images) {
      std::printf("  %5d %4s %10s %10.3f %5d %8d %.2f\n", l.frame, l.place.c_str(),
                  Name(places, r.place).c_str(), r.confidence, r.votes,
                  r.other_votes, ms.back());
    }
  }
  fig->median_ms = Median(ms);
  std::printf("  single image: %d/%d correct (%.1f %%), median %.2f ms per recognition\n",
              fig->single_correct, fig->single_total,
              fig->single_total ? 100.0 * fig->single_correct / fig->single_total : 0.0,
              fig->median_ms);
  std::printf("  confusion (rows: true place, columns: recognised; '-' none)\n      ");
  for (int c = 0; c <= n_places; ++c) std::printf(" %4s", c < n_places ? places.names[c].c_str() : "-");
  std::printf("\n");
  for (int t = 0; t <= n_places; ++t) {
    int row = 0;
    for (int c = 0; c <= n_places; ++c) row += confusion[t][c];
    if (t == n_places && row == 0) break;
    std::printf("  %4s", t < n_places ? places.names[t].c_str() : "?");
    for (int c = 0; c <= n_places; ++c) std::printf(" %4d", confusion[t][c]);
    std::printf("\n");
  }
  return Status::Ok();
}

Status RobotMode(PlaceRecogniser* rec, const Places& places,
                 const std::vector<LabelledFrame>& test,
                 const std::vector<FrameFeatures>& features, int step,
                 bool print_steps, RunFigures* fig) {
  const std::vector<std::vector<int>> steps = CutSteps(test, step);
  std::vector<double> ms;
  if (print_steps) std::printf("  step frames true p* images r* decision\n");
  for (const std::vector<int>& s : steps) {
    const auto t0 = std::chrono::steady_clock::now();
    PIRFNAV_TRY(rec->BeginStep());
    for (int i : s) {
      const FrameFeatures& f = features[static_cast<std::size_t>(test[i].frame)];
      ImageRecognition r;
      PIRFNAV_TRY(rec->AddStepImage(Data(f), Count(f), &r));
    }
    StepDecision d;
    Status end = rec->EndStep(&d);
    ms.push_back(std::chrono::duration<double, std::milli>(
                     std::chrono::steady_clock::now() - t0).count() / static_cast<double>(s.size()));
    const std::string& truth = test[s.front()].place;
    const bool correct = end.ok() && d.recognised && Name(places, d.reliability.place) == truth;
    fig->steps_correct += correct;
    ++fig->steps_total;
    fig->step_images_correct += correct ? static_cast<int>(s.size()) : 0;
    fig->step_images_total += static_cast<int>(s.size());
    fig->new_places += d.new_place >= 0;
    if (print_steps) {
      const char* what = !end.ok() ? end.message()
                         : d.recognised ? "recognised"
                         : d.new_place >= 0 ? "new place"
                         : "new place, no PIRF (not added)";
      std::string added = d.new_place >= 0 ? Name(places, d.new_place) : "";
      if (d.reduced > 0) {
        added += " (online reduction dropped ";
        added += std::to_string(d.reduced);
        added += " PIRFs first)";
      }
      std::printf("  %4zu %d-%d %4s %4s %d/%d %.3f %s %s\n", &s - steps.data(),
                  test[s.front()].frame, test[s.back()].frame, truth.c_str(),
                  Name(places, d.reliability.place).c_str(), d.reliability.images,
                  d.n_images, d.reliability.score, what,
                  added.c_str());
    }
    if (!end.ok() && end.code() == StatusCode::kResourceExhausted) return end;
  }
  fig->median_step_ms = Median(ms);
  std::printf("  robot mode (steps of %d): %d/%d steps correct (%.1f %%), %d/%d "
              "images in correct steps, %d new places, median %.2f ms per image\n",
              step, fig->steps_correct, fig->steps_total,
              fig->steps_total ? 100.0 * fig->steps_correct / fig->steps_total : 0.0,
              fig->step_images_correct, fig->step_images_total, fig->new_places,
              fig->median_step_ms);
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  Config config;
  int code = ParseArgs(argc, argv, &o, &config);
  if (code >= 0) return code;
  if (o.make_labels != nullptr) return MakeLabels(o);
  Status valid = Validate(config);
  if (!valid.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", valid.message());
    return kExitUsage;
  }
  if (o.frames == nullptr || o.train == nullptr || o.test == nullptr) {
    std::fprintf(stderr, "pirfnav-places: needs FRAMES, --train and --test (see --help)\n");
    return kExitUsage;
  }
  SetFeatureThreads(o.threads);
  RetainFeatureWorkingMemory();  // see its header: no per-frame page faults
  std::vector<LabelledFrame> train, test;
  for (auto [path, labels] : {std::pair{o.train, &train}, std::pair{o.test, &test}}) {
    Status s = LoadLabels(path, labels);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
      return kExitInput;
    }
  }
  if (train.empty() || test.empty()) {
    std::fprintf(stderr, "pirfnav-places: empty labels (train %zu, test %zu)\n",
                 train.size(), test.size());
    return kExitInput;
  }
  const int max_frame = std::max(train.back().frame, test.back().frame);
  std::vector<FrameFeatures> features;
  double sift_ms = 0.0;
  code = ExtractAll(o, config, max_frame, &features, &sift_ms);
  if (code != kExitOk) return code;
  // A frame that could not be read has no descriptors: it still votes
  // (for nothing) and still trains (breaking its place's chains).
  const Places places = GroupPlaces(train);

  PlaceRecogniser rec;
  Status s = rec.Init(config);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
    return s.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitRuntime;
  }
  std::printf("input: %zu training frames in %zu places, %zu test frames; SIFT "
              "median %.1f ms/frame; core memory %zu B (%.1f MiB)\n",
              train.size(), places.names.size(), test.size(), sift_ms, rec.bytes(),
              static_cast<double>(rec.bytes()) / (1024.0 * 1024.0));

  std::vector<double> rates = {0.0};
  rates.insert(rates.end(), o.rates.begin(), o.rates.end());
  std::vector<RunFigures> table;
  for (double rate : rates) {
    RunFigures fig;
    fig.rate = rate;
    std::printf("\n== R = %.2f%s\n", rate, rate > 0.0 ? " (batch reduction after a re-test on the training images)" : " (no reduction)");
    s = Train(&rec, places, features, rate == 0.0);
    if (s.ok() && rate > 0.0) {
      for (const LabelledFrame& l : train) {
        const FrameFeatures& f = features[static_cast<std::size_t>(l.frame)];
        ImageRecognition r;
        s = rec.ScoreImage(Data(f), Count(f), TrueId(places, l.place), &r);
        if (!s.ok()) break;
      }
      if (s.ok()) {
        const std::uint32_t before = rec.store().total_pirfs();
        Result<std::uint32_t> dropped = rec.Reduce(rate);
        s = dropped.status();
        if (s.ok()) std::printf("  reduction: %u of %u PIRFs dropped\n", dropped.value(), before);
      }
    }
    if (s.ok()) {
      fig.pirfs = rec.store().total_pirfs();
      std::printf("  dictionaries: %d places, %u PIRFs\n", rec.store().places(), fig.pirfs);
      s = SingleImage(&rec, places, test, features, !o.quiet_images, o.timing_repeats, &fig);
    }
    if (s.ok()) s = RobotMode(&rec, places, test, features, o.step, !o.quiet_images, &fig);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-places: %s\n", s.message());
      return kExitRuntime;
    }
    table.push_back(fig);
  }
  std::printf("\n| R | PIRFs | single-image accuracy | robot-mode accuracy (steps of %d) | new places | median ms / recognition |\n"
              "|---|---|---|---|---|---|\n", o.step);
  for (const RunFigures& f : table) {
    std::printf("| %.2f | %u | %d/%d = %.1f %% | %d/%d = %.1f %% | %d | %.2f |\n", f.rate,
                f.pirfs, f.single_correct, f.single_total,
                f.single_total ? 100.0 * f.single_correct / f.single_total : 0.0,
                f.steps_correct, f.steps_total,
                f.steps_total ? 100.0 * f.steps_correct / f.steps_total : 0.0,
                f.new_places, f.median_ms);
  }
  return kExitOk;
}
