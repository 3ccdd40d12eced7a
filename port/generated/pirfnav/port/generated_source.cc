#include "pirfnav/port/generated_source.h"

#include <chrono>
#include <climits>
#include <cmath>
#include <cstring>
#include <new>

namespace pirfnav {
namespace {

// Rows of world above and below the frame: room for the vertical part of
// the revisit offset (plus one row for bilinear interpolation).
constexpr int kMarginRows = 16;
constexpr float kMaxOffsetPx = 8.0f;  // kMarginRows / 2: leaves slack for the +1 row
constexpr int kMinSide = 32;
constexpr int kMaxSide = 4096;
// Caps the panorama (and keeps x in 1/16 px inside int): 2^20 px of route
// is a lap of 16 384 frames at 64 px (~0.5 GB at 480 rows).
constexpr int kMaxStripPx = 1 << 20;
constexpr std::size_t kMaxBlockBytes = std::size_t{1} << 31;

// Salts that split the seed into independent streams.
constexpr std::uint64_t kLoopSalt = 0x6c6f6f70;       // "loop"
constexpr std::uint64_t kDetourSalt = 0x64657472;     // "detr"
constexpr std::uint64_t kLapSalt = 0x6c6170;          // "lap"
constexpr std::uint64_t kJitterSalt = 0x6a6974;       // "jit"
constexpr std::uint64_t kNoiseSalt = 0x6e6f6973;      // "nois"
constexpr std::uint64_t kBackgroundSalt = 0x626b67;   // "bkg"
constexpr std::uint64_t kGrainSalt = 0x6772616e;      // "gran"
constexpr std::uint64_t kSessionSalt = 0x73657373;    // "sess"
constexpr std::uint64_t kStartSalt = 0x73747274;      // "strt"
constexpr int kMaxSession = 1 << 20;

// The sequence's PRNG is defined here on purpose, not taken from
// pirfnav/core/rng.h: a generated sequence is named by (seed, options), so
// its pixels must not change when the core's sampler is retuned.
// splitmix64: one 64-bit word of state, same output everywhere.
std::uint64_t Finalize(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t Mix(std::uint64_t a, std::uint64_t b) {
  return Finalize(a ^ Finalize(b + 0x9E3779B97F4A7C15ull));
}

class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() { return Finalize(state_ += 0x9E3779B97F4A7C15ull); }
  // Uniform in [0, 1) with 53 random bits.
  double Unit() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Range(double lo, double hi) { return lo + (hi - lo) * Unit(); }
  // Uniform integer in [-r, r]. The modulo bias (< 2^-40 for the small r
  // used here) is irrelevant for jitter and cheaper than rejection.
  int Symmetric(int r) {
    const std::uint64_t span = 2 * static_cast<std::uint64_t>(r) + 1;
    return static_cast<int>(Next() % span) - r;
  }

 private:
  std::uint64_t state_;
};

// The key of one of the sequence's random streams: session 0 keeps the
// keys it always had, a later session mixes its number in (so its offsets,
// looks, noise and detour are its own while the route stays the same).
std::uint64_t StreamKey(const GeneratedSequenceOptions& o, std::uint64_t salt) {
  const std::uint64_t base = Mix(o.seed, salt);
  if (o.session == 0) return base;
  return Mix(base, Mix(kSessionSalt, static_cast<std::uint64_t>(o.session)));
}

int Mod(int a, int m) {
  const int r = a % m;
  return r < 0 ? r + m : r;
}

// The route places [*first, *last] (not reduced mod the lap) a frame at
// x_px can be within tolerance_px of: only those within reach steps of its
// own place; all of a lap when that window covers it.
void PlacesWithinReach(double x_px, double tolerance_px, int frames_per_lap, double step_px,
                       int* first, int* last) {
  const double reach_steps = tolerance_px / step_px + 1.0;
  *first = 0;
  *last = frames_per_lap - 1;
  if (2.0 * reach_steps + 1.0 < frames_per_lap) {
    const int centre = static_cast<int>(std::floor(x_px / step_px + 0.5));
    const int reach = static_cast<int>(reach_steps);
    *first = centre - reach;
    *last = centre + reach;
  }
}

std::size_t AlignUp(std::size_t n) { return (n + 63) & ~std::size_t{63}; }

// ---- World texture -------------------------------------------------------
//
// Only + - * / and sqrt on doubles (all correctly rounded in IEEE 754, and
// GCC does not contract to FMA in ISO mode) and no sin/exp/pow, whose libm
// results may differ in the last bit: the world is the same on every
// platform.

struct Canvas {
  std::uint8_t* data;
  int width;
  int height;
  std::ptrdiff_t stride;
  bool periodic;  // x wraps at width (the closed route)

