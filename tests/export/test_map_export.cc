// Topological map export: a hand-made run -> exact nodes and edges, in the
// structure, in map.json (parsed back) and in map.dot.
#include <doctest/doctest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "json_mini.h"
#include "map_export.h"
#include "pirfnav/core/arena.h"
#include "pirfnav/map/location_map.h"

namespace pirfnav {
namespace {

FrameResult NewPlace(int frame) {
  FrameResult r;
  r.frame = frame;
  r.decision = Decision::kNewPlace;
  r.reason = Reason::kBelowTau1;
  r.store = StoreOutcome::kAdded;
  return r;
}
FrameResult Closure(int frame, int location, int location_frame, double score) {
  FrameResult r;
  r.frame = frame;
  r.decision = Decision::kLoopClosure;
  r.reason = Reason::kAccepted;
  r.store = StoreOutcome::kDiscarded;
  r.matched_location = location;
  r.matched_frame = location_frame;
  r.has_score = true;
  r.score = score;
  return r;
}
FrameResult BadImage(int frame) {
  FrameResult r;  // the defaults: bad image, not stored
  r.frame = frame;
  return r;
}
FrameResult StoreFull(int frame) {
  FrameResult r = NewPlace(frame);
  r.store = StoreOutcome::kStoreFull;
  return r;
}
MapNode Node(int id, int source_frame, int n_pirf) {
  MapNode n;
  n.id = id;
  n.source_frame = source_frame;
  n.n_pirf = n_pirf;
  return n;
}

// Frames 0..9 without 8 (unreadable): a bad image, three new places, two
// closures onto L0, a frame the full store refused, a new place after the
// closures, a closure onto L1.
std::vector<FrameResult> SyntheticRun() {
  return {BadImage(0),          NewPlace(1),          NewPlace(2),
          NewPlace(3),          Closure(4, 0, 1, 5.25), Closure(5, 0, 1, 7.5),
          StoreFull(6),         NewPlace(7),          Closure(9, 1, 2, 4.0)};
}
std::vector<MapNode> SyntheticNodes() {
  return {Node(0, 1, 120), Node(1, 2, 95), Node(2, 3, 150), Node(3, 7, 60)};
}
// Frame 1's file name has everything that needs escaping: a quote, a
// backslash, a newline, a byte that is not UTF-8; frame 2's is UTF-8.
std::vector<std::string> SyntheticNames() {
  return {"f0", "a\"b\\c\nd\xFF", "caf\xC3\xA9", "f3", "", "", "", "f7"};
}

struct Expected {
  MapEdgeKind kind;
  int from, to, frame, from_frame;
  double score;
};
// Worked out by hand from the rules in map_export.h.
const Expected kEdges[] = {
    {MapEdgeKind::kTemporal, 0, 1, 2, 1, 0.0},      // L0 then new L1
    {MapEdgeKind::kTemporal, 1, 2, 3, 2, 0.0},      // L1 then new L2
    {MapEdgeKind::kLoopClosure, 2, 0, 4, 3, 5.25},  // at L2, recognises L0
    {MapEdgeKind::kLoopClosure, 0, 0, 5, 4, 7.5},   // still at L0: self-loop
    {MapEdgeKind::kTemporal, 0, 3, 7, 5, 0.0},      // frame 6 unplaced: from L0 (frame 5)
    {MapEdgeKind::kLoopClosure, 3, 1, 9, 7, 4.0},   // frame 8 unreadable: from L3
};

TEST_CASE("map export: nodes and edges of a hand-made run") {
  Result<TopologicalMap> built =
      BuildTopologicalMap(SyntheticNodes(), SyntheticRun(), SyntheticNames());
  REQUIRE(built.ok());
  const TopologicalMap& map = built.value();
  CHECK(map.frames == 9);
  CHECK(map.unplaced_frames == 2);  // frames 0 and 6
  REQUIRE(map.nodes.size() == 4);
  const int visits[4] = {3, 2, 1, 1};  // L0: frames 1, 4, 5; L1: 2, 9
  for (int i = 0; i < 4; ++i) {
    CAPTURE(i);
    CHECK(map.nodes[i].visits == visits[i]);
    CHECK(map.nodes[i].in_run);
  }
  CHECK(map.nodes[1].name == "caf\xC3\xA9");  // frame 2
  CHECK(map.nodes[2].name == "f3");
  CHECK(map.nodes[3].name == "f7");
  REQUIRE(map.edges.size() == 6);
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    const MapEdge& e = map.edges[i];
    CHECK(e.kind == kEdges[i].kind);
    CHECK(e.from == kEdges[i].from);
    CHECK(e.to == kEdges[i].to);
    CHECK(e.frame == kEdges[i].frame);
    CHECK(e.from_frame == kEdges[i].from_frame);
    CHECK(e.score == kEdges[i].score);
  }
}

TEST_CASE("map export: map.json parses and holds exactly the nodes and edges") {
  Result<TopologicalMap> built =
      BuildTopologicalMap(SyntheticNodes(), SyntheticRun(), SyntheticNames());
  REQUIRE(built.ok());
  const json_mini::Value doc = json_mini::Parse(MapToJson(built.value()));
  CHECK(doc.string("format") == "pirfnav-topological-map");
  CHECK(doc.number("version") == 1);
  CHECK(doc.number("frames") == 9);
  CHECK(doc.number("unplaced_frames") == 2);
  const auto& nodes = doc.at("nodes").arr;
  REQUIRE(nodes.size() == 4);
  const int sources[4] = {1, 2, 3, 7}, pirfs[4] = {120, 95, 150, 60};
  for (int i = 0; i < 4; ++i) {
    CAPTURE(i);
    CHECK(nodes[i].number("id") == i);
    CHECK(nodes[i].number("source_frame") == sources[i]);
    CHECK(nodes[i].number("n_pirf") == pirfs[i]);
    CHECK(nodes[i].at("in_run").b);
  }
  // Escaped and read back: the bad byte became U+FFFD (the reader returns
  // non-ASCII bytes as they are).
  CHECK(nodes[0].string("name") == "a\"b\\c\nd\xEF\xBF\xBD");
  CHECK(nodes[1].string("name") == "caf\xC3\xA9");
  const auto& edges = doc.at("edges").arr;
  REQUIRE(edges.size() == 6);
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    const bool closure = kEdges[i].kind == MapEdgeKind::kLoopClosure;
    CHECK(edges[i].string("kind") == (closure ? "loop_closure" : "temporal"));
    CHECK(edges[i].number("from") == kEdges[i].from);
    CHECK(edges[i].number("to") == kEdges[i].to);
    CHECK(edges[i].number("frame") == kEdges[i].frame);
    CHECK(edges[i].number("from_frame") == kEdges[i].from_frame);
    CHECK(edges[i].has("score") == closure);
    if (closure) CHECK(edges[i].number("score") == kEdges[i].score);
  }
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}
std::vector<std::string> LinesWith(const std::string& text, const std::string& part) {
  std::vector<std::string> out;
  for (const std::string& l : Lines(text)) {
    if (l.find(part) != std::string::npos) out.push_back(l);
  }
  return out;
}

