// Kernel benchmarks (issue 2): VI.A DF-MRAC 20 s at h = 1e-3 against a hand-written scalar loop
// of the same model; an 11-state, 6-input, 7-basis problem (the GTM size); step cost against
// tau/h. Run: build/bench/bench_kernel  (add --benchmark_repetitions=5 for spread).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "dfmrac/scenario.hpp"
#include "dfmrac/sim/tail_gradient.hpp"
#include "dfmrac/simulator.hpp"
#include "run_steps.hpp"

namespace {

using namespace dfmrac;
using bench::run_steps;

Problem via(const std::vector<std::string>& sets = {}) {
  return load_scenario(std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml", sets);
}

// The fixed-size kernel that simulate() runs VI.A on: the lean row of kernel_sizes.hpp, with the
// optional parts (kernel_terms.hpp) compiled out.
void BM_ViaKernelFixed(benchmark::State& state) {
  const Problem p = via();
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<1, 1, 1, 1, 1, 0>(p, 20000));
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_ViaKernelFixed)->Unit(benchmark::kMillisecond);

// The full scalar row (every optional part compiled in, skipped at run time): VI.C and the scalar
// problems with MRAC, a modification, the input law, actuators or plant terms.
void BM_ViaKernelFixedAllParts(benchmark::State& state) {
  const Problem p = via();
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<1, 1, 1, 1>(p, 20000));
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_ViaKernelFixedAllParts)->Unit(benchmark::kMillisecond);

void BM_ViaKernelDynamic(benchmark::State& state) {
  const Problem p = via();
  constexpr int D = Eigen::Dynamic;
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<D, D, D, D>(p, 20000));
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_ViaKernelDynamic)->Unit(benchmark::kMillisecond);

void BM_ViaSimulateWithRecording(benchmark::State& state) {
  const Problem p = via();
  for (auto _ : state) benchmark::DoNotOptimize(simulate(p).metrics.max_e);
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_ViaSimulateWithRecording)->Unit(benchmark::kMillisecond);

// The file read and built, then simulated with every sample recorded: what dfmrac.simulate(path)
// does in C++ (bench/bench_python.py compares the two).
void BM_ViaLoadAndSimulate(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(simulate(via()).metrics.max_e);
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_ViaLoadAndSimulate)->Unit(benchmark::kMillisecond);

// The same VI.A DF-MRAC closed loop written out by hand: the baseline for the kernel.
double hand_loop(long steps) {
  const double h = 1e-3, om = 0.5, g2 = 200.0, PB = 0.5;
  const int N = 10;
  std::vector<double> ring(N + 1, 0.0);
  long count = 0;
  auto push = [&](double v) { ring[static_cast<std::size_t>(count++ % (N + 1))] = v; };
  auto lag = [&](int l) {
    const long i = count - 1 - l;
    return i < 0 ? 0.0 : ring[static_cast<std::size_t>(i % (N + 1))];
  };
  auto sq = [](double t, double P) {
    const double ph = t / P - std::floor(t / P);
    return ph < 0.5 ? 1.0 : -1.0;
  };
  double w_hat = 0.0;
  auto f = [&](double t, double c, double x, double xm, double& dx, double& dxm) {
    const double wd = c == 0.0 ? lag(N) : c == 1.0 ? lag(N - 1) : (1 - c) * lag(N) + c * lag(N - 1);
    const double r = sq(t, 10.0), e = x - xm;
    w_hat = om * wd + g2 * x * (PB * e);
    const double u = -x + 2.0 * r - w_hat * x;
    dx = -x + (u + sq(t, 5.0) * x);
    dxm = -2.0 * xm + 2.0 * r;
  };
  double x = 0, xm = 0, k1x, k1m, k2x, k2m, k3x, k3m, k4x, k4m;
  f(0.0, 1.0, x, xm, k1x, k1m);
  push(w_hat);
  for (long k = 0; k < steps; ++k) {
    const double t = k * h;
    f(t + h / 2, 0.5, x + h / 2 * k1x, xm + h / 2 * k1m, k2x, k2m);
    f(t + h / 2, 0.5, x + h / 2 * k2x, xm + h / 2 * k2m, k3x, k3m);
    f(t + h, 1.0, x + h * k3x, xm + h * k3m, k4x, k4m);
    x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    xm += h / 6 * (k1m + 2 * k2m + 2 * k3m + k4m);
    f((k + 1) * h, 1.0, x, xm, k1x, k1m);
    push(w_hat);
  }
  return x;
}

void BM_ViaHandLoop(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(hand_loop(20000));
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_ViaHandLoop)->Unit(benchmark::kMillisecond);

