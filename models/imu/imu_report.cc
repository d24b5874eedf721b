#include "models/imu/imu_report.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "models/imu/imu_rests.h"
#include "models/imu/rest_norm.h"

namespace pemcal {
namespace imu {

namespace {

// The norm over time, raw and calibrated, each value clamped to [lo, hi]
// (the frame of a zoomed panel: what lies outside is drawn on its edge).
PlotPanel NormPanel(const Sequence& log,
                    const std::vector<Eigen::Vector3d>& calibrated,
                    double gravity,
                    const std::vector<SampleRange>& rests,
                    double lo,
                    double hi) {
  const int n = log.size();
  PlotPanel p = PlotPanel::Titled("norm of the specific force", "t [s]", "norm [m/s^2]");
  PlotSeries raw{"raw", 1, PlotSeries::Mark::kLine, {}, {}};
  PlotSeries cal{"calibrated", 0, PlotSeries::Mark::kLine, {}, {}};
  std::vector<char> part_start(n, 0);
  for (const SampleRange& part : log.parts) {
    if (part.begin > 0 && part.begin < n) part_start[part.begin] = 1;
  }
  for (int k = 0; k < n; ++k) {
    if (part_start[k]) {  // a gap between parts breaks the line
      for (PlotSeries* s : {&raw, &cal}) {
        s->x.push_back(log.t[k]);
        s->y.push_back(std::numeric_limits<double>::quiet_NaN());
      }
    }
    raw.x.push_back(log.t[k]);
    raw.y.push_back(std::clamp(log.acc[k].norm(), lo, hi));
    cal.x.push_back(log.t[k]);
    cal.y.push_back(std::clamp(calibrated[k].norm(), lo, hi));
  }
  p.series = {std::move(raw), std::move(cal)};
  for (const SampleRange& r : rests) {
    if (r.size() > 0 && r.end <= n) p.x_spans.push_back({log.t[r.begin], log.t[r.end - 1]});
  }
  p.x_spans_label = "rest";
  p.lines.push_back({gravity, "g"});
  return p;
}

// The same norms about g, on a scale where the calibration's gain shows: on
// the full range (0 to the turns' peaks, 30-40 m/s^2) a rest error of
// 0.1 m/s^2 is under a pixel. Half-height: 5 times the larger rest-norm RMS
// (raw or calibrated; the raw one, unless the calibration made it worse), at
// least 4 s.d. of the calibrated single samples at rest, so that the noise
// band fits.
ReportFigure ZoomedNormFigure(const Sequence& log,
                              const std::vector<Eigen::Vector3d>& calibrated,
                              const Eigen::Matrix3d& D,
                              const Eigen::Vector3d& b_a,
                              double gravity,
                              const std::vector<SampleRange>& rests) {
  const RestNorms r = ComputeRestNorms(log, D, b_a, gravity, rests);
  double half = std::max(5.0 * std::max(r.rms_raw, r.rms_calibrated), 4.0 * r.sample_sd_calibrated);
  if (!(half > 0.0) || !std::isfinite(half)) half = 0.05 * gravity;  // no rest: +-5 %
  ReportFigure fig{
      "norm-zoom",
      "Accelerometer norm near g",
      "The norms of the figure above on g +- " + FormatNumber(half, 3) +
          " m/s^2 (5 times the larger rest-norm RMS, at least 4 s.d. of the calibrated samples "
          "at rest); values outside, the turns and much of the raw norm, are drawn on the "
          "frame's edge. Over the " +
          std::to_string(r.rests) + " rests, the RMS of the rest means' norm minus g is " +
          FormatNumber(r.rms_raw, 3) + " m/s^2 raw and " + FormatNumber(r.rms_calibrated, 3) +
          " m/s^2 calibrated.",
      {}};
  fig.panels.push_back(NormPanel(log, calibrated, gravity, rests, gravity - half, gravity + half));
  fig.panels.back().title = "norm of the specific force near g (clipped at the frame)";
  return fig;
}

}  // namespace

std::vector<ReportFigure> AccelerometerFigures(const Sequence& log,
                                               const Eigen::Matrix3d& D,
                                               const Eigen::Vector3d& b_a,
                                               double gravity,
                                               const std::vector<SampleRange>& rests) {
  const int n = log.size();
  const Eigen::Matrix3d D_inv = D.inverse();
  std::vector<Eigen::Vector3d> calibrated(n);
  for (int k = 0; k < n; ++k) calibrated[k] = D_inv * (log.acc[k] - b_a);

  ReportFigure sphere{
      "sphere",
      "Accelerometer samples against the sphere of radius g",
      "Raw samples y_a and calibrated samples D^-1 (y_a - b_a), every sample of the log, "
      "projected on three body planes; the dashed circle has radius g = " +
          FormatNumber(gravity) +
          " m/s^2. At rest a calibrated sample lies on the sphere; in a turn the hand's "
          "acceleration (and the lever arm) moves it off.",
      {}};
  const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const char* names = "xyz";
  for (const auto& a : axes) {
    PlotPanel p = PlotPanel::Titled(std::string(1, names[a[0]]) + "-" + names[a[1]] + " plane",
                                    std::string("a_") + names[a[0]] + " [m/s^2]",
                                    std::string("a_") + names[a[1]] + " [m/s^2]");
    p.circle_radius = gravity;
    PlotSeries raw{"raw", 1, PlotSeries::Mark::kDots, {}, {}};
    PlotSeries cal{"calibrated", 0, PlotSeries::Mark::kDots, {}, {}};
    raw.dot_cell = cal.dot_cell = 3.0;  // the cloud's shape, at a third of the file size of 1 px
    raw.x.reserve(n), raw.y.reserve(n), cal.x.reserve(n), cal.y.reserve(n);
    for (int k = 0; k < n; ++k) {
      raw.x.push_back(log.acc[k][a[0]]);
      raw.y.push_back(log.acc[k][a[1]]);
      cal.x.push_back(calibrated[k][a[0]]);
      cal.y.push_back(calibrated[k][a[1]]);
    }
    p.series = {std::move(raw), std::move(cal)};
    sphere.panels.push_back(std::move(p));
  }

  ReportFigure norm{"norm",
                    "Accelerometer norm over time",
                    "|y_a| before and |D^-1 (y_a - b_a)| after calibration; the shaded intervals "
                    "are the rests the model detected, where the calibrated norm should equal g.",
                    {}};
  const double inf = std::numeric_limits<double>::infinity();
  norm.panels.push_back(NormPanel(log, calibrated, gravity, rests, -inf, inf));
  return {std::move(sphere),
          std::move(norm),
          ZoomedNormFigure(log, calibrated, D, b_a, gravity, rests)};
}

}  // namespace imu
}  // namespace pemcal