  std::uint8_t* row(int y) const { return data + y * stride; }
};

// Smooth lattice noise in [0, 1) with no stored lattice: node values are
// hashes of their coordinates, so any route length costs no memory.
class ValueNoise {
 public:
  ValueNoise(std::uint64_t key, const Canvas& canvas, double spacing_px)
      : key_(key) {
    nodes_x_ = static_cast<int>(canvas.width / spacing_px);
    if (nodes_x_ < 1) nodes_x_ = 1;
    // Periodic canvas: fit a whole number of cells into the width so the
    // texture has no seam where the route closes.
    step_x_ = canvas.periodic ? static_cast<double>(canvas.width) / nodes_x_
                              : spacing_px;
    step_y_ = spacing_px;
    periodic_ = canvas.periodic;
  }

  double At(int x, int y) const {
    const double gx = (x + 0.5) / step_x_;
    const double gy = (y + 0.5) / step_y_;
    const int ix = static_cast<int>(gx);  // x, y >= 0: truncation is floor
    const int iy = static_cast<int>(gy);
    const double fx = Smooth(gx - ix);
    const double fy = Smooth(gy - iy);
    const int ix1 = periodic_ ? Mod(ix + 1, nodes_x_) : ix + 1;
    const int ix0 = periodic_ ? Mod(ix, nodes_x_) : ix;
    const double v00 = Node(ix0, iy), v10 = Node(ix1, iy);
    const double v01 = Node(ix0, iy + 1), v11 = Node(ix1, iy + 1);
    const double top = v00 + (v10 - v00) * fx;
    const double bottom = v01 + (v11 - v01) * fx;
    return top + (bottom - top) * fy;
  }

 private:
  static double Smooth(double t) { return t * t * (3.0 - 2.0 * t); }
  double Node(int ix, int iy) const {
    const std::uint64_t h =
        Mix(key_, (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) |
                      static_cast<std::uint32_t>(iy));
    return static_cast<double>(h >> 11) * 0x1.0p-53;
  }

