#include "framework/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <unordered_set>

namespace pemcal {
namespace {

// Colour-blind-safe enough and distinct in print: the common ten-colour
// cycle's first eight.
const char* const kPalette[] = {
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
constexpr int kPaletteCount = 8;

// Margins of a panel's plot area (px): room for the tick labels, the axis
// labels and the title.
constexpr double kLeft = 62, kRight = 12, kTop = 26, kBottom = 42;

std::string Num(double v) {
  // Pixel coordinates to 0.1 px: finer is invisible and only grows the file.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  std::string s = buf;
  if (s.size() > 2 && s.compare(s.size() - 2, 2, ".0") == 0) s.resize(s.size() - 2);
  return s == "-0" ? "0" : s;
}

std::string TickLabel(double v, double step) {
  if (std::abs(v) < 1e-12 * std::max(1.0, std::abs(step))) return "0";
  char buf[32];
  const double a = std::abs(v);
  if (a >= 1e5 || a < 1e-3) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    // As many decimals as the step needs.
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 6), v);
  }
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool Empty() const { return !(lo <= hi); }
};

// Data -> pixel maps of one panel's plot area.
struct Axes {
  double x0, x1, y0, y1;  // data range (log10 of it on a log axis)
  double left, top, width, height;
  bool log_y;
  double X(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double Y(double y) const {
    const double v = log_y ? std::log10(y) : y;
    return top + height - (v - y0) / (y1 - y0) * height;
  }
  bool Valid(double x, double y) const {
    return std::isfinite(x) && std::isfinite(y) && (!log_y || y > 0.0);
  }
};

void Pad(double* lo, double* hi, bool log) {
  if (*lo == *hi) {
    *lo -= log ? 1.0 : (*lo == 0.0 ? 1.0 : 0.1 * std::abs(*lo));
    *hi += log ? 1.0 : (*hi == 0.0 ? 1.0 : 0.1 * std::abs(*hi));
  }
  const double pad = 0.03 * (*hi - *lo);
  *lo -= pad;
  *hi += pad;
}

}  // namespace

std::string PaletteColor(int index) {
  return kPalette[((index % kPaletteCount) + kPaletteCount) % kPaletteCount];
}

std::string EscapeXml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * p;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first; k * step <= hi + 1e-9 * step; k += 1.0) {
    const double v = k * step;
    if (v >= lo - 1e-9 * step) ticks.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return ticks;
}

std::vector<double> LogTicks(double lo, double hi) {
  std::vector<double> ticks;
  if (!(lo > 0.0) || !(hi > lo) || !std::isfinite(hi)) return ticks;
  const bool fine = std::log10(hi / lo) < 3.0;
  for (int e = static_cast<int>(std::floor(std::log10(lo))); e <= std::ceil(std::log10(hi)); ++e) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !fine) continue;
      const double v = m * std::pow(10.0, e);
      if (v >= lo * (1 - 1e-12) && v <= hi * (1 + 1e-12)) ticks.push_back(v);
    }
  }
  return ticks;
}

std::vector<int> DecimateLine(const std::vector<double>& px, const std::vector<double>& py) {
  std::vector<int> keep;
  const int n = static_cast<int>(std::min(px.size(), py.size()));
  int i = 0;
  while (i < n) {
    if (!std::isfinite(px[i]) || !std::isfinite(py[i])) {
      keep.push_back(i++);
      continue;
    }
    const double column = std::floor(px[i]);
    int low = i, high = i;
    for (; i < n && std::isfinite(px[i]) && std::isfinite(py[i]) && std::floor(px[i]) == column;
         ++i) {
      if (py[i] < py[low]) low = i;
      if (py[i] > py[high]) high = i;
    }
    keep.push_back(std::min(low, high));
    if (high != low) keep.push_back(std::max(low, high));
  }
  return keep;
}

std::vector<int> DecimateDots(const std::vector<double>& px,
                              const std::vector<double>& py,
                              double cell) {
  std::vector<int> keep;
  std::unordered_set<long long> seen;
  const int n = static_cast<int>(std::min(px.size(), py.size()));
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(px[i]) || !std::isfinite(py[i])) continue;
    const long long cx = static_cast<long long>(std::floor(px[i] / cell));
    const long long cy = static_cast<long long>(std::floor(py[i] / cell));
    if (seen.insert((cx << 32) ^ (cy & 0xffffffffLL)).second) keep.push_back(i);
  }
  return keep;
}

