#include "pirfnav/port/panorama_route.h"

#include <cmath>
#include <cstdio>
#include <new>

#include "pirfnav/core/rng.h"
#include "pirfnav/port/luma.h"

namespace pirfnav {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Integer hash of a few coordinates (splitmix64's finaliser), for
// world-fixed textures and per-pixel noise that any frame can recompute.
std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
std::uint64_t Hash(std::uint64_t seed, std::int64_t a, std::int64_t b, std::int64_t c = 0) {
  std::uint64_t h = Mix(seed + 0x9E3779B97F4A7C15ull);
  h = Mix(h ^ static_cast<std::uint64_t>(a));
  h = Mix(h ^ (static_cast<std::uint64_t>(b) * 0x9E3779B97F4A7C15ull));
  return Mix(h ^ (static_cast<std::uint64_t>(c) * 0xC2B2AE3D27D4EB4Full));
}
// Uniform in [0, 1) from a hash.
double Unit(std::uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }
std::int64_t Cell(double v, double size) { return static_cast<std::int64_t>(std::floor(v / size)); }

struct Colour {
  double r, g, b;
};

Colour Scale(Colour c, double f) { return {c.r * f, c.g * f, c.b * f}; }

// Off-road ground types and building colours: varied chroma, none of
// them the road's grey (a grey wall or car park would look like road to a
// chromaticity model: see docs/junctions.md, limits).
constexpr Colour kGround[] = {
    {70, 120, 50},   // grass
    {45, 95, 40},    // hedge
    {135, 100, 60},  // soil
    {160, 90, 70},   // brick paving
};
constexpr Colour kKerb = {190, 165, 135};
constexpr Colour kConcrete = {128, 122, 114};
constexpr Colour kOvercast = {200, 200, 206};
constexpr Colour kBuildings[] = {
    {150, 70, 50},    // red brick
    {190, 170, 90},   // yellow render
    {185, 150, 115},  // sandstone
    {70, 100, 150},   // blue glass
    {90, 60, 45},     // dark brick
    {80, 120, 90},    // green paint
    {200, 180, 150},  // light stone
};

std::uint8_t Clamp8(double v) {
  if (v <= 0.0) return 0;
  if (v >= 255.0) return 255;
  return static_cast<std::uint8_t>(v + 0.5);
}

Status Check(bool ok, const char* field, double value) {
  if (ok) return Status::Ok();
  return Status::Error(StatusCode::kInvalidArgument,
                       "panorama_route.%s = %g is out of range", field, value);
}

double SegmentDistance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  const double ex = ax + t * dx - px, ey = ay + t * dy - py;
  return std::sqrt(ex * ex + ey * ey);
}

}  // namespace

int PanoramaRouteSource::degree(int node) const {
  if (node < 0 || node >= n_nodes_) return 0;
  return node_[node].degree;
}

