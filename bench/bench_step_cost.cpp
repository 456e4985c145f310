// Step cost of the kernels against the number of states (issue 15): fixed-size and dynamic-size
// kernels for n = 1 to 32 with each Table 1 row. Run: build/bench/bench_step_cost; docs/testing.md "Tests and
// benchmarks" gives the table and scripts/bench/bench_kernel.sh the command that makes it.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <utility>

#include "run_steps.hpp"

namespace {

using namespace dfmrac;
using bench::run_steps;

// Step cost against the number of states n (issue 15): n states, m = min(n, 2) inputs, the sigmoid
// basis over every state (s = n + 1), m reference inputs, DF-MRAC with each Table 1 row, in the
// fixed-size kernel (instantiated here for each n) and the dynamic one. items/s = steps/s.
using Mod = LawOptions::Modification;

Problem sized(int n, Mod mod) {
  Problem p = bench::random_problem(n, std::min(n, 2), std::min(n, 2), n, 11 + n);
  p.law.omega1 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  p.law.gamma2 = Eigen::VectorXd::Constant(1, 10.0);
  p.law.tau_s = 0.01;
  p.law.modification = mod;
  p.law.kappa = mod == Mod::kNone ? 0.0 : 0.01;
  p.law.window_s = mod == Mod::kQ || mod == Mod::kK ? 0.005 : 0.0;
  p.run.duration_s = 2.0;
  p.validate();
  return p;
}

constexpr long kSizedSteps = 2000;

template <int N>
void BM_StepCostVsStates(benchmark::State& state, Mod mod, bool fixed) {
  const Problem p = sized(N, mod);
  constexpr int M = N < 2 ? N : 2, D = Eigen::Dynamic;
  for (auto _ : state) {
    if (fixed)
      benchmark::DoNotOptimize(run_steps<N, M, N + 1, M, M>(p, kSizedSteps));
    else
      benchmark::DoNotOptimize(run_steps<D, D, D, D, D>(p, kSizedSteps));
  }
  state.SetItemsProcessed(state.iterations() * kSizedSteps);
}

template <int N>
void register_sized() {
  const std::pair<const char*, Mod> rows[] = {
      {"original", Mod::kNone},   {"sigma", Mod::kSigma}, {"e", Mod::kE}, {"alr", Mod::kAlr},
      {"optimal", Mod::kOptimal}, {"q", Mod::kQ},         {"k", Mod::kK}};
  for (const auto& [name, mod] : rows)
    for (const bool fixed : {true, false})
      benchmark::RegisterBenchmark(
          ("BM_StepCostVsStates/" + std::string(name) + "/n=" + std::to_string(N) + (fixed ? "/fixed" : "/dynamic"))
              .c_str(),
          BM_StepCostVsStates<N>, mod, fixed)
          ->Unit(benchmark::kMicrosecond);
}

}  // namespace

int main(int argc, char** argv) {
  register_sized<1>();
  register_sized<2>();
  register_sized<4>();
  register_sized<8>();
  register_sized<12>();
  register_sized<16>();
  register_sized<24>();
  register_sized<32>();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
