#include "svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "text_format.h"

namespace pirfnav {
namespace {

// The plot area inside the picture (px).
constexpr double kLeft = SvgPlot::kPlotLeft, kRight = SvgPlot::kPlotRight;
constexpr double kTop = SvgPlot::kPlotTop, kBottom = SvgPlot::kPlotBottom;
constexpr double kLegendRow = 18, kLegendFont = 12;
constexpr double kEmPerChar = 0.575;  // TextWidth

// Characters (UTF-8 code points) of a text.
int TextLength(const std::string& s) {
  int n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

std::string TickLabel(double v, int decimals) {
  if (std::fabs(v) < 1e-12) v = 0.0;  // no "-0"
  return StrFormat("%.*f", decimals, v);
}

std::string StrokeAttributes(const SeriesStyle& s) {
  std::string a = StrFormat(" stroke=\"%s\" stroke-width=\"%.2f\"", XmlEscape(s.color).c_str(),
                         s.line_width);
  if (!s.dash.empty()) a += " stroke-dasharray=\"" + XmlEscape(s.dash) + "\"";
  return a;
}

// attrs: written into the element (a data point's class and data-x; none
// for a legend sample, which is not a data point).
std::string MarkerElement(const SeriesStyle& s, double cx, double cy, const std::string& attrs) {
  const double r = s.marker_size;
  const std::string color = XmlEscape(s.color);
  const std::string paint =
      s.marker_filled ? StrFormat(" fill=\"%s\" stroke=\"%s\"", color.c_str(), color.c_str())
                      : StrFormat(" fill=\"white\" stroke=\"%s\" stroke-width=\"1.5\"", color.c_str());
  switch (s.marker) {
    case Marker::kCircle:
      return StrFormat("<circle%s cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\"%s/>", attrs.c_str(), cx, cy,
                    r, paint.c_str());
    case Marker::kSquare:
      return StrFormat("<rect%s x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\"%s/>",
                    attrs.c_str(), cx - r, cy - r, 2 * r, 2 * r, paint.c_str());
    case Marker::kDiamond:
      return StrFormat("<path%s d=\"M%.2f,%.2f L%.2f,%.2f L%.2f,%.2f L%.2f,%.2f Z\"%s/>",
                    attrs.c_str(), cx, cy - 1.3 * r, cx + 1.3 * r, cy, cx, cy + 1.3 * r,
                    cx - 1.3 * r, cy, paint.c_str());
    case Marker::kTriangle:  // pointing up, its centroid at (cx, cy)
      return StrFormat("<path%s d=\"M%.2f,%.2f L%.2f,%.2f L%.2f,%.2f Z\"%s/>", attrs.c_str(), cx,
                    cy - 1.4 * r, cx + 1.2 * r, cy + 0.7 * r, cx - 1.2 * r, cy + 0.7 * r,
                    paint.c_str());
    case Marker::kCross:
      return StrFormat("<path%s d=\"M%.2f,%.2f L%.2f,%.2f M%.2f,%.2f L%.2f,%.2f\" "
                    "fill=\"none\" stroke=\"%s\" stroke-width=\"2\"/>",
                    attrs.c_str(), cx - r, cy - r, cx + r, cy + r, cx - r, cy + r, cx + r, cy - r,
                    color.c_str());
    case Marker::kNone:
      break;
  }
  return "";
}

}  // namespace

double TextWidth(const std::string& text, double font_size) {
  return TextLength(text) * kEmPerChar * font_size;
}

std::vector<std::string> WrapText(const std::string& text, double font_size, double max_width) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t at = 0;
  while (at < text.size()) {
    std::size_t end = text.find(' ', at);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(at, end - at);
    at = end + 1;
    if (word.empty()) continue;
    const std::string longer = line.empty() ? word : line + " " + word;
    if (line.empty() || TextWidth(longer, font_size) <= max_width) {
      line = longer;
    } else {
      lines.push_back(line);
      line = word;
    }
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

AxisTicks NiceAxis(double lo, double hi, int target, bool widen) {
  AxisTicks a;
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    lo = 0.0;
    hi = 1.0;
  }
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) {  // one value: a range around it
    const double d = lo == 0.0 ? 1.0 : std::fabs(lo) * 0.1;
    lo -= d;
    hi += d;
  }
  const double raw = (hi - lo) / std::max(target, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / magnitude;
  const double nice = f < 1.5 ? 1.0 : f < 3.0 ? 2.0 : f < 7.0 ? 5.0 : 10.0;
  a.step = nice * magnitude;
  constexpr double kEps = 1e-9;
  if (widen) {
    lo = std::floor(lo / a.step + kEps) * a.step;
    hi = std::ceil(hi / a.step - kEps) * a.step;
  }
  a.lo = lo;
  a.hi = hi;
  const double first = std::ceil(lo / a.step - kEps);
  for (int k = 0;; ++k) {
    const double t = (first + k) * a.step;
    if (t > hi + a.step * kEps) break;
    a.ticks.push_back(std::fabs(t) < a.step * kEps ? 0.0 : t);
  }
  a.decimals = std::max(0, static_cast<int>(-std::floor(std::log10(a.step) + kEps)));
  return a;
}

SvgPlot::SvgPlot(std::string title, std::string x_label, std::string y_label)
    : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)) {}

