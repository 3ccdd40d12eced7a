// pirfnav-onboard's parts, without SIFT or a camera: JSON lines, the
// latency window, backoff, option parsing, the paced source, and the loop
// (events, health, camera lost/back, stop flag, bad source frames).
#include <doctest/doctest.h>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "json_line.h"
#include "json_mini.h"
#include "latency_window.h"
#include "onboard_loop.h"
#include "onboard_options.h"
#include "paced_source.h"
#include "test_util.h"

using namespace pirfnav;
using namespace onboard_test;

// ------------------------------------------------------------------ JsonLine

TEST_CASE("JsonLine: fields in order, numbers, nested object, newline") {
  JsonLine j("memory");
  j.Int("a", -3).UInt("b", 18446744073709551615ull).Num("c", 1.23456, 2).Bool("d", true);
  j.BeginObject("core").UInt("x", 1).UInt("y", 2).EndObject().Str("s", "ok");
  const std::string line = j.Finish();
  CHECK(line ==
        "{\"event\":\"memory\",\"a\":-3,\"b\":18446744073709551615,\"c\":1.23,\"d\":true,"
        "\"core\":{\"x\":1,\"y\":2},\"s\":\"ok\"}\n");
  CHECK_FALSE(j.truncated());
  const json_mini::Value v = json_mini::Parse(line);
  CHECK(v.at("core").number("y") == 2);
}

TEST_CASE("JsonLine: strings are escaped, non-finite numbers are null") {
  JsonLine j("bad_frame");
  j.Str("message", "a \"quoted\" \\ path\nwith\ttabs and \x01 control");
  j.Num("nan", std::nan(""), 3).Num("inf", 1.0 / 0.0, 3).Num("big", 1e300, 3);
  const std::string line = j.Finish();
  const json_mini::Value v = json_mini::Parse(line);
  CHECK(v.string("message") == "a \"quoted\" \\ path\nwith\ttabs and \x01 control");
  CHECK(v.at("nan").type == json_mini::Value::kNull);
  CHECK(v.at("inf").type == json_mini::Value::kNull);
  CHECK(v.number("big") == doctest::Approx(1e300));
}

TEST_CASE("JsonLine: too many fields or a huge string still gives valid JSON, marked truncated") {
  const std::string huge(5000, 'x');
  JsonLine a("x");
  a.Str("message", huge.c_str()).Int("after", 1);
  std::string line = a.Finish();
  CHECK(a.truncated());
  CHECK(line.size() <= JsonLine::kCapacity);
  json_mini::Value v = json_mini::Parse(line);
  CHECK(v.at("truncated").b);
  CHECK(v.string("message").size() > 500);

  JsonLine b("y");
  b.BeginObject("o");
  for (int i = 0; i < 200; ++i) b.Int("field_with_a_long_name", i);  // duplicates: cut early
  line = b.Finish();
  CHECK(b.truncated());
  CHECK(line.back() == '\n');
  // Duplicate keys are what json_mini refuses; count the braces instead.
  int depth = 0, min_depth = 0;
  for (char c : line) {
    depth += c == '{' ? 1 : c == '}' ? -1 : 0;
    min_depth = depth < min_depth ? depth : min_depth;
  }
  CHECK(depth == 0);
  CHECK(min_depth == 0);

  // Escapes are never cut in half.
  const std::string quotes(3000, '"');
  JsonLine c("z");
  c.Str("q", quotes.c_str());
  v = json_mini::Parse(c.Finish());
  CHECK(v.string("q").find_first_not_of('"') == std::string::npos);
}

TEST_CASE("JsonLine: Finish twice returns the same line") {
  JsonLine j("e");
  j.Int("n", 1);
  const std::string first = j.Finish();
  j.Int("m", 2);
  CHECK(std::string(j.Finish()) == first);
}

// ------------------------------------------------------------ LatencyWindow

