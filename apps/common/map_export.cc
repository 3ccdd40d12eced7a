#include "map_export.h"

#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "output_files.h"
#include "text_format.h"

namespace pirfnav {
namespace {

std::string JsonNumber(double v) { return std::isfinite(v) ? StrFormat("%.4f", v) : "null"; }
std::string JsonIndex(int v) { return v < 0 ? "null" : StrFormat("%d", v); }

int CountKind(const TopologicalMap& map, MapEdgeKind kind) {
  int n = 0;
  for (const MapEdge& e : map.edges) n += e.kind == kind;
  return n;
}

}  // namespace

const char* MapEdgeKindName(MapEdgeKind kind) {
  return kind == MapEdgeKind::kTemporal ? "temporal" : "loop_closure";
}

std::vector<MapNode> NodesOfMap(const LocationMap& map) {
  std::vector<MapNode> nodes(static_cast<std::size_t>(map.size()));
  for (int i = 0; i < map.size(); ++i) {
    nodes[i].id = i;
    nodes[i].source_frame = map.location(i).source_frame;
    nodes[i].n_pirf = map.location(i).n_pirf;
  }
  return nodes;
}

Result<TopologicalMap> BuildTopologicalMap(
    std::vector<MapNode> nodes, const std::vector<FrameResult>& results,
    const std::vector<std::string>& frame_names) {
  TopologicalMap map;
  std::unordered_map<int, int> by_source;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].id != static_cast<int>(i)) {
      return Status::Error(StatusCode::kInvalidArgument,
                           "map export: node %zu has id %d", i, nodes[i].id);
    }
    by_source[nodes[i].source_frame] = static_cast<int>(i);
    const int f = nodes[i].source_frame;
    if (f >= 0 && f < static_cast<int>(frame_names.size())) nodes[i].name = frame_names[f];
  }
  const int n_nodes = static_cast<int>(nodes.size());
  int at = -1, at_frame = -1;  // where the robot is: location and frame
  for (const FrameResult& r : results) {
    ++map.frames;
    MapEdge e;
    e.frame = r.frame;
    e.from = at;
    e.from_frame = at_frame;
    if (r.decision == Decision::kLoopClosure) {
      if (r.matched_location < 0 || r.matched_location >= n_nodes ||
          nodes[r.matched_location].source_frame != r.matched_frame) {
        return Status::Error(StatusCode::kDataLoss,
                             "map export: frame %d closed a loop with location %d "
                             "(frame %d), which the map does not have",
                             r.frame, r.matched_location, r.matched_frame);
      }
      e.kind = MapEdgeKind::kLoopClosure;
      e.to = r.matched_location;
      e.score = r.score;
      map.edges.push_back(e);
    } else if (r.store == StoreOutcome::kAdded) {
      const auto it = by_source.find(r.frame);
      if (it == by_source.end()) {
        return Status::Error(StatusCode::kDataLoss,
                             "map export: frame %d added a location the map does not have",
                             r.frame);
      }
      e.kind = MapEdgeKind::kTemporal;
      e.to = it->second;
      nodes[e.to].in_run = true;
      if (at >= 0) map.edges.push_back(e);
    } else {
      ++map.unplaced_frames;  // bad image, or the store was full
      continue;
    }
    ++nodes[e.to].visits;
    at = e.to;
    at_frame = r.frame;
  }
  map.nodes = std::move(nodes);
  return map;
}