void SvgPlot::SetXRange(double lo, double hi) {
  x_fixed_ = true;
  x_lo_ = lo;
  x_hi_ = hi;
}

void SvgPlot::SetYRange(double lo, double hi) {
  y_fixed_ = true;
  y_lo_ = lo;
  y_hi_ = hi;
}

void SvgPlot::AddSeries(std::string legend, std::vector<PlotPoint> points, SeriesStyle style,
                        std::string key) {
  series_.push_back({std::move(legend), std::move(points), std::move(style), std::move(key)});
  legend_order_.push_back({LegendKind::kSeries, series_.size() - 1});
}

void SvgPlot::AddHorizontalLine(std::string legend, double y, SeriesStyle style) {
  hlines_.push_back({std::move(legend), y, std::move(style)});
  legend_order_.push_back({LegendKind::kHLine, hlines_.size() - 1});
}

void SvgPlot::AddXBands(std::string legend, std::vector<std::pair<double, double>> bands,
                        std::string color) {
  bands_.push_back({std::move(legend), std::move(bands), std::move(color)});
  legend_order_.push_back({LegendKind::kBands, bands_.size() - 1});
}

AxisTicks SvgPlot::Axis(bool x) const {
  if (x ? x_fixed_ : y_fixed_) {
    return x ? NiceAxis(x_lo_, x_hi_, 8, false) : NiceAxis(y_lo_, y_hi_, 6, false);
  }
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  auto take = [&](double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  };
  for (const Series& s : series_) {
    for (const PlotPoint& p : s.points) {
      if (std::isfinite(p.x) && std::isfinite(p.y)) take(x ? p.x : p.y);
    }
  }
  if (!x) {
    for (const HLine& h : hlines_) take(h.y);
    for (double v : y_include_) take(v);
  } else {
    for (double v : x_include_) take(v);
    for (const Bands& b : bands_) {
      for (const auto& band : b.bands) {
        take(band.first);
        take(band.second);
      }
    }
  }
  if (!(lo <= hi)) {  // no data
    lo = 0.0;
    hi = 1.0;
  }
  return NiceAxis(lo, hi, x ? 8 : 6, true);
}

AxisTicks SvgPlot::XAxis() const { return Axis(true); }
AxisTicks SvgPlot::YAxis() const { return Axis(false); }

std::vector<std::string> SvgPlot::SubtitleLines() const {
  const double room = kTextRight - kTextLeft;
  std::vector<std::string> lines = WrapText(subtitle_, kSubtitleSize, room);
  if (lines.size() > static_cast<std::size_t>(kSubtitleLines)) {
    lines.resize(kSubtitleLines);
    std::string& last = lines.back();
    while (!last.empty() && TextWidth(last + " …", kSubtitleSize) > room) {
      const std::size_t space = last.rfind(' ');
      last.resize(space == std::string::npos ? 0 : space);
    }
    last += last.empty() ? "…" : " …";
  }
  return lines;
}