TEST_CASE("LatencyWindow: nearest-rank percentiles, then only the last 1024") {
  LatencyWindow w;
  CHECK(w.Percentile(50) == 0.0);
  for (int i = 1; i <= 100; ++i) w.Add(i);
  CHECK(w.count() == 100);
  CHECK(w.Percentile(50) == 50.0);
  CHECK(w.Percentile(99) == 99.0);
  CHECK(w.Percentile(100) == 100.0);
  CHECK(w.Percentile(1) == 1.0);
  for (int i = 0; i < LatencyWindow::kCapacity; ++i) w.Add(1000.0);
  CHECK(w.count() == LatencyWindow::kCapacity);
  CHECK(w.Percentile(1) == 1000.0);  // the early samples are gone
  w.Add(5.0);
  CHECK(w.Percentile(0.01) == 5.0);
}

// ------------------------------------------------------------------ Backoff

TEST_CASE("Backoff: 0.5 s doubling to 5 s, Reset starts over") {
  Backoff b(0.5, 5.0);
  const double expect[] = {0.5, 1.0, 2.0, 4.0, 5.0, 5.0, 5.0};
  for (double e : expect) CHECK(b.Next() == e);
  b.Reset();
  CHECK(b.Next() == 0.5);
}

// ------------------------------------------------------------------ options

TEST_CASE("source specs") {
  SourceSpec s;
  REQUIRE(ParseSourceSpec("file:/data/frames", &s).ok());
  CHECK(s.kind == SourceKind::kFile);
  CHECK(std::string(s.arg) == "/data/frames");
  REQUIRE(ParseSourceSpec("generated", &s).ok());
  CHECK(s.kind == SourceKind::kGenerated);
  CHECK(s.laps == 2);
  REQUIRE(ParseSourceSpec("generated:170", &s).ok());
  CHECK(s.laps == 170);
  REQUIRE(ParseSourceSpec("v4l2:/dev/video0", &s).ok());
  CHECK(s.kind == SourceKind::kV4l2);
  CHECK(std::string(s.arg) == "/dev/video0");
  REQUIRE(ParseSourceSpec("libcamera", &s).ok());
  CHECK(s.kind == SourceKind::kLibcamera);
  CHECK(std::string(s.arg).empty());
  REQUIRE(ParseSourceSpec("libcamera:1", &s).ok());
  CHECK(std::string(s.arg) == "1");
  for (const char* bad : {"", "file:", "generated:0", "generated:x", "generated:-2", "v4l2:",
                          "webcam", "FILE:/x", "generated:1.5"}) {
    CHECK_MESSAGE(ParseSourceSpec(bad, &s).code() == StatusCode::kInvalidArgument, bad);
  }
}

namespace {
int Parse(std::vector<const char*> args, OnboardOptions* o, Config* c) {
  args.insert(args.begin(), "pirfnav-onboard");
  std::FILE* err = std::tmpfile();
  const int code = ParseOnboardArgs(static_cast<int>(args.size()),
                                    const_cast<char**>(args.data()), o, c, err);
  std::fclose(err);
  return code;
}
}  // namespace

TEST_CASE("arguments: a full valid line, and --PARAM sets config fields") {
  OnboardOptions o;
  Config c;
  CHECK(Parse({"--source", "generated:3", "--max-frames", "300", "--fps", "12.5",
               "--health-seconds", "2", "--width", "320", "--height", "240", "--tau2", "2.5",
               "--threads", "2"},
              &o, &c) == -1);
  CHECK(o.have_source);
  CHECK(o.source.laps == 3);
  CHECK(o.max_frames == 300);
  CHECK(o.fps == 12.5);
  CHECK(o.health_seconds == 2.0);
  CHECK(o.width == 320);
  CHECK(o.height == 240);
  CHECK(o.threads == 2);
  CHECK(c.tau2 == 2.5);
}

