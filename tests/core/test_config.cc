// Config: thesis defaults, Validate (ranges and relations), SetField,
// LoadConfigFile, PrintConfig round trip.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>

#include "pirfnav/core/config.h"
#include "pirfnav/core/text_lines.h"

namespace pirfnav {
namespace {

bool Contains(const char* haystack, const char* needle) {
  return std::strstr(haystack, needle) != nullptr;
}

// A temp file with the given contents, removed at scope exit.
struct TempFile {
  std::string path;
  explicit TempFile(const char* contents) {
    char name[] = "/tmp/pirfnav_test_config_XXXXXX";
    const int fd = mkstemp(name);
    REQUIRE(fd >= 0);
    path = name;
    const std::size_t len = std::strlen(contents);
    REQUIRE(write(fd, contents, len) == static_cast<ssize_t>(len));
    close(fd);
  }
  ~TempFile() { std::remove(path.c_str()); }
};

TEST_CASE("Config defaults: the thesis values, theta from the project sweep") {
  const Config c;
  // Sequential-matching theta: the thesis uses 0.5 (4.2); the project's
  // default is 0.7, chosen from its own precision-recall sweep (commit
  // da13c30 "Defaults from the sweep"). Step 1 keeps the thesis's 0.5.
  CHECK(c.theta == 0.7);
  CHECK(c.window_initial == 3);             // w_size starts at 3
  CHECK(c.n_pirf_min == 10);
  CHECK(c.n_pirf_max == 100);
  CHECK(c.max_pirfs_per_image == 150);      // 4.3.2.3 hard cap
  CHECK(c.virtual_capacity == 3000);        // M_0 holds 3000 PIRFs
  CHECK(c.virtual_samples_per_model == 5);  // 5 per new model
  CHECK(c.virtual_rebuild_period == 300);   // rebuilt every 300 frames
  CHECK(c.tau1 == 3.0);
  CHECK(c.omega == 3);
  CHECK(c.gaussian_sigma == 2.0);
  CHECK(c.l_n == 7);
  CHECK(c.tau2 == 3.1);
  CHECK(c.match_theta == 0.5);
  CHECK_FALSE(c.gaussian_normalised);       // peak-1 kernel: tau2's scale
  // E at least w_max (spec).
  CHECK(c.exclusion_window >= c.window_max);
  CHECK(Validate(c).ok());
}

TEST_CASE("Validate: each out-of-range field is InvalidArgument naming the field") {
  struct Bad {
    const char* name;
    const char* value;
  };
  const Bad cases[] = {
      {"theta", "0"},        {"theta", "1.5"},
      {"match_theta", "0.001"},
      {"window_initial", "1"}, {"window_max", "33"},
      {"n_pirf_min", "0"},   {"n_pirf_max", "1001"},
      {"max_pirfs_per_image", "151"}, {"max_pirfs_per_image", "0"},
      {"max_keypoints", "15"}, {"max_locations", "0"},
      {"max_stored_pirfs", "0"},
      {"virtual_capacity", "4"}, {"virtual_capacity", "3001"},
      {"virtual_samples_per_model", "0"},
      {"virtual_rebuild_period", "-1"},
      {"seed", "-1"},
      {"lone_second_angle_deg", "181"},
      {"tau1", "-0.5"},
      {"omega", "101"}, {"omega", "-1"},
      {"gaussian_sigma", "0.05"},
      {"l_n", "0"},
      {"exclusion_window", "-1"},
      {"sift_contrast_threshold", "2"},
  };
  for (const Bad& b : cases) {
    CAPTURE(b.name);
    CAPTURE(b.value);
    Config c;
    REQUIRE(SetField(&c, b.name, b.value).ok());  // parses; range is Validate's
    const Status s = Validate(c);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    const std::string want = std::string("config.") + b.name + " =";
    CHECK(Contains(s.message(), want.c_str()));
  }
}

TEST_CASE("Validate: exact message for one range error, boundaries inclusive") {
  Config c;
  c.window_initial = 2;
  c.window_max = 1;
  const Status s = Validate(c);
  CHECK(std::string(s.message()) == "config.window_max = 1 is out of range [2, 32]");

  // Both ends of a range are valid.
  Config lo;
  lo.theta = 0.01;
  lo.virtual_capacity = 5;
  lo.virtual_samples_per_model = 5;
  lo.omega = 0;
  CHECK(Validate(lo).ok());
  Config hi;
  hi.theta = 1.0;
  hi.window_initial = 32;
  hi.window_max = 32;
  hi.omega = 100;
  hi.virtual_capacity = 3000;
  CHECK(Validate(hi).ok());

  Config nan;
  nan.theta = std::nan("");
  const Status sn = Validate(nan);
  CHECK(sn.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(sn.message(), "config.theta"));
}

TEST_CASE("Validate: relations between fields") {
  {
    Config c;
    c.window_initial = 5;
    c.window_max = 4;
    const Status s = Validate(c);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "window_initial"));
    CHECK(Contains(s.message(), "window_max"));
    c.window_max = 5;  // equal is fine
    CHECK(Validate(c).ok());
  }
  {
    Config c;
    c.n_pirf_min = 50;
    c.n_pirf_max = 40;
    const Status s = Validate(c);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "n_pirf_min"));
  }
  {
    Config c;
    c.max_pirfs_per_image = 5;  // < n_pirf_min = 10
    const Status s = Validate(c);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "max_pirfs_per_image"));
  }
  {
    Config c;
    c.max_stored_pirfs = 149;  // < max_pirfs_per_image = 150
    const Status s = Validate(c);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "max_stored_pirfs"));
    c.max_stored_pirfs = 150;
    CHECK(Validate(c).ok());
  }
  {
    Config c;
    c.virtual_capacity = 8;
    c.virtual_samples_per_model = 10;
    const Status s = Validate(c);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), "virtual_samples_per_model"));
  }
}