std::string SvgPlot::Render() const {
  const AxisTicks xa = XAxis();
  const AxisTicks ya = YAxis();
  const auto px = [&](double v) { return kLeft + (v - xa.lo) / (xa.hi - xa.lo) * (kRight - kLeft); };
  const auto py = [&](double v) { return kBottom - (v - ya.lo) / (ya.hi - ya.lo) * (kBottom - kTop); };
  const double mid = kWidth / 2.0;

  std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += StrFormat("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
              "viewBox=\"0 0 %d %d\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n",
              kWidth, kHeight, kWidth, kHeight);
  s += "<title>" + XmlEscape(title_) + "</title>\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  // Lines and markers may reach a little past the frame (a point at the
  // axis limit keeps its whole marker), not across the labels.
  s += StrFormat("<defs><clipPath id=\"plot-area\"><rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" "
              "height=\"%.2f\"/></clipPath></defs>\n",
              kLeft - 8, kTop - 8, kRight - kLeft + 16, kBottom - kTop + 16);
  s += StrFormat("<text class=\"title\" x=\"%.1f\" y=\"26\" text-anchor=\"middle\" "
              "font-size=\"%g\" font-weight=\"bold\">%s</text>\n",
              mid, kTitleSize, XmlEscape(title_).c_str());
  // One line at 46, or two at 42 and 56 (above the frame at 66).
  const std::vector<std::string> subtitle = SubtitleLines();
  for (std::size_t i = 0; i < subtitle.size(); ++i) {
    const double y = (subtitle.size() == 1 ? 46.0 : 42.0) + 14.0 * static_cast<double>(i);
    s += StrFormat("<text class=\"subtitle\" x=\"%.1f\" y=\"%.0f\" text-anchor=\"middle\" "
                "font-size=\"%g\" fill=\"#555555\">%s</text>\n", mid, y, kSubtitleSize,
                XmlEscape(subtitle[i]).c_str());
  }

  // Bands under everything, clipped to the frame itself.
  for (const Bands& b : bands_) {
    s += "<g class=\"bands\" data-legend=\"" + XmlEscape(b.legend) + "\" fill=\"" +
         XmlEscape(b.color) + "\">\n";
    for (const auto& band : b.bands) {
      const double a = std::clamp(px(band.first), kLeft, kRight);
      const double z = std::clamp(px(band.second), kLeft, kRight);
      if (z <= a) continue;
      s += StrFormat("<rect class=\"band\" x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\"/>\n",
                  a, kTop, z - a, kBottom - kTop);
    }
    s += "</g>\n";
  }

  // Grid, frame, ticks.
  s += "<g class=\"grid\" stroke=\"#e6e6e6\" stroke-width=\"1\">\n";
  for (double t : xa.ticks) {
    s += StrFormat("<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"/>\n", px(t), kTop, px(t), kBottom);
  }
  for (double t : ya.ticks) {
    s += StrFormat("<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"/>\n", kLeft, py(t), kRight, py(t));
  }
  s += "</g>\n";
  s += StrFormat("<rect class=\"frame\" x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
              "fill=\"none\" stroke=\"#333333\"/>\n", kLeft, kTop, kRight - kLeft, kBottom - kTop);
  s += "<g class=\"ticks\" font-size=\"11\" fill=\"#333333\">\n";
  for (double t : xa.ticks) {
    s += StrFormat("<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"#333333\"/>\n",
                px(t), kBottom, px(t), kBottom + 5);
    s += StrFormat("<text class=\"tick-x\" x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\">%s</text>\n",
                px(t), kBottom + 18, TickLabel(t, xa.decimals).c_str());
  }
  for (double t : ya.ticks) {
    s += StrFormat("<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"#333333\"/>\n",
                kLeft - 5, py(t), kLeft, py(t));
    s += StrFormat("<text class=\"tick-y\" x=\"%.2f\" y=\"%.2f\" text-anchor=\"end\">%s</text>\n",
                kLeft - 8, py(t) + 4, TickLabel(t, ya.decimals).c_str());
  }
  s += "</g>\n";
  s += StrFormat("<text class=\"label-x\" x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\" "
              "font-size=\"13\">%s</text>\n",
              (kLeft + kRight) / 2, kHeight - 16.0, XmlEscape(x_label_).c_str());
  s += StrFormat("<text class=\"label-y\" x=\"0\" y=\"0\" text-anchor=\"middle\" font-size=\"13\" "
              "transform=\"translate(20,%.2f) rotate(-90)\">%s</text>\n",
              (kTop + kBottom) / 2, XmlEscape(y_label_).c_str());

  // Reference lines, then the data on top.
  for (const HLine& h : hlines_) {
    if (!std::isfinite(h.y) || h.y < ya.lo || h.y > ya.hi) continue;
    s += StrFormat("<line class=\"hline\" x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"%s/>\n",
                kLeft, py(h.y), kRight, py(h.y), StrokeAttributes(h.style).c_str());
  }
  for (const Series& ser : series_) {
    s += "<g class=\"series\" data-legend=\"" + XmlEscape(ser.legend) + "\"";
    if (!ser.key.empty()) s += " data-key=\"" + XmlEscape(ser.key) + "\"";
    s += " clip-path=\"url(#plot-area)\">\n";
    if (ser.style.line_width > 0) {
      std::string points;
      int n = 0;
      auto flush = [&]() {
        if (n >= 2) {
          s += "<polyline class=\"line\" fill=\"none\"" + StrokeAttributes(ser.style) +
               " stroke-linejoin=\"round\" points=\"" + points + "\"/>\n";
        }
        points.clear();
        n = 0;
      };
      for (const PlotPoint& p : ser.points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
          flush();
          continue;
        }
        points += StrFormat(n ? " %.2f,%.2f" : "%.2f,%.2f", px(p.x), py(p.y));
        ++n;
      }
      flush();
    }
    if (ser.style.marker != Marker::kNone) {
      for (const PlotPoint& p : ser.points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
        s += MarkerElement(ser.style, px(p.x), py(p.y),
                           StrFormat(" class=\"marker\" data-x=\"%.10g\"", p.x)) +
             "\n";
      }
    }
    s += "</g>\n";
  }

  // Legend: a box in the chosen corner of the frame.
  int rows = 0;
  double text_width = 0;
  for (const LegendEntry& e : legend_order_) {
    const std::string& text = LegendText(e);
    if (text.empty()) continue;
    ++rows;
    text_width = std::max(text_width, TextWidth(text, kLegendFont));
  }
  if (rows > 0) {
    const double w = 44 + text_width, h = rows * kLegendRow + 10;
    const auto box_at = [&](LegendCorner c, double* bx, double* by) {
      const bool right = c == LegendCorner::kTopRight || c == LegendCorner::kBottomRight;
      const bool top = c == LegendCorner::kTopLeft || c == LegendCorner::kTopRight;
      *bx = right ? kRight - 10 - w : kLeft + 10;
      *by = top ? kTop + 10 : kBottom - 10 - h;
    };
    LegendCorner corner = legend_corner_;
    if (corner == LegendCorner::kAuto) {
      const LegendCorner order[4] = {LegendCorner::kTopRight, LegendCorner::kTopLeft,
                                     LegendCorner::kBottomRight, LegendCorner::kBottomLeft};
      long best = -1;
      for (LegendCorner c : order) {
        double bx, by;
        box_at(c, &bx, &by);
        long covered = 0;
        for (const Series& ser : series_) {
          for (std::size_t i = 0; i < ser.points.size(); ++i) {
            const PlotPoint& p = ser.points[i];
            if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
            const double qx = px(p.x), qy = py(p.y);
            covered += qx >= bx - 4 && qx <= bx + w + 4 && qy >= by - 4 && qy <= by + h + 4;
          }
        }
        if (best < 0 || covered < best) {
          best = covered;
          corner = c;
        }
      }
    }
    double x, y;
    box_at(corner, &x, &y);
    s += StrFormat("<g class=\"legend\" font-size=\"%g\">\n", kLegendFont);
    s += StrFormat("<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"white\" "
                "fill-opacity=\"0.9\" stroke=\"#bbbbbb\"/>\n", x, y, w, h);
    int row = 0;
    for (const LegendEntry& e : legend_order_) {
      const std::string& text = LegendText(e);
      if (text.empty()) continue;
      const double cy = y + 5 + kLegendRow * (row++ + 0.5);
      const double sx = x + 8, ex = x + 32;
      if (e.kind == LegendKind::kBands) {
        s += StrFormat("<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"10\" fill=\"%s\"/>\n", sx,
                    cy - 5, ex - sx, XmlEscape(bands_[e.index].color).c_str());
      } else {
        const SeriesStyle& st =
            e.kind == LegendKind::kSeries ? series_[e.index].style : hlines_[e.index].style;
        if (st.line_width > 0) {
          s += StrFormat("<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"%s/>\n", sx, cy, ex, cy,
                      StrokeAttributes(st).c_str());
        }
        if (st.marker != Marker::kNone) {
          // The legend's sample is not a data point: no "marker" class.
          s += MarkerElement(st, (sx + ex) / 2, cy, "") + "\n";
        }
      }
      s += StrFormat("<text x=\"%.2f\" y=\"%.2f\">%s</text>\n", ex + 6, cy + 4, XmlEscape(text).c_str());
    }
    s += "</g>\n";
  }
  s += "</svg>\n";
  return s;
}

const std::string& SvgPlot::LegendText(const LegendEntry& e) const {
  switch (e.kind) {
    case LegendKind::kSeries: return series_[e.index].legend;
    case LegendKind::kHLine: return hlines_[e.index].legend;
    case LegendKind::kBands: break;
  }
  return bands_[e.index].legend;
}

}  // namespace pirfnav
