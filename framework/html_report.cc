#include "framework/html_report.h"

#include "framework/svg_plot.h"

namespace pemcal {
namespace {

std::string Cell(const std::string& text) {
  std::string out;
  std::size_t start = 0;
  while (true) {
    const std::size_t nl = text.find('\n', start);
    out += EscapeXml(text.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
    if (nl == std::string::npos) break;
    out += "<br>";
    start = nl + 1;
  }
  return out;
}

std::string IdAttribute(const std::string& id) {
  return id.empty() ? "" : " id=\"" + EscapeXml(id) + "\"";
}

}  // namespace

void HtmlReport::Heading(const std::string& text, const std::string& id) {
  body_ += "<h2" + IdAttribute(id) + ">" + EscapeXml(text) + "</h2>\n";
}

void HtmlReport::Paragraph(const std::string& text, const std::string& css_class) {
  body_ += "<p" + (css_class.empty() ? std::string() : " class=\"" + css_class + "\"") + ">" +
           Cell(text) + "</p>\n";
}

void HtmlReport::KeyValues(const std::string& id,
                           const std::vector<std::pair<std::string, std::string>>& rows) {
  body_ += "<table class=\"kv\"" + IdAttribute(id) + ">\n";
  for (const auto& [key, value] : rows) {
    body_ += "<tr><th>" + EscapeXml(key) + "</th><td>" + Cell(value) + "</td></tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlReport::Table(const std::string& id,
                       const std::vector<std::string>& header,
                       const std::vector<std::vector<std::string>>& rows) {
  body_ += "<table class=\"grid\"" + IdAttribute(id) + ">\n<tr>";
  for (const auto& h : header) body_ += "<th>" + EscapeXml(h) + "</th>";
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (const auto& c : row) body_ += "<td>" + Cell(c) + "</td>";
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlReport::OpenBox(const std::string& id, const std::string& css_class) {
  body_ += "<div class=\"" + EscapeXml(css_class) + "\"" + IdAttribute(id) + ">\n";
}

void HtmlReport::CloseBox() { body_ += "</div>\n"; }

void HtmlReport::FigureOpen(const std::string& id,
                            const std::string& title,
                            const std::string& caption) {
  body_ += "<figure class=\"figure\"" + IdAttribute(id) + ">\n<figcaption><b>" + EscapeXml(title) +
           "</b>" + (caption.empty() ? "" : " " + Cell(caption)) +
           "</figcaption>\n<div class=\"panels\">";
}

void HtmlReport::Figure(const ReportFigure& figure, int panel_width, int panel_height) {
  FigureOpen(figure.id, figure.title, figure.caption);
  for (std::size_t i = 0; i < figure.panels.size(); ++i) {
    body_ += RenderPanelSvg(
        figure.panels[i], panel_width, panel_height, figure.id + "-" + std::to_string(i + 1));
  }
  body_ += "</div></figure>\n";
}

void HtmlReport::SvgFigure(const std::string& id,
                           const std::string& title,
                           const std::string& caption,
                           const std::string& svg) {
  FigureOpen(id, title, caption);
  body_ += svg + "</div></figure>\n";
}

std::string HtmlReport::Html() const {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         EscapeXml(title_) +
         "</title>\n<style>\n"
         "body{font-family:sans-serif;margin:24px auto;max-width:1180px;color:#222;"
         "line-height:1.35}\n"
         "h1{font-size:22px;margin-bottom:4px}h2{font-size:17px;margin-top:28px;"
         "border-bottom:1px solid #ccc}\n"
         "table{border-collapse:collapse;margin:8px 0;font-size:13px}\n"
         "th,td{border:1px solid #d4d4d4;padding:3px 7px;text-align:left;vertical-align:top}\n"
         "th{background:#f3f3f3}table.kv th{width:16em}\n"
         "td{font-variant-numeric:tabular-nums}\n"
         "figure{margin:14px 0}figcaption{font-size:13px;margin-bottom:6px}\n"
         ".panels{display:flex;flex-wrap:wrap;gap:6px}\n"
         ".warn{color:#a33;font-weight:bold}.note{color:#555;font-size:13px}\n"
         ".box,.headline{border:1px solid #bbb;background:#fafafa;padding:4px 14px;"
         "margin:14px 0}.headline{border:2px solid #5a8;background:#f5fbf7}\n"
         ".headline.attention{border-color:#c66;background:#fdf6f6}\n"
         "@media print{figure{break-inside:avoid}}\n"
         "</style>\n</head>\n<body>\n<h1>" +
         EscapeXml(title_) + "</h1>\n" + body_ + "</body>\n</html>\n";
}

}  // namespace pemcal