Status PanoramaRouteSource::Open(const PanoramaRouteOptions& o) {
  open_ = false;
  next_ = 0;
  rgb_view_ = RgbImageView{};
  PIRFNAV_TRY(Check(o.width >= 8 && o.width <= 8192, "width", o.width));
  PIRFNAV_TRY(Check(o.height >= 8 && o.height <= 8192, "height", o.height));
  PIRFNAV_TRY(Check(o.frames >= 1 && o.frames <= 10000000, "frames", o.frames));
  PIRFNAV_TRY(Check(o.grid_columns >= 2 && o.grid_columns <= 16, "grid_columns", o.grid_columns));
  PIRFNAV_TRY(Check(o.grid_rows >= 2 && o.grid_rows <= 16, "grid_rows", o.grid_rows));
  PIRFNAV_TRY(Check(o.block_m >= 10.0 && o.block_m <= 1000.0, "block_m", o.block_m));
  PIRFNAV_TRY(Check(o.node_jitter_m >= 0.0 && o.node_jitter_m <= 0.2 * o.block_m,
                    "node_jitter_m (<= 0.2 block_m)", o.node_jitter_m));
  PIRFNAV_TRY(Check(o.extra_edges >= 0.0 && o.extra_edges <= 1.0, "extra_edges", o.extra_edges));
  PIRFNAV_TRY(Check(o.road_half_width_min_m > 0.0 &&
                        o.road_half_width_min_m <= o.road_half_width_max_m &&
                        o.road_half_width_max_m <= 0.2 * o.block_m,
                    "road_half_width_min_m/max_m", o.road_half_width_min_m));
  PIRFNAV_TRY(Check(o.step_m > 0.0 && o.step_m <= o.block_m, "step_m", o.step_m));
  PIRFNAV_TRY(Check(o.lateral_offset_m >= 0.0 && o.lateral_offset_m < o.road_half_width_min_m,
                    "lateral_offset_m", o.lateral_offset_m));
  PIRFNAV_TRY(Check(o.junction_radius_m > 0.0 && o.junction_radius_m < 0.5 * o.block_m,
                    "junction_radius_m", o.junction_radius_m));
  PIRFNAV_TRY(Check(o.camera_height_m > 0.0 && o.camera_height_m <= 10.0, "camera_height_m",
                    o.camera_height_m));
  PIRFNAV_TRY(Check(o.horizon > 0.05 && o.horizon < 0.95, "horizon", o.horizon));
  PIRFNAV_TRY(Check(o.max_depression_deg > 1.0 && o.max_depression_deg < 89.0,
                    "max_depression_deg", o.max_depression_deg));
  PIRFNAV_TRY(Check(o.max_elevation_deg > 1.0 && o.max_elevation_deg < 89.0,
                    "max_elevation_deg", o.max_elevation_deg));
  PIRFNAV_TRY(Check(o.noise >= 0 && o.noise <= 64, "noise", o.noise));
  PIRFNAV_TRY(Check(o.concrete_share >= 0.0 && o.concrete_share <= 1.0, "concrete_share",
                    o.concrete_share));
  options_ = o;
  if (!BuildGraph()) {
    return Status::Error(StatusCode::kInternal, "panorama_route: graph construction failed");
  }
  const auto pixels = static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height);
  poses_.reset(new (std::nothrow) Pose[static_cast<std::size_t>(o.frames)]);
  rgb_buf_.reset(new (std::nothrow) std::uint8_t[3 * pixels]);
  luma_buf_.reset(new (std::nothrow) std::uint8_t[pixels]);
  if (!poses_ || !rgb_buf_ || !luma_buf_) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "panorama_route: cannot allocate %zu bytes of frame buffers",
                         4 * pixels + sizeof(Pose) * static_cast<std::size_t>(o.frames));
  }
  bytes_ = 4 * pixels + sizeof(Pose) * static_cast<std::size_t>(o.frames);
  BuildRoute();
  std::snprintf(name_, sizeof(name_), "panorama-route");
  open_ = true;
  return Status::Ok();
}

