// experiment.kind: fleet. Every log of experiment.logs (or of
// experiment.manifest) is calibrated in this process with the config's
// `model` and `optimizer` sections and its `data` section, each with the
// log's own overrides (experiment_logs.cc); the result goes to
// PREFIX/<sensor>.yaml (atomically, as `pemcal calibrate` writes it) and
// the row holds the verdicts and the calibration blocks' values and
// standard errors as the result file has them. model.free: auto is allowed:
// a block a log's fit did not estimate has empty fields.
#include "apps/pemcal/experiment_fleet.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/pemcal/check.h"
#include "apps/pemcal/commands.h"
#include "apps/pemcal/result_summary.h"
#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

namespace {

constexpr const char* kFleetColumns[] = {"sensor",
                                         "path",
                                         "message",
                                         "identifiable",
                                         "model_fit",
                                         "rest_norm_rms_raw",
                                         "rest_norm_rms_calibrated"};
constexpr std::size_t kFleetFixed = std::size(kFleetColumns);

// 12 significant digits: the result file's own text, read back.
std::string Num12(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

std::string OneLine(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c != '\r') out += c == '\n' ? ' ' : c;
  }
  return out;
}

struct BlockColumns {
  std::string name;
  int rows = 1, cols = 1;
};

std::string EntryName(const BlockColumns& b, int k) {
  return b.cols > 1
             ? b.name + "[" + std::to_string(k / b.cols) + "][" + std::to_string(k % b.cols) + "]"
             : b.name + "[" + std::to_string(k) + "]";
}

// The calibration blocks (not the recording's nuisance blocks) of the
// layout of the first log that loads, in layout order; the same for every
// shard. None when no log loads (every row is then a failure).
std::vector<BlockColumns> CalibrationBlocks(const std::vector<FleetLog>& logs,
                                            const std::string& config_path) {
  for (const FleetLog& log : logs) {
    try {
      const ConfigNode m = ConfigNode::LoadString(log.config_text, config_path);
      const ModelChoice model = ParseModelSection(m.Section("model"));
      m.ThrowIfErrors();
      const auto seq = std::make_shared<const Sequence>(
          LoadSequence(log.file, ParseDataOptions(m.Section("data"))));
      const std::unique_ptr<CalibrationProblem> problem = CreateCalibrationProblem(model, seq, m);
      std::vector<BlockColumns> out;
      for (const ParameterBlock& b : problem->layout().blocks()) {
        std::string why;
        if (BlockCheckRole(b.name, &why) != CheckRole::kNuisance)
          out.push_back({b.name, b.rows, b.cols});
      }
      return out;
    } catch (const Error&) {
      continue;  // this log's own row says why
    }
  }
  return {};
}

// The row's fields after sensor, path, message from the result as written.
void ResultFields(const ResultSummary& s,
                  const std::vector<BlockColumns>& blocks,
                  std::vector<std::string>* f) {
  for (const SummaryVerdict& v : s.verdicts) {
    if (v.label == "identifiable") (*f)[3] = v.ok ? "1" : "0";
    if (v.label == "model fit" && v.text.rfind("not assessed", 0) != 0) (*f)[4] = v.ok ? "1" : "0";
  }
  if (s.rests > 0) {
    (*f)[5] = Num12(s.rest_norm_raw);
    (*f)[6] = Num12(s.rest_norm_calibrated);
  }
  std::size_t c = kFleetFixed;
  for (const BlockColumns& b : blocks) {
    const SummaryBlock* found = nullptr;
    for (const SummaryBlock& sb : s.blocks) {
      if (sb.name == b.name && static_cast<int>(sb.values.size()) == b.rows * b.cols) found = &sb;
    }
    for (int k = 0; k < b.rows * b.cols; ++k, c += 2) {
      if (!found) continue;
      (*f)[c] = Num12(found->values[k]);
      if (!found->errors.empty()) (*f)[c + 1] = Num12(found->errors[k]);
    }
  }
}

