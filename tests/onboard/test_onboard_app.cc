// pirfnav-onboard as a user runs it (the real binary, real SIFT, the
// generated source): every stdout line is one JSON object, the memory
// budget comes first, events appear, SIGTERM/SIGINT give the summary and
// exit 0, --fps with a pipeline slower than the rate drops frames and
// counts them, and bad command lines exit 2, missing sources 3.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "json_mini.h"

#ifndef PIRFNAV_ONBOARD_EXE
#error "PIRFNAV_ONBOARD_EXE must name the pirfnav-onboard binary"
#endif

namespace {

struct RunResult {
  int exit_code = -1;
  std::vector<std::string> lines;  // stdout
  std::string err;                 // stderr
  std::vector<json_mini::Value> json() const {
    std::vector<json_mini::Value> out;
    for (const std::string& l : lines) out.push_back(json_mini::Parse(l));
    return out;
  }
};

// Runs the app with `args`. With signal_after > 0, sends `sig` once that
// many stdout lines have arrived.
RunResult Run(const std::vector<std::string>& args, int signal_after = 0, int sig = SIGTERM) {
  RunResult r;
  int out_pipe[2];
  REQUIRE(pipe(out_pipe) == 0);
  char err_path[] = "/tmp/onboard-err-XXXXXX";
  const int err_fd = mkstemp(err_path);
  REQUIRE(err_fd >= 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    dup2(out_pipe[1], 1);
    dup2(err_fd, 2);
    close(out_pipe[0]);
    close(out_pipe[1]);
    std::vector<char*> argv;
    std::string exe = PIRFNAV_ONBOARD_EXE;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  close(out_pipe[1]);
  std::string cur;
  bool signalled = false;
  char buf[4096];
  for (;;) {
    const ssize_t n = read(out_pipe[0], buf, sizeof buf);
    if (n <= 0) break;
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] != '\n') {
        cur += buf[i];
        continue;
      }
      r.lines.push_back(cur);
      cur.clear();
      if (signal_after > 0 && !signalled && static_cast<int>(r.lines.size()) >= signal_after) {
        kill(pid, sig);
        signalled = true;
      }
    }
  }
  if (!cur.empty()) r.lines.push_back(cur + "  <- no newline");
  close(out_pipe[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  std::ifstream e(err_path);
  r.err.assign(std::istreambuf_iterator<char>(e), std::istreambuf_iterator<char>());
  close(err_fd);
  unlink(err_path);
  return r;
}

const std::vector<std::string> kSmall = {"--width", "160", "--height", "120"};

std::vector<std::string> Args(std::vector<std::string> a, const std::vector<std::string>& more) {
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

void CheckMemoryLine(const json_mini::Value& m) {
  CHECK(m.string("event") == "memory");
  const json_mini::Value& core = m.at("core");
  double core_sum = 0;
  for (const char* k : {"window", "locations", "pirf_store", "virtual_location", "scratch"}) {
    CHECK_MESSAGE(core.number(k) > 0, k);
    core_sum += core.number(k);
  }
  CHECK(core.number("total") >= core_sum);  // alignment padding included
  for (const char* k : {"descriptors", "source_buffers", "camera_mapped", "handoff"}) {
    CHECK_MESSAGE(m.has(k), k);
  }
  CHECK(m.number("total") == core.number("total") + m.number("descriptors") +
                                 m.number("source_buffers") + m.number("camera_mapped") +
                                 m.number("handoff"));
}

}  // namespace

TEST_CASE("generated, 300 frames: JSON lines, memory first, events, health, summary last") {
  const RunResult r =
      Run(Args({"--source", "generated:3", "--max-frames", "300", "--health-seconds", "0.5"},
               kSmall));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.lines.size() > 300);
  const std::vector<json_mini::Value> v = r.json();  // throws on any bad line
  CheckMemoryLine(v.front());
  CHECK(v.front().number("width") == 160);
  CHECK(v.front().number("handoff") == 0);
  std::set<std::string> kinds;
  int frame_events = 0, last_frame = -1;
  for (std::size_t i = 1; i + 1 < v.size(); ++i) {
    const std::string e = v[i].string("event");
    kinds.insert(e);
    CHECK(e != "memory");
    CHECK(e != "summary");
    if (e == "new_place" || e == "loop_closure" || e == "bad_frame") {
      ++frame_events;
      const int f = static_cast<int>(v[i].number("frame"));
      CHECK(f > last_frame);
      last_frame = f;
    }
    if (e == "loop_closure") {
      CHECK(v[i].number("matched_frame") < v[i].number("frame"));
      CHECK(v[i].has("score"));
      CHECK(v[i].has("matched_location"));
    }
    if (e == "bad_frame") CHECK(v[i].has("reason"));
    if (e == "health") {
      CHECK(v[i].number("ms_p99") >= v[i].number("ms_p50"));
      CHECK(v[i].number("locations_capacity") == 4000);
      CHECK(v[i].number("pirfs_capacity") == 120000);
    }
  }
  CHECK(frame_events == 300);
  CHECK(kinds.count("new_place") == 1);
  CHECK(kinds.count("loop_closure") == 1);  // the laps revisit
  CHECK(kinds.count("health") == 1);
  const json_mini::Value& s = v.back();
  CHECK(s.string("event") == "summary");
  CHECK(s.string("reason") == "max_frames");
  CHECK(s.number("frames") == 300);
  CHECK(s.number("exit_code") == 0);
  CHECK(s.number("dropped") == 0);
  CHECK(s.number("new_places") + s.number("loop_closures") + s.number("bad_frames") == 300);
  CHECK(s.number("loop_closures") > 50);
  MESSAGE("summary: " << r.lines.back());
}