// 11 states, 6 inputs, sigmoid basis on 6 states (s = 7), W 7 x 6, 3 reference inputs, with
// the ALR row (the GTM case's law) and without.
Problem gtm_sized(const char* mod) {
  Problem p = bench::random_problem(11, 6, 3, 6, 3);
  p.law.omega1 = Eigen::MatrixXd::Constant(1, 1, 0.1);
  p.law.gamma2 = Eigen::VectorXd::Constant(1, 10.0);
  p.law.tau_s = 0.5;
  p.law.kappa = 2.5;
  p.law.modification = std::string(mod) == "alr" ? LawOptions::Modification::kAlr : LawOptions::Modification::kNone;
  p.run.duration_s = 30.0;
  p.validate();
  return p;
}

void BM_GtmSized(benchmark::State& state, const char* mod) {
  const Problem p = gtm_sized(mod);
  constexpr int D = Eigen::Dynamic;
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<D, D, D, D>(p, 30000));
  state.SetItemsProcessed(state.iterations() * 30000);
}
BENCHMARK_CAPTURE(BM_GtmSized, original_30s, "none")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GtmSized, alr_30s, "alr")->Unit(benchmark::kMillisecond);

// The GTM damage case as shipped (issue 4): 9 states, 6 surfaces with servos, limits and the
// allocation, DF-MRAC + ALR (68) and the input law (69), 30 s at h = 1e-3, recorded every 0.01 s.
void BM_GtmLeftWingtip30s(benchmark::State& state) {
  const Problem p = load_scenario(std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml");
  for (auto _ : state) benchmark::DoNotOptimize(simulate(p).metrics.max_e);
  state.SetItemsProcessed(state.iterations() * 30000);
}
BENCHMARK(BM_GtmLeftWingtip30s)->Unit(benchmark::kMillisecond);

// Step cost against tau/h (the lean scalar row): a ring buffer read costs the same for any delay.
void BM_StepCostVsDelay(benchmark::State& state) {
  const long n_tau = state.range(0);
  const Problem p = via({"law.dfmrac.tau_s=" + std::to_string(n_tau * 1e-3), "run.duration_s=20.0"});
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<1, 1, 1, 1, 1, 0>(p, 20000));
  state.SetItemsProcessed(state.iterations() * 20000);
}
BENCHMARK(BM_StepCostVsDelay)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// The gradient search's evaluation (issue 30; docs/theory.md section 6): VI.A's tail max|e| with W(t)
// on 20,000 pieces, alone (the forward sweep) and with its gradient (the backward sweep too), against
// BM_ViaKernelFixed's run. The cost does not depend on the number of pieces.
void BM_ViaTailGradient(benchmark::State& state) {
  Problem p = via({"run.tail_start_s=10.0"});
  detail::TailGradient f(p, 20000, "bench");
  std::vector<double> v(f.pieces(), 0.5), g;
  const bool gradient = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(f(v, gradient ? &g : nullptr));
  state.SetItemsProcessed(state.iterations() * 20000);
  state.SetLabel(gradient ? "value and gradient" : "value");
}
BENCHMARK(BM_ViaTailGradient)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

// Issue 33: VI.B's plant as matrices against the same plant as expressions (plant.drift and
// uncertainty.delta, muparser), on VI.B's fixed-size row and on the dynamic kernel; the expression
// step must cost at most 3x the matrix one (docs/testing.md, "Tests and benchmarks").
Problem vib(bool expressions) {
  std::vector<std::string> sets;
  if (expressions)
    sets = {"plant.drift=[\"-x1\", \"-x1\"]", "uncertainty.weights=[[0.0], [0.0], [0.0]]",
            "uncertainty.delta=[\"1 + 5 * x1\"]"};
  return load_scenario(std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_b.toml", sets);
}
void BM_VibFixed(benchmark::State& state) {
  const Problem p = vib(state.range(0) != 0);
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<2, 1, 3, 1>(p, 20000));
  state.SetItemsProcessed(state.iterations() * 20000);
  state.SetLabel(state.range(0) ? "expressions" : "matrices");
}
BENCHMARK(BM_VibFixed)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
void BM_VibDynamic(benchmark::State& state) {
  const Problem p = vib(state.range(0) != 0);
  constexpr int D = Eigen::Dynamic;
  for (auto _ : state) benchmark::DoNotOptimize(run_steps<D, D, D, D>(p, 20000));
  state.SetItemsProcessed(state.iterations() * 20000);
  state.SetLabel(state.range(0) ? "expressions" : "matrices");
}
BENCHMARK(BM_VibDynamic)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