TEST_CASE("arguments: every mistake is a usage error (2)") {
  const std::vector<std::vector<const char*>> bad = {
      {},                                                    // no --source
      {"--source"},                                          // no value
      {"--source", "nope"},
      {"--source", "generated", "--fps", "0"},
      {"--source", "generated", "--fps", "abc"},
      {"--source", "generated", "--fps", "2000"},
      {"--source", "generated", "--max-frames", "-1"},
      {"--source", "generated", "--health-seconds", "-1"},
      {"--source", "generated", "--width", "8"},
      {"--source", "generated", "--tau2", "abc"},            // config: not a number
      {"--source", "generated", "--window_max", "1"},        // config: out of range
      {"--source", "generated", "--no_such_param", "3"},     // config: unknown
      {"--source", "generated", "--config", "/nonexistent/x.cfg"},
      {"--source", "generated", "stray"},
      {"--source", "file:/tmp", "--width", "320"},           // not for files
      {"--source", "generated", "--max-width", "320"},       // files only
      {"--source", "libcamera", "--fps", "30"},
      {"--source", "libcamera", "--buffers", "2"},
      {"--source", "v4l2:/dev/video0", "--fps", "7.5"},
  };
  for (const auto& args : bad) {
    OnboardOptions o;
    Config c;
    std::string text;
    for (const char* a : args) text += std::string(a) + " ";
    CHECK_MESSAGE(Parse(args, &o, &c) == kExitUsage, text);
  }
}

TEST_CASE("arguments: --config is read first, --PARAM overrides it") {
  char path[] = "/tmp/onboard-cfg-XXXXXX";
  const int fd = mkstemp(path);
  REQUIRE(fd >= 0);
  const char text[] = "# test\ntau2 = 2.0\nomega = 4\n";
  REQUIRE(write(fd, text, sizeof text - 1) == static_cast<ssize_t>(sizeof text - 1));
  close(fd);
  OnboardOptions o;
  Config c;
  CHECK(Parse({"--tau2", "5", "--source", "generated", "--config", path}, &o, &c) == -1);
  CHECK(c.tau2 == 5.0);
  CHECK(c.omega == 4);
  unlink(path);
}

// ------------------------------------------------------------- PacedSource

namespace {
GeneratedSequenceOptions SmallGenerated(int laps) {
  GeneratedSequenceOptions o;
  o.width = 64;
  o.height = 48;
  o.step_px = 8;
  o.laps = laps;
  return o;
}
}  // namespace

TEST_CASE("PacedSource: a fast consumer gets every frame, in order, then the end") {
  GeneratedSource gen;
  REQUIRE(gen.Open(SmallGenerated(1)).ok());  // 130 frames
  PacedSource paced;
  // 20 ms a frame (2.6 s in all): a consumer that is descheduled for a few
  // ms on a loaded CI machine (ctest -j2 on 2 cores) must still not drop.
  REQUIRE(paced.Start(&gen, 50.0, 64, 48, 200).ok());
  CHECK(paced.buffer_bytes() == 3u * 64 * 48);
  int expected = 0;
  std::vector<std::uint8_t> last_pixels;
  for (;;) {
    Frame f;
    const Status s = paced.Next(&f);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (s.code() == StatusCode::kUnavailable) continue;
    REQUIRE(s.ok());
    CHECK(f.image.width == 64);
    CHECK(f.image.height == 48);
    CHECK(f.index >= expected);  // a rare drop on a loaded machine is allowed
    expected = f.index + 1;
    if (f.index == 129) last_pixels.assign(f.image.data, f.image.data + 64 * 48);
  }
  CHECK(expected == 130);  // the last frame always arrives
  CHECK(paced.published() == 130);
  CHECK(paced.dropped() < 10);
  // Content: the copy equals the generated frame.
  GeneratedSource gen2;
  REQUIRE(gen2.Open(SmallGenerated(1)).ok());
  std::vector<std::uint8_t> want(64 * 48);
  REQUIRE(gen2.RenderTo(129, GrayImageSpan{want.data(), 64, 48, 64}).ok());
  CHECK(last_pixels == want);
  paced.Stop();
}

