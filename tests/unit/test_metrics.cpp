// Every metric against a brute-force recomputation from the every-step trajectory, on runs where
// each one is non-trivial (several states and channels, a transient larger than the tail, a
// control that rises and falls, channels that saturate at different times), and the damage switch
// at the step start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

using Eigen::Index;
using Eigen::VectorXd;

// Two decoupled channels with position limits of 1.5 and 2: channel 0 follows a faster square
// wave than channel 1, so they reach their limits at different times.
const char* kTwoChannels = R"(
[plant]
A = [[-1.0, 0.0], [0.0, -2.0]]
B = [[1.0, 0.0], [0.0, 1.0]]
[uncertainty]
basis = "linear"
weights = [[1.0, 0.0], [0.5, 2.0]]
signal = { kind = "sine", amplitude = 1.0, freq_rad_s = 1.3 }
[actuators]
channels = [{ min = -1.5, max = 1.5 }, { min = -2.0, max = 2.0 }]
[reference]
Am = [[-2.0, 0.0], [0.0, -3.0]]
Bm = [[2.0, 0.0], [0.0, 3.0]]
signals = [{ kind = "square", amplitude = 0.6, period_s = 3.0 }, { kind = "square", amplitude = 0.5, period_s = 7.0 }]
[law]
kind = "dfmrac"
Q = [[2.0, 0.5], [0.5, 1.0]]
[law.dfmrac]
omega1 = 0.5
gamma2 = [50.0, 20.0]
tau_s = 0.01
[run]
duration_s = 9.0
step_s = 1e-3
tail_start_s = 3.7
settle_band = [0.1, 0.16]
)";

struct Brute {
  double max_e = 0, sum_e2 = 0, max_half = 0, max_tail = 0, max_wt_tail = 0, max_u = 0, tv = 0, udot2 = 0, limit = 0;
  double sum_wt2_tail = 0, sum_w2_tail = 0, max_w_tail = 0;  // sums over the tail's grid points
  long tail_points = 0;
  VectorXd max_abs_e, ise, max_abs_x, max_abs_xm, settle;
  double first_half_max = 0;  // for the non-triviality checks
  long limit_steps[2] = {0, 0};
};

Brute brute_force(const Problem& p, const SimulationResult& r) {
  const int n = p.n(), m = p.m();
  const double h = p.run.step_s;
  const long K = static_cast<long>(r.t.size()) - 1;
  const long half = (p.steps() + 1) / 2;
  const long tail = static_cast<long>(std::ceil(p.run.tail_start_s / h - 1e-9));
  Brute b;
  b.max_abs_e = b.ise = b.max_abs_x = b.max_abs_xm = b.settle = VectorXd::Zero(n);
  for (long k = 0; k <= K; ++k) {
    const Index i = k;
    const VectorXd e = (r.x.row(i) - r.xm.row(i)).transpose();
    const double en = e.norm();
    b.max_e = std::max(b.max_e, en);
    b.sum_e2 += en * en;
    if (k >= half)
      b.max_half = std::max(b.max_half, en);
    else
      b.first_half_max = std::max(b.first_half_max, en);
    if (k >= tail) {
      b.max_tail = std::max(b.max_tail, en);
      const double wt = (r.w_true.row(i) - r.w_hat.row(i)).norm();
      b.max_wt_tail = std::max(b.max_wt_tail, wt);
      b.sum_wt2_tail += wt * wt;
      b.sum_w2_tail += r.w_true.row(i).squaredNorm();
      b.max_w_tail = std::max(b.max_w_tail, r.w_true.row(i).norm());
      ++b.tail_points;
    }
    b.max_u = std::max(b.max_u, r.u.row(i).cwiseAbs().maxCoeff());
    for (int j = 0; j < n; ++j) {
      b.max_abs_e(j) = std::max(b.max_abs_e(j), std::abs(e(j)));
      b.max_abs_x(j) = std::max(b.max_abs_x(j), std::abs(r.x(i, j)));
      b.max_abs_xm(j) = std::max(b.max_abs_xm(j), std::abs(r.xm(i, j)));
      if (k > 0) b.ise(j) += h * e(j) * e(j);
      if (k > 0 && std::abs(e(j)) > p.run.settle_band(j)) b.settle(j) = r.t[static_cast<std::size_t>(k)];
    }
    if (k == 0) continue;
    bool any = false;
    for (int j = 0; j < m; ++j) {
      const double du = r.u(i, j) - r.u(i - 1, j);
      b.tv += std::abs(du);
      b.udot2 += du * du / h;
      const Actuator& a = p.actuators[static_cast<std::size_t>(j)];
      const bool sat = r.u(i, j) < a.min || r.u(i, j) > a.max;
      if (sat) ++b.limit_steps[j];
      any = any || sat;
    }
    if (any) b.limit += h;
  }
  return b;
}

