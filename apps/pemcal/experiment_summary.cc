// PREFIX.md of an experiment, from the table's rows alone (so that merged
// shards give the bytes of one process): per block of theta the RMSE, the
// root-mean Fisher bound, their ratio, the coverage of the 95 % intervals
// and the NEES; a noise covariance also in its own units; the reference
// table when the config gives one.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include "apps/pemcal/experiment.h"

namespace pemcal {

namespace {

constexpr const char* kLogSd = ".noise_log_sd";
constexpr const char* kOffDiag = ".noise_cholesky_offdiag";

std::string Num(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

double Field(const std::string& text) {
  return text.empty() ? NAN : std::strtod(text.c_str(), nullptr);
}

// The table's blocks: per block, the column of each entry's estimate (its
// .se and .truth follow it), in column order.
std::vector<std::pair<std::string, std::vector<int>>> Blocks(const ExperimentTable& t) {
  std::vector<std::pair<std::string, std::vector<int>>> blocks;
  for (std::size_t c = 0; c + 2 < t.columns.size(); ++c) {
    const std::string& name = t.columns[c];
    if (t.columns[c + 1] != name + ".se" || t.columns[c + 2] != name + ".truth") continue;
    const std::string block = name.substr(0, name.find('['));
    if (blocks.empty() || blocks.back().first != block) blocks.push_back({block, {}});
    blocks.back().second.push_back(static_cast<int>(c));
    c += 2;
  }
  return blocks;
}

// The error, standard error pairs of one run's entries; false when a field is missing.
bool RunEntries(const ExperimentRow& r,
                const std::vector<int>& cols,
                Eigen::VectorXd* x,
                Eigen::VectorXd* se,
                Eigen::VectorXd* truth) {
  const int m = static_cast<int>(cols.size());
  x->resize(m), se->resize(m), truth->resize(m);
  for (int j = 0; j < m; ++j) {
    (*x)[j] = Field(r.fields[cols[j]]);
    (*se)[j] = Field(r.fields[cols[j] + 1]);
    (*truth)[j] = Field(r.fields[cols[j] + 2]);
  }
  return x->allFinite() && se->allFinite() && truth->allFinite();
}

// Accumulates err and se (same length) of one run into the block's figures.
void AddRun(const Eigen::VectorXd& err, const Eigen::VectorXd& se, bool nees, BlockStatistics* s) {
  const int m = static_cast<int>(err.size());
  s->runs += 1;
  s->rmse += err.squaredNorm();
  s->bound += se.squaredNorm();
  double q = 0.0;
  for (int j = 0; j < m; ++j) {
    s->coverage += std::abs(err[j]) <= 1.96 * se[j] ? 1.0 : 0.0;
    q += se[j] > 0.0 ? err[j] * err[j] / (se[j] * se[j]) : 0.0;
  }
  s->nees += nees ? q : NAN;
  s->run_rms_error.push_back(std::sqrt(err.squaredNorm() / m));
  s->run_rms_se.push_back(std::sqrt(se.squaredNorm() / m));
}

void Finalize(BlockStatistics* s) {
  const double n = static_cast<double>(s->runs) * s->entries;
  if (s->runs == 0) {
    s->rmse = s->bound = s->coverage = s->nees = NAN;
    return;
  }
  s->rmse = std::sqrt(s->rmse / n);
  s->bound = std::sqrt(s->bound / n);
  s->coverage /= n;
  s->nees /= s->runs;
}

// Sigma = L L^T from p = (log diag L, strict lower L), and the delta-method
// s.d. of each entry of Sigma (row-major) from the s.d. of p's entries.
Eigen::VectorXd Covariance(const Eigen::VectorXd& p,
                           int n,
                           const Eigen::VectorXd* se,
                           Eigen::VectorXd* sd) {
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  std::vector<std::pair<int, int>> at;
  for (int i = 0; i < n; ++i) at.push_back({i, i});
  for (int r = 1; r < n; ++r) {
    for (int c = 0; c < r; ++c) at.push_back({r, c});
  }
  for (std::size_t k = 0; k < at.size(); ++k) {
    L(at[k].first, at[k].second) = k < static_cast<std::size_t>(n) ? std::exp(p[k]) : p[k];
  }
  const Eigen::MatrixXd S = L * L.transpose();
  if (se != nullptr) {
    Eigen::MatrixXd var = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t k = 0; k < at.size(); ++k) {
      Eigen::MatrixXd dL = Eigen::MatrixXd::Zero(n, n);
      dL(at[k].first, at[k].second) = k < static_cast<std::size_t>(n) ? L(k, k) : 1.0;
      const Eigen::MatrixXd dS = dL * L.transpose() + L * dL.transpose();
      var += (dS.array().square() * ((*se)[k] * (*se)[k])).matrix();
    }
    const Eigen::MatrixXd sdm = var.array().sqrt().matrix().transpose();  // row-major
    *sd = Eigen::Map<const Eigen::VectorXd>(sdm.data(), n * n);
  }
  const Eigen::MatrixXd St = S.transpose();
  return Eigen::Map<const Eigen::VectorXd>(St.data(), n * n);
}

void AddDerived(const ExperimentTable& t,
                const std::vector<std::pair<std::string, std::vector<int>>>& blocks,
                std::vector<BlockStatistics>* out) {
  std::map<std::string, std::vector<int>> by_name(blocks.begin(), blocks.end());
  for (const auto& [name, sd_cols] : blocks) {
    const std::string suffix = kLogSd;
    if (name.size() <= suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string prefix = name.substr(0, name.size() - suffix.size());
    const auto off = by_name.find(prefix + kOffDiag);
    const int n = static_cast<int>(sd_cols.size());
    if (off == by_name.end() || static_cast<int>(off->second.size()) != n * (n - 1) / 2) continue;
    std::vector<int> cols = sd_cols;
    cols.insert(cols.end(), off->second.begin(), off->second.end());
    BlockStatistics s;
    s.block = prefix + ".noise_covariance";
    s.entries = n * n;
    s.derived = true;
    for (const ExperimentRow& r : t.rows) {
      Eigen::VectorXd x, se, truth, sd, unused;
      if (!RunEntries(r, cols, &x, &se, &truth)) {
        s.failures += r.fields[cols[0]].empty();
        continue;
      }
      const Eigen::VectorXd err =
          Covariance(x, n, &se, &sd) - Covariance(truth, n, nullptr, &unused);
      AddRun(err, sd, false, &s);
    }
    Finalize(&s);
    out->push_back(s);
  }
}

}  // namespace

std::vector<BlockStatistics> SummarizeExperiment(const ExperimentTable& t) {
  const auto blocks = Blocks(t);
  std::vector<BlockStatistics> out;
  for (const auto& [name, cols] : blocks) {
    BlockStatistics s;
    s.block = name;
    s.entries = static_cast<int>(cols.size());
    for (const ExperimentRow& r : t.rows) {
      Eigen::VectorXd x, se, truth;
      if (!RunEntries(r, cols, &x, &se, &truth)) {
        s.failures += r.fields[cols[0]].empty();
        continue;
      }
      AddRun(x - truth, se, true, &s);
    }
    Finalize(&s);
    out.push_back(s);
  }
  AddDerived(t, blocks, &out);
  return out;
}

std::string ExperimentMarkdown(const ExperimentTable& t, const ExperimentReference& reference) {
  const std::vector<BlockStatistics> stats = SummarizeExperiment(t);
  std::map<std::string, int> statuses;
  for (const ExperimentRow& r : t.rows)
    ++statuses[r.status + " (exit " + std::to_string(r.exit_status) + ")"];
  std::ostringstream md;
  md << "# Monte Carlo experiment\n\n" << t.rows.size() << " runs";
  if (!t.rows.empty())
    md << " (indices " << t.rows.front().index << " to " << t.rows.back().index << ")";
  md << "; status:";
  for (const auto& [status, count] : statuses) md << " " << status << " " << count << ";";
  md << "\n\nPer block of theta (the optimizer's parameters), over the runs with an estimate: RMSE "
        "= "
        "sqrt of the mean of err^2 over runs and entries (err = estimate - truth); bound = sqrt "
        "of the mean of se^2 (the root-mean Fisher bound); ratio = RMSE / bound (1 at the bound); "
        "coverage = share of |err| <= 1.96 se (0.95 when the intervals hold); NEES = mean over "
        "runs of sum_j (err_j / se_j)^2 with each entry's own standard error (the correlations "
        "within a block are left out; its expectation is the number of entries); failures = runs "
        "without an estimate.\n\n";
  md << "| block | entries | runs | RMSE | bound | ratio | coverage | NEES (expected) | failures "
        "|\n";
  md << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  bool derived = false;
  for (const BlockStatistics& s : stats) {
    derived = derived || s.derived;
    md << "| " << s.block << " | " << s.entries << " | " << s.runs << " | " << Num(s.rmse) << " | "
       << Num(s.bound) << " | " << Num(s.rmse / s.bound) << " | " << Num(s.coverage) << " | "
       << (s.derived ? std::string("-") : Num(s.nees) + " (" + std::to_string(s.entries) + ")")
       << " | " << s.failures << " |\n";
  }
  if (derived) {
    md << "\nP.noise_covariance rows are in the covariance's units: each run's Sigma = L L^T is "
          "rebuilt from its theta entries (L's diagonal exp(P.noise_log_sd), its strict lower "
          "triangle P.noise_cholesky_offdiag, row by row), for the estimate and for the truth, and "
          "the RMSE is over all n^2 entries of Sigma_hat - Sigma. Its bound is the delta method's: "
          "var(Sigma_ij) = sum_k (dSigma_ij / dp_k)^2 se_k^2 over the block's theta entries p_k, "
          "their correlations left out.\n";
  }
  if (!reference.rmse.empty()) {
    md << "\n## Against the reference\n\n";
    if (!reference.source.empty()) md << "Reference: " << reference.source << ".\n\n";
    md << "| block | reference RMSE | RMSE | bound | RMSE / reference "
          "|\n|---|---:|---:|---:|---:|\n";
    for (const auto& [block, value] : reference.rmse) {
      const BlockStatistics* s = nullptr;
      for (const BlockStatistics& b : stats) {
        if (b.block == block) s = &b;
      }
      md << "| " << block << " | " << Num(value) << " | "
         << (s ? Num(s->rmse) : "not in this table") << " | " << (s ? Num(s->bound) : "-") << " | "
         << (s ? Num(s->rmse / value) : "-") << " |\n";
    }
  }
  return md.str();
}

}  // namespace pemcal