TEST_CASE("PacedSource: a slow consumer gets the newest frame and the rest are counted as dropped") {
  GeneratedSource gen;
  REQUIRE(gen.Open(SmallGenerated(1)).ok());
  PacedSource paced;
  REQUIRE(paced.Start(&gen, 500.0, 64, 48, 200).ok());  // 2 ms a frame
  int taken = 0, last = -1;
  for (;;) {
    Frame f;
    const Status s = paced.Next(&f);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (!s.ok()) continue;
    CHECK(f.index > last);
    last = f.index;
    ++taken;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // "processing"
  }
  CHECK(last == 129);
  CHECK(paced.dropped() > 50);
  CHECK(paced.published() == 130);
  CHECK(static_cast<std::uint64_t>(taken) + paced.dropped() == 130);
}

TEST_CASE("PacedSource: a frame larger than the buffers is a named bad frame, not an overflow") {
  GeneratedSource gen;
  REQUIRE(gen.Open(SmallGenerated(1)).ok());
  PacedSource paced;
  REQUIRE(paced.Start(&gen, 200.0, 32, 32, 200).ok());
  Frame f;
  Status s = paced.Next(&f);
  while (s.code() == StatusCode::kUnavailable) s = paced.Next(&f);
  CHECK(s.code() == StatusCode::kResourceExhausted);
  CHECK(std::strstr(s.message(), "larger than") != nullptr);
  CHECK(f.index >= 0);
  paced.Stop();
}

TEST_CASE("PacedSource: bad rate refused, Stop is prompt at a slow rate") {
  GeneratedSource gen;
  REQUIRE(gen.Open(SmallGenerated(1)).ok());
  PacedSource paced;
  CHECK(paced.Start(&gen, 0.0, 64, 48, 200).code() == StatusCode::kInvalidArgument);
  CHECK(paced.Start(&gen, 5000.0, 64, 48, 200).code() == StatusCode::kInvalidArgument);
  REQUIRE(paced.Start(&gen, 0.1, 64, 48, 50).ok());  // one frame per 10 s
  Frame f;
  (void)paced.Next(&f);
  const auto t0 = std::chrono::steady_clock::now();
  paced.Stop();
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(500));
}

// --------------------------------------------------------------- the loop

namespace {
// Raises the stop flag (as the signal handler does) at one frame.
class StoppingProcessor final : public FrameProcessor {
 public:
  StoppingProcessor(volatile std::sig_atomic_t* stop, int at) : stop_(stop), at_(at) {}
  Status Process(int frame_index, const FeatureSlot&, FrameResult* r) override {
    *r = FrameResult{};
    r->frame = frame_index;
    r->decision = Decision::kNewPlace;
    if (frame_index == at_) *stop_ = 1;
    ++calls;
    return Status::Ok();
  }
  StoreFill fill() const override { return {}; }
  int calls = 0;

 private:
  volatile std::sig_atomic_t* stop_;
  int at_;
};
}  // namespace

TEST_CASE("loop: a signal with 2 feature workers decides every frame already read, then stops") {
  GeneratedSource gen;
  REQUIRE(gen.Open(SmallGenerated(1)).ok());
  static NoFeatures none;
  FeatureStage stage;
  Config config;
  config.max_keypoints = 16;
  REQUIRE(stage.Init(config, 2, &none).ok());
  volatile std::sig_atomic_t stop = 0;
  StoppingProcessor proc(&stop, 10);
  std::FILE* out = std::tmpfile();
  LoopSettings settings;
  settings.health_seconds = 0;
  settings.threads = 2;
  OnboardLoop loop(&proc, &stage, &gen, nullptr, out, settings);
  CHECK(loop.Run(&stop) == kExitOk);
  std::fclose(out);
  CHECK(loop.stop_reason() == StopReason::kSignal);
  // Frames 0..10, then the ones the workers had read (up to 3 more): all
  // decided, none after the reading stopped, none lost.
  CHECK(loop.totals().frames == proc.calls);
  CHECK(proc.calls >= 11);
  CHECK(proc.calls <= 14);
}

