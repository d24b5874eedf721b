// A figure of the HTML report (`pemcal report`, framework/html_report.h), as
// plain data: a model plugin says what to draw in its own units, the report
// draws it (framework/svg_plot.h). No drawing code in a plugin.
//
// A figure is one or more panels side by side; a panel is a 2-D plot of
// series (lines or dots) with optional shaded x intervals (e.g. rests), a
// shaded y band (e.g. a chi-square interval), horizontal reference lines and
// a circle about the origin (e.g. the sphere of radius g, with equal axes).
#ifndef PEMCAL_FRAMEWORK_REPORT_FIGURE_H_
#define PEMCAL_FRAMEWORK_REPORT_FIGURE_H_

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace pemcal {

struct PlotSeries {
  enum class Mark { kLine, kDots };
  std::string label;  ///< legend text; empty: not in the legend
  int color = 0;      ///< index into the report's palette (svg_plot.h)
  Mark mark = Mark::kLine;
  std::vector<double> x, y;  ///< same length; non-finite points are skipped
  /// Dots: one is drawn per cell of this many pixels (larger: a smaller
  /// file and a sparser cloud).
  double dot_cell = 2.0;
};

struct ReferenceLine {
  double y = 0.0;
  std::string label;
};

struct PlotPanel {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  /// Shaded x intervals [first, second], drawn behind the series.
  std::vector<std::pair<double, double>> x_spans;
  std::string x_spans_label;
  /// A shaded y band [band_low, band_high] (NaN: none).
  double band_low = std::numeric_limits<double>::quiet_NaN();
  double band_high = std::numeric_limits<double>::quiet_NaN();
  std::string band_label;
  std::vector<ReferenceLine> lines;
  /// > 0: a circle of this radius about the origin; the axes then share one
  /// scale and are symmetric about 0.
  double circle_radius = 0.0;
  bool log_y = false;  ///< logarithmic y axis (values <= 0 are skipped)

  /// An empty panel with its title and axis labels.
  static PlotPanel Titled(std::string title,
                          std::string x_label,
                          std::string y_label,
                          bool log_y = false) {
    PlotPanel p;
    p.title = std::move(title);
    p.x_label = std::move(x_label);
    p.y_label = std::move(y_label);
    p.log_y = log_y;
    return p;
  }
};

struct ReportFigure {
  std::string id;  ///< HTML id of the figure (unique in a report)
  std::string title, caption;
  std::vector<PlotPanel> panels;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_REPORT_FIGURE_H_