TEST(MetricsBruteForce, EveryMetricEqualsItsRecomputationFromTheTrajectory) {
  const Problem p = parse_scenario(kTwoChannels, "two_channels.toml");
  const SimulationResult r = simulate_every_step(p);
  ASSERT_TRUE(r.completed()) << r.message;
  ASSERT_EQ(static_cast<long>(r.t.size()), p.steps() + 1);
  const Brute b = brute_force(p, r);
  const Metrics& m = r.metrics;
  const double rel = 1e-12;
  EXPECT_EQ(m.max_e, b.max_e);
  EXPECT_NEAR(m.rms_e, std::sqrt(b.sum_e2 / static_cast<double>(r.t.size())), rel * m.rms_e);
  EXPECT_EQ(m.max_e_last_half, b.max_half);
  EXPECT_EQ(m.max_e_tail, b.max_tail);
  EXPECT_NEAR(m.max_w_tilde_tail, b.max_wt_tail, rel * b.max_wt_tail);
  const double points = static_cast<double>(b.tail_points);
  EXPECT_EQ(b.tail_points, p.steps() + 1 - 3700);  // grid points t_k >= 3.7 s
  EXPECT_NEAR(m.rms_w_tilde_tail, std::sqrt(b.sum_wt2_tail / points), rel * m.rms_w_tilde_tail);
  EXPECT_NEAR(m.rms_w_tail, std::sqrt(b.sum_w2_tail / points), rel * m.rms_w_tail);
  // An RMS lies strictly below the maximum of a varying signal (a maximum would pass for it).
  EXPECT_LT(m.rms_w_tilde_tail, 0.9 * b.max_wt_tail);
  EXPECT_LT(m.rms_w_tail, 0.9 * b.max_w_tail);
  EXPECT_EQ(m.max_u, b.max_u);
  EXPECT_NEAR(m.tv_u, b.tv, rel * b.tv);
  EXPECT_NEAR(m.udot2, b.udot2, rel * b.udot2);
  EXPECT_NEAR(m.limit_time_s, b.limit, 1e-9);
  for (int j = 0; j < p.n(); ++j) {
    EXPECT_EQ(m.max_abs_e(j), b.max_abs_e(j));
    EXPECT_NEAR(m.ise(j), b.ise(j), rel * b.ise(j));
    EXPECT_EQ(m.max_abs_x(j), b.max_abs_x(j));
    EXPECT_EQ(m.max_abs_xm(j), b.max_abs_xm(j));
    EXPECT_EQ(m.settle_time_s(j), b.settle(j));
  }

  // The run makes each metric discriminating: a transient above the last half, states of unequal
  // size, a control that reverses (so a signed sum would differ), channels that saturate apart,
  // and settling times inside the run.
  EXPECT_GT(std::abs(b.first_half_max - b.max_half), 0.1 * b.max_e);
  EXPECT_GT(std::abs(b.max_abs_e(0) - b.max_abs_e(1)), 0.05 * b.max_e);
  double signed_tv = 0.0;
  for (Index j = 0; j < p.m(); ++j) signed_tv += std::abs(r.u(static_cast<Index>(r.t.size()) - 1, j) - r.u(0, j));
  EXPECT_GT(b.tv, 3.0 * signed_tv);
  EXPECT_GT(b.limit_steps[0], 50);
  EXPECT_GT(b.limit_steps[1], 50);
  // Some channel on a limit (the union) differs from every channel on one (the intersection).
  EXPECT_GT(b.limit, p.run.step_s * static_cast<double>(std::max(b.limit_steps[0], b.limit_steps[1]) + 50));
  for (int j = 0; j < p.n(); ++j) {
    EXPECT_GT(b.settle(j), 0.5);
    EXPECT_LT(b.settle(j), p.run.duration_s - 0.5);
  }
  // The recorded per-interval activity sums to the totals.
  double tv = 0, ud = 0, lim = 0;
  for (std::size_t k = 0; k < r.t.size(); ++k) tv += r.tv_u[k], ud += r.udot2[k], lim += r.limit_s[k];
  EXPECT_NEAR(tv, m.tv_u, rel * tv);
  EXPECT_NEAR(ud, m.udot2, rel * ud);
  EXPECT_NEAR(lim, m.limit_time_s, 1e-9);
}