TEST_CASE("loop: one event per frame with its keys, health lines, summary last") {
  GeneratedSource gen;
  REQUIRE(gen.Open(SmallGenerated(1)).ok());
  ScriptedProcessor proc;
  std::FILE* out = std::tmpfile();
  LoopSettings settings;
  settings.max_frames = 100;
  settings.health_seconds = 1e-6;  // a health line after every frame
  settings.source_name = "generated:1";
  OnboardLoop loop(&proc, ScriptedStage(), &gen, nullptr, out, settings);
  CHECK(loop.Run(nullptr) == kExitOk);
  CHECK(loop.stop_reason() == StopReason::kMaxFrames);
  const std::vector<std::string> lines = ReadLines(out);
  std::fclose(out);
  int events = 0, health = 0, loops = 0, bad = 0, places = 0;
  for (const std::string& l : lines) {
    const json_mini::Value v = json_mini::Parse(l);
    const std::string e = v.string("event");
    CHECK(v.has("t"));
    if (e == "health") {
      ++health;
      for (const char* k : {"frames", "processed", "threads", "fps", "ms_p50", "ms_p99", "ms_window", "cpu_ms_p50", "cpu_ms_p99",
                            "dropped", "locations", "locations_capacity", "pirfs",
                            "pirfs_capacity", "rss_kb"}) {
        CHECK_MESSAGE(v.has(k), k);
      }
    } else if (e == "loop_closure") {
      ++loops, ++events;
      CHECK(v.number("matched_frame") == v.number("frame") - 100);
      CHECK(v.number("score") == 4.25);
      CHECK(v.has("matched_location"));
    } else if (e == "bad_frame") {
      ++bad, ++events;
      CHECK(v.string("reason") == "not_enough_pirfs");
    } else if (e == "new_place") {
      ++places, ++events;
      CHECK(v.has("location"));
      CHECK(v.string("store") == "added");
    }
  }
  CHECK(events == 100);
  CHECK(health >= 99);
  CHECK(loops > 20);
  CHECK(bad > 10);
  const json_mini::Value last = json_mini::Parse(lines.back());
  CHECK(last.string("event") == "summary");
  CHECK(last.string("reason") == "max_frames");
  CHECK(last.number("frames") == 100);
  CHECK(last.number("loop_closures") == loops);
  CHECK(last.number("bad_frames") == bad);
  CHECK(last.number("new_places") == places);
  CHECK(last.number("locations") == places);
  CHECK(last.number("exit_code") == 0);
}

TEST_CASE("loop: camera lost, reopened with backoff, back, and the run goes on") {
  FakeCamera cam(/*lose_after=*/5, /*failed_reopens=*/2, /*total=*/12);
  ScriptedProcessor proc;
  std::FILE* out = std::tmpfile();
  LoopSettings settings;
  settings.health_seconds = 0;
  settings.source_name = "fake";
  settings.backoff_initial_s = 0.02;
  settings.backoff_max_s = 0.05;
  OnboardLoop loop(&proc, ScriptedStage(), &cam, &cam, out, settings);
  CHECK(loop.Run(nullptr) == kExitOk);
  const std::vector<std::string> lines = ReadLines(out);
  std::fclose(out);
  std::vector<std::string> kinds;
  json_mini::Value back;
  for (const std::string& l : lines) {
    const json_mini::Value v = json_mini::Parse(l);
    kinds.push_back(v.string("event"));
    if (kinds.back() == "camera_back") back = v;
    if (kinds.back() == "camera_lost") {
      CHECK(v.string("source") == "fake");
      CHECK(v.string("message").find("device lost") != std::string::npos);
    }
  }
  // 5 frames, lost, back, 7 frames, summary.
  REQUIRE(kinds.size() == 15);
  CHECK(kinds[5] == "camera_lost");
  CHECK(kinds[6] == "camera_back");
  CHECK(back.number("attempts") == 3);
  // Waited 0.02 + 0.04 + 0.05 before the third attempt.
  CHECK(back.number("down_s") >= 0.10);
  CHECK(cam.reopen_calls == 3);
  const json_mini::Value summary = json_mini::Parse(lines.back());
  CHECK(summary.number("camera_lost") == 1);
  CHECK(summary.number("frames") == 12);
  CHECK(summary.number("dropped") == 7);  // from the control
  CHECK(summary.string("reason") == "end_of_source");
}