std::string RenderPanelSvg(const PlotPanel& panel, int width, int height, const std::string& id) {
  // Data ranges.
  Range xr, yr;
  for (const PlotSeries& s : panel.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      if (panel.log_y && !(s.y[i] > 0.0)) continue;
      xr.Add(s.x[i]);
      yr.Add(panel.log_y ? std::log10(s.y[i]) : s.y[i]);
    }
  }
  auto add_y = [&](double v) {
    if (panel.log_y) {
      if (v > 0.0) yr.Add(std::log10(v));
    } else {
      yr.Add(v);
    }
  };
  for (const ReferenceLine& l : panel.lines) add_y(l.y);
  if (std::isfinite(panel.band_low) && std::isfinite(panel.band_high)) {
    add_y(panel.band_low);
    add_y(panel.band_high);
  }
  // Spans widen nothing: they only mark parts of the data's x range.
  if (xr.Empty()) xr.lo = 0, xr.hi = 1;
  if (yr.Empty()) yr.lo = 0, yr.hi = 1;

  Axes ax;
  ax.log_y = panel.log_y;
  ax.left = kLeft;
  ax.top = kTop;
  ax.width = width - kLeft - kRight;
  ax.height = height - kTop - kBottom;
  if (panel.circle_radius > 0.0) {
    // Equal axes, symmetric about 0, square plot area.
    // The 99th percentile of |coordinate|, between 1.3 and 2 radii: a few
    // samples of a knock must not shrink the circle to a dot (they are
    // clipped at the frame).
    std::vector<double> magnitudes;
    for (const PlotSeries& s : panel.series) {
      const std::size_t n = std::min(s.x.size(), s.y.size());
      for (std::size_t i = 0; i < n; ++i) {
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
          magnitudes.push_back(std::max(std::abs(s.x[i]), std::abs(s.y[i])));
        }
      }
    }
    double m = 1.3 * panel.circle_radius;
    if (!magnitudes.empty()) {
      const std::size_t q = static_cast<std::size_t>(0.99 * (magnitudes.size() - 1));
      std::nth_element(magnitudes.begin(), magnitudes.begin() + q, magnitudes.end());
      m = std::clamp(1.05 * magnitudes[q], 1.3 * panel.circle_radius, 2.0 * panel.circle_radius);
    }
    ax.x0 = ax.y0 = -m;
    ax.x1 = ax.y1 = m;
    const double side = std::min(ax.width, ax.height);
    ax.left += 0.5 * (ax.width - side);
    ax.width = ax.height = side;
  } else {
    ax.x0 = xr.lo, ax.x1 = xr.hi, ax.y0 = yr.lo, ax.y1 = yr.hi;
    if (ax.x0 == ax.x1) Pad(&ax.x0, &ax.x1, false);
    Pad(&ax.y0, &ax.y1, panel.log_y);
  }

  std::ostringstream o;
  const std::string clip = id + "-clip";
  o << "<svg class=\"panel\" id=\"" << EscapeXml(id) << "\" width=\"" << width << "\" height=\""
    << height << "\" viewBox=\"0 0 " << width << " " << height
    << "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">";
  o << "<title>" << EscapeXml(panel.title) << "</title>";
  o << "<defs><clipPath id=\"" << EscapeXml(clip) << "\"><rect x=\"" << Num(ax.left) << "\" y=\""
    << Num(ax.top) << "\" width=\"" << Num(ax.width) << "\" height=\"" << Num(ax.height)
    << "\"/></clipPath></defs>";
  o << "<rect x=\"0\" y=\"0\" width=\"" << width << "\" height=\"" << height
    << "\" fill=\"#ffffff\"/>";
  o << "<g clip-path=\"url(#" << EscapeXml(clip) << ")\">";
  for (const auto& [a, b] : panel.x_spans) {
    const double xa = std::max(ax.left, ax.X(a)), xb = std::min(ax.left + ax.width, ax.X(b));
    if (!(xb >= xa)) continue;
    o << "<rect class=\"span\" x=\"" << Num(xa) << "\" y=\"" << Num(ax.top) << "\" width=\""
      << Num(std::max(0.6, xb - xa)) << "\" height=\"" << Num(ax.height) << "\" fill=\"#dcefd8\"/>";
  }
  if (std::isfinite(panel.band_low) && std::isfinite(panel.band_high) &&
      (!panel.log_y || (panel.band_low > 0.0 && panel.band_high > 0.0))) {
    const double ya = ax.Y(panel.band_high), yb = ax.Y(panel.band_low);
    o << "<rect class=\"band\" x=\"" << Num(ax.left) << "\" y=\"" << Num(ya) << "\" width=\""
      << Num(ax.width) << "\" height=\"" << Num(yb - ya) << "\" fill=\"#fbe3c0\"/>";
  }
  o << "</g>";

  // Grid and ticks.
  const std::vector<double> xt = NiceTicks(ax.x0, ax.x1, 6);
  const std::vector<double> yt = panel.log_y
                                     ? LogTicks(std::pow(10.0, ax.y0), std::pow(10.0, ax.y1))
                                     : NiceTicks(ax.y0, ax.y1, 5);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  o << "<g stroke=\"#e4e4e4\" stroke-width=\"1\">";
  for (double v : xt) {
    o << "<line x1=\"" << Num(ax.X(v)) << "\" y1=\"" << Num(ax.top) << "\" x2=\"" << Num(ax.X(v))
      << "\" y2=\"" << Num(ax.top + ax.height) << "\"/>";
  }
  for (double v : yt) {
    const double y = ax.Y(v);
    o << "<line x1=\"" << Num(ax.left) << "\" y1=\"" << Num(y) << "\" x2=\""
      << Num(ax.left + ax.width) << "\" y2=\"" << Num(y) << "\"/>";
  }
  o << "</g><g fill=\"#333333\">";
  for (double v : xt) {
    o << "<text x=\"" << Num(ax.X(v)) << "\" y=\"" << Num(ax.top + ax.height + 14)
      << "\" text-anchor=\"middle\">" << TickLabel(v, xstep) << "</text>";
  }
  for (double v : yt) {
    const double y = ax.Y(v);
    char label[32];
    if (panel.log_y) {
      std::snprintf(label, sizeof label, "%g", v);
    }
    o << "<text x=\"" << Num(ax.left - 5) << "\" y=\"" << Num(y + 4) << "\" text-anchor=\"end\">"
      << (panel.log_y ? std::string(label) : TickLabel(v, ystep)) << "</text>";
  }
  o << "</g>";

  // Reference circle and lines.
  o << "<g clip-path=\"url(#" << EscapeXml(clip) << ")\">";
  if (panel.circle_radius > 0.0) {
    o << "<circle class=\"reference\" cx=\"" << Num(ax.X(0)) << "\" cy=\"" << Num(ax.Y(0))
      << "\" r=\"" << Num(panel.circle_radius / (ax.x1 - ax.x0) * ax.width)
      << "\" fill=\"none\" stroke=\"#444444\" stroke-width=\"1.2\" stroke-dasharray=\"5 3\"/>";
  }
  for (const ReferenceLine& l : panel.lines) {
    if (panel.log_y && !(l.y > 0.0)) continue;
    const double y = ax.Y(l.y);
    o << "<line class=\"reference\" x1=\"" << Num(ax.left) << "\" y1=\"" << Num(y) << "\" x2=\""
      << Num(ax.left + ax.width) << "\" y2=\"" << Num(y)
      << "\" stroke=\"#444444\" stroke-width=\"1.2\" stroke-dasharray=\"5 3\"/>";
  }

  // Series.
  for (const PlotSeries& s : panel.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    std::vector<double> px(n), py(n);
    for (std::size_t i = 0; i < n; ++i) {
      const bool ok = ax.Valid(s.x[i], s.y[i]);
      px[i] = ok ? ax.X(s.x[i]) : std::numeric_limits<double>::quiet_NaN();
      py[i] = ok ? ax.Y(s.y[i]) : std::numeric_limits<double>::quiet_NaN();
    }
    const std::string color = PaletteColor(s.color);
    std::ostringstream d;
    if (s.mark == PlotSeries::Mark::kDots) {
      for (int i : DecimateDots(px, py, s.dot_cell))
        d << "M" << Num(px[i]) << " " << Num(py[i]) << "h0";
      o << "<path class=\"series\" data-label=\"" << EscapeXml(s.label) << "\" d=\"" << d.str()
        << "\" stroke=\"" << color
        << "\" stroke-width=\"2.6\" stroke-linecap=\"round\" stroke-opacity=\"0.55\" "
           "fill=\"none\"/>";
    } else {
      bool pen_down = false;
      for (int i : DecimateLine(px, py)) {
        if (!std::isfinite(px[i]) || !std::isfinite(py[i])) {
          pen_down = false;
          continue;
        }
        d << (pen_down ? "L" : "M") << Num(px[i]) << " " << Num(py[i]);
        pen_down = true;
      }
      o << "<path class=\"series\" data-label=\"" << EscapeXml(s.label) << "\" d=\"" << d.str()
        << "\" stroke=\"" << color
        << "\" stroke-width=\"1.3\" stroke-linejoin=\"round\" fill=\"none\"/>";
    }
  }
  o << "</g>";

  // Frame, labels, title, legend.
  o << "<rect x=\"" << Num(ax.left) << "\" y=\"" << Num(ax.top) << "\" width=\"" << Num(ax.width)
    << "\" height=\"" << Num(ax.height) << "\" fill=\"none\" stroke=\"#555555\"/>";
  o << "<text x=\"" << Num(ax.left + 0.5 * ax.width) << "\" y=\"16\" text-anchor=\"middle\" "
    << "font-size=\"12.5\" font-weight=\"bold\">" << EscapeXml(panel.title) << "</text>";
  o << "<text x=\"" << Num(ax.left + 0.5 * ax.width) << "\" y=\"" << height - 8
    << "\" text-anchor=\"middle\">" << EscapeXml(panel.x_label) << "</text>";
  o << "<text transform=\"translate(13 " << Num(ax.top + 0.5 * ax.height)
    << ") rotate(-90)\" text-anchor=\"middle\">" << EscapeXml(panel.y_label) << "</text>";
  std::vector<std::pair<std::string, std::string>> legend;  // (swatch colour, text)
  for (const PlotSeries& s : panel.series) {
    if (!s.label.empty()) legend.push_back({PaletteColor(s.color), s.label});
  }
  if (!panel.x_spans.empty() && !panel.x_spans_label.empty()) {
    legend.push_back({"#dcefd8", panel.x_spans_label});
  }
  if (!panel.band_label.empty() && std::isfinite(panel.band_low)) {
    legend.push_back({"#fbe3c0", panel.band_label});
  }
  for (const ReferenceLine& l : panel.lines) {
    if (!l.label.empty()) legend.push_back({"dash", l.label});
  }
  if (panel.circle_radius > 0.0) legend.push_back({"dash", "sphere"});
  if (!legend.empty()) {
    std::size_t longest = 0;
    for (const auto& e : legend) longest = std::max(longest, e.second.size());
    const double w = 30 + 6.2 * longest, h = 6 + 14.0 * legend.size();
    const double x = ax.left + ax.width - w - 4, y = ax.top + 4;
    o << "<g class=\"legend\"><rect x=\"" << Num(x) << "\" y=\"" << Num(y) << "\" width=\""
      << Num(w) << "\" height=\"" << Num(h)
      << "\" fill=\"#ffffff\" fill-opacity=\"0.85\" stroke=\"#cccccc\"/>";
    for (std::size_t i = 0; i < legend.size(); ++i) {
      const double ly = y + 12 + 14.0 * i;
      if (legend[i].first == "dash") {
        o << "<line x1=\"" << Num(x + 5) << "\" y1=\"" << Num(ly - 4) << "\" x2=\"" << Num(x + 22)
          << "\" y2=\"" << Num(ly - 4) << "\" stroke=\"#444444\" stroke-dasharray=\"5 3\"/>";
      } else {
        o << "<rect x=\"" << Num(x + 5) << "\" y=\"" << Num(ly - 9) << "\" width=\"17\" "
          << "height=\"9\" fill=\"" << legend[i].first << "\"/>";
      }
      o << "<text x=\"" << Num(x + 27) << "\" y=\"" << Num(ly) << "\">"
        << EscapeXml(legend[i].second) << "</text>";
    }
    o << "</g>";
  }
  o << "</svg>";
  return o.str();
}

