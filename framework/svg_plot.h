// SVG drawing of report figures (framework/report_figure.h) for a
// self-contained HTML page: no script, no external file, no plotting
// library. Output size is bounded by the pixels, not by the samples: a line
// keeps per pixel column its lowest and highest point (the drawn envelope
// is the full line's), dots one point per cell of a few pixels (a dot is
// 2.6 px wide: the dropped ones would hide behind the kept).
//
// Pixel coordinates: x to the right, y down, origin at the top left of the
// panel; data coordinates map linearly (log10 for a log axis) onto the plot
// area inside the margins.
#ifndef PEMCAL_FRAMEWORK_SVG_PLOT_H_
#define PEMCAL_FRAMEWORK_SVG_PLOT_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "framework/report_figure.h"

namespace pemcal {

/// Colour of palette entry `index` (wraps), as "#rrggbb".
std::string PaletteColor(int index);

/// `text` with &, <, >, " escaped for XML and HTML.
std::string EscapeXml(const std::string& text);

/// About `target` tick positions covering [lo, hi], at steps of 1, 2 or 5
/// times a power of ten, every one inside [lo, hi].
std::vector<double> NiceTicks(double lo, double hi, int target);

/// Tick positions of a log10 axis over [lo, hi] (lo > 0): the powers of ten
/// inside, with 2 and 5 times them when the range spans less than 3 decades.
std::vector<double> LogTicks(double lo, double hi);

/// The points of a line to draw, as indices into (px, py) (pixel
/// coordinates, px non-decreasing): per integer pixel column the first,
/// lowest and highest point, in their original order (at one pixel per
/// column the line between them is the column's envelope). Non-finite
/// points are kept (they break the line).
std::vector<int> DecimateLine(const std::vector<double>& px, const std::vector<double>& py);

/// The points of a dot series to draw: the first point of every occupied
/// cell of `cell` x `cell` pixels, in order. Non-finite points are dropped.
std::vector<int> DecimateDots(const std::vector<double>& px,
                              const std::vector<double>& py,
                              double cell);

/// One panel as an <svg> element of width x height pixels; `id` must be
/// unique in the page (it names the panel's clip path).
std::string RenderPanelSvg(const PlotPanel& panel, int width, int height, const std::string& id);

/// A correlation matrix (entries in [-1, 1], NaN drawn grey) as a heat map,
/// rows and columns numbered, row labels `names`; each cell's tooltip gives
/// its row, column and value.
std::string RenderCorrelationSvg(const std::vector<std::string>& names,
                                 const Eigen::MatrixXd& correlation,
                                 const std::string& id);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SVG_PLOT_H_
