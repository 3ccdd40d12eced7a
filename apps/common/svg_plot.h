// A small chart writer: one x/y plot as a self-contained SVG file, with a
// title, axes, "nice" ticks (1, 2 or 5 times a power of ten), grid, axis
// labels and a legend. Enough for the pictures of pirfnav-run --plot; no
// dependency, text that renders in any browser (or rsvg-convert to PNG).
//
// The elements carry classes that tests and scripts can count: a series is
// <g class="series"> (data-legend, and data-key when given), its markers
// class="marker" (data-x: the point's x), bands class="band", tick labels
// class="tick-x"/"tick-y", the title class="title" and each line of the
// subtitle class="subtitle".
// Offline tooling: allocates.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace pirfnav {

// An axis from lo to hi with ticks every `step` (ticks lie in [lo, hi]).
struct AxisTicks {
  double lo = 0.0;
  double hi = 1.0;
  double step = 0.2;
  std::vector<double> ticks;
  int decimals = 0;  // for the tick labels: enough to tell ticks apart
};
// Ticks for [lo, hi] with about `target` intervals; `widen` extends the
// range to the ticks around it (for ranges taken from data).
AxisTicks NiceAxis(double lo, double hi, int target, bool widen);

enum class Marker { kNone, kCircle, kSquare, kCross, kDiamond, kTriangle };

// The width a text is given in the picture at font_size px, an upper bound
// for DejaVu Sans, Helvetica and Arial on ordinary text (0.575 em per
// character: DejaVu Sans, the widest of the three, averages about 0.5 em).
double TextWidth(const std::string& text, double font_size);
// text broken at spaces into lines of at most max_width (TextWidth); a word
// longer than that is a line of its own.
std::vector<std::string> WrapText(const std::string& text, double font_size, double max_width);

struct SeriesStyle {
  std::string color = "#1f77b4";
  double line_width = 1.5;  // 0: no line, markers only
  std::string dash;         // SVG stroke-dasharray, e.g. "6 4"; empty: solid
  Marker marker = Marker::kNone;
  double marker_size = 3.5;  // radius-like, px
  bool marker_filled = true;
};

struct PlotPoint {
  double x = 0.0;
  double y = 0.0;  // NaN: a gap (the line breaks, no marker)
};

// kAuto: the corner whose legend box covers the fewest data points (ties:
// top right, top left, bottom right, bottom left).
enum class LegendCorner { kAuto, kTopLeft, kTopRight, kBottomLeft, kBottomRight };

class SvgPlot {
 public:
  static constexpr int kWidth = 860;
  static constexpr int kHeight = 480;
  // The plot area (the frame around the data), px.
  static constexpr double kPlotLeft = 82, kPlotRight = kWidth - 24;
  static constexpr double kPlotTop = 66, kPlotBottom = kHeight - 58;
  // Title and subtitle fit between these x (centred on the picture): 17 px
  // bold title on one line, 12 px subtitle on at most kSubtitleLines (a
  // longer one ends its last line with "…").
  static constexpr double kTextLeft = 12, kTextRight = kWidth - 12;
  static constexpr double kTitleSize = 17, kSubtitleSize = 12;
  static constexpr int kSubtitleLines = 2;

  SvgPlot(std::string title, std::string x_label, std::string y_label);

  void set_subtitle(std::string subtitle) { subtitle_ = std::move(subtitle); }
  void set_legend_corner(LegendCorner corner) { legend_corner_ = corner; }
  // Fixed ranges; without them the range comes from the data (series,
  // lines and bands), widened to nice ticks.
  void SetXRange(double lo, double hi);
  void SetYRange(double lo, double hi);
  // Keep v inside the automatic range (e.g. 0 for counts, the first frame).
  void IncludeX(double v) { x_include_.push_back(v); }
  void IncludeY(double v) { y_include_.push_back(v); }

  // Points joined in order (a NaN y breaks the line) and/or markers.
  // An empty legend keeps the series out of the legend; key, when given, is
  // written as the group's data-key (what the series is, for scripts).
  void AddSeries(std::string legend, std::vector<PlotPoint> points, SeriesStyle style,
                 std::string key = "");
  // A horizontal line across the plot at y (e.g. a threshold).
  void AddHorizontalLine(std::string legend, double y, SeriesStyle style);
  // Shaded x intervals [first, second] over the full height.
  void AddXBands(std::string legend, std::vector<std::pair<double, double>> bands,
                 std::string color);

  // The axes the picture will use (after widening), for tests and callers.
  AxisTicks XAxis() const;
  AxisTicks YAxis() const;

  // The subtitle as drawn: wrapped to the text width, at most
  // kSubtitleLines lines.
  std::vector<std::string> SubtitleLines() const;

  std::string Render() const;

 private:
  struct Series {
    std::string legend;
    std::vector<PlotPoint> points;
    SeriesStyle style;
    std::string key;
  };
  struct HLine {
    std::string legend;
    double y;
    SeriesStyle style;
  };
  struct Bands {
    std::string legend;
    std::vector<std::pair<double, double>> bands;
    std::string color;
  };
  enum class LegendKind { kSeries, kHLine, kBands };
  struct LegendEntry {
    LegendKind kind;
    std::size_t index;
  };
  AxisTicks Axis(bool x) const;
  const std::string& LegendText(const LegendEntry& e) const;

  std::string title_, subtitle_, x_label_, y_label_;
  bool x_fixed_ = false, y_fixed_ = false;
  double x_lo_ = 0, x_hi_ = 1, y_lo_ = 0, y_hi_ = 1;
  LegendCorner legend_corner_ = LegendCorner::kAuto;
  std::vector<double> x_include_, y_include_;
  std::vector<Series> series_;
  std::vector<HLine> hlines_;
  std::vector<Bands> bands_;
  std::vector<LegendEntry> legend_order_;  // legend rows in the order added
};

}  // namespace pirfnav
