// The tail max|e| as a function of a piecewise-constant W(t) (src/dfmrac/sim/tail_gradient.hpp,
// docs/theory.md section 6): its value is simulate()'s, bit for bit, for each law kind the row takes;
// its gradient is that of central differences of simulate()'s own runs; a diverged run has none; a
// problem outside the row is refused with the key named. And the gradient search of a study's
// [worst_case] reports the largest value it saw, at least its start's.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/error.hpp"
#include "dfmrac/signals.hpp"
#include "dfmrac/sim/tail_gradient.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/workflows/study_detail.hpp"
#include "support/test_util.hpp"

using namespace dfmrac;

namespace {

// Values in [-1, 1] from a fixed stream.
std::vector<double> values(std::size_t n, std::uint64_t seed) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = 2.0 * hash_uniform(seed, i) - 1.0;
  return v;
}

double simulated(Problem p, const Signal& s) {
  p.w_signal = s;
  const SimulationResult r = simulate(p);
  return r.completed() ? r.metrics.max_e_tail : NAN;
}

std::vector<Problem> rows() {
  const std::string tail = "run.tail_start_s=4.0";
  return {test::load("vi_a_square.toml", {"run.duration_s=8", tail}),
          test::load("vi_a_square.toml", {"run.duration_s=8", tail, "law.dfmrac.tau_s=0.05", "law.dfmrac.gamma2=50"}),
          test::load("vi_a_square.toml", {"run.duration_s=8", tail, "law.dfmrac.tau_s=0.001"}),
          test::load("vi_a_square.toml", {"run.duration_s=8", tail, "law.kind=mrac"}),
          test::load("vi_a_square.toml", {"run.duration_s=8", tail, "law.kind=none"})};
}

}  // namespace

// The same operations in the same order as the kernel: the same double, for pieces that are whole
// steps and pieces that are not (7 pieces of 8 s: a piece boundary between grid points).
TEST(TailGradient, TheValueIsSimulatesBitForBit) {
  int row = 0;
  for (const Problem& p : rows()) {
    ++row;
    for (int pieces : {1, 7, 40, 8000}) {
      detail::TailGradient f(p, pieces, "worst_case.gradient_segments");
      const std::vector<double> v = values(f.pieces(), static_cast<std::uint64_t>(pieces));
      const double want = simulated(p, f.signal(v));
      EXPECT_EQ(f(v, nullptr), want) << "row " << row << ", " << pieces << " pieces";
    }
  }
}

// Central differences of simulate()'s tail max|e| in each value: the gradient of the map the kernel
// computes (RK4 and the delay line's interpolation), not an approximation of the ODE's.
TEST(TailGradient, TheGradientIsThatOfTheRunsCentralDifferences) {
  int row = 0;
  for (const Problem& p : rows()) {
    ++row;
    detail::TailGradient f(p, 16, "worst_case.gradient_segments");
    const std::vector<double> v = values(f.pieces(), 3);
    std::vector<double> g;
    const double j = f(v, &g);
    ASSERT_EQ(g.size(), f.pieces());
    double scale = 0.0;
    for (double x : g) scale = std::max(scale, std::fabs(x));
    ASSERT_GT(scale, 1e-4) << "row " << row;
    const double d = 1e-6;
    for (std::size_t i = 0; i < v.size(); ++i) {
      std::vector<double> up = v, down = v;
      up[i] += d, down[i] -= d;
      const double fd = (simulated(p, f.signal(up)) - simulated(p, f.signal(down))) / (2.0 * d);
      EXPECT_NEAR(g[i], fd, 1e-6 * scale) << "row " << row << " piece " << i << " (J = " << j << ")";
    }
  }
}

// A run that diverges has no tail maximum: NaN, as the study reports it; the row's limits are named.
TEST(TailGradient, ADivergedRunAndAProblemOutsideTheRow) {
  const Problem p = test::load("vi_a_square.toml", {"law.dfmrac.gamma2=1e5", "law.dfmrac.tau_s=0.05"});
  detail::TailGradient f(p, 20, "worst_case.gradient_segments");
  std::vector<double> g(3, 7.0);
  EXPECT_TRUE(std::isnan(f(std::vector<double>(f.pieces(), 1.0), &g)));
  EXPECT_TRUE(std::isnan(simulated(p, f.signal(std::vector<double>(f.pieces(), 1.0)))));
  auto error_of = [](const Problem& q, int pieces) {
    try {
      detail::TailGradient(q, pieces, "worst_case.gradient_segments");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string two = error_of(test::load("vi_b.toml"), 20);
  EXPECT_NE(two.find("worst_case.gradient_segments: the gradient search runs on the scalar row only"),
            std::string::npos)
      << two;
  EXPECT_NE(two.find("n = m = s = rdim = q = 1"), std::string::npos) << two;
  EXPECT_NE(error_of(test::load("vi_a_square.toml", {"law.dfmrac.modification=\"sigma\"", "law.dfmrac.kappa=0.1"}), 20),
            "");
  EXPECT_NE(error_of(p, 0).find("gradient_segments = 0"), std::string::npos);
  const std::string long_run = error_of(test::load("vi_a_square.toml", {"run.duration_s=6000"}), 20);
  EXPECT_NE(long_run.find("6000000 steps, more than the 5000000"), std::string::npos) << long_run;
}

// The search reports the largest value it saw: at least its greedy start's, and no run it did not make
// (each value it reports, simulated again from its signal, is what simulate() gives).
TEST(TailGradient, TheSearchReportsTheLargestValueItSaw) {
  const Problem p = test::load("vi_a_square.toml", {"run.duration_s=8", "run.tail_start_s=4.0"});
  const detail::GradientSearch s = detail::worst_gradient(p, 800, 30);
  ASSERT_FALSE(std::isnan(s.value));
  EXPECT_GE(s.value, s.start_value);
  EXPECT_GT(s.start_value, 0.0);
  detail::TailGradient f(p, 800, "worst_case.gradient_segments");
  EXPECT_EQ(simulated(p, f.signal(s.values)), s.value);
  for (double x : s.values) {
    EXPECT_LE(std::fabs(x), 1.0);
  }
}
