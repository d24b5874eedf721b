// A self-contained HTML page of headings, tables and figures
// (framework/report_figure.h, drawn by framework/svg_plot.h): one file with
// its style inline, no script, no external resource, readable in any
// browser and printable. The content is the caller's (apps/pemcal/report.cc).
#ifndef PEMCAL_FRAMEWORK_HTML_REPORT_H_
#define PEMCAL_FRAMEWORK_HTML_REPORT_H_

#include <string>
#include <utility>
#include <vector>

#include "framework/report_figure.h"

namespace pemcal {

class HtmlReport {
 public:
  explicit HtmlReport(std::string title) : title_(std::move(title)) {}

  void Heading(const std::string& text, const std::string& id = "");
  /// A paragraph of plain text (escaped).
  void Paragraph(const std::string& text, const std::string& css_class = "");
  /// A two-column table of (name, value) rows; values are plain text.
  void KeyValues(const std::string& id,
                 const std::vector<std::pair<std::string, std::string>>& rows);
  /// A table with a header row; cells are plain text (a newline starts a new
  /// line inside the cell).
  void Table(const std::string& id,
             const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows);
  /// A framed box around what follows up to CloseBox() (e.g. the
  /// headline); boxes do not nest.
  void OpenBox(const std::string& id, const std::string& css_class = "box");
  void CloseBox();
  /// A figure: its panels side by side, each panel_width x panel_height px.
  void Figure(const ReportFigure& figure, int panel_width, int panel_height);
  /// A figure whose drawing is already SVG (e.g. RenderCorrelationSvg).
  void SvgFigure(const std::string& id,
                 const std::string& title,
                 const std::string& caption,
                 const std::string& svg);

  std::string Html() const;

 private:
  void FigureOpen(const std::string& id, const std::string& title, const std::string& caption);
  std::string title_;
  std::string body_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_HTML_REPORT_H_