TEST_CASE("SetField: parses each type") {
  Config c;
  CHECK(SetField(&c, "theta", "0.75").ok());
  CHECK(c.theta == 0.75);
  CHECK(SetField(&c, "window_max", "12").ok());
  CHECK(c.window_max == 12);
  CHECK(SetField(&c, "tau2", "-2.5e1").ok());
  CHECK(c.tau2 == -25.0);
  for (const char* t : {"true", "1", "on", "yes"}) {
    c.window_persist = false;
    CHECK(SetField(&c, "window_persist", t).ok());
    CHECK(c.window_persist);
  }
  for (const char* f : {"false", "0", "off", "no"}) {
    c.window_persist = true;
    CHECK(SetField(&c, "window_persist", f).ok());
    CHECK_FALSE(c.window_persist);
  }
}

TEST_CASE("SetField: parse errors and unknown names leave the config unchanged") {
  struct Bad {
    const char* name;
    const char* value;
  };
  const Bad cases[] = {
      {"theta", "abc"},  {"theta", "0.5x"}, {"theta", ""},
      {"theta", "inf"},  {"theta", "nan"},
      {"window_max", "3.5"}, {"window_max", "99999999999"}, {"window_max", "7 "},
      {"window_persist", "maybe"}, {"window_persist", "TRUE"},
  };
  for (const Bad& b : cases) {
    CAPTURE(b.name);
    CAPTURE(b.value);
    Config c;
    const Config before = c;
    const Status s = SetField(&c, b.name, b.value);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(Contains(s.message(), b.name));
    CHECK(c.theta == before.theta);
    CHECK(c.window_max == before.window_max);
    CHECK(c.window_persist == before.window_persist);
  }
  Config c;
  const Status s = SetField(&c, "no_such_field", "1");
  CHECK(s.code() == StatusCode::kNotFound);
  CHECK(Contains(s.message(), "'no_such_field'"));
}

TEST_CASE("ForEachTextLine: the one reader of config, ground truth and labels") {
  TempFile f("# header\n\n  a, b  # note\r\n\t\n last");  // no final line end
  std::string seen;
  const Status s = ForEachTextLine(f.path.c_str(), "test", [&](int n, char* text) {
    seen += std::to_string(n) + "[" + text + "]";
    return Status::Ok();
  });
  CHECK(s.ok());
  CHECK(seen == "3[a, b]5[last]");

  // The visitor's error stops the reading and comes back unchanged.
  int calls = 0;
  TempFile g("one\ntwo\nthree\n");
  const Status stop = ForEachTextLine(g.path.c_str(), "test", [&](int n, char*) {
    ++calls;
    return n == 2 ? Status::Error(StatusCode::kOutOfRange, "stop at %d", n) : Status::Ok();
  });
  CHECK(stop.code() == StatusCode::kOutOfRange);
  CHECK(calls == 2);

  // A line longer than the buffer is an error, not two lines.
  const std::string longest(kMaxTextLine, 'x');
  const std::string too_long = std::string(kMaxTextLine + 1, 'y') + "\nz\n";
  TempFile ok_file((longest + "\r\n").c_str());
  int longest_len = 0;
  CHECK(ForEachTextLine(ok_file.path.c_str(), "test", [&](int, char* text) {
          longest_len = static_cast<int>(std::strlen(text));
          return Status::Ok();
        }).ok());
  CHECK(longest_len == kMaxTextLine);
  TempFile bad_file(too_long.c_str());
  calls = 0;
  const Status overlong = ForEachTextLine(bad_file.path.c_str(), "labels", [&](int, char*) {
    ++calls;
    return Status::Ok();
  });
  CHECK(overlong.code() == StatusCode::kDataLoss);
  CHECK(Contains(overlong.message(), "labels"));
  CHECK(Contains(overlong.message(), ":1:"));
  CHECK(calls == 0);

  const Status missing = ForEachTextLine("/nonexistent/pirfnav", "ground truth",
                                         [](int, char*) { return Status::Ok(); });
  CHECK(missing.code() == StatusCode::kNotFound);
  CHECK(Contains(missing.message(), "ground truth /nonexistent/pirfnav"));
}