TEST_CASE("map export: map.dot has one statement per node and per edge") {
  Result<TopologicalMap> built =
      BuildTopologicalMap(SyntheticNodes(), SyntheticRun(), SyntheticNames());
  REQUIRE(built.ok());
  const std::string dot = MapToDot(built.value());
  CHECK(dot.find("digraph pirfnav_map {") != std::string::npos);
  CHECK(dot.substr(dot.size() - 2) == "}\n");
  CHECK(dot.find("4 locations, 3 temporal edges, 3 loop closures (9 frames)") !=
        std::string::npos);
  const std::vector<std::string> nodes = {
      // Revisited locations filled; the name escaped for DOT (the newline a
      // space, quote and backslash with a backslash, U+FFFD for the bad byte).
      "  L0 [label=\"L0\\nframe 1\", tooltip=\"a\\\"b\\\\c d\xEF\xBF\xBD\", style=filled, "
      "fillcolor=\"#c7e9c0\"];",
      "  L1 [label=\"L1\\nframe 2\", tooltip=\"caf\xC3\xA9\", style=filled, "
      "fillcolor=\"#c7e9c0\"];",
      "  L2 [label=\"L2\\nframe 3\", tooltip=\"f3\"];",
      "  L3 [label=\"L3\\nframe 7\", tooltip=\"f7\"];",
  };
  CHECK(LinesWith(dot, "[label=\"L") == nodes);
  const std::string closure = " [style=dashed, color=\"#d62728\", constraint=false, ";
  const std::vector<std::string> edges = {
      "  L0 -> L1 [tooltip=\"frame 2\"];",
      "  L1 -> L2 [tooltip=\"frame 3\"];",
      "  L2 -> L0" + closure + "label=\"5.25\", tooltip=\"frame 4, score 5.2500\"];",
      "  L0 -> L0" + closure + "label=\"7.50\", tooltip=\"frame 5, score 7.5000\"];",
      "  L0 -> L3 [tooltip=\"frame 7\"];",
      "  L3 -> L1" + closure + "label=\"4.00\", tooltip=\"frame 9, score 4.0000\"];",
  };
  CHECK(LinesWith(dot, " -> ") == edges);
}