// The two-channel scenario with one piece of its text replaced.
Problem two_channels_with(const std::string& from, const std::string& to) {
  std::string text = kTwoChannels;
  text.replace(text.find(from), from.size(), to);
  return parse_scenario(text, "two_channels.toml");
}

// Per channel: the time on a limit, the command and deflection peaks. Channel 0 made one-sided
// (limits [0, 1.5], a spoiler): its command is clamped at 0 for much of the run, which is its rest
// position and not time on a limit; its clamps at 1.5 are. Without servos the deflection is the
// clamped command.
TEST(MetricsBruteForce, PerChannelLimitsAndAOneSidedSurfaceAtRest) {
  const Problem p = two_channels_with("{ min = -1.5, max = 1.5 }", "{ min = 0.0, max = 1.5 }");
  const SimulationResult r = simulate_every_step(p);
  ASSERT_TRUE(r.completed()) << r.message;
  const Metrics& m = r.metrics;
  ASSERT_EQ(m.limit_time_by_channel_s.size(), 2);
  long on_limit[2] = {0, 0}, at_rest = 0, union_steps = 0;
  double cmd[2] = {0, 0}, defl[2] = {0, 0};
  for (Index k = 0; k < static_cast<Index>(r.t.size()); ++k) {
    bool any = false;
    for (int j = 0; j < 2; ++j) {
      const Actuator& a = p.actuators[static_cast<std::size_t>(j)];
      const double u = r.u(k, j);
      cmd[j] = std::max(cmd[j], std::abs(u));
      defl[j] = std::max(defl[j], std::abs(std::clamp(u, a.min, a.max)));
      if (k == 0) continue;
      const bool rest = j == 0 && u < 0.0;
      const bool sat = (u < a.min || u > a.max) && !rest;
      at_rest += rest;
      on_limit[j] += sat;
      any = any || sat;
    }
    union_steps += k > 0 && any;
  }
  const double h = p.run.step_s;
  EXPECT_GT(at_rest, 500);     // the exclusion matters
  EXPECT_GT(on_limit[0], 50);  // and the upper limit still counts
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(m.limit_time_by_channel_s(j), h * static_cast<double>(on_limit[j]), 1e-9) << "channel " << j;
    EXPECT_EQ(m.max_abs_command(j), cmd[j]) << "channel " << j;
    EXPECT_EQ(m.max_abs_deflection(j), defl[j]) << "channel " << j;
  }
  EXPECT_GT(m.max_abs_command(0), m.max_abs_deflection(0) + 0.1);  // the command beyond the limit
  EXPECT_NEAR(m.limit_time_s, h * static_cast<double>(union_steps), 1e-9);
}

TEST(MetricsBruteForce, TheLargestInputOnTheSecondChannel) {
  // The first channel's reference three times smaller: max_u comes from channel 1.
  const Problem p = two_channels_with("amplitude = 0.6, period_s = 3.0", "amplitude = 0.2, period_s = 3.0");
  const SimulationResult r = simulate_every_step(p);
  ASSERT_TRUE(r.completed()) << r.message;
  const Brute b = brute_force(p, r);
  EXPECT_GT(r.u.col(1).cwiseAbs().maxCoeff(), 1.2 * r.u.col(0).cwiseAbs().maxCoeff());
  EXPECT_EQ(r.metrics.max_u, b.max_u);
  EXPECT_NEAR(r.metrics.limit_time_s, b.limit, 1e-9);
  EXPECT_NEAR(r.metrics.tv_u, b.tv, 1e-12 * b.tv);
}

