// The report's SVG drawing (framework/svg_plot.h): tick positions, the
// decimation that bounds the file size without changing what is drawn, the
// data-to-pixel map, and escaping.
#include "framework/svg_plot.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

namespace pemcal {
namespace {

TEST(SvgPlot, NiceTicksAreRoundStepsInsideTheRange) {
  const double ranges[][2] = {{0, 1}, {-3.7, 12.2}, {9.79, 9.83}, {0, 159.7}, {-1e5, 3e5}};
  for (const auto& r : ranges) {
    const std::vector<double> t = NiceTicks(r[0], r[1], 6);
    ASSERT_GE(t.size(), 3u) << r[0] << " " << r[1];
    EXPECT_LE(t.size(), 15u);
    const double step = t[1] - t[0];
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
    EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                std::abs(mantissa - 5) < 1e-9)
        << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_GE(t[i], r[0] - 1e-9 * step);
      EXPECT_LE(t[i], r[1] + 1e-9 * step);
      if (i > 0) {
        EXPECT_NEAR(t[i] - t[i - 1], step, 1e-9 * step);
      }
      // On the step's grid.
      EXPECT_NEAR(t[i] / step, std::round(t[i] / step), 1e-9);
    }
  }
}

TEST(SvgPlot, LogTicksArePowersOfTenAndFinerOnShortRanges) {
  EXPECT_EQ(LogTicks(1e-3, 1e3), (std::vector<double>{1e-3, 1e-2, 1e-1, 1, 10, 100, 1000}));
  const std::vector<double> fine = LogTicks(0.15, 12);
  EXPECT_EQ(fine, (std::vector<double>{0.2, 0.5, 1, 2, 5, 10}));
  EXPECT_TRUE(LogTicks(-1, 10).empty());
}

TEST(SvgPlot, LineDecimationKeepsEveryColumnsExtremes) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> step(0.0, 1.0);
  const int n = 20000;
  std::vector<double> px(n), py(n);
  double y = 0;
  for (int i = 0; i < n; ++i) {
    px[i] = 500.0 * i / n;  // 40 points per pixel column
    py[i] = (y += step(rng));
  }
  const std::vector<int> keep = DecimateLine(px, py);
  EXPECT_LE(keep.size(), 2u * 500u);
  EXPECT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  std::map<int, std::pair<double, double>> full, kept;
  auto add = [](std::map<int, std::pair<double, double>>* m, double x, double v) {
    auto [it, fresh] = m->insert({static_cast<int>(std::floor(x)), {v, v}});
    if (!fresh) it->second = {std::min(it->second.first, v), std::max(it->second.second, v)};
  };
  for (int i = 0; i < n; ++i) add(&full, px[i], py[i]);
  for (int i : keep) add(&kept, px[i], py[i]);
  EXPECT_EQ(full, kept);
  // A non-finite point breaks the line and is kept as the break.
  std::vector<double> gx = {0.1, 0.2, NAN, 3.0}, gy = {1, 2, 3, 4};
  EXPECT_EQ(DecimateLine(gx, gy), (std::vector<int>{0, 1, 2, 3}));
}

TEST(SvgPlot, DotDecimationKeepsOnePointPerOccupiedCell) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(100.0, 20.0);
  std::vector<double> px(5000), py(5000);
  for (int i = 0; i < 5000; ++i) px[i] = g(rng), py[i] = g(rng);
  px[7] = NAN;
  const double cell = 3.0;
  const std::vector<int> keep = DecimateDots(px, py, cell);
  auto key = [&](int i) {
    return std::make_pair(std::floor(px[i] / cell), std::floor(py[i] / cell));
  };
  std::set<std::pair<double, double>> all, kept;
  for (int i = 0; i < 5000; ++i) {
    if (std::isfinite(px[i])) all.insert(key(i));
  }
  for (int i : keep) EXPECT_TRUE(kept.insert(key(i)).second) << "two kept in one cell";
  EXPECT_EQ(all, kept);  // every occupied cell still drawn
  EXPECT_LT(keep.size(), 5000u);
}

PlotPanel OneDot(double x, double y) {
  PlotPanel p;
  p.series.push_back({"", 0, PlotSeries::Mark::kDots, {0.0, x, 10.0}, {0.0, y, 10.0}});
  return p;
}