  std::uint64_t key_;
  int nodes_x_ = 1;
  double step_x_ = 1.0;
  double step_y_ = 1.0;
  bool periodic_ = false;
};

enum class ShapeKind { kEllipse, kRing, kRectangle, kBlob };

struct Shape {
  ShapeKind kind;
  double cx, cy;  // centre
  double a, b;    // half-axes along (c, s) and across it
  double c, s;    // unit direction of the first axis
  int value;      // target intensity (kBlob: signed amplitude)
  double gu, gv;  // shading: intensity slope per px along u and v
  int alpha;      // opacity in 1/256 (opaque kinds)
};

void Blend(std::uint8_t* p, int value, int alpha) {
  value = value < 0 ? 0 : (value > 255 ? 255 : value);
  *p = static_cast<std::uint8_t>(*p + (((value - *p) * alpha) >> 8));
}

void DrawShape(const Canvas& canvas, const Shape& sh) {
  const double reach = sh.kind == ShapeKind::kRectangle
                           ? std::sqrt(sh.a * sh.a + sh.b * sh.b)
                           : (sh.a > sh.b ? sh.a : sh.b);
  int y0 = static_cast<int>(std::floor(sh.cy - reach));
  int y1 = static_cast<int>(std::ceil(sh.cy + reach));
  int x0 = static_cast<int>(std::floor(sh.cx - reach));
  int x1 = static_cast<int>(std::ceil(sh.cx + reach));
  if (y0 < 0) y0 = 0;
  if (y1 > canvas.height - 1) y1 = canvas.height - 1;
  if (!canvas.periodic) {
    if (x0 < 0) x0 = 0;
    if (x1 > canvas.width - 1) x1 = canvas.width - 1;
  }
  const double ia2 = 1.0 / (sh.a * sh.a);
  const double ib2 = 1.0 / (sh.b * sh.b);
  for (int y = y0; y <= y1; ++y) {
    std::uint8_t* row = canvas.row(y);
    const double dy = y + 0.5 - sh.cy;
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - sh.cx;
      const double u = dx * sh.c + dy * sh.s;
      const double v = dy * sh.c - dx * sh.s;
      const double t = u * u * ia2 + v * v * ib2;
      std::uint8_t* p = row + (canvas.periodic ? Mod(x, canvas.width) : x);
      switch (sh.kind) {
        case ShapeKind::kEllipse:
          if (t <= 1.0) Blend(p, sh.value + static_cast<int>(sh.gu * u + sh.gv * v), sh.alpha);
          break;
        case ShapeKind::kRing:
          if (t <= 1.0 && t >= 0.4) Blend(p, sh.value + static_cast<int>(sh.gu * u + sh.gv * v), sh.alpha);
          break;
        case ShapeKind::kRectangle:
          if (u * u <= sh.a * sh.a && v * v <= sh.b * sh.b) Blend(p, sh.value + static_cast<int>(sh.gu * u + sh.gv * v), sh.alpha);
          break;
        case ShapeKind::kBlob:
          if (t < 1.0) {
            const double w = (1.0 - t) * (1.0 - t);
            int q = *p + static_cast<int>(sh.value * w);
            *p = static_cast<std::uint8_t>(q < 0 ? 0 : (q > 255 ? 255 : q));
          }
          break;
      }
    }
  }
}

Shape RandomShape(SplitMix& rng, const Canvas& canvas, double r_min, double r_max) {
  Shape sh{};
  const std::uint64_t k = rng.Next() % 8;
  // Mostly hard-edged shapes (corners and T-junctions are where SIFT finds
  // stable, distinctive points); soft blobs add DoG-friendly extrema.
  sh.kind = k < 3 ? ShapeKind::kEllipse
          : k < 5 ? ShapeKind::kRectangle
          : k < 6 ? ShapeKind::kRing
                  : ShapeKind::kBlob;
  sh.a = rng.Range(r_min, r_max);
  sh.b = sh.a * rng.Range(0.35, 1.0);
  sh.cx = rng.Range(0.0, canvas.width);
  sh.cy = rng.Range(-0.5 * sh.a, canvas.height + 0.5 * sh.a);
  // A random direction without trigonometry: a point in the unit disc,
  // normalised (rejection keeps the angle uniform).
  double c = 0, s = 0, n2 = 0;
  do {
    c = rng.Range(-1.0, 1.0);
    s = rng.Range(-1.0, 1.0);
    n2 = c * c + s * s;
  } while (n2 > 1.0 || n2 < 1e-4);
  const double n = std::sqrt(n2);
  sh.c = c / n;
  sh.s = s / n;
  if (sh.kind == ShapeKind::kBlob) {
    const int amp = 40 + static_cast<int>(rng.Next() % 80);
    sh.value = (rng.Next() & 1) ? amp : -amp;
  } else {
    sh.value = static_cast<int>(rng.Next() % 256);
    sh.alpha = 150 + static_cast<int>(rng.Next() % 107);  // 150..256
    // Shading: up to +-100 gray levels across the shape. Flat fills make
    // every shape of a size look alike to SIFT; a random gradient makes each
    // one (and its junctions with neighbours) distinctive, which is what
    // keeps far-away places from matching.
    sh.gu = rng.Range(-100.0, 100.0) / sh.a;
    sh.gv = rng.Range(-100.0, 100.0) / sh.b;
  }
  return sh;
}

// Draws the world into `canvas`: a smooth background, three tiers of
// overlapping shaded primitives from large to small (so small detail is not
// buried), then faint grain, as a camera sensor would add; stronger grain
// only added unstable single-scale keypoints.
void DrawWorld(const Canvas& canvas, std::uint64_t key) {
  const ValueNoise background(Mix(key, kBackgroundSalt), canvas, 96.0);
  const ValueNoise grain(Mix(key, kGrainSalt), canvas, 3.0);
  for (int y = 0; y < canvas.height; ++y) {
    std::uint8_t* row = canvas.row(y);
    for (int x = 0; x < canvas.width; ++x) {
      row[x] = static_cast<std::uint8_t>(60.0 + 140.0 * background.At(x, y));
    }
  }

  struct Tier {
    double r_min, r_max;
    int px_per_shape;  // density: one shape per this much area
  };
  // Half-axes 2..30 px, i.e. shapes 4..60 px across. Densities tuned with
  // OpenCV SIFT (defaults) on 640x480 crops: ~1300 keypoints per frame.
  // Denser worlds gave 4000+, which only costs the pipeline time.
  constexpr Tier kTiers[] = {{14.0, 30.0, 1500}, {6.0, 14.0, 1200}, {2.0, 6.0, 5000}};
  SplitMix rng(key);
  const long long area = static_cast<long long>(canvas.width) * canvas.height;
  for (const Tier& tier : kTiers) {
    const long long count = area / tier.px_per_shape + 1;
    for (long long i = 0; i < count; ++i) {
      DrawShape(canvas, RandomShape(rng, canvas, tier.r_min, tier.r_max));
    }
  }

  for (int y = 0; y < canvas.height; ++y) {
    std::uint8_t* row = canvas.row(y);
    for (int x = 0; x < canvas.width; ++x) {
      const int q = row[x] + static_cast<int>(4.0 * grain.At(x, y)) - 2;
      row[x] = static_cast<std::uint8_t>(q < 0 ? 0 : (q > 255 ? 255 : q));
    }
  }
}

// ---- Frame rendering -----------------------------------------------------

// Lap 1 and the detour: a plain crop at whole-pixel position.
void RenderClean(const std::uint8_t* strip, std::ptrdiff_t stride, int x, int y,
                 GrayImageSpan out) {
  for (int r = 0; r < out.height; ++r) {
    std::memcpy(out.row(r), strip + (y + r) * stride + x,
                static_cast<std::size_t>(out.width));
  }
}

// Revisits: bilinear crop at 1/16 px, then the lap's contrast/brightness
// (a 256-entry table) and uniform per-pixel noise. Integer arithmetic only,
// one weight set per frame since the offset is the same for every pixel.
void RenderPerturbed(const std::uint8_t* strip, std::ptrdiff_t stride, int x16, int y16,
                     const int* tone, const int* noise, std::uint64_t noise_seed,
                     GrayImageSpan out) {
  const int xi = x16 >> 4, fx = x16 & 15;
  const int yi = y16 >> 4, fy = y16 & 15;
  const int w00 = (16 - fx) * (16 - fy), w10 = fx * (16 - fy);
  const int w01 = (16 - fx) * fy, w11 = fx * fy;
  SplitMix rng(noise_seed);
  for (int r = 0; r < out.height; ++r) {
    const std::uint8_t* r0 = strip + (yi + r) * stride + xi;
    const std::uint8_t* r1 = r0 + stride;
    std::uint8_t* o = out.row(r);
    std::uint64_t bits = 0;
    for (int x = 0; x < out.width; ++x) {
      if ((x & 7) == 0) bits = rng.Next();  // 8 noise bytes per draw
      const int v = (w00 * r0[x] + w10 * r0[x + 1] + w01 * r1[x] + w11 * r1[x + 1] + 128) >> 8;
      const int q = tone[v] + noise[bits & 255];
      bits >>= 8;
      o[x] = static_cast<std::uint8_t>(q < 0 ? 0 : (q > 255 ? 255 : q));
    }
  }
}

struct LapLook {
  int gain_permille;  // contrast change, e.g. +37 = 3.7% more contrast
  int bias;           // brightness shift in gray levels
};

LapLook LookOfLap(const GeneratedSequenceOptions& o, int lap) {
  SplitMix rng(Mix(StreamKey(o, kLapSalt), static_cast<std::uint64_t>(lap)));
  // Skip the two draws used for the lap's offset (see RevisitOffset16).
  rng.Next();
  rng.Next();
  const int g = static_cast<int>(std::lround(o.revisit_gain * 1000.0f));
  const int b = static_cast<int>(std::lround(o.revisit_gain * 128.0f));
  LapLook look;
  look.gain_permille = rng.Symmetric(g);
  look.bias = rng.Symmetric(b);
  return look;
}

// Camera offset of a revisit frame in 1/16 px: mostly a per-lap offset (the
// camera drives a slightly different line each lap), plus a little per-frame
// jitter (vibration); together never beyond revisit_offset_px.
void RevisitOffset16(const GeneratedSequenceOptions& o, int lap, int index, int* dx16,
                     int* dy16) {
  const int max16 = static_cast<int>(std::lround(o.revisit_offset_px * 16.0f));
  const int lap16 = max16 * 3 / 4;
  const int jitter16 = max16 - lap16;
  SplitMix lap_rng(Mix(StreamKey(o, kLapSalt), static_cast<std::uint64_t>(lap)));
  SplitMix frame_rng(Mix(StreamKey(o, kJitterSalt), static_cast<std::uint64_t>(index)));
  *dx16 = lap_rng.Symmetric(lap16) + frame_rng.Symmetric(jitter16);
  *dy16 = lap_rng.Symmetric(lap16) + frame_rng.Symmetric(jitter16);
}

// Squared distance from a revisit camera to the lap-1 camera at x = ref_x
// (y = 0), the short way round the closed route.
double LoopDistance2(const GeneratedFrameInfo& q, int ref_x, int route) {
  double dx = q.x_px - ref_x;  // both in [0, route): dx in (-route, route)
  if (dx > 0.5 * route) dx -= route;
  if (dx < -0.5 * route) dx += route;
  return dx * dx + q.y_px * q.y_px;
}

Status Invalid(const char* format, int value) {
  return Status::Error(StatusCode::kInvalidArgument, format, value);
}

}  // namespace

