// Study members in SIMD lanes (issue 36; src/dfmrac/sim/lanes.hpp): VI.A DF-MRAC members per second on
// one core, the scalar kernel against the lane kernel on AVX2 (4 lanes) and AVX-512 (8 lanes), side by
// side in one run, with the hand-written scalar loop of bench_kernel as the scalar limit.
// Run: build/bench/bench_lanes --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// The members: VI.A (studies/scenarios/vi_a_square.toml, 20 s at h = 1e-3, 20,000 RK4 steps each)
// over 64 values of gamma2 and 4 of tau, as a grid study makes them ("shared"); and the same with
// W(t)'s amplitude of each member its own ("own_signal"), as a Monte Carlo over it makes them, where
// each lane evaluates its own signal. Every run records its metrics alone (Recording::kEnds), as a
// study's rows do.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/scenario.hpp"
#include "dfmrac/sim/lanes.hpp"
#include "dfmrac/simulator.hpp"

namespace {

using namespace dfmrac;
using detail::LaneIsa;

std::vector<Problem> members(bool own_signal) {
  std::vector<Problem> out;
  const std::string path = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";
  for (int i = 0; i < 64; ++i) {
    const double g2 = 20.0 * std::pow(50.0, i / 63.0), tau = 0.002 * (1 + i % 4);
    std::vector<std::string> sets = {"law.dfmrac.gamma2=" + std::to_string(g2),
                                     "law.dfmrac.tau_s=" + std::to_string(tau)};
    if (own_signal) sets.push_back("uncertainty.signal.amplitude=" + std::to_string(0.5 + i / 42.0));
    out.push_back(load_scenario(path, sets));
  }
  return out;
}

void BM_ViaMembers(benchmark::State& state, LaneIsa isa, bool own_signal) {
  if (static_cast<int>(isa) > static_cast<int>(detail::lane_isa_of_cpu())) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  const std::vector<Problem> ps = members(own_signal);
  std::vector<const Problem*> ptrs;
  for (const Problem& p : ps) ptrs.push_back(&p);
  for (auto _ : state) {
    double acc = 0.0;
    if (isa == LaneIsa::kScalar) {
      for (const Problem& p : ps) acc += simulate(p, Recording::kEnds).metrics.max_e;
    } else {
      for (const SimulationResult& r : detail::run_lanes(ptrs, -1, isa)) acc += r.metrics.max_e;
    }
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(ps.size()));
  state.counters["us_per_member"] =
      benchmark::Counter(static_cast<double>(ps.size()) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_ViaMembers, scalar_shared, LaneIsa::kScalar, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ViaMembers, avx2_shared, LaneIsa::kAvx2, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ViaMembers, avx512_shared, LaneIsa::kAvx512, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ViaMembers, scalar_own_signal, LaneIsa::kScalar, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ViaMembers, avx2_own_signal, LaneIsa::kAvx2, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ViaMembers, avx512_own_signal, LaneIsa::kAvx512, true)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