std::string MapToJson(const TopologicalMap& map) {
  std::string s = "{\n";
  s += "  \"format\": \"pirfnav-topological-map\",\n  \"version\": 1,\n";
  s += StrFormat("  \"frames\": %d,\n  \"unplaced_frames\": %d,\n", map.frames,
              map.unplaced_frames);
  s += "  \"nodes\": [";
  for (std::size_t i = 0; i < map.nodes.size(); ++i) {
    const MapNode& n = map.nodes[i];
    s += i ? ",\n    " : "\n    ";
    s += StrFormat("{\"id\": %d, \"source_frame\": %d, \"name\": \"", n.id, n.source_frame);
    s += JsonEscape(n.name);
    s += StrFormat("\", \"n_pirf\": %d, \"visits\": %d, \"in_run\": %s}", n.n_pirf,
                n.visits, n.in_run ? "true" : "false");
  }
  s += map.nodes.empty() ? "],\n" : "\n  ],\n";
  s += "  \"edges\": [";
  for (std::size_t i = 0; i < map.edges.size(); ++i) {
    const MapEdge& e = map.edges[i];
    s += i ? ",\n    " : "\n    ";
    s += StrFormat("{\"kind\": \"%s\", \"from\": %s, \"to\": %d, \"frame\": %d, "
                "\"from_frame\": %s",
                MapEdgeKindName(e.kind), JsonIndex(e.from).c_str(), e.to, e.frame,
                JsonIndex(e.from_frame).c_str());
    if (e.kind == MapEdgeKind::kLoopClosure) s += ", \"score\": " + JsonNumber(e.score);
    s += "}";
  }
  s += map.edges.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return s;
}

std::string MapToDot(const TopologicalMap& map) {
  const int temporal = CountKind(map, MapEdgeKind::kTemporal);
  const int closures = CountKind(map, MapEdgeKind::kLoopClosure);
  std::string s = "// PIRF-Nav topological map (pirfnav-run --export-map).\n";
  // The graph asks for the spring layout (neato), in which a loop the robot
  // closed looks like a loop; dot's layered layout draws a long chain.
  s += "// Render: dot -Tsvg map.dot -o map.svg  (neato layout; -Kdot: layered,\n";
  s += "// -Ksfdp: thousands of locations)\n";
  s += "digraph pirfnav_map {\n";
  s += StrFormat("  graph [label=\"PIRF-Nav map: %zu locations, %d temporal edges, "
              "%d loop closures (%d frames)\", labelloc=t, layout=neato, overlap=false, "
                 "fontname=\"Helvetica\"];\n",
              map.nodes.size(), temporal, closures, map.frames);
  s += "  node [shape=ellipse, fontname=\"Helvetica\", fontsize=10];\n";
  s += "  edge [fontname=\"Helvetica\", fontsize=9];\n";
  for (const MapNode& n : map.nodes) {
    // Label: location and source frame; the file name as tooltip (SVG).
    s += StrFormat("  L%d [label=\"L%d\\nframe %d\"", n.id, n.id, n.source_frame);
    if (!n.name.empty()) s += ", tooltip=\"" + DotEscape(n.name) + "\"";
    if (n.visits > 1) s += ", style=filled, fillcolor=\"#c7e9c0\"";  // revisited
    if (!n.in_run) s += ", shape=box";  // loaded, not created in this run
    s += "];\n";
  }
  for (const MapEdge& e : map.edges) {
    std::string from = StrFormat("L%d", e.from);
    if (e.from < 0) {  // a closure with no placed frame before it
      from = StrFormat("start_f%d", e.frame);
      s += "  " + from + " [shape=point];\n";
    }
    if (e.kind == MapEdgeKind::kTemporal) {
      s += StrFormat("  %s -> L%d [tooltip=\"frame %d\"];\n", from.c_str(), e.to, e.frame);
    } else {
      s += StrFormat("  %s -> L%d [style=dashed, color=\"#d62728\", constraint=false, "
                  "label=\"%.2f\", tooltip=\"frame %d, score %.4f\"];\n",
                  from.c_str(), e.to, e.score, e.frame, e.score);
    }
  }
  s += "}\n";
  return s;
}

Status WriteMapFiles(const std::string& dir, const TopologicalMap& map) {
  PIRFNAV_TRY(MakeDirectory(dir));
  PIRFNAV_TRY(WriteTextFile(JoinPath(dir, "map.json"), MapToJson(map)));
  return WriteTextFile(JoinPath(dir, "map.dot"), MapToDot(map));
}

}  // namespace pirfnav