Status GeneratedSource::Open(const GeneratedSequenceOptions& o) {
  block_.reset();
  block_bytes_ = 0;
  loop_ = detour_ = frame_ = nullptr;
  start_place_ = 0;
  total_frames_ = 0;
  next_index_ = 0;

  if (o.width < kMinSide || o.width > kMaxSide) {
    return Invalid("generated: width must be in [32, 4096], got %d", o.width);
  }
  if (o.height < kMinSide || o.height > kMaxSide) {
    return Invalid("generated: height must be in [32, 4096], got %d", o.height);
  }
  if (o.step_px < 1 || o.step_px > o.width) {
    return Invalid("generated: step_px must be in [1, width], got %d", o.step_px);
  }
  if (o.frames_per_lap < 1) {
    return Invalid("generated: frames_per_lap must be >= 1, got %d", o.frames_per_lap);
  }
  const long long route = static_cast<long long>(o.frames_per_lap) * o.step_px;
  // A route shorter than a frame would show the same world twice in one
  // frame: the "no repeating tile" promise would break.
  if (route < o.width || route > kMaxStripPx) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: frames_per_lap * step_px (route length %lld px) must be "
                         "in [width, %d]; frames_per_lap=%d",
                         route, kMaxStripPx, o.frames_per_lap);
  }
  if (o.laps < 1) return Invalid("generated: laps must be >= 1, got %d", o.laps);
  if (o.new_territory_frames < 0 ||
      static_cast<long long>(o.new_territory_frames) * o.step_px > kMaxStripPx) {
    return Invalid("generated: new_territory_frames must be in [0, 2^20 / step_px], got %d",
                   o.new_territory_frames);
  }
  const long long total =
      static_cast<long long>(o.laps) * o.frames_per_lap + o.new_territory_frames;
  if (total > INT_MAX) {
    return Invalid("generated: laps * frames_per_lap + new_territory_frames exceeds INT_MAX; "
                   "laps=%d",
                   o.laps);
  }
  // Written as !(in range) so that NaN is rejected too.
  if (!(o.revisit_offset_px >= 0.0f && o.revisit_offset_px <= kMaxOffsetPx)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: revisit_offset_px must be in [0, 8], got %g",
                         static_cast<double>(o.revisit_offset_px));
  }
  if (!(o.revisit_gain >= 0.0f && o.revisit_gain <= 0.5f)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: revisit_gain must be in [0, 0.5], got %g",
                         static_cast<double>(o.revisit_gain));
  }
  if (o.revisit_noise < 0 || o.revisit_noise > 64) {
    return Invalid("generated: revisit_noise must be in [0, 64], got %d", o.revisit_noise);
  }
  if (o.start_place != kRandomStartPlace &&
      (o.start_place < 0 || o.start_place >= o.frames_per_lap)) {
    return Invalid("generated: start_place must be in [0, frames_per_lap) or -1 (random), "
                   "got %d",
                   o.start_place);
  }
  if (o.session < 0 || o.session > kMaxSession) {
    return Invalid("generated: session must be in [0, 2^20], got %d", o.session);
  }

  const int rows = o.height + 2 * kMarginRows;
  // The loop strip holds the periodic world plus a copy of its first
  // width+1 columns, so every crop (and its bilinear neighbour column) is
  // contiguous even across the point where the route closes.
  const int loop_cols = static_cast<int>(route) + o.width + 1;
  const int detour_cols =
      o.new_territory_frames > 0 ? o.new_territory_frames * o.step_px + o.width : 0;
  const std::size_t loop_bytes = AlignUp(static_cast<std::size_t>(loop_cols) * rows);
  const std::size_t detour_bytes = AlignUp(static_cast<std::size_t>(detour_cols) * rows);
  const std::size_t frame_bytes = AlignUp(static_cast<std::size_t>(o.width) * o.height);
  const std::size_t bytes = loop_bytes + detour_bytes + frame_bytes;
  if (bytes > kMaxBlockBytes) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "generated: options need %zu bytes (limit %zu); reduce "
                         "frames_per_lap, step_px or height",
                         bytes, kMaxBlockBytes);
  }
  std::unique_ptr<std::uint8_t[]> block(new (std::nothrow) std::uint8_t[bytes]);
  if (block == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "generated: cannot allocate %zu bytes", bytes);
  }

  options_ = o;
  block_ = std::move(block);
  block_bytes_ = bytes;
  loop_ = block_.get();
  detour_ = loop_ + loop_bytes;
  frame_ = detour_ + detour_bytes;
  loop_stride_ = loop_cols;
  detour_stride_ = detour_cols;
  route_px_ = static_cast<int>(route);
  total_frames_ = static_cast<int>(total);
  start_place_ = o.start_place;
  if (o.start_place == kRandomStartPlace) {
    SplitMix start_rng(Mix(StreamKey(o, kStartSalt), static_cast<std::uint64_t>(o.session)));
    start_place_ =
        static_cast<int>(start_rng.Next() % static_cast<std::uint64_t>(o.frames_per_lap));
  }

  const Canvas loop{loop_, route_px_, rows, loop_stride_, true};
  DrawWorld(loop, Mix(o.seed, kLoopSalt));
  for (int y = 0; y < rows; ++y) {
    std::uint8_t* row = loop.row(y);
    for (int x = route_px_; x < loop_cols; ++x) row[x] = row[x - route_px_];
  }
  if (detour_cols > 0) {
    const Canvas detour{detour_, detour_cols, rows, detour_stride_, false};
    DrawWorld(detour, StreamKey(o, kDetourSalt));
  }
  return Status::Ok();
}

