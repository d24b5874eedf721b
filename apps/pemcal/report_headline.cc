#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "apps/pemcal/report_sections.h"
#include "apps/pemcal/result_nodes.h"
#include "framework/model_fit.h"

namespace pemcal {
namespace {

using result_nodes::Find;
using result_nodes::Fmt;
using result_nodes::Leaves;
using result_nodes::NumberAt;
using result_nodes::Root;
using result_nodes::Split;
using result_nodes::TextAt;
using result_nodes::ValueText;

std::string Lines(const SummaryBlock& b, bool errors) {
  std::string out;
  for (int r = 0; r < b.rows; ++r) out += (r ? "\n" : "") + BlockRowText(b, r, errors);
  return out;
}

bool AllOk(const ResultSummary& s) {
  for (const SummaryVerdict& v : s.verdicts) {
    if (!v.ok) return false;
  }
  return true;
}

}  // namespace

void HeadlineBox(const ResultSummary& s, HtmlReport* page) {
  page->OpenBox("headline", AllOk(s) ? "headline" : "headline attention");
  std::string line;
  for (const SummaryVerdict& v : s.verdicts) {
    if (v.label == "rest norm") continue;  // a figure, in the table below
    const std::string word = v.text.substr(0, v.text.find_first_of(" :;("));
    line += (line.empty() ? "" : "; ") + v.label + ": " + word;
  }
  page->Paragraph("Result: " + line +
                  ". Estimates with their standard errors (Fisher "
                  "information; they assume the model describes the log, see below).");
  std::vector<std::vector<std::string>> rows;
  for (const SummaryBlock& b : s.blocks) {
    rows.push_back({b.name,
                    Lines(b, false),
                    b.errors.empty() ? "-" : Lines(b, true),
                    b.unit.empty() ? "-" : UnitText(b.unit)});
  }
  page->Table("headline-parameters", {"quantity", "estimate", "standard error", "unit"}, rows);
  std::vector<std::pair<std::string, std::string>> verdicts;
  for (const SummaryVerdict& v : s.verdicts) verdicts.push_back({v.label, v.text});
  page->KeyValues("headline-verdicts", verdicts);
  page->CloseBox();
}

void ParameterTable(const ConfigNode& result, HtmlReport* page) {
  const YAML::Node params = Root(result, "parameters");
  const YAML::Node se = Root(result, "standard_errors");
  const YAML::Node sandwich = Root(result, "standard_errors_sandwich");
  // Absent in results of earlier versions: no unit is shown then, rather
  // than one guessed from the name.
  const YAML::Node units = Root(result, "units");
  std::vector<std::pair<std::string, YAML::Node>> leaves, se_leaves;
  Leaves(params, "", &leaves);
  if (se.IsMap()) Leaves(se, "", &se_leaves);
  const bool with_sandwich = sandwich.IsMap();
  std::vector<std::vector<std::string>> rows;
  auto lookup = [](const YAML::Node& root, const std::string& name) {
    if (!root.IsMap()) return std::string("-");
    const YAML::Node v = Find(root, Split(name));
    return v.IsDefined() ? ValueText(v) : std::string("-");
  };
  auto unit = [&](const std::string& name) {
    const YAML::Node u = Find(units, Split(name));
    return u.IsDefined() && u.IsScalar() ? UnitText(u.Scalar()) : std::string("-");
  };
  for (const auto& [name, value] : leaves) {
    std::vector<std::string> row = {name, unit(name), ValueText(value), lookup(se, name)};
    if (with_sandwich) row.push_back(lookup(sandwich, name));
    rows.push_back(std::move(row));
  }
  // Standard errors of free quantities reported in another form (a tilt
  // correction, a log-s.d.): listed after the parameters.
  for (const auto& [name, value] : se_leaves) {
    if (Find(params, Split(name)).IsDefined()) continue;
    std::vector<std::string> row = {
        name, unit(name), "(estimated; see parameters)", ValueText(value)};
    if (with_sandwich) row.push_back(lookup(sandwich, name));
    rows.push_back(std::move(row));
  }
  std::vector<std::string> header = {"quantity", "unit", "estimate", "standard error (Fisher)"};
  if (with_sandwich) header.push_back("standard error (sandwich)");
  page->Table("parameters", header, rows);
}

void ModelFitParagraph(const ConfigNode& result, HtmlReport* page) {
  const std::string verdict = TextAt(result, "diagnostics.model_fit.verdict");
  if (verdict.empty()) return;
  const std::string figures = ModelFitExplanation(result, true);
  std::string text =
      "How the model-fit verdict is reached (docs/model.md, the misfit gate): a measurement "
      "model fits poorly when its mean NIS exceeds " +
      Fmt(kMisfitNisFactor) +
      " times its measurement dimension, or when a component of its whitened innovations keeps "
      "an autocorrelation above " +
      Fmt(kMisfitAutocorrelation) + " at some lag of " + Fmt(1000 * kWhitenessLagMinS) + "-" +
      Fmt(1000 * kWhitenessLagMaxS) + " ms. Here: " + figures + ". ";
  text +=
      "The gate is not set at the white-noise bound, because no real sensor is white at "
      "that resolution (its noise is coloured and quantised, and a hand moves the sensor a "
      "little while it rests), so every real log would fail it; its limits were measured on "
      "the bundled real logs and on simulated misspecified ones. ";
  text += verdict == "poor" ? "A limit is exceeded, so the fit is poor: " +
                                  TextAt(result, "diagnostics.model_fit.reason") + "."
                            : "Both figures are inside the limits, so the fit is good.";
  page->Paragraph(text);
}

void StandardErrorParagraph(const ConfigNode& result, HtmlReport* page) {
  const bool converged = TextAt(result, "status") == "converged";
  const bool identifiable = TextAt(result, "identifiability.identifiable") == "true";
  const std::string fit = TextAt(result, "diagnostics.model_fit.verdict");
  const bool trusted = converged && identifiable && fit != "poor";
  std::string text =
      "When the standard errors can be trusted: they are the square roots of the diagonal of "
      "the inverse Fisher information at the estimate, the spread the estimate would have over "
      "repeated recordings of the same motion if the model described the sensor exactly. That "
      "needs a converged fit (here: " +
      std::string(converged ? "yes" : "no") +
      "), an identifiable estimate (here: " + (identifiable ? "yes" : "no") +
      ") and a model that fits the log (here: " + (fit.empty() ? "not assessed" : fit) +
      "). Even then they assume the model is right: an effect it leaves out (a temperature "
      "drift, a lever arm or a gain not freed) biases the estimate by an amount they do not "
      "include. ";
  if (Root(result, "standard_errors_sandwich").IsMap()) {
    const std::string bread = TextAt(result, "uncertainty.sandwich_bread");
    text += "The sandwich standard errors (bread: " + (bread.empty() ? std::string("-") : bread) +
            ") do not assume the noise distribution is right, only the model of the signal; "
            "where they are much larger than the Fisher ones, the noise model is off and they "
            "are the ones to use. ";
  }
  text += trusted ? "All three conditions hold for this result."
                  : "Not all conditions hold: read the standard errors as a lower bound at most.";
  page->Paragraph(text, trusted ? "" : "warn");
}

void NextStepsSection(const ResultSummary& s, HtmlReport* page) {
  page->Heading("What to do next", "next-steps-heading");
  if (!s.improve.empty()) {
    std::string text = "Before relying on this calibration, record again or change the model:";
    for (const std::string& item : s.improve) text += "\n- " + item;
    page->Paragraph(text, "warn");
  }
  std::vector<std::vector<std::string>> rows;
  for (const std::string& c : s.commands) {
    const std::string what = c.rfind("pemcal apply", 0) == 0    ? "calibrate a log (CSV)"
                             : c.rfind("pemcal export", 0) == 0 ? "use it in another tool"
                                                                : "write this report again";
    rows.push_back({what, c});
  }
  page->Table("next-steps", {"to", "command"}, rows);
}

}  // namespace pemcal