TEST_CASE("LoadConfigFile: comments, blanks, whitespace and CRLF") {
  TempFile f(
      "# a full-line comment\n"
      "\n"
      "theta = 0.6   # trailing comment\n"
      "  \t window_max=7\r\n"
      "window_persist = true\n"
      "   \n"
      "tau2\t=\t4.5\n");
  Config c;
  const Status s = LoadConfigFile(&c, f.path.c_str());
  CHECK(s.ok());
  CHECK(c.theta == 0.6);
  CHECK(c.window_max == 7);
  CHECK(c.window_persist);
  CHECK(c.tau2 == 4.5);
}

TEST_CASE("LoadConfigFile: a bad line stops with its line number") {
  TempFile f(
      "theta = 0.6\n"
      "this line has no equals sign\n"
      "window_max = 8\n");
  Config c;
  const Status s = LoadConfigFile(&c, f.path.c_str());
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(s.message(), ":2:"));
  CHECK(Contains(s.message(), f.path.c_str()));
  CHECK(c.theta == 0.6);      // line 1 applied
  CHECK(c.window_max == 5);   // line 3 never read

  TempFile g("omega = 2\nbogus = 1\n");
  Config d;
  const Status sg = LoadConfigFile(&d, g.path.c_str());
  CHECK(sg.code() == StatusCode::kNotFound);  // the SetField code is kept
  CHECK(Contains(sg.message(), ":2:"));
  CHECK(Contains(sg.message(), "bogus"));

  TempFile h("omega = two\n");
  Config e;
  const Status sh = LoadConfigFile(&e, h.path.c_str());
  CHECK(sh.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(sh.message(), ":1:"));
  CHECK(Contains(sh.message(), "omega"));

  Config m;
  const Status sm = LoadConfigFile(&m, "/nonexistent/dir/pirfnav.conf");
  CHECK(sm.code() == StatusCode::kNotFound);
}

TEST_CASE("PrintConfig output loads back to the same config") {
  Config c;
  c.theta = 0.625;
  c.window_max = 9;
  c.window_persist = true;
  c.tau2 = -1.5;
  c.seed = 77;
  char name[] = "/tmp/pirfnav_test_print_XXXXXX";
  const int fd = mkstemp(name);
  REQUIRE(fd >= 0);
  std::FILE* out = fdopen(fd, "w");
  REQUIRE(out != nullptr);
  PrintConfig(out, c);
  std::fclose(out);
  Config back;
  const Status s = LoadConfigFile(&back, name);
  std::remove(name);
  REQUIRE(s.ok());
  CHECK(back.theta == 0.625);
  CHECK(back.window_max == 9);
  CHECK(back.window_persist);
  CHECK(back.tau2 == -1.5);
  CHECK(back.seed == 77);
  CHECK(back.n_pirf_max == 100);
}

TEST_CASE("ApplyProfile: thesis is the defaults, realtime changes only its fields") {
  Config c;
  c.theta = 0.3;
  REQUIRE(ApplyProfile(&c, "thesis").ok());
  CHECK(c.theta == Config{}.theta);
  REQUIRE(ApplyProfile(&c, "realtime").ok());
  CHECK(c.feature_max_width == 320);
  CHECK(c.pirf_index);
  CHECK(c.compact_store);
  CHECK(c.compact_sequential);
  CHECK(c.max_keypoints == Config{}.max_keypoints);
  CHECK(Validate(c).ok());
  Config before = c;
  const Status s = ApplyProfile(&c, "fast");
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK(Contains(s.message(), "'fast'"));
  CHECK(Contains(s.message(), "realtime"));
  CHECK(c.feature_max_width == before.feature_max_width);
}

TEST_CASE("ReadConfigArgs: profile, then config files, last --profile wins") {
  TempFile file("index_probes = 20\ntheta = 0.6\n");
  std::string path = file.path;
  char* argv1[] = {const_cast<char*>("app"), const_cast<char*>("--profile"),
                   const_cast<char*>("thesis"), const_cast<char*>("--config"),
                   path.data(), const_cast<char*>("--profile"),
                   const_cast<char*>("realtime"), const_cast<char*>("--theta"),
                   const_cast<char*>("0.9")};
  Config c;
  REQUIRE(ReadConfigArgs(&c, 9, argv1, "thesis").ok());
  CHECK(c.pirf_index);               // the last --profile
  CHECK(c.index_probes == 20);       // the file over the profile
  CHECK(c.theta == 0.6);             // --theta is the app's to apply
  char* argv2[] = {const_cast<char*>("app")};
  Config d;
  REQUIRE(ReadConfigArgs(&d, 1, argv2, "realtime").ok());
  CHECK(d.feature_max_width == 320);  // the app's default profile
  char* argv3[] = {const_cast<char*>("app"), const_cast<char*>("--config"),
                   const_cast<char*>("/nonexistent/pirfnav.conf")};
  Config e;
  e.theta = 0.4;
  CHECK(ReadConfigArgs(&e, 3, argv3, "realtime").code() == StatusCode::kNotFound);
  CHECK(e.theta == 0.4);  // unchanged on error
  CHECK(!e.pirf_index);
  char* argv4[] = {const_cast<char*>("app"), const_cast<char*>("--profile")};
  CHECK(ReadConfigArgs(&e, 2, argv4, "thesis").code() == StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace pirfnav