Status GeneratedSource::CheckIndex(int index) const {
  if (!is_open()) {
    return Status::Error(StatusCode::kFailedPrecondition, "generated: Open() not called");
  }
  if (index < 0 || index >= total_frames_) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: index %d outside [0, %d)", index, total_frames_);
  }
  return Status::Ok();
}

Status GeneratedSource::Seek(int index) {
  if (!is_open()) {
    return Status::Error(StatusCode::kFailedPrecondition, "generated: Open() not called");
  }
  if (index < 0 || index > total_frames_) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: Seek index %d outside [0, %d]", index, total_frames_);
  }
  next_index_ = index;
  return Status::Ok();
}

GeneratedSource::Pose GeneratedSource::PoseOf(int index) const {
  const GeneratedSequenceOptions& o = options_;
  Pose pose;
  pose.y16 = kMarginRows * 16;
  int place = 0;  // on the route
  if (index < o.frames_per_lap) {
    place = Mod(start_place_ + index, o.frames_per_lap);
    if (o.session == 0) {  // the first visit: plain crops
      pose.strip = loop_;
      pose.stride = loop_stride_;
      pose.x16 = place * o.step_px * 16;
      return pose;
    }
  } else if (index - o.frames_per_lap < o.new_territory_frames) {
    pose.strip = detour_;
    pose.stride = detour_stride_;
    pose.x16 = (index - o.frames_per_lap) * o.step_px * 16;
    return pose;
  } else {
    const int revisit = index - o.frames_per_lap - o.new_territory_frames;
    place = Mod(start_place_ + revisit % o.frames_per_lap, o.frames_per_lap);
    pose.lap = 2 + revisit / o.frames_per_lap;
  }
  pose.perturbed = true;
  int dx16 = 0, dy16 = 0;
  RevisitOffset16(o, pose.lap, index, &dx16, &dy16);
  pose.strip = loop_;
  pose.stride = loop_stride_;
  pose.x16 = Mod(place * o.step_px * 16 + dx16, route_px_ * 16);
  pose.y16 += dy16;
  return pose;
}

