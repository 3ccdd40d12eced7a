// Panoramic colour frames along a street graph with junctions (GENERATED,
// not a dataset): frames and exact ground truth for junction detection
// (pirfnav/junction), and their luma for the rest of pirfnav.
//
// World. A seeded street graph on a jittered grid of nodes: a random
// spanning tree of the grid (leaves are dead ends) plus a share of the
// remaining grid edges, so the graph has straight roads, corners (two
// streets at a node: not a junction), T (3) and X (4) junctions and dead
// ends. Each street is a strip of road of its own width around its
// segment; ground off the road is kerb, grass, soil or paving, coloured by
// block; above the horizon buildings of seeded colours and heights, and sky.
//
// Camera. A 360 degree panorama (width columns = 360 degrees, the robot's
// heading at the centre column, straight behind split across the left and
// right edges), rows linear in elevation: the bottom row looks
// max_depression_deg down, the row at `horizon` (fraction of the height
// above the bottom row) looks level, the top row max_elevation_deg up.
// Each pixel below the horizon is the ground point the ray hits (camera
// camera_height_m above a flat ground), so every street leaving the
// robot's position is an opening of road colour at its true azimuth,
// wider when near, narrowing to its vanishing point at the horizon. No
// occlusion by buildings.
//
// Route. The robot walks the graph (step_m a frame) along the middle of
// the road (with a small seeded lateral offset), taking at each node the
// least used street (ties seeded; never straight back, except at a dead
// end, where it turns round), for `frames` frames.
//
// Ground truth per frame: the nearest node within junction_radius_m gives
// the number of paths (its degree); elsewhere a road has 2. A frame is a
// junction when that node has degree >= 3.
//
// Everything derives from `seed` through pirfnav::Rng and integer hashes,
// so a (seed, options) pair is one sequence on every platform. Memory: one
// block per buffer taken in Open() (memory_bytes()); Next() renders into
// it and never allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "pirfnav/core/image.h"
#include "pirfnav/core/rgb_image.h"
#include "pirfnav/core/status.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav {

struct PanoramaRouteOptions {
  int width = 360;  // columns = 360 degrees
  int height = 120;
  int frames = 600;
  std::uint64_t seed = 1;
  int grid_columns = 5;  // nodes across, 2..16
  int grid_rows = 4;     // nodes down, 2..16
  double block_m = 40.0;         // node spacing
  double node_jitter_m = 5.0;    // each node moved by up to this per axis
  double extra_edges = 0.35;     // share of non-tree grid edges kept
  double road_half_width_min_m = 3.0;
  double road_half_width_max_m = 5.0;
  double step_m = 1.0;           // robot motion per frame
  double lateral_offset_m = 0.8; // max |offset| from the road's middle
  double junction_radius_m = 8.0;
  double camera_height_m = 1.5;
  double horizon = 0.55;            // fraction of the height above the bottom
  double max_depression_deg = 60.0; // bottom row
  double max_elevation_deg = 40.0;  // top row
  int noise = 8;                    // per-channel uniform noise in [-n, n]
  // Harder worlds (0 / false by default: the clean case). concrete_share:
  // the share of blocks whose off-road ground is grey concrete, a colour
  // a chromaticity model cannot tell from the road. overcast: a grey sky
  // instead of a blue one, so the background model also holds grey.
  double concrete_share = 0.0;
  bool overcast = false;
};

struct PanoramaTruth {
  int paths = 2;          // streets leaving the robot's position
  bool junction = false;  // near a node of degree >= 3
  int node = -1;          // the node within junction_radius_m, or -1
  int degree = 0;         // its degree (0 without a node)
  double distance_m = 0;  // to that node (or to the nearest node)
  double x_m = 0, y_m = 0, heading_deg = 0;
};

class PanoramaRouteSource final : public FrameSource {
 public:
  static constexpr int kMaxNodes = 256;
  static constexpr int kMaxEdges = 2 * kMaxNodes;

  PanoramaRouteSource() = default;
  PanoramaRouteSource(const PanoramaRouteSource&) = delete;
  PanoramaRouteSource& operator=(const PanoramaRouteSource&) = delete;

  // Validates (InvalidArgument naming the field), builds the graph and the
  // route, allocates the frame buffers. May be called again.
  Status Open(const PanoramaRouteOptions& options);
  const PanoramaRouteOptions& options() const { return options_; }
  std::size_t memory_bytes() const { return bytes_; }

  Status Seek(int index);
  // Renders frame `index` into caller buffers (rgb stride >= 3 * width;
  // luma may be an empty span). Const, allocation-free.
  Status RenderTo(int index, const RgbImageSpan& rgb, const GrayImageSpan& luma) const;
  // The colour view of the frame the last Next() returned (its luma is
  // Frame::image); empty before.
  RgbImageView rgb() const { return rgb_view_; }
  Result<PanoramaTruth> Truth(int index) const;

  // The graph, for tests and reports.
  int nodes() const { return n_nodes_; }
  int edges() const { return n_edges_; }
  int degree(int node) const;

 private:
  Status DoNext(Frame* frame) override;
  int DoSize() const override { return options_.frames; }

  struct Node {
    double x = 0, y = 0;
    int degree = 0;
  };
  struct Edge {
    int a = 0, b = 0;
    double half_width = 4.0;
  };
  struct Pose {
    double x = 0, y = 0, heading = 0;  // heading in radians
  };
  bool BuildGraph();
  void BuildRoute();
  bool OnRoad(double x, double y) const;

  PanoramaRouteOptions options_;
  Node node_[kMaxNodes];
  Edge edge_[kMaxEdges];
  int n_nodes_ = 0;
  int n_edges_ = 0;
  std::unique_ptr<Pose[]> poses_;
  std::unique_ptr<std::uint8_t[]> rgb_buf_;
  std::unique_ptr<std::uint8_t[]> luma_buf_;
  RgbImageView rgb_view_;
  std::size_t bytes_ = 0;
  int next_ = 0;
  bool open_ = false;
  char name_[32] = {};
};

}  // namespace pirfnav
