// The report's sections that explain the result (apps/pemcal/report.cc
// places them): the headline box (what was calibrated, with units, and the
// verdicts in words; the same as the terminal summary, result_summary.h),
// the parameter table with its units column, why the model-fit verdict is
// what it is, when the standard errors can be trusted, and what to do next.
// Every figure is read from the result file; nothing here recomputes one.
#ifndef PEMCAL_APPS_PEMCAL_REPORT_SECTIONS_H_
#define PEMCAL_APPS_PEMCAL_REPORT_SECTIONS_H_

#include "apps/pemcal/result_summary.h"
#include "framework/config.h"
#include "framework/html_report.h"

namespace pemcal {

/// The box the report opens with: table "headline-parameters" (quantity,
/// estimate, standard error, unit; a matrix one row per line) and table
/// "headline-verdicts".
void HeadlineBox(const ResultSummary& summary, HtmlReport* page);
/// Every quantity of `parameters` with its unit, Fisher (and sandwich)
/// standard errors: table "parameters".
void ParameterTable(const ConfigNode& result, HtmlReport* page);
/// What the whiteness figure and the mean NIS are against the gate's rule
/// (framework/model_fit.h), and why the verdict follows.
void ModelFitParagraph(const ConfigNode& result, HtmlReport* page);
/// When the standard errors can be relied on, with this result's conditions.
void StandardErrorParagraph(const ConfigNode& result, HtmlReport* page);
/// The closing section: the commands and, when a verdict is not ok, what to
/// record or change (the result's advice keys).
void NextStepsSection(const ResultSummary& summary, HtmlReport* page);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_REPORT_SECTIONS_H_