Status GeneratedSource::RenderTo(int index, GrayImageSpan out) const {
  PIRFNAV_TRY(CheckIndex(index));
  if (out.data == nullptr || out.width != options_.width || out.height != options_.height ||
      out.stride < out.width) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: output must be %dx%d with stride >= width, got %dx%d "
                         "stride %td",
                         options_.width, options_.height, out.width, out.height, out.stride);
  }
  const Pose pose = PoseOf(index);
  if (!pose.perturbed) {
    RenderClean(pose.strip, pose.stride, pose.x16 >> 4, pose.y16 >> 4, out);
    return Status::Ok();
  }
  // Tables sized 256 on the stack: per-frame set-up, no heap.
  const LapLook look = LookOfLap(options_, pose.lap);
  int tone[256];
  for (int v = 0; v < 256; ++v) {
    const int t = (v - 128) * (1000 + look.gain_permille);
    const int scaled = t >= 0 ? (t + 500) / 1000 : -((-t + 500) / 1000);
    tone[v] = 128 + scaled + look.bias;
  }
  int noise[256];
  const int n = options_.revisit_noise;
  for (int b = 0; b < 256; ++b) noise[b] = ((b * (2 * n + 1)) >> 8) - n;
  const std::uint64_t noise_seed =
      Mix(StreamKey(options_, kNoiseSalt), static_cast<std::uint64_t>(index));
  RenderPerturbed(pose.strip, pose.stride, pose.x16, pose.y16, tone, noise, noise_seed, out);
  return Status::Ok();
}

