// pirfnav-run --export-map / --plot as a user runs them: on the generated
// sequence (no data needed) the files appear, parse, and agree with the
// per-frame CSV of the same run; a folder that cannot be made is an error.
#include <doctest/doctest.h>

#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "json_mini.h"
#include "xml_mini.h"

namespace {

const std::string kRun = PIRFNAV_RUN_EXE;
const std::string kOut = "test_export_cli_out";

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("missing " + path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

int Run(const std::string& args, const std::string& name) {
  const std::string cmd = kRun + " " + args + " >" + kOut + "/" + name + ".stdout 2>" + kOut +
                          "/" + name + ".stderr";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The per-frame CSV as rows of named fields.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::istringstream in(Slurp(path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) header.push_back(f);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream l(line);
    std::map<std::string, std::string> row;
    std::size_t i = 0;
    for (std::string f; std::getline(l, f, ',') && i < header.size(); ++i) row[header[i]] = f;
    rows.push_back(row);
  }
  return rows;
}
int Int(const std::map<std::string, std::string>& row, const char* key) {
  return std::atoi(row.at(key).c_str());
}

TEST_CASE("--export-map and --plot on the generated sequence") {
  ::mkdir(kOut.c_str(), 0755);
  const std::string dir = kOut + "/generated";
  REQUIRE(Run("--quiet --out " + dir + ".csv --export-map " + dir + "/map --plot " + dir +
                  "/plots",
              "generated") == 0);
  const auto rows = ReadCsv(dir + ".csv");
  REQUIRE(rows.size() > 100);
  int closures = 0, added = 0, scored = 0;
  std::map<int, const std::map<std::string, std::string>*> by_frame;
  for (const auto& r : rows) {
    closures += r.at("decision") == "loop_closure";
    added += r.at("store") == "added";
    scored += Int(r, "n_candidates") > 0;  // steps 2-3 ran: has a score
    by_frame[Int(r, "frame")] = &r;
  }
  REQUIRE(closures > 0);
  const std::string stdout_text = Slurp(kOut + "/generated.stdout");
  CHECK(stdout_text.find("map files: " + dir + "/map/map.json") != std::string::npos);

  // map.json: a node per stored location, a temporal edge into each but the
  // first, a loop-closure edge per accepted closure with the CSV's score.
  const json_mini::Value doc = json_mini::Parse(Slurp(dir + "/map/map.json"));
  CHECK(doc.number("frames") == static_cast<double>(rows.size()));
  const auto& nodes = doc.at("nodes").arr;
  CHECK(nodes.size() == static_cast<std::size_t>(added));
  CHECK(nodes.size() == static_cast<std::size_t>(Int(rows.back(), "n_locations")));
  int temporal = 0, loop = 0;
  for (const auto& e : doc.at("edges").arr) {
    const int frame = static_cast<int>(e.number("frame"));
    REQUIRE(by_frame.count(frame));
    const auto& row = *by_frame[frame];
    if (e.string("kind") == "temporal") {
      ++temporal;
      CHECK(row.at("store") == "added");
      CHECK(nodes.at(static_cast<std::size_t>(e.number("to"))).number("source_frame") == frame);
    } else {
      ++loop;
      CHECK(e.string("kind") == "loop_closure");
      CHECK(row.at("decision") == "loop_closure");
      CHECK(e.number("to") == Int(row, "matched_location"));
      CHECK(e.number("score") == doctest::Approx(std::atof(row.at("score").c_str())).epsilon(1e-6));
    }
  }
  CHECK(temporal == added - 1);
  CHECK(loop == closures);
  for (const auto& n : nodes) {
    CHECK(n.string("name").rfind("generated/", 0) == 0);
    CHECK(n.at("in_run").b);
  }

  // map.dot: a statement per edge; graphviz, when installed, lays it out.
  const std::string dot = Slurp(dir + "/map/map.dot");
  int arrows = 0;
  for (std::size_t p = dot.find(" -> "); p != std::string::npos; p = dot.find(" -> ", p + 1)) ++arrows;
  CHECK(arrows == temporal + loop);
  if (std::system("command -v dot >/dev/null 2>&1") == 0) {
    const std::string cmd = "dot -Tsvg " + dir + "/map/map.dot -o " + dir + "/map/map.svg";
    CHECK(std::system(cmd.c_str()) == 0);
    CHECK(Slurp(dir + "/map/map.svg").find("</svg>") != std::string::npos);
  } else {
    MESSAGE("graphviz 'dot' not installed: map.dot not laid out (its statements are checked)");
  }

  // The pictures: well-formed, one trace marker per scored frame, one
  // stored-PIRFs point per processed frame.
  const auto pr = xml_mini::Parse(Slurp(dir + "/plots/precision_recall.svg"));
  CHECK(pr->ByClass("series").size() == 3);
  CHECK(pr->ByClass("series")[0]->ByClass("marker").size() >= 1);
  const auto trace = xml_mini::Parse(Slurp(dir + "/plots/score_trace.svg"));
  CHECK(trace->ByClass("marker").size() == static_cast<std::size_t>(scored));
  // Each frame's mark is in the series of its CSV reason (data-key), once;
  // the generated sequence has frames rejected by geometry among them.
  std::map<std::string, int> marks_by_reason;
  std::map<int, int> marks_of_frame;
  for (const auto* series : trace->ByClass("series")) {
    for (const auto* m : series->ByClass("marker")) {
      const int frame = std::atoi(m->attr("data-x").c_str());
      REQUIRE(by_frame.count(frame));
      CAPTURE(frame);
      CHECK(series->attr("data-key") == by_frame[frame]->at("reason"));
      CHECK(Int(*by_frame[frame], "n_candidates") > 0);
      ++marks_of_frame[frame];
      ++marks_by_reason[series->attr("data-key")];
    }
  }
  for (const auto& [frame, n] : marks_of_frame) CHECK(n == 1);
  CHECK(marks_by_reason["rejected_by_geometry"] >= 1);
  CHECK(marks_by_reason["accepted"] == closures);
  CHECK(trace->ByClass("band").size() >= 1);  // the second lap's revisits
  const auto pirfs = xml_mini::Parse(Slurp(dir + "/plots/stored_pirfs.svg"));
  REQUIRE(pirfs->ByClass("line").size() == 1);
  const std::string points = pirfs->ByClass("line")[0]->attr("points");
  std::size_t n_points = 0;
  for (char c : points) n_points += c == ',';
  CHECK(n_points == rows.size());
}

// A few textured frames (random bytes), so that a run takes a second.
std::string TinyFrames() {
  const std::string dir = kOut + "/tiny";
  ::mkdir(dir.c_str(), 0755);
  std::mt19937 rng(7);
  for (int i = 1; i <= 3; ++i) {
    std::ofstream f(dir + "/f" + std::to_string(i) + ".pgm", std::ios::binary);
    f << "P5\n160 120\n255\n";
    for (int k = 0; k < 160 * 120; ++k) f.put(static_cast<char>(rng() & 0xFF));
  }
  return dir;
}

TEST_CASE("without ground truth no precision-recall picture, and it says so") {
  ::mkdir(kOut.c_str(), 0755);
  const std::string frames = TinyFrames();
  REQUIRE(Run(frames + " --quiet --plot " + kOut + "/tiny_plots --export-map " + kOut +
                  "/tiny_map",
              "tiny") == 0);
  CHECK(Slurp(kOut + "/tiny.stdout").find("no ground truth") != std::string::npos);
  CHECK(xml_mini::Parse(Slurp(kOut + "/tiny_plots/score_trace.svg"))->name == "svg");
  CHECK(xml_mini::Parse(Slurp(kOut + "/tiny_plots/stored_pirfs.svg"))->name == "svg");
  CHECK_THROWS(Slurp(kOut + "/tiny_plots/precision_recall.svg"));
  CHECK(json_mini::Parse(Slurp(kOut + "/tiny_map/map.json")).number("frames") == 3);
}

TEST_CASE("a folder that cannot be made is a runtime failure (exit 1), named") {
  ::mkdir(kOut.c_str(), 0755);
  const std::string frames = TinyFrames();
  std::ofstream(kOut + "/a_file") << "x";
  CHECK(Run(frames + " --quiet --plot " + kOut + "/a_file/plots", "bad_plot") == 1);
  CHECK(Slurp(kOut + "/bad_plot.stderr").find("a_file/plots") != std::string::npos);
  CHECK(Run(frames + " --quiet --export-map " + kOut + "/a_file/map", "bad_map") == 1);
  CHECK(Slurp(kOut + "/bad_map.stderr").find("a_file/map") != std::string::npos);
  CHECK(Run("--help", "help") == 0);
  const std::string help = Slurp(kOut + "/help.stdout");
  CHECK(help.find("--export-map DIR") != std::string::npos);
  CHECK(help.find("--plot DIR") != std::string::npos);
}

}  // namespace