bool PanoramaRouteSource::BuildGraph() {
  const PanoramaRouteOptions& o = options_;
  Rng rng(o.seed * 0x2545F4914F6CDD1Dull + 17);
  auto uniform = [&rng]() { return static_cast<double>(rng.Next() >> 11) * (1.0 / 9007199254740992.0); };
  n_nodes_ = o.grid_columns * o.grid_rows;
  if (n_nodes_ > kMaxNodes) return false;
  for (int r = 0; r < o.grid_rows; ++r) {
    for (int c = 0; c < o.grid_columns; ++c) {
      Node& n = node_[r * o.grid_columns + c];
      n.x = c * o.block_m + o.node_jitter_m * (2.0 * uniform() - 1.0);
      n.y = r * o.block_m + o.node_jitter_m * (2.0 * uniform() - 1.0);
      n.degree = 0;
    }
  }
  // Candidate grid edges, shuffled; Kruskal keeps a random spanning tree,
  // then a share of the rest.
  int cand_a[kMaxEdges], cand_b[kMaxEdges];
  int n_cand = 0;
  for (int r = 0; r < o.grid_rows; ++r) {
    for (int c = 0; c < o.grid_columns; ++c) {
      const int i = r * o.grid_columns + c;
      if (c + 1 < o.grid_columns) {
        cand_a[n_cand] = i;
        cand_b[n_cand++] = i + 1;
      }
      if (r + 1 < o.grid_rows) {
        cand_a[n_cand] = i;
        cand_b[n_cand++] = i + o.grid_columns;
      }
    }
  }
  for (int i = n_cand - 1; i > 0; --i) {
    const int j = static_cast<int>(rng.Below(static_cast<std::uint32_t>(i + 1)));
    const int ta = cand_a[i], tb = cand_b[i];
    cand_a[i] = cand_a[j];
    cand_b[i] = cand_b[j];
    cand_a[j] = ta;
    cand_b[j] = tb;
  }
  int parent[kMaxNodes];
  for (int i = 0; i < n_nodes_; ++i) parent[i] = i;
  auto find = [&parent](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  bool in_tree[kMaxEdges] = {};
  for (int k = 0; k < n_cand; ++k) {
    const int ra = find(cand_a[k]), rb = find(cand_b[k]);
    if (ra == rb) continue;
    parent[ra] = rb;
    in_tree[k] = true;
  }
  n_edges_ = 0;
  for (int k = 0; k < n_cand; ++k) {
    const bool keep = in_tree[k] || uniform() < o.extra_edges;
    const double hw = o.road_half_width_min_m +
                      (o.road_half_width_max_m - o.road_half_width_min_m) * uniform();
    if (!keep) continue;
    Edge& e = edge_[n_edges_++];
    e.a = cand_a[k];
    e.b = cand_b[k];
    e.half_width = hw;
    ++node_[e.a].degree;
    ++node_[e.b].degree;
  }
  return true;
}

void PanoramaRouteSource::BuildRoute() {
  const PanoramaRouteOptions& o = options_;
  Rng rng(o.seed * 0x9E3779B97F4A7C15ull + 5);
  int uses[kMaxEdges] = {};
  // Picks the least used street at `node`, not `from` unless it is the
  // only one; ties by a seeded draw.
  auto next_edge = [&](int node, int from) {
    int best = -1;
    std::uint64_t best_key = 0;
    for (int e = 0; e < n_edges_; ++e) {
      if (edge_[e].a != node && edge_[e].b != node) continue;
      if (e == from && node_[node].degree > 1) continue;
      const std::uint64_t key =
          (static_cast<std::uint64_t>(uses[e]) << 32) | (rng.Next() >> 32);
      if (best < 0 || key < best_key) {
        best = e;
        best_key = key;
      }
    }
    return best;
  };
  int u = static_cast<int>(rng.Below(static_cast<std::uint32_t>(n_nodes_)));
  int e = next_edge(u, -1);
  ++uses[e];
  int v = edge_[e].a == u ? edge_[e].b : edge_[e].a;
  double lateral = o.lateral_offset_m * (2.0 * static_cast<double>(rng.Below(1001)) / 1000.0 - 1.0);
  double pos = 0.0;
  for (int i = 0; i < o.frames; ++i) {
    double len = std::hypot(node_[v].x - node_[u].x, node_[v].y - node_[u].y);
    while (pos >= len) {
      pos -= len;
      const int f = next_edge(v, e);
      ++uses[f];
      e = f;
      u = v;
      v = edge_[e].a == u ? edge_[e].b : edge_[e].a;
      len = std::hypot(node_[v].x - node_[u].x, node_[v].y - node_[u].y);
      lateral = o.lateral_offset_m * (2.0 * static_cast<double>(rng.Below(1001)) / 1000.0 - 1.0);
    }
    const double dx = (node_[v].x - node_[u].x) / len;
    const double dy = (node_[v].y - node_[u].y) / len;
    Pose& p = poses_[static_cast<std::size_t>(i)];
    // The offset fades out towards both nodes, so the robot crosses a
    // node at its centre.
    const double fade = std::fmin(1.0, std::fmin(pos, len - pos) / (2.0 * o.junction_radius_m));
    p.x = node_[u].x + dx * pos - dy * lateral * fade;
    p.y = node_[u].y + dy * pos + dx * lateral * fade;
    p.heading = std::atan2(dy, dx);
    pos += o.step_m;
  }
}

bool PanoramaRouteSource::OnRoad(double x, double y) const {
  for (int e = 0; e < n_edges_; ++e) {
    const Node& a = node_[edge_[e].a];
    const Node& b = node_[edge_[e].b];
    if (SegmentDistance(x, y, a.x, a.y, b.x, b.y) <= edge_[e].half_width) return true;
  }
  return false;
}

Status PanoramaRouteSource::Seek(int index) {
  if (!open_) {
    return Status::Error(StatusCode::kFailedPrecondition, "PanoramaRouteSource: not open");
  }
  if (index < 0 || index > options_.frames) {
    return Status::Error(StatusCode::kInvalidArgument, "PanoramaRouteSource: seek to %d of %d",
                         index, options_.frames);
  }
  next_ = index;
  return Status::Ok();
}

Result<PanoramaTruth> PanoramaRouteSource::Truth(int index) const {
  if (!open_) {
    return Status::Error(StatusCode::kFailedPrecondition, "PanoramaRouteSource: not open");
  }
  if (index < 0 || index >= options_.frames) {
    return Status::Error(StatusCode::kInvalidArgument, "PanoramaRouteSource: frame %d of %d",
                         index, options_.frames);
  }
  const Pose& p = poses_[static_cast<std::size_t>(index)];
  PanoramaTruth t;
  t.x_m = p.x;
  t.y_m = p.y;
  t.heading_deg = p.heading / kDeg;
  int nearest = 0;
  double best = 1e300;
  for (int n = 0; n < n_nodes_; ++n) {
    const double d = std::hypot(node_[n].x - p.x, node_[n].y - p.y);
    if (d < best) {
      best = d;
      nearest = n;
    }
  }
  t.distance_m = best;
  if (best <= options_.junction_radius_m) {
    t.node = nearest;
    t.degree = node_[nearest].degree;
    t.paths = t.degree;
    t.junction = t.degree >= 3;
  }
  return t;
}

Status PanoramaRouteSource::RenderTo(int index, const RgbImageSpan& rgb,
                                     const GrayImageSpan& luma) const {
  if (!open_) {
    return Status::Error(StatusCode::kFailedPrecondition, "PanoramaRouteSource: not open");
  }
  const PanoramaRouteOptions& o = options_;
  if (index < 0 || index >= o.frames) {
    return Status::Error(StatusCode::kInvalidArgument, "PanoramaRouteSource: frame %d of %d",
                         index, o.frames);
  }
  if (rgb.data == nullptr || rgb.width != o.width || rgb.height != o.height ||
      rgb.stride < 3 * static_cast<std::ptrdiff_t>(o.width)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "PanoramaRouteSource: RGB buffer must be %dx%d, stride >= %d", o.width,
                         o.height, 3 * o.width);
  }
  const bool want_luma = luma.data != nullptr;
  if (want_luma && (luma.width != o.width || luma.height != o.height || luma.stride < o.width)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "PanoramaRouteSource: luma buffer must be %dx%d", o.width, o.height);
  }
  const Pose& pose = poses_[static_cast<std::size_t>(index)];
  const std::uint64_t seed = o.seed;
  // Per-sequence colours: the road's grey tint, the sky's blue.
  const double tint_r = 8.0 * (Unit(Hash(seed, 1, 0)) - 0.5);
  const double tint_g = 8.0 * (Unit(Hash(seed, 2, 0)) - 0.5);
  const Colour road_base = {112.0 + tint_r, 112.0 + tint_g, 116.0};
  const Colour sky_base = o.overcast ? kOvercast
                                     : Colour{105.0 + 20.0 * Unit(Hash(seed, 3, 0)),
                                              145.0 + 15.0 * Unit(Hash(seed, 4, 0)), 215.0};
  const double kerb_m = 1.5;
  for (int x = 0; x < o.width; ++x) {
    // Heading at the centre column; columns turn clockwise seen from above.
    const double rel = 2.0 * kPi * (x + 0.5) / o.width - kPi;
    const double az = pose.heading - rel;
    const double ca = std::cos(az), sa = std::sin(az);
    // What stands in this direction: the block 25 m away.
    const double bx = pose.x + 25.0 * ca, by = pose.y + 25.0 * sa;
    const std::uint64_t building = Hash(seed, Cell(bx, o.block_m * 0.5), Cell(by, o.block_m * 0.5), 7);
    const Colour wall = kBuildings[building % (sizeof(kBuildings) / sizeof(kBuildings[0]))];
    const double wall_height = 6.0 + 14.0 * Unit(Mix(building));
    const double wall_top_deg = std::atan2(wall_height - o.camera_height_m, 25.0) / kDeg;
    const double az_deg = az / kDeg;
    for (int y = 0; y < o.height; ++y) {
      const double b = (o.height - y - 0.5) / o.height;  // fraction above the bottom
      Colour c;
      if (b < o.horizon) {
        const double dep = o.max_depression_deg * (1.0 - b / o.horizon) * kDeg;
        double d = o.camera_height_m / std::tan(std::fmax(dep, 0.05 * kDeg));
        if (d > 1000.0) d = 1000.0;
        const double gx = pose.x + d * ca, gy = pose.y + d * sa;
        double margin = 1e300;  // distance beyond the nearest road's edge
        for (int e = 0; e < n_edges_; ++e) {
          const Node& na = node_[edge_[e].a];
          const Node& nb = node_[edge_[e].b];
          const double m = SegmentDistance(gx, gy, na.x, na.y, nb.x, nb.y) - edge_[e].half_width;
          margin = m < margin ? m : margin;
        }
        if (margin <= 0.0) {
          // Asphalt: fine texture, and shadows (chromaticity keeps them road).
          double f = 0.88 + 0.24 * Unit(Hash(seed, Cell(gx, 0.4), Cell(gy, 0.4), 11));
          if (Unit(Hash(seed, Cell(gx, 5.0), Cell(gy, 5.0), 12)) < 0.15) f *= 0.6;
          c = Scale(road_base, f);
        } else if (margin <= kerb_m) {
          c = Scale(kKerb, 0.85 + 0.3 * Unit(Hash(seed, Cell(gx, 0.5), Cell(gy, 0.5), 13)));
        } else {
          const std::uint64_t cell = Hash(seed, Cell(gx, o.block_m * 0.5), Cell(gy, o.block_m * 0.5), 14);
          const Colour g = Unit(Mix(cell)) < o.concrete_share
                               ? kConcrete
                               : kGround[cell % (sizeof(kGround) / sizeof(kGround[0]))];
          c = Scale(g, 0.8 + 0.4 * Unit(Hash(seed, Cell(gx, 0.3), Cell(gy, 0.3), 15)));
        }
      } else {
        const double elev = o.max_elevation_deg * (b - o.horizon) / (1.0 - o.horizon);
        if (elev < wall_top_deg) {
          // Facade: windows as a brightness pattern fixed to the world.
          const bool window = (Cell(az_deg, 3.0) + Cell(elev, 4.0)) % 2 == 0 &&
                              Unit(Hash(seed, Cell(az_deg, 3.0), Cell(elev, 4.0), 16)) < 0.6;
          c = Scale(wall, window ? 0.65 : 0.95 + 0.1 * Unit(Hash(seed, x, y, 17)));
        } else {
          c = Scale(sky_base, 0.9 + 0.15 * (elev / o.max_elevation_deg));
        }
      }
      std::uint8_t* px = rgb.row(y) + 3 * x;
      if (o.noise > 0) {
        const std::uint64_t h = Hash(seed ^ 0xABCDEFull, index, y * o.width + x, 99);
        const double span = 2.0 * o.noise + 1.0;
        c.r += std::floor(span * Unit(h)) - o.noise;
        c.g += std::floor(span * Unit(Mix(h + 1))) - o.noise;
        c.b += std::floor(span * Unit(Mix(h + 2))) - o.noise;
      }
      px[0] = Clamp8(c.r);
      px[1] = Clamp8(c.g);
      px[2] = Clamp8(c.b);
    }
  }
  if (want_luma) {
    PackedRgbToLuma(rgb.data, rgb.stride, 0, o.width, o.height, luma.data, luma.stride);
  }
  return Status::Ok();
}

Status PanoramaRouteSource::DoNext(Frame* frame) {
  if (!open_) {
    return Status::Error(StatusCode::kFailedPrecondition, "PanoramaRouteSource: not open");
  }
  frame->image = GrayImageView{};
  frame->index = next_;
  frame->name = name_;
  frame->decode_ms = 0.0;
  rgb_view_ = RgbImageView{};
  if (next_ >= options_.frames) {
    return Status::Error(StatusCode::kOutOfRange, "end of %d frames", options_.frames);
  }
  const int w = options_.width, h = options_.height;
  const RgbImageSpan rgb{rgb_buf_.get(), w, h, 3 * static_cast<std::ptrdiff_t>(w)};
  const GrayImageSpan luma{luma_buf_.get(), w, h, w};
  PIRFNAV_TRY(RenderTo(next_, rgb, luma));
  ++next_;
  rgb_view_ = rgb.view();
  frame->image = luma.view();
  return Status::Ok();
}

}  // namespace pirfnav
