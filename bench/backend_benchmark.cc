// Whole minimisations per optimizer backend on the same simulated log
// (the poster's protocol, 1600 samples, 12 free parameters: D and b_a),
// from the same start. Counters: iterations and objective evaluations.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

const testing::SimulatedProblem& Problem() {
  static const testing::SimulatedProblem p =
      testing::MakeSimulatedProblem(testing::PosterSimulation(), 1, /*known_nuisance=*/false);
  return p;
}

void RunBackend(benchmark::State& state, const std::string& yaml) {
  const ConfigNode cfg = ConfigNode::LoadString("optimizer: " + yaml + "\n", "bench.yaml");
  const ConfigNode section = cfg.Section("optimizer");
  const std::unique_ptr<Optimizer> optimizer =
      Optimizers().Create(section.GetString("name", ""), section);
  cfg.Finish();
  const auto objective = testing::AutoDiff(Problem());
  Summary s;
  for (auto _ : state) {
    Eigen::VectorXd x = Problem().setup.layout.FreeValues();
    s = optimizer->Minimize(*objective, &x);
    benchmark::DoNotOptimize(x.data());
  }
  if (!s.IsUsable()) state.SkipWithError(s.BriefReport().c_str());
  state.counters["iterations"] = s.iterations;
  state.counters["evaluations"] =
      static_cast<double>(s.evaluations.cost + s.evaluations.gradient + s.evaluations.curvature);
}

}  // namespace
}  // namespace pemcal

using pemcal::RunBackend;

BENCHMARK_CAPTURE(RunBackend, gauss_newton, "{name: gauss_newton}")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(RunBackend, nlopt_LD_LBFGS, "{name: nlopt, algorithm: LD_LBFGS}")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(RunBackend, nlopt_LD_SLSQP, "{name: nlopt, algorithm: LD_SLSQP}")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(RunBackend, nlopt_LN_BOBYQA, "{name: nlopt, algorithm: LN_BOBYQA}")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(RunBackend, ceres_LBFGS, "{name: ceres, line_search_direction: LBFGS}")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(RunBackend, ceres_BFGS, "{name: ceres, line_search_direction: BFGS}")
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