Status GeneratedSource::DoNext(Frame* frame) {
  if (!is_open()) {
    return Status::Error(StatusCode::kFailedPrecondition, "generated: Open() not called");
  }
  if (next_index_ >= total_frames_) {
    return Status::Error(StatusCode::kOutOfRange, "generated: end of sequence (%d frames)",
                         total_frames_);
  }
  const int index = next_index_++;
  const auto start = std::chrono::steady_clock::now();
  const GrayImageSpan span{frame_, options_.width, options_.height, options_.width};
  PIRFNAV_TRY(RenderTo(index, span));
  const auto end = std::chrono::steady_clock::now();
  std::snprintf(name_, sizeof(name_), "generated/%06d", index);
  frame->image = span.view();
  frame->index = index;
  frame->name = name_;
  frame->decode_ms = std::chrono::duration<double, std::milli>(end - start).count();
  return Status::Ok();
}

Result<GeneratedFrameInfo> GeneratedSource::Info(int index) const {
  PIRFNAV_TRY(CheckIndex(index));
  const Pose pose = PoseOf(index);
  GeneratedFrameInfo info;
  const int f = options_.frames_per_lap;
  if (index < f) {
    info.segment = GeneratedSegment::kFirstLap;
    info.place = index;
  } else if (index < f + options_.new_territory_frames) {
    info.segment = GeneratedSegment::kNewTerritory;
    info.place = index - f;
  } else {
    info.segment = GeneratedSegment::kRevisit;
    info.place = (index - f - options_.new_territory_frames) % f;
  }
  info.route_place = info.segment == GeneratedSegment::kNewTerritory
                         ? -1
                         : Mod(start_place_ + info.place, f);
  info.lap = pose.lap;
  info.x_px = pose.x16 / 16.0;
  info.y_px = (pose.y16 - kMarginRows * 16) / 16.0;
  return info;
}

Result<int> GeneratedSource::References(int query, double tolerance_px, int* out,
                                        int capacity) const {
  Result<GeneratedFrameInfo> info_or = Info(query);
  if (!info_or.ok()) return info_or.status();
  if (!(tolerance_px >= 0.0) || capacity < 0 || (out == nullptr && capacity > 0)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: References needs tolerance_px >= 0 and an output "
                         "array for capacity %d",
                         capacity);
  }
  int count = 0;
  VisitReferences(query, info_or.value(), tolerance_px, [&](int ref) {
    if (count < capacity) out[count] = ref;
    ++count;
  });
  return count;
}

template <typename Visit>
void GeneratedSource::VisitReferences(int query, const GeneratedFrameInfo& q,
                                      double tolerance_px, Visit&& add) const {
  if (q.segment == GeneratedSegment::kNewTerritory) return;
  const int f = options_.frames_per_lap;
  int first = 0, last = 0;
  PlacesWithinReach(q.x_px, tolerance_px, f, options_.step_px, &first, &last);
  const double tol2 = tolerance_px * tolerance_px;
  // j runs over route places; the lap-1 frame at place j is j - start.
  for (int j = first; j <= last; ++j) {
    const int ref = Mod(j - start_place_, f);
    // Within lap 1 only the wrap-around counts: the last frames close the
    // loop onto the first ones. Frames just behind the query are the same
    // stretch of road seen a moment ago, not a revisit.
    if (q.segment == GeneratedSegment::kFirstLap && 2 * (query - ref) < f) continue;
    // Session 0's lap 1 is at whole places; a later session's has offsets.
    const int ref_x = options_.session == 0
                          ? Mod(j, f) * options_.step_px
                          : static_cast<int>(std::lround(Info(ref).value().x_px));
    if (LoopDistance2(q, ref_x, route_px_) <= tol2) add(ref);
  }
  if (q.segment != GeneratedSegment::kRevisit) return;
  // A revisit also sees the earlier revisit laps' frames of its place, and
  // (as lap 1 does) its own lap's first frames once it wraps round: the
  // same views with their own small offsets, so they are measured from
  // their own camera position.
  const int lap2 = f + options_.new_territory_frames;
  const int own_lap_start = lap2 + (q.lap - 2) * f;
  for (int lap_start = lap2; lap_start <= query; lap_start += f) {
    for (int j = first; j <= last; ++j) {
      const int ref = lap_start + Mod(j - start_place_, f);
      if (ref >= query) continue;
      if (lap_start == own_lap_start && 2 * (query - ref) < f) continue;  // just behind
      const GeneratedFrameInfo r = Info(ref).value();
      if (LoopDistance2(q, static_cast<int>(std::lround(r.x_px)), route_px_) <= tol2) add(ref);
    }
  }
}

bool GeneratedSource::SameWorld(const GeneratedSource& other) const {
  return is_open() && other.is_open() && options_.seed == other.options_.seed &&
         options_.height == other.options_.height && route_px_ == other.route_px_;
}

