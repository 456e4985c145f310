// Study benchmarks (issue 3): closed-form bound evaluations per second on one core, a bounds
// study's rows (with CSV formatting), and a simulation sweep on 1 and 2 threads.
// Run: build/bench/bench_study
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "dfmrac/bounds.hpp"
#include "dfmrac/study.hpp"

namespace {

using namespace dfmrac;

DesignScalars via() { return {2.0, 0.5, 0.5, 0.25, 200.0, 0.01, 1.5}; }

// 10^6 closed-form evaluations of Theorem 1 / Corollaries 1-2 over a (gamma1, alpha) grid.
void BM_Theorem1Million(benchmark::State& state) {
  const DesignScalars d = via();
  for (auto _ : state) {
    double acc = 0.0;
    for (int i = 0; i < 1000; ++i) {
      const double g1 = 0.2501 + 0.7498 * i / 999.0;
      for (int j = 0; j < 1000; ++j) {
        const double al = 1.0 + (1.0 / g1 - 1.0) * (j + 0.5) / 1000.0;
        const Theorem1Bounds b = theorem1_bounds(d, g1, al);
        acc += b.psi1 + b.r + b.cr_printed;
      }
    }
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations() * 1000000);
}
BENCHMARK(BM_Theorem1Million)->Unit(benchmark::kMillisecond);

std::string study_path(const char* name) { return std::string(DFMRAC_SOURCE_DIR) + "/" + name; }

// A bounds study's rows (all 21 outputs formatted), one thread.
void BM_BoundsStudyRows(benchmark::State& state) {
  const StudySpec spec = load_study(study_path("studies/tradeoff/psi_vs_alpha.toml"));
  for (auto _ : state)
    for (long i = 0; i < spec.points(); ++i) benchmark::DoNotOptimize(evaluate_point(spec, spec.point(i)));
  state.SetItemsProcessed(state.iterations() * spec.points());
}
BENCHMARK(BM_BoundsStudyRows)->Unit(benchmark::kMillisecond);

// A simulation sweep (the 24 points of studies/tradeoff/sim_vs_bounds.toml with its first six weights,
// the open-loop ones, 20 s VI.A runs at h = 1 ms without the step check, without its worst-case
// searches) on 1 and 2 threads.
void BM_SimulationSweep(benchmark::State& state) {
  StudySpec spec = load_study(study_path("studies/tradeoff/sim_vs_bounds.toml"));
  spec.worst_segments = spec.worst_switches = spec.worst_gradient_segments = 0;
  spec.weights.resize(6);
  spec.overrides.push_back("run.step_s=1e-3");
  spec.overrides.push_back("run.step_check=false");
  StudyRunOptions o;
  o.threads = static_cast<int>(state.range(0));
  o.progress = false;
  const std::string out =
      (std::filesystem::temp_directory_path() / ("bench_sweep_" + std::to_string(::getpid()) + ".csv")).string();
  for (auto _ : state) run_study(spec, out, o);
  std::filesystem::remove(out);
  state.SetItemsProcessed(state.iterations() * spec.points());
}
BENCHMARK(BM_SimulationSweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
