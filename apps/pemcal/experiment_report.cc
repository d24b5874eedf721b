// The HTML page of `pemcal experiment --report` (and `merge --report`): the
// summary table and, per block, each run's RMS error against its RMS
// standard error, and the coverage of the 95 % intervals per block; from
// the table's rows alone, as PREFIX.md.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "apps/pemcal/experiment.h"
#include "framework/html_report.h"

namespace pemcal {

namespace {

std::string Num(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

ReportFigure ErrorAgainstBound(const BlockStatistics& s, int number) {
  PlotPanel p = PlotPanel::Titled(s.block, "run's RMS standard error", "run's RMS error");
  PlotSeries dots;
  dots.label = "runs";
  dots.mark = PlotSeries::Mark::kDots;
  dots.x = s.run_rms_se;
  dots.y = s.run_rms_error;
  p.series.push_back(dots);
  if (!s.run_rms_se.empty()) {
    const auto [lo, hi] = std::minmax_element(s.run_rms_se.begin(), s.run_rms_se.end());
    PlotSeries diagonal;
    diagonal.label = "error = standard error";
    diagonal.color = 1;
    diagonal.x = {*lo, *hi};
    diagonal.y = {*lo, *hi};
    p.series.push_back(diagonal);
  }
  ReportFigure f;
  f.id = "error-" + std::to_string(number);
  f.title = s.block + ": error against the Fisher bound";
  f.caption =
      "One dot per run: the RMS over the block's entries of estimate - truth against the "
      "RMS of their standard errors. RMSE " +
      Num(s.rmse) + ", root-mean bound " + Num(s.bound) + ", ratio " + Num(s.rmse / s.bound) + ".";
  f.panels.push_back(p);
  return f;
}

ReportFigure Coverage(const std::vector<BlockStatistics>& stats) {
  PlotPanel p = PlotPanel::Titled(
      "coverage of the 95 % intervals", "block (number in the table)", "share of |err| <= 1.96 se");
  PlotSeries dots;
  dots.label = "coverage";
  dots.mark = PlotSeries::Mark::kDots;
  dots.dot_cell = 1.0;
  for (std::size_t i = 0; i < stats.size(); ++i) {
    dots.x.push_back(static_cast<double>(i + 1));
    dots.y.push_back(stats[i].coverage);
  }
  p.series.push_back(dots);
  p.lines.push_back({0.95, "0.95"});
  ReportFigure f;
  f.id = "coverage";
  f.title = "Coverage per block";
  f.caption = "0.95 when the reported intervals hold; blocks numbered as in the table above.";
  f.panels.push_back(p);
  return f;
}

}  // namespace

std::string ExperimentReportHtml(const ExperimentTable& table,
                                 const ExperimentReference& reference) {
  const std::vector<BlockStatistics> stats = SummarizeExperiment(table);
  HtmlReport html("pemcal experiment: " + table.source);
  html.Heading("Monte Carlo experiment", "summary");
  html.Paragraph(std::to_string(table.rows.size()) + " runs of " + table.source +
                 ". Figures from the table's rows, as in its Markdown summary.");
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < stats.size(); ++i) {
    const BlockStatistics& s = stats[i];
    rows.push_back({std::to_string(i + 1),
                    s.block,
                    std::to_string(s.runs),
                    Num(s.rmse),
                    Num(s.bound),
                    Num(s.rmse / s.bound),
                    Num(s.coverage),
                    s.derived ? "-" : Num(s.nees),
                    std::to_string(s.failures)});
  }
  html.Table("blocks",
             {"#", "block", "runs", "RMSE", "bound", "ratio", "coverage", "NEES", "failures"},
             rows);
  if (!reference.rmse.empty()) {
    std::vector<std::vector<std::string>> ref;
    for (const auto& [block, value] : reference.rmse) {
      std::string ours = "-";
      for (const BlockStatistics& s : stats) {
        if (s.block == block) ours = Num(s.rmse);
      }
      ref.push_back({block, Num(value), ours});
    }
    html.Heading("Against the reference", "reference");
    if (!reference.source.empty()) html.Paragraph(reference.source);
    html.Table("reference-table", {"block", "reference RMSE", "RMSE"}, ref);
  }
  html.Figure(Coverage(stats), 640, 300);
  for (std::size_t i = 0; i < stats.size(); ++i) {
    if (stats[i].runs > 0)
      html.Figure(ErrorAgainstBound(stats[i], static_cast<int>(i + 1)), 420, 320);
  }
  return html.Html();
}

}  // namespace pemcal