std::string RenderCorrelationSvg(const std::vector<std::string>& names,
                                 const Eigen::MatrixXd& correlation,
                                 const std::string& id) {
  const int n = static_cast<int>(correlation.rows());
  const double cell = std::clamp(520.0 / std::max(1, n), 6.0, 28.0);
  std::size_t longest = 0;
  for (const auto& s : names) longest = std::max(longest, s.size());
  const double label_w = 14 + 6.0 * longest, top = 30, bar = 60;
  const double width = label_w + cell * n + bar + 10, height = top + cell * n + 10;
  // White at 0, the palette's red at +1 and blue at -1.
  auto color = [](double r) {
    if (!std::isfinite(r)) return std::string("#bbbbbb");
    r = std::clamp(r, -1.0, 1.0);
    const double t = std::abs(r);
    const int tr = r > 0 ? 214 : 31, tg = r > 0 ? 39 : 119, tb = r > 0 ? 40 : 180;
    char buf[8];
    std::snprintf(buf,
                  sizeof buf,
                  "#%02x%02x%02x",
                  static_cast<int>(255 + t * (tr - 255)),
                  static_cast<int>(255 + t * (tg - 255)),
                  static_cast<int>(255 + t * (tb - 255)));
    return std::string(buf);
  };
  std::ostringstream o;
  o << "<svg class=\"panel\" id=\"" << EscapeXml(id) << "\" width=\"" << Num(width)
    << "\" height=\"" << Num(height) << "\" viewBox=\"0 0 " << Num(width) << " " << Num(height)
    << "\" font-family=\"sans-serif\" font-size=\"" << Num(std::min(11.0, cell * 0.8))
    << "\" role=\"img\"><title>correlations of the free parameters</title>";
  o << "<rect x=\"0\" y=\"0\" width=\"" << Num(width) << "\" height=\"" << Num(height)
    << "\" fill=\"#ffffff\"/>";
  for (int i = 0; i < n; ++i) {
    const std::string name = i < static_cast<int>(names.size()) ? names[i] : "";
    o << "<text x=\"" << Num(label_w - 4) << "\" y=\"" << Num(top + cell * (i + 0.75))
      << "\" text-anchor=\"end\">" << i + 1 << " " << EscapeXml(name) << "</text>";
    if (cell >= 10 || (i + 1) % 5 == 0 || i == 0) {
      o << "<text x=\"" << Num(label_w + cell * (i + 0.5)) << "\" y=\"" << Num(top - 4)
        << "\" text-anchor=\"middle\">" << i + 1 << "</text>";
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double r = correlation(i, j);
      char value[32];
      std::snprintf(value, sizeof value, "%.3f", r);
      o << "<rect x=\"" << Num(label_w + cell * j) << "\" y=\"" << Num(top + cell * i)
        << "\" width=\"" << Num(cell) << "\" height=\"" << Num(cell) << "\" fill=\"" << color(r)
        << "\"><title>" << i + 1 << "," << j + 1 << ": " << value << "</title></rect>";
    }
  }
  // Colour bar, -1 (bottom) to +1 (top).
  const double bx = label_w + cell * n + 16, bh = std::min(200.0, cell * n);
  for (int k = 0; k < 20; ++k) {
    const double r = 1.0 - (k + 0.5) / 10.0;
    o << "<rect x=\"" << Num(bx) << "\" y=\"" << Num(top + bh * k / 20.0) << "\" width=\"12\" "
      << "height=\"" << Num(bh / 20.0 + 0.5) << "\" fill=\"" << color(r) << "\"/>";
  }
  o << "<g font-size=\"10\"><text x=\"" << Num(bx + 15) << "\" y=\"" << Num(top + 8)
    << "\">+1</text><text x=\"" << Num(bx + 15) << "\" y=\"" << Num(top + bh / 2 + 4)
    << "\">0</text><text x=\"" << Num(bx + 15) << "\" y=\"" << Num(top + bh)
    << "\">-1</text></g></svg>";
  return o.str();
}

}  // namespace pemcal