TEST(MetricsBruteForce, TheTailWindowStartsAtItsFirstGridPoint) {
  // With run.tail_start_s at the grid time where |e| peaks, the tail maximum is the run's maximum:
  // a window that started a few steps late would miss it.
  const Problem p = parse_scenario(kTwoChannels, "two_channels.toml");
  const SimulationResult r = simulate_every_step(p);
  Eigen::Index peak = 0;
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(r.t.size()); ++k)
    if ((r.x.row(k) - r.xm.row(k)).norm() > (r.x.row(peak) - r.xm.row(peak)).norm()) peak = k;
  ASSERT_GT(peak, 100);
  const Problem q = parse_scenario(kTwoChannels, "two_channels.toml",
                                   {"run.tail_start_s=" + std::to_string(static_cast<double>(peak) * p.run.step_s)});
  const SimulationResult rq = simulate(q);
  EXPECT_EQ(rq.metrics.max_e_tail, r.metrics.max_e);
  // One step later the peak is outside the window.
  const Problem q1 =
      parse_scenario(kTwoChannels, "two_channels.toml",
                     {"run.tail_start_s=" + std::to_string(static_cast<double>(peak + 1) * p.run.step_s)});
  EXPECT_LT(simulate(q1).metrics.max_e_tail, r.metrics.max_e);
}

TEST(MetricsBruteForce, SampledRecordingGivesTheSameMetrics) {
  // Metrics are over every grid point whatever the recording rate.
  const Problem p = parse_scenario(std::string(kTwoChannels) + "record_every_s = 0.05\n", "two_channels.toml");
  const SimulationResult every = simulate_every_step(p), sampled = simulate(p);
  EXPECT_EQ(sampled.t.size(), 181u);
  EXPECT_EQ(sampled.metrics.max_e_tail, every.metrics.max_e_tail);
  EXPECT_EQ(sampled.metrics.tv_u, every.metrics.tv_u);
  EXPECT_EQ(sampled.metrics.limit_time_s, every.metrics.limit_time_s);
}

// The damage switches at a grid point: the step that ends at damage.time_s still runs the healthy
// plant in all four stages, the steps from it on the damaged one.
TEST(Damage, SwitchesAtTheStepStartNotAtAStageTime) {
  const std::vector<std::string> base = {"law.kind=none", "run.record_every_s=0"};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), base.begin(), base.end());
    return simulate_every_step(test::load("vi_a_square.toml", more));
  };
  const SimulationResult healthy = with({});
  const SimulationResult damaged = with({"damage={time_s=1.0, A=[[-4.0]], B=[[0.5]]}"});
  const SimulationResult from_start =
      with({"plant.A=[[-4.0]]", "plant.B=[[0.5]]", "nominal.K1=-1.0", "nominal.K2=2.0"});
  const SimulationResult damaged_at_0 = with({"damage={time_s=0.0, A=[[-4.0]], B=[[0.5]]}"});
  const Index k1 = 1000;  // t = 1 s
  for (Index k = 0; k <= k1; ++k) ASSERT_EQ(damaged.x(k, 0), healthy.x(k, 0)) << "k = " << k;
  EXPECT_NE(damaged.x(k1 + 1, 0), healthy.x(k1 + 1, 0));
  // From t = 0 on: the same as a plant that was always the damaged one (same K1, K2).
  for (Index k = 0; k < static_cast<Index>(from_start.t.size()); k += 97)
    ASSERT_EQ(damaged_at_0.x(k, 0), from_start.x(k, 0)) << "k = " << k;
  EXPECT_GT(std::abs(damaged.x(3000, 0) - healthy.x(3000, 0)), 1e-2);
}

}  // namespace
}  // namespace dfmrac
