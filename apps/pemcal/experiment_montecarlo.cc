// experiment.kind: montecarlo. Every run simulates a log from the
// `simulation` section (any plugin's simulator, with seed RunSeed(seed, i))
// and calibrates it in this process with the config's `model` and
// `optimizer` sections, one thread per calibration. Its row holds, per free
// entry of the layout (theta space, where the Fisher standard errors
// apply), the estimate, its standard error and the truth in that space.
#include <Eigen/Cholesky>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/compare_backends.h"
#include "apps/pemcal/experiment.h"
#include "framework/error.h"

namespace pemcal {

namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// (log diag L, strict lower L row by row) of an SPD matrix, as
// framework/spd_parameters.h's CholeskyParameters for any size.
bool CholeskyParametersOf(const NamedValue& cov, Eigen::VectorXd* p) {
  const int n = cov.rows;
  if (cov.cols != n || cov.values.size() != n * n) return false;
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n * n; ++i) m(i / n, i % n) = cov.values[i];
  const Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd L = llt.matrixL();
  p->resize(n * (n + 1) / 2);
  for (int i = 0; i < n; ++i) (*p)[i] = std::log(L(i, i));
  int k = n;
  for (int r = 1; r < n; ++r) {
    for (int c = 0; c < r; ++c) (*p)[k++] = L(r, c);
  }
  return true;
}

}  // namespace

/// The truth in theta space (NaN where the simulator does not know it): a
/// block the truth names is taken as it is; a noise covariance's blocks
/// P.noise_log_sd and P.noise_cholesky_offdiag (framework/spd_parameters.h)
/// come from the truth's P.noise_covariance.
Eigen::VectorXd TruthTheta(const ParameterLayout& layout, const std::vector<NamedValue>& truth) {
  Eigen::VectorXd t =
      Eigen::VectorXd::Constant(layout.size(), std::numeric_limits<double>::quiet_NaN());
  for (const ParameterBlock& b : layout.blocks()) {
    const NamedValue* v = FindNamedValue(truth, b.name);
    if (v != nullptr && v->values.size() == b.size()) {
      t.segment(b.offset, b.size()) = v->values;
      continue;
    }
    for (const std::string suffix : {".noise_log_sd", ".noise_cholesky_offdiag"}) {
      if (!EndsWith(b.name, suffix)) continue;
      const std::string prefix = b.name.substr(0, b.name.size() - suffix.size());
      const NamedValue* cov = FindNamedValue(truth, prefix + ".noise_covariance");
      Eigen::VectorXd p;
      if (cov == nullptr || !CholeskyParametersOf(*cov, &p)) continue;
      const int n = cov->rows;
      if (suffix == ".noise_log_sd" && b.size() == n) t.segment(b.offset, n) = p.head(n);
      if (suffix != ".noise_log_sd" && b.size() == p.size() - n) {
        t.segment(b.offset, b.size()) = p.tail(b.size());
      }
    }
  }
  return t;
}

ExperimentTable RunMonteCarlo(const ExperimentContext& ctx) {
  const ConfigNode& cfg = *ctx.cfg;
  const ConfigNode model_section = cfg.Section("model");
  const ModelChoice model = ParseModelSection(model_section);
  ParseOptimizerSection(cfg.Section("optimizer"));  // its problems before any run
  if (!cfg.Has("simulation")) {
    cfg.AddError("simulation",
                 "missing; a montecarlo experiment simulates every run's log from it");
  }
  const ConfigNode simulation = cfg.Section("simulation");
  simulation.Accept("seed");  // run i uses RunSeed(experiment.seed, i) instead
  std::unique_ptr<Simulator> simulator;
  if (model.plugin) simulator = model.plugin->ParseSimulation(model_section, simulation);
  for (const char* key : {"data", "output"}) cfg.Accept(key);  // a calibration config's; unused
  cfg.Finish();
  if (model.plugin->Selection(*model.config).enabled) {
    throw Error(model_section.Where("free") +
                ": auto chooses the blocks run by run, so the runs would not share columns; "
                "list the blocks to estimate");
  }
  std::ifstream in(ctx.config_path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  const std::string config_text = text.str();

  // The columns: the free entries of the layout of run 0's log (the same
  // for every shard).
  std::vector<std::string> entries;
  {
    const auto log =
        std::make_shared<const Sequence>(simulator->Run(RunSeed(ctx.seed, 0), nullptr));
    entries = CreateCalibrationProblem(model, log, cfg)->layout().FreeEntryNames();
  }
  ExperimentTable table;
  for (const std::string& e : entries) {
    for (const char* suffix : {"", ".se", ".truth"}) table.columns.push_back(e + suffix);
  }
  const auto run = [&](long index, std::uint64_t seed) {
    std::vector<NamedValue> truth;
    CalibrateRequest request;
    request.config_path = ctx.config_path;
    request.config_text = config_text;
    request.require_output_path = false;
    request.write_files = false;
    request.threads = 1;  // the runs are the parallel work
    request.log = std::make_shared<const Sequence>(simulator->Run(seed, &truth));
    const CalibrationOutcome out = Calibrate(request, nullptr);
    ExperimentRow row{
        index, seed, ToString(out.summary.termination), CalibrationExitStatus(out), {}};
    if (!out.fisher_invertible) return row;  // no standard errors: empty fields
    const ParameterLayout& layout = out.problem->layout();
    if (layout.FreeEntryNames() != entries) {
      throw Error("run " + std::to_string(index) + ": its free entries differ from run 0's");
    }
    const Eigen::VectorXd x = layout.FreeValues(out.theta);
    const Eigen::VectorXd t = layout.FreeValues(TruthTheta(layout, truth));
    for (int j = 0; j < x.size(); ++j) {
      row.fields.push_back(ExactNumber(x[j]));
      row.fields.push_back(ExactNumber(std::sqrt(std::max(0.0, out.covariance(j, j)))));
      row.fields.push_back(std::isfinite(t[j]) ? ExactNumber(t[j]) : std::string());
    }
    return row;
  };
  table.rows =
      RunInParallel(ctx.Indices(), ctx.seed, ctx.threads, table.columns.size(), run, ctx.progress);
  return table;
}

}  // namespace pemcal
