// The topological map of a PIRF-Nav run, for people and graph tools:
// `pirfnav-run --export-map DIR` writes DIR/map.json and DIR/map.dot.
//
// Nodes are the map's locations (index, source frame, PIRFs). Edges follow
// the robot: every processed frame is *at* a location —
//   - a new place that was stored (store kAdded) is at the location it
//     created;
//   - an accepted loop closure is at the matched location (PIRF-Nav
//     discards the closing frame's own model, thesis 4.3.2.4, so the frame
//     has no location of its own: it is merged into the one it recognised);
//   - a bad image or a frame the full store refused is at no location; the
//     path simply continues across it (unplaced_frames counts them).
// Between consecutive placed frames, an edge from where the robot was to
// where it is now:
//   - kind "temporal" when the later frame created its location: temporal
//     adjacency is "this location was first seen right after that one".
//     Every location created in the run except the first has exactly one
//     incoming temporal edge, so temporal edges form a tree (a chain until
//     the first closure; a new place after a closure hangs off the
//     location that was recognised).
//   - kind "loop_closure" when the later frame closed a loop, one edge per
//     accepted closure with its score beta_j - T: previous location ->
//     matched location. It is the transition the closure revealed (RTAB-Map
//     draws the closing node -> old node; here the closing node merged into
//     the old one). Two closures in a row onto the same location give a
//     self-loop; a closure with no placed frame before it has from = -1.
// Repeated traversals are not merged: one edge per event, each naming the
// frame that made it, so a closure can be looked up in the per-frame CSV.
// Offline tooling (after the run): allocates.
#pragma once

#include <string>
#include <vector>

#include "pirfnav/core/status.h"
#include "pirfnav/decision/frame_result.h"
#include "pirfnav/map/location_map.h"

namespace pirfnav {

struct MapNode {
  int id = -1;            // location index in the LocationMap
  int source_frame = -1;  // the frame whose model it is
  int n_pirf = 0;
  std::string name;       // that frame's file name, if known
  int visits = 0;         // frames of the run at this location
  bool in_run = false;    // created by a frame of this run (not loaded)
};

enum class MapEdgeKind { kTemporal, kLoopClosure };
const char* MapEdgeKindName(MapEdgeKind kind);  // "temporal", "loop_closure"

struct MapEdge {
  MapEdgeKind kind = MapEdgeKind::kTemporal;
  int from = -1;        // location of the previous placed frame (-1: none)
  int to = -1;          // location of `frame`
  int frame = -1;       // the frame that made the edge
  int from_frame = -1;  // the previous placed frame (-1: none)
  double score = 0.0;   // loop closure: beta_j - T of the accepted candidate
};

struct TopologicalMap {
  std::vector<MapNode> nodes;  // by id
  std::vector<MapEdge> edges;  // in frame order
  int frames = 0;              // processed frames of the run
  int unplaced_frames = 0;     // bad images and frames the full store refused
};

// The locations of `map` as nodes (visits 0, in_run false, no name).
std::vector<MapNode> NodesOfMap(const LocationMap& map);

// Walks the run's results (in frame order) over `nodes` (ids 0..n-1 in
// order). frame_names[f] names frame f where known (may be shorter).
// DataLoss when the results do not fit the nodes: a stored new place with
// no node of that source frame, or a closure whose matched location is not
// a node or was created by another frame than matched_frame.
Result<TopologicalMap> BuildTopologicalMap(
    std::vector<MapNode> nodes, const std::vector<FrameResult>& results,
    const std::vector<std::string>& frame_names);

// One node or edge a line (see docs/cli.md "Map and pictures" for the fields).
std::string MapToJson(const TopologicalMap& map);
// Graphviz: solid temporal edges, dashed red closures labelled with their
// score (constraint=false, so the layout follows the temporal tree),
// revisited locations filled, loaded ones boxed.
std::string MapToDot(const TopologicalMap& map);

// Makes `dir` and writes dir/map.json and dir/map.dot.
Status WriteMapFiles(const std::string& dir, const TopologicalMap& map);

}  // namespace pirfnav