TEST_CASE("map export: a loaded map and a closure before any placed frame") {
  // L0 and L1 come from a map file (source frames 0, 1); the run starts at
  // frame 10 with a closure onto L1, then a new place.
  std::vector<MapNode> nodes = {Node(0, 0, 40), Node(1, 1, 41), Node(2, 11, 42)};
  const std::vector<FrameResult> run = {Closure(10, 1, 1, 3.5), NewPlace(11)};
  Result<TopologicalMap> built = BuildTopologicalMap(nodes, run, {});
  REQUIRE(built.ok());
  const TopologicalMap& map = built.value();
  CHECK_FALSE(map.nodes[0].in_run);
  CHECK_FALSE(map.nodes[1].in_run);
  CHECK(map.nodes[2].in_run);
  CHECK(map.nodes[0].visits == 0);
  CHECK(map.nodes[1].visits == 1);
  REQUIRE(map.edges.size() == 2);
  CHECK(map.edges[0].kind == MapEdgeKind::kLoopClosure);
  CHECK(map.edges[0].from == -1);
  CHECK(map.edges[0].from_frame == -1);
  CHECK(map.edges[1].kind == MapEdgeKind::kTemporal);
  CHECK(map.edges[1].from == 1);
  CHECK(map.edges[1].to == 2);

  const json_mini::Value doc = json_mini::Parse(MapToJson(map));
  CHECK(doc.at("edges").arr[0].at("from").type == json_mini::Value::kNull);
  CHECK(doc.at("edges").arr[0].at("from_frame").type == json_mini::Value::kNull);
  CHECK_FALSE(doc.at("nodes").arr[0].at("in_run").b);

  const std::string dot = MapToDot(map);
  CHECK(LinesWith(dot, "shape=box").size() == 2);  // loaded locations
  CHECK(LinesWith(dot, "start_f10 [shape=point];").size() == 1);
  CHECK(LinesWith(dot, "start_f10 -> L1 ").size() == 1);
}

TEST_CASE("map export: an empty run gives valid, empty files") {
  Result<TopologicalMap> built = BuildTopologicalMap({}, {}, {});
  REQUIRE(built.ok());
  const json_mini::Value doc = json_mini::Parse(MapToJson(built.value()));
  CHECK(doc.at("nodes").arr.empty());
  CHECK(doc.at("edges").arr.empty());
  CHECK(LinesWith(MapToDot(built.value()), " -> ").empty());
}

TEST_CASE("map export: results that do not fit the map are refused, naming the frame") {
  SUBCASE("closure onto a location the map does not have") {
    Result<TopologicalMap> r =
        BuildTopologicalMap(SyntheticNodes(), {NewPlace(1), Closure(4, 7, 1, 5.0)}, {});
    CHECK(r.status().code() == StatusCode::kDataLoss);
    CHECK(std::string(r.status().message()).find("frame 4") != std::string::npos);
  }
  SUBCASE("closure whose matched frame is not the location's source frame") {
    Result<TopologicalMap> r =
        BuildTopologicalMap(SyntheticNodes(), {NewPlace(1), Closure(4, 0, 3, 5.0)}, {});
    CHECK(r.status().code() == StatusCode::kDataLoss);
  }
  SUBCASE("a stored new place with no location of that frame") {
    Result<TopologicalMap> r = BuildTopologicalMap(SyntheticNodes(), {NewPlace(5)}, {});
    CHECK(r.status().code() == StatusCode::kDataLoss);
    CHECK(std::string(r.status().message()).find("frame 5") != std::string::npos);
  }
}

TEST_CASE("map export: NodesOfMap reads the LocationMap") {
  Arena arena;
  REQUIRE(arena.Allocate(1 << 20).ok());
  LocationMap lm;
  REQUIRE(lm.Init(&arena, 8, 64));
  std::vector<Descriptor> pirfs(5);
  for (auto& d : pirfs) d.v[0] = 1.0f;
  REQUIRE(lm.Add(3, pirfs.data(), 2).ok());
  REQUIRE(lm.Add(8, pirfs.data(), 5).ok());
  const std::vector<MapNode> nodes = NodesOfMap(lm);
  REQUIRE(nodes.size() == 2);
  CHECK(nodes[0].id == 0);
  CHECK(nodes[0].source_frame == 3);
  CHECK(nodes[0].n_pirf == 2);
  CHECK(nodes[1].id == 1);
  CHECK(nodes[1].source_frame == 8);
  CHECK(nodes[1].n_pirf == 5);
}

TEST_CASE("map export: WriteMapFiles makes the folder and both files") {
  const std::string dir = "test_map_export_out/nested";
  Result<TopologicalMap> built =
      BuildTopologicalMap(SyntheticNodes(), SyntheticRun(), SyntheticNames());
  REQUIRE(built.ok());
  REQUIRE(WriteMapFiles(dir, built.value()).ok());
  std::ifstream json(dir + "/map.json"), dot(dir + "/map.dot");
  REQUIRE(json.good());
  REQUIRE(dot.good());
  std::stringstream j, d;
  j << json.rdbuf();
  d << dot.rdbuf();
  CHECK(j.str() == MapToJson(built.value()));
  CHECK(d.str() == MapToDot(built.value()));
  // A path under a regular file cannot be a folder.
  CHECK_FALSE(WriteMapFiles(dir + "/map.json/x", built.value()).ok());
}

}  // namespace
}  // namespace pirfnav