TEST(SvgPlot, DataMapOntoThePlotArea) {
  // 474 x 368 px leaves a 400 x 300 px plot area at (62, 26). x spans the
  // data, y is padded by 3 % on each side: [-0.3, 10.3].
  const std::string svg = RenderPanelSvg(OneDot(5.0, 5.0), 474, 368, "t");
  EXPECT_NE(svg.find("M262 176h0"), std::string::npos) << svg;
  EXPECT_NE(svg.find("M62 317.5h0"), std::string::npos);  // (0, 0): 26 + 300 (1 - 0.3 / 10.6)
  // y up: a larger value is higher on the page.
  const std::string up = RenderPanelSvg(OneDot(5.0, 7.65), 474, 368, "t");
  EXPECT_NE(up.find("M262 101h0"), std::string::npos) << up;  // 26 + 300 (1 - 7.95 / 10.6)
}

TEST(SvgPlot, CircleHasEqualAxesAndTheRadiusInPixels) {
  PlotPanel p;
  p.circle_radius = 9.81;
  PlotSeries s{"on the sphere", 0, PlotSeries::Mark::kDots, {}, {}};
  for (int i = 0; i < 360; ++i) {
    s.x.push_back(9.81 * std::cos(i * M_PI / 180));
    s.y.push_back(9.81 * std::sin(i * M_PI / 180));
  }
  p.series.push_back(s);
  // Square area of min(400, 300) = 300 px over [-1.3 r, 1.3 r].
  const std::string svg = RenderPanelSvg(p, 474, 368, "c");
  EXPECT_NE(svg.find("r=\"115.4\""), std::string::npos) << svg;
  EXPECT_NE(svg.find("cx=\"262\" cy=\"176\""), std::string::npos);
}

TEST(SvgPlot, LogAxisSkipsNonPositiveValuesAndTextIsEscaped) {
  PlotPanel p;
  p.log_y = true;
  p.title = "<NIS & more>";
  p.series.push_back(
      {"a \"b\"", 0, PlotSeries::Mark::kLine, {0, 1, 2, 3}, {1.0, -1.0, 0.0, 100.0}});
  const std::string svg = RenderPanelSvg(p, 474, 368, "l");
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  EXPECT_NE(svg.find("&lt;NIS &amp; more&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("<NIS"), std::string::npos);
  EXPECT_NE(svg.find("a &quot;b&quot;"), std::string::npos);
  // The two positive points, each its own piece: the skipped ones break the
  // line (two moves, no line between them).
  const std::size_t at = svg.find("class=\"series\"");
  ASSERT_NE(at, std::string::npos);
  const std::size_t d0 = svg.find("d=\"", at) + 3, d1 = svg.find('"', d0);
  const std::string d = svg.substr(d0, d1 - d0);
  EXPECT_EQ(std::count(d.begin(), d.end(), 'M'), 2) << d;
  EXPECT_EQ(std::count(d.begin(), d.end(), 'L'), 0) << d;
  EXPECT_EQ(d.rfind("M62 ", 0), 0u) << d;
}

TEST(SvgPlot, CorrelationCellsAreColouredBySign) {
  Eigen::Matrix3d c;
  c << 1, -1, NAN, -1, 1, 0, NAN, 0, 1;
  const std::string svg = RenderCorrelationSvg({"a", "b", "c"}, c, "r");
  auto count = [&](const std::string& s) {
    int k = 0;
    for (std::size_t at = svg.find(s); at != std::string::npos; at = svg.find(s, at + 1)) ++k;
    return k;
  };
  EXPECT_EQ(count("<title>"), 1 + 9);               // the figure's and one per cell
  EXPECT_EQ(count("fill=\"#d62728\"><title>"), 3);  // +1: the diagonal
  EXPECT_EQ(count("fill=\"#1f77b4\"><title>"), 2);  // -1
  EXPECT_EQ(count("fill=\"#bbbbbb\"><title>"), 2);  // undefined
  EXPECT_EQ(count("fill=\"#ffffff\"><title>"), 2);  // 0
}

}  // namespace
}  // namespace pemcal