Result<int> GeneratedSource::CrossReferences(const GeneratedSource& earlier, int query,
                                             double tolerance_px, int* out,
                                             int capacity) const {
  Result<GeneratedFrameInfo> info_or = Info(query);
  if (!info_or.ok()) return info_or.status();
  if (!earlier.is_open()) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "generated: CrossReferences: the earlier source is not open");
  }
  if (!(tolerance_px >= 0.0) || capacity < 0 || (out == nullptr && capacity > 0)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: CrossReferences needs tolerance_px >= 0 and an output "
                         "array for capacity %d",
                         capacity);
  }
  int count = 0;
  auto add = [&](int ref) {
    if (count < capacity) out[count] = ref;
    ++count;
  };
  if (!SameWorld(earlier)) return count;
  const GeneratedFrameInfo q = info_or.value();
  const GeneratedSequenceOptions& e = earlier.options_;
  const double tol2 = tolerance_px * tolerance_px;
  if (q.segment == GeneratedSegment::kNewTerritory) {
    // The same detour only within one session (its strip is drawn from
    // (seed, session) and its length).
    if (e.session != options_.session || e.new_territory_frames != options_.new_territory_frames) {
      return count;
    }
    for (int j = 0; j < e.new_territory_frames; ++j) {
      const int ref = e.frames_per_lap + j;
      const GeneratedFrameInfo r = earlier.Info(ref).value();
      const double dx = q.x_px - r.x_px, dy = q.y_px - r.y_px;
      if (dx * dx + dy * dy <= tol2) add(ref);
    }
    return count;
  }
  const int f = e.frames_per_lap;
  int first = 0, last = 0;
  PlacesWithinReach(q.x_px, tolerance_px, f, e.step_px, &first, &last);
  for (int lap = 1; lap <= e.laps; ++lap) {
    const int lap_start = lap == 1 ? 0 : f + e.new_territory_frames + (lap - 2) * f;
    for (int j = first; j <= last; ++j) {  // route places
      const int ref = lap_start + Mod(j - earlier.start_place_, f);
      const GeneratedFrameInfo r = earlier.Info(ref).value();
      double dx = q.x_px - r.x_px;  // both in [0, route): the short way round
      if (dx > 0.5 * route_px_) dx -= route_px_;
      if (dx < -0.5 * route_px_) dx += route_px_;
      const double dy = q.y_px - r.y_px;
      if (dx * dx + dy * dy <= tol2) add(ref);
    }
  }
  return count;
}

Status GeneratedSource::WriteGroundTruthCsv(std::FILE* file, double tolerance_px) const {
  if (!is_open()) {
    return Status::Error(StatusCode::kFailedPrecondition, "generated: Open() not called");
  }
  if (file == nullptr || !(tolerance_px >= 0.0)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "generated: WriteGroundTruthCsv needs a file and tolerance_px >= 0");
  }
  const GeneratedSequenceOptions& o = options_;
  const int f = o.frames_per_lap;
  const int n = o.new_territory_frames;
  std::fprintf(file,
               "# pirfnav GENERATED image sequence (synthetic world, not a real dataset)\n"
               "# seed=%llu width=%d height=%d frames_per_lap=%d laps=%d "
               "new_territory_frames=%d step_px=%d\n"
               "# revisit_offset_px=%g revisit_gain=%g revisit_noise=%d\n"
               "# frames [0,%d) lap 1 (new places; its last frames close the loop onto "
               "its first); [%d,%d) new territory (never revisited); [%d,%d) laps 2..%d "
               "(revisits of lap 1)\n"
               "# a query revisits a lap-1 reference when their camera positions are "
               "within tolerance_px=%g; frames not listed have no reference\n"
               "# query,reference (0-based frame indices)\n",
               static_cast<unsigned long long>(o.seed), o.width, o.height, f, o.laps, n,
               o.step_px, static_cast<double>(o.revisit_offset_px),
               static_cast<double>(o.revisit_gain), o.revisit_noise, f, f, f + n, f + n,
               total_frames_, o.laps, tolerance_px);
  if (start_place_ != 0 || o.session != 0) {  // not written for the default sequence
    std::fprintf(file,
                 "# start_place=%d (laps start at this place of the route) session=%d%s\n",
                 start_place_, o.session,
                 o.session != 0 ? " (a later visit: lap 1 perturbed, a detour of its own)"
                                : "");
  }
  for (int query = 0; query < total_frames_; ++query) {
    Result<GeneratedFrameInfo> q = Info(query);
    if (!q.ok()) return q.status();
    VisitReferences(query, q.value(), tolerance_px,
                    [&](int ref) { std::fprintf(file, "%d,%d\n", query, ref); });
  }
  if (std::fflush(file) != 0 || std::ferror(file)) {
    return Status::Error(StatusCode::kInternal, "generated: writing ground truth CSV failed");
  }
  return Status::Ok();
}

}  // namespace pirfnav
