// SvgPlot: nice ticks worked out by hand, well-formed XML, the number of
// lines, markers and bands drawn, and points where the axes put them.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "svg_plot.h"
#include "text_format.h"
#include "xml_mini.h"

namespace pirfnav {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void CheckTicks(const AxisTicks& a, const std::vector<double>& expected) {
  REQUIRE(a.ticks.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    CAPTURE(i);
    CHECK(a.ticks[i] == doctest::Approx(expected[i]).epsilon(1e-12));
  }
}

TEST_CASE("svg: nice axes, worked out by hand") {
  SUBCASE("frames 0..249, 8 intervals: step 50 (31.1 -> 5 x 10), widened to 250") {
    const AxisTicks a = NiceAxis(0, 249, 8, true);
    CHECK(a.step == 50);
    CHECK(a.lo == 0);
    CHECK(a.hi == 250);
    CheckTicks(a, {0, 50, 100, 150, 200, 250});
    CHECK(a.decimals == 0);
  }
  SUBCASE("0.3..0.95, 6 intervals: step 0.1 (0.108 -> 1 x 0.1)") {
    const AxisTicks a = NiceAxis(0.3, 0.95, 6, true);
    CHECK(a.step == doctest::Approx(0.1));
    CHECK(a.lo == doctest::Approx(0.3));
    CHECK(a.hi == doctest::Approx(1.0));
    CheckTicks(a, {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0});
    CHECK(a.decimals == 1);
  }
  SUBCASE("scores -3.2..71.5: step 10 (12.45 -> 1 x 10), widened to -10..80") {
    const AxisTicks a = NiceAxis(-3.2, 71.5, 6, true);
    CHECK(a.lo == -10);
    CHECK(a.hi == 80);
    CheckTicks(a, {-10, 0, 10, 20, 30, 40, 50, 60, 70, 80});
  }
  SUBCASE("fixed 0..1.02: ticks stop at 1.0, the range does not move") {
    const AxisTicks a = NiceAxis(0, 1.02, 8, false);
    CHECK(a.lo == 0);
    CHECK(a.hi == 1.02);
    CHECK(a.ticks.size() == 11);
    CHECK(a.ticks.back() == doctest::Approx(1.0));
  }
  SUBCASE("one value 5: 4.5..5.5, step 0.2 (0.167 -> 2 x 0.1), widened to 4.4..5.6") {
    const AxisTicks a = NiceAxis(5, 5, 6, true);
    CHECK(a.step == doctest::Approx(0.2));
    CHECK(a.lo == doctest::Approx(4.4));
    CHECK(a.hi == doctest::Approx(5.6));
    CHECK(a.ticks.size() == 7);
    CHECK(a.decimals == 1);
  }
  SUBCASE("step 0.05: two decimals") { CHECK(NiceAxis(0, 0.3, 6, true).decimals == 2); }
}

// Series A: 5 points with a gap (2 lines, 4 markers); series B: markers
// only, one NaN (3 markers); a threshold line at 1.5; two bands.
SvgPlot Example() {
  SvgPlot plot("Title <&> \"quoted\"", "x label", "y label");
  plot.set_subtitle("sub & title");
  SeriesStyle a;
  a.marker = Marker::kCircle;
  plot.AddSeries("series A", {{0, 0}, {5, 0.5}, {6, kNaN}, {8, 0.2}, {10, 1}}, a);
  SeriesStyle b;
  b.line_width = 0;
  b.marker = Marker::kCross;
  plot.AddSeries("series B", {{1, 0.1}, {2, kNaN}, {3, 0.3}, {4, 0.4}}, b);
  SeriesStyle t;
  t.dash = "6 4";
  plot.AddHorizontalLine("threshold", 1.5, t);
  plot.AddXBands("bands", {{2, 3}, {7, 9}}, "#dddddd");
  return plot;
}

double Num(const xml_mini::Element* e, const char* attr) {
  return std::strtod(e->attr(attr).c_str(), nullptr);
}

TEST_CASE("svg: the picture is well-formed and draws exactly what was added") {
  const SvgPlot plot = Example();
  const std::string svg = plot.Render();
  const auto root = xml_mini::Parse(svg);  // throws unless well-formed
  CHECK(root->name == "svg");
  CHECK(root->attr("width") == "860");
  CHECK(root->attr("height") == "480");
  CHECK(root->attr("xmlns") == "http://www.w3.org/2000/svg");
  REQUIRE(root->ByClass("title").size() == 1);
  CHECK(root->ByClass("title")[0]->text == "Title <&> \"quoted\"");
  CHECK(root->ByClass("subtitle")[0]->text == "sub & title");
  CHECK(root->ByClass("label-x")[0]->text == "x label");
  CHECK(root->ByClass("label-y")[0]->text == "y label");

  const auto series = root->ByClass("series");
  REQUIRE(series.size() == 2);
  CHECK(series[0]->attr("data-legend") == "series A");
  CHECK(series[0]->ByClass("line").size() == 2);  // broken at the NaN
  CHECK(series[0]->ByClass("marker").size() == 4);
  CHECK(series[1]->ByClass("line").empty());      // markers only
  CHECK(series[1]->ByClass("marker").size() == 3);
  CHECK(root->ByClass("marker").size() == 7);     // legend samples are not markers
  CHECK(root->ByClass("hline").size() == 1);
  CHECK(root->ByClass("band").size() == 2);
  // Legend: one row per named item (text elements inside the legend group).
  const auto legend = root->ByClass("legend");
  REQUIRE(legend.size() == 1);
  std::vector<std::string> rows;
  for (const auto* t : legend[0]->ByName("text")) rows.push_back(t->text);
  CHECK(rows == std::vector<std::string>{"series A", "series B", "threshold", "bands"});
}

TEST_CASE("svg: axis ranges come from the data and points land where they belong") {
  const SvgPlot plot = Example();
  // x: data 0..10, bands to 9 -> step 1 (1.25 -> 1); y: 0..1 and the line at
  // 1.5 -> step 0.2 (0.25 -> 2 x 0.1), widened to 0..1.6.
  const AxisTicks x = plot.XAxis(), y = plot.YAxis();
  CHECK(x.lo == 0);
  CHECK(x.hi == 10);
  CHECK(x.ticks.size() == 11);
  CHECK(y.lo == 0);
  CHECK(y.hi == doctest::Approx(1.6));
  CHECK(y.ticks.size() == 9);

  const auto root = xml_mini::Parse(plot.Render());
  std::vector<std::string> xs, ys;
  for (const auto* t : root->ByClass("tick-x")) xs.push_back(t->text);
  for (const auto* t : root->ByClass("tick-y")) ys.push_back(t->text);
  CHECK(xs == std::vector<std::string>{"0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "10"});
  CHECK(ys == std::vector<std::string>{"0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "1.2", "1.4",
                                       "1.6"});
  // Series A's second marker is (5, 0.5): half way across, 0.5/1.6 up.
  const auto* m = root->ByClass("series")[0]->ByClass("marker")[1];
  const double w = SvgPlot::kPlotRight - SvgPlot::kPlotLeft;
  const double h = SvgPlot::kPlotBottom - SvgPlot::kPlotTop;
  CHECK(Num(m, "cx") == doctest::Approx(SvgPlot::kPlotLeft + 0.5 * w).epsilon(1e-4));
  CHECK(Num(m, "cy") == doctest::Approx(SvgPlot::kPlotBottom - 0.5 / 1.6 * h).epsilon(1e-4));
  // The band [7, 9] spans 2/10 of the width from 7/10.
  const auto* band = root->ByClass("band")[1];
  CHECK(Num(band, "x") == doctest::Approx(SvgPlot::kPlotLeft + 0.7 * w).epsilon(1e-4));
  CHECK(Num(band, "width") == doctest::Approx(0.2 * w).epsilon(1e-4));
  // The line at 1.5 runs across the whole frame.
  const auto* line = root->ByClass("hline")[0];
  CHECK(Num(line, "y1") == doctest::Approx(SvgPlot::kPlotBottom - 1.5 / 1.6 * h).epsilon(1e-4));
  CHECK(Num(line, "x1") == doctest::Approx(SvgPlot::kPlotLeft));
  CHECK(Num(line, "x2") == doctest::Approx(SvgPlot::kPlotRight));
}

TEST_CASE("svg: fixed ranges override the data") {
  SvgPlot plot("t", "x", "y");
  plot.SetXRange(0, 1.02);
  plot.SetYRange(0.5, 1.01);
  plot.AddSeries("s", {{0.2, 0.7}, {3.0, 0.1}}, SeriesStyle());
  CHECK(plot.XAxis().hi == 1.02);
  CHECK(plot.YAxis().lo == 0.5);
  // y ticks 0.5..1.0 at 0.1 (0.085 -> 10 x 0.01)
  CHECK(plot.YAxis().ticks.size() == 6);
  CHECK(xml_mini::Parse(plot.Render())->name == "svg");
}

TEST_CASE("svg: the legend goes to the corner with the fewest points under it") {
  SvgPlot plot("t", "x", "y");
  std::vector<PlotPoint> top_right;  // a cloud in the top right corner
  for (int i = 0; i < 20; ++i) top_right.push_back({9.0 + i * 0.05, 9.0 + i * 0.05});
  top_right.push_back({0, 0});
  plot.AddSeries("cloud", top_right, SeriesStyle());
  const auto root = xml_mini::Parse(plot.Render());
  const auto* box = root->ByClass("legend")[0]->ByName("rect")[0];
  // Not top right (the first choice when free): top left.
  CHECK(Num(box, "x") < SvgPlot::kWidth / 2.0);
  CHECK(Num(box, "y") < SvgPlot::kHeight / 2.0);
}

TEST_CASE("svg: text widths and wrapping") {
  // 0.575 em per character: at 12 px, 6.9 px.
  CHECK(TextWidth("abcd", 12) == doctest::Approx(27.6));
  CHECK(TextWidth("β_j − T", 12) == doctest::Approx(7 * 6.9));  // code points, not bytes
  // An upper bound of DejaVu Sans (the widest font the pictures name),
  // measured from its advance widths at 12 px: the old precision-recall
  // subtitle 962.4 px, a legend row 245.4 px.
  CHECK(TextWidth("39 thresholds over the frames the score alone decides (verified inliers "
                  "with geom_verify, else β_j − T past step 1) · 44 ground-truth revisits · "
                  "tolerance 0 frames", 12) >= 962.4);
  CHECK(TextWidth("stopped at step 1 (M_0 won or below τ1)", 12) >= 245.4);
  // Wrapping at spaces: "aaaa bbbb cccc" at 6.9 px a character, 70 px wide
  // (10 characters): "aaaa bbbb" (9), then "cccc".
  CHECK(WrapText("aaaa bbbb cccc", 12, 70) == std::vector<std::string>{"aaaa bbbb", "cccc"});
  CHECK(WrapText("  aaaa   bbbb ", 12, 1000) == std::vector<std::string>{"aaaa bbbb"});
  CHECK(WrapText("aaaaaaaaaaaaaaa bb", 12, 70) ==
        std::vector<std::string>{"aaaaaaaaaaaaaaa", "bb"});  // a long word alone
  CHECK(WrapText("", 12, 70).empty());
}

TEST_CASE("svg: a long subtitle wraps onto two lines, a longer one is cut short") {
  const double room = SvgPlot::kTextRight - SvgPlot::kTextLeft;
  std::string words;
  for (int i = 0; words.size() < 150; ++i) words += "word" + std::to_string(i) + " ";
  SvgPlot plot("t", "x", "y");
  plot.set_subtitle(words);
  REQUIRE(TextWidth(words, 12) > room);
  auto root = xml_mini::Parse(plot.Render());
  auto lines = root->ByClass("subtitle");
  REQUIRE(lines.size() == 2);
  CHECK(lines[0]->text + " " + lines[1]->text + " " == words);
  for (const auto* l : lines) CHECK(TextWidth(l->text, 12) <= room);
  CHECK(Num(lines[1], "y") < SvgPlot::kPlotTop);

  std::string more = words + words + words;
  plot.set_subtitle(more);
  root = xml_mini::Parse(plot.Render());
  lines = root->ByClass("subtitle");
  REQUIRE(lines.size() == 2);
  const std::string& last = lines[1]->text;
  CHECK(last.substr(last.size() - 4) == " …");
  for (const auto* l : lines) CHECK(TextWidth(l->text, 12) <= room);
  CHECK(more.rfind(lines[0]->text + " " + last.substr(0, last.size() - 4), 0) == 0);
}

TEST_CASE("svg: series keys and the x of each marker") {
  SvgPlot plot("t", "x", "y");
  SeriesStyle st;
  st.line_width = 0;
  st.marker = Marker::kTriangle;
  plot.AddSeries("tri", {{1, 1}, {2.5, 2}}, st, "some_key");
  plot.AddSeries("plain", {{3, 1}}, SeriesStyle());
  const auto root = xml_mini::Parse(plot.Render());
  const auto series = root->ByClass("series");
  REQUIRE(series.size() == 2);
  CHECK(series[0]->attr("data-key") == "some_key");
  CHECK(series[1]->attrs.count("data-key") == 0);
  const auto markers = series[0]->ByClass("marker");
  REQUIRE(markers.size() == 2);
  CHECK(markers[0]->name == "path");
  CHECK(markers[0]->attr("data-x") == "1");
  CHECK(markers[1]->attr("data-x") == "2.5");
  // The legend's sample of the triangle carries neither class nor x.
  const auto legend_paths = root->ByClass("legend")[0]->ByName("path");
  REQUIRE(legend_paths.size() == 1);
  CHECK(legend_paths[0]->attrs.count("class") == 0);
  CHECK(legend_paths[0]->attrs.count("data-x") == 0);
}

TEST_CASE("svg: no data still gives a valid picture") {
  SvgPlot plot("empty", "x", "y");
  plot.AddSeries("nothing", {}, SeriesStyle());
  const auto root = xml_mini::Parse(plot.Render());
  CHECK(root->ByClass("marker").empty());
  CHECK(root->ByClass("line").empty());
  CHECK(plot.XAxis().lo == 0);
  CHECK(plot.XAxis().hi == 1);
}

TEST_CASE("text: escaping for XML, JSON and DOT") {
  CHECK(XmlEscape("a<b>&\"c'") == "a&lt;b&gt;&amp;&quot;c&apos;");
  CHECK(XmlEscape("x\x01y") == "x y");                  // not allowed in XML 1.0
  CHECK(JsonEscape("q\"b\\n\n\t\x01") == "q\\\"b\\\\n\\n\\t\\u0001");
  CHECK(DotEscape("q\"b\\c\nd") == "q\\\"b\\\\c d");
  // UTF-8 passes; a stray byte, a truncated sequence, an overlong form and a
  // surrogate become U+FFFD (one per byte).
  CHECK(JsonEscape("caf\xC3\xA9") == "caf\xC3\xA9");
  CHECK(JsonEscape("\xF0\x9F\x98\x80") == "\xF0\x9F\x98\x80");
  CHECK(JsonEscape("a\xFF") == "a\xEF\xBF\xBD");
  CHECK(JsonEscape("\xC3") == "\xEF\xBF\xBD");
  CHECK(JsonEscape("\xC0\xAF") == "\xEF\xBF\xBD\xEF\xBF\xBD");
  CHECK(JsonEscape("\xED\xA0\x80") == "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");
  CHECK(StrFormat("%s-%d", std::string(300, 'x').c_str(), 7).size() == 302);
}

}  // namespace
}  // namespace pirfnav