TEST_CASE("SIGTERM stops it cleanly: summary line, exit 0") {
  const RunResult r = Run(Args({"--source", "generated:1000"}, kSmall), 30, SIGTERM);
  INFO(r.err);
  CHECK(r.exit_code == 0);
  const std::vector<json_mini::Value> v = r.json();
  CHECK(v.front().string("event") == "memory");
  CHECK(v.back().string("event") == "summary");
  CHECK(v.back().string("reason") == "signal");
  CHECK(v.back().number("exit_code") == 0);
  CHECK(v.back().number("frames") >= 29);
}

TEST_CASE("SIGINT stops it cleanly too") {
  const RunResult r = Run(Args({"--source", "generated:1000"}, kSmall), 10, SIGINT);
  CHECK(r.exit_code == 0);
  CHECK(json_mini::Parse(r.lines.back()).string("reason") == "signal");
}

TEST_CASE("--fps faster than the pipeline: frames dropped, counted, newest processed") {
  // 640x480 takes ~100 ms a frame here; 100 fps offers ten times that.
  // 100 laps = 2 min of frames at 100 fps (laps cost no memory): --max-frames
  // ends it, also on a loaded machine or under ASan (~1 s a frame, where
  // 10 laps ran out after 7 frames).
  const RunResult r = Run({"--source", "generated:100", "--fps", "100", "--max-frames", "8",
                           "--health-seconds", "0.3"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::vector<json_mini::Value> v = r.json();
  CheckMemoryLine(v.front());
  CHECK(v.front().number("handoff") == 3 * 640 * 480);
  CHECK(v.front().number("handoff_slots") == 3);
  int gaps = 0, last = -1;
  for (const json_mini::Value& e : v) {
    const std::string k = e.string("event");
    if (k != "new_place" && k != "loop_closure" && k != "bad_frame") continue;
    const int f = static_cast<int>(e.number("frame"));
    gaps += f > last + 1;
    last = f;
  }
  const json_mini::Value& s = v.back();
  CHECK(s.string("event") == "summary");
  CHECK(s.number("frames") == 8);
  CHECK(s.number("dropped") > 0);
  CHECK(gaps > 0);  // the frames it skipped are the dropped ones
  MESSAGE("dropped " << s.number("dropped") << " while processing 8");
}

TEST_CASE("a file source: bad files are bad_frame events naming the file, the run goes on") {
  char dir[] = "/tmp/onboard-files-XXXXXX";
  REQUIRE(mkdtemp(dir) != nullptr);
  const std::string d = dir;
  std::srand(7);
  for (int i : {1, 2, 3, 5}) {
    std::ofstream f(d + "/f" + std::to_string(i) + ".pgm", std::ios::binary);
    f << "P5\n160 120\n255\n";
    for (int k = 0; k < 160 * 120; ++k) f.put(static_cast<char>(std::rand() & 0xFF));
  }
  { std::ofstream f(d + "/f4.pgm"); f << "P5\n160 120\n255\nshort"; }
  const RunResult r = Run({"--source", "file:" + d, "--health-seconds", "0"});
  INFO(r.err);
  CHECK(r.exit_code == 0);
  const std::vector<json_mini::Value> v = r.json();
  int decode_errors = 0;
  for (const json_mini::Value& e : v) {
    if (e.string("event") == "bad_frame" && e.string("reason") == "decode_error") {
      ++decode_errors;
      CHECK(e.string("message").find("f4.pgm") != std::string::npos);
      CHECK(e.number("frame") == 3);
    }
  }
  CHECK(decode_errors == 1);
  CHECK(v.back().number("frames") == 5);
  CHECK(v.back().string("reason") == "end_of_source");
  CHECK(v.front().string("source") == "file");
  // FileSource's own buffers: at least the decode buffer for the default
  // --max-width x --max-height (2048 x 2048).
  CHECK(v.front().number("source_buffers") >= 2048.0 * 2048.0);
  system(("rm -rf '" + d + "'").c_str());
}

TEST_CASE("bad command lines exit 2, nothing on stdout") {
  const std::vector<std::vector<std::string>> bad = {
      {},
      {"--source", "nope"},
      {"--source", "generated", "--fps", "0"},
      {"--source", "generated", "--tau2", "abc"},
      {"--source", "generated", "--window_max", "1"},
      {"--source", "generated", "--no_such_param", "1"},
      {"--source", "generated", "--config", "/nonexistent.cfg"},
      {"--source", "generated", "--max-frames", "ten"},
      {"--source", "file:/tmp", "--width", "100"},
  };
  for (const auto& args : bad) {
    const RunResult r = Run(args);
    std::string text;
    for (const std::string& a : args) text += a + " ";
    CHECK_MESSAGE(r.exit_code == 2, text);
    CHECK_MESSAGE(r.lines.empty(), text);
    CHECK_MESSAGE(!r.err.empty(), text);
  }
  const RunResult named = Run({"--source", "generated", "--tau2", "abc"});
  CHECK(named.err.find("config.tau2") != std::string::npos);
}

TEST_CASE("a source that cannot be opened exits 3") {
  CHECK(Run({"--source", "file:/nonexistent/frames"}).exit_code == 3);
  CHECK(Run({"--source", "v4l2:/dev/nonexistent-video"}).exit_code == 3);
  // No camera on this machine (or built without libcamera): 3 either way.
  const RunResult lc = Run({"--source", "libcamera:7"});
  CHECK(lc.exit_code == 3);
  CHECK(lc.lines.empty());
}

TEST_CASE("--help exits 0 and documents sources, events and exit codes") {
  const RunResult r = Run({"--help"});
  CHECK(r.exit_code == 0);
  std::string all;
  for (const std::string& l : r.lines) all += l + "\n";
  for (const char* k : {"file:DIR", "generated[:LAPS]", "v4l2:/dev/videoN", "libcamera[:ID]",
                        "--fps", "--max-frames", "--health-seconds", "exit codes", "--tau2"}) {
    CHECK_MESSAGE(all.find(k) != std::string::npos, k);
  }
}