std::string NotOkVerdicts(const ResultSummary& s) {
  std::string out;
  for (const SummaryVerdict& v : s.verdicts) {
    if (!v.ok) out += (out.empty() ? "" : "; ") + v.label + ": " + v.text;
  }
  return OneLine(out);
}

}  // namespace

ExperimentTable RunFleet(const ExperimentContext& ctx) {
  const ConfigNode& cfg = *ctx.cfg;
  const ConfigNode experiment = cfg.Section("experiment");
  if (ctx.runs_given) {
    experiment.AddError("runs",
                        "a fleet has one run per log; leave experiment.runs and --runs out");
  }
  ParseModelSection(cfg.Section("model"));
  ParseOptimizerSection(cfg.Section("optimizer"));
  const ConfigNode data = cfg.Section("data");
  ParseDataOptions(data);
  data.Accept("path");  // each log's path is the fleet's
  const std::vector<FleetLog> logs = ParseFleetLogs(cfg, ctx.config_path);
  for (const char* key : {"output", "simulation"})
    cfg.Accept(key);  // a calibration config's; unused
  cfg.Finish();

  ExperimentTable table;
  table.columns.assign(std::begin(kFleetColumns), std::end(kFleetColumns));
  const std::vector<BlockColumns> blocks = CalibrationBlocks(logs, ctx.config_path);
  for (const BlockColumns& b : blocks) {
    for (int k = 0; k < b.rows * b.cols; ++k) {
      table.columns.push_back(EntryName(b, k));
      table.columns.push_back(EntryName(b, k) + ".se");
    }
  }
  std::vector<long> indices;
  for (long i = 0; i < static_cast<long>(logs.size()); ++i) {
    if (ctx.shard.Contains(i)) indices.push_back(i);
  }
  for (const long i : indices) {
    const std::string result_path = ctx.output_prefix + "/" + logs[i].sensor + ".yaml";
    CheckWritable(result_path);
    CheckNotAnInput(result_path, "a fleet result", {ctx.config_path, logs[i].file});
  }
  if (!indices.empty())
    EnsureParentFolder(ctx.output_prefix + "/" + logs[indices[0]].sensor + ".yaml");
  const auto run = [&](long index, std::uint64_t) {
    const FleetLog& log = logs[index];
    const std::string result_path = ctx.output_prefix + "/" + log.sensor + ".yaml";
    ExperimentRow row{index, 0, "", 0, std::vector<std::string>(table.columns.size())};
    row.fields[0] = log.sensor;
    row.fields[1] = log.path;
    try {
      CalibrateRequest request;
      request.config_path = ctx.config_path;
      request.config_text = log.config_text;
      request.data_path = log.file;
      request.require_output_path = false;
      request.write_files = false;
      request.threads = 1;  // the logs are the parallel work
      const CalibrationOutcome out = Calibrate(request, nullptr);
      row.status = ToString(out.summary.termination);
      row.exit_status = CalibrationExitStatus(out);
      WriteFileAtomically(result_path, out.result_yaml);
      const ResultSummary s =
          SummarizeResult(ConfigNode::LoadString(out.result_yaml, result_path), result_path, "");
      ResultFields(s, blocks, &row.fields);
      if (row.exit_status != 0) row.fields[2] = NotOkVerdicts(s);
    } catch (const std::exception& e) {
      const Error* error = dynamic_cast<const Error*>(&e);
      row.status = error ? "error" : "internal_error";
      row.exit_status = error ? error->exit_status() : 70;
      row.fields[2] = OneLine(e.what());
      std::error_code ignored;  // no stale result beside a failed row
      std::filesystem::remove(result_path, ignored);
    }
    return row;
  };
  table.rows =
      RunInParallel(indices, ctx.seed, ctx.threads, table.columns.size(), run, ctx.progress);
  for (ExperimentRow& r : table.rows) r.seed = 0;  // a fleet's logs are recorded, not seeded
  return table;
}

}  // namespace pemcal