TEST_CASE("loop: the stop flag ends it (also while the camera is away) with the summary") {
  FakeCamera cam(3, 1000000, 100);  // never comes back
  ScriptedProcessor proc;
  std::FILE* out = std::tmpfile();
  LoopSettings settings;
  settings.health_seconds = 0.05;
  settings.backoff_initial_s = 0.5;
  volatile std::sig_atomic_t stop = 0;
  OnboardLoop loop(&proc, ScriptedStage(), &cam, &cam, out, settings);
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop = 1;
  });
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = loop.Run(&stop);
  stopper.join();
  CHECK(rc == kExitOk);
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(1000));
  const std::vector<std::string> lines = ReadLines(out);
  std::fclose(out);
  const json_mini::Value summary = json_mini::Parse(lines.back());
  CHECK(summary.string("reason") == "signal");
  CHECK(summary.number("camera_lost") == 1);
  int health = 0;
  for (const std::string& l : lines) health += json_mini::Parse(l).string("event") == "health";
  CHECK(health >= 2);  // health goes on while the camera is away
}

namespace {
// A source whose every other frame is corrupt, then a fatal error.
class FlakySource final : public FrameSource {
  Status DoNext(Frame* f) override {
    *f = Frame{};
    f->index = n_;
    if (n_ == 6) return Status::Error(StatusCode::kInternal, "driver broke the contract");
    if (n_++ % 2 == 1) return Status::Error(StatusCode::kDataLoss, "f%d.jpg: corrupt \"JPEG\"", n_);
    f->image = GrayImageView{pixels_, 8, 8, 8};
    return Status::Ok();
  }
  std::uint8_t pixels_[64] = {};
  int n_ = 0;
};
}  // namespace

TEST_CASE("loop: bad source frames are reported and counted, a fatal error exits 1") {
  FlakySource src;
  ScriptedProcessor proc;
  std::FILE* out = std::tmpfile();
  LoopSettings settings;
  settings.health_seconds = 0;
  OnboardLoop loop(&proc, ScriptedStage(), &src, nullptr, out, settings);
  CHECK(loop.Run(nullptr) == kExitRuntime);
  const std::vector<std::string> lines = ReadLines(out);
  std::fclose(out);
  int decode_errors = 0;
  for (const std::string& l : lines) {
    const json_mini::Value v = json_mini::Parse(l);
    if (v.string("event") == "bad_frame" && v.string("reason") == "decode_error") {
      ++decode_errors;
      CHECK(v.string("message").find("corrupt \"JPEG\"") != std::string::npos);
    }
  }
  CHECK(decode_errors == 3);
  CHECK(json_mini::Parse(lines[lines.size() - 2]).string("event") == "error");
  const json_mini::Value summary = json_mini::Parse(lines.back());
  CHECK(summary.string("reason") == "error");
  CHECK(summary.number("exit_code") == 1);
  CHECK(summary.number("frames") == 6);
  CHECK(proc.calls == 3);
}
