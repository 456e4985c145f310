// The loop analysis (loop.hpp, docs/theory.md section 13): published margins, closed forms, the
// frozen-weight loop of a run, the loop-at-a-time identities, the simulated delay margin, refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "dfmrac/error.hpp"
#include "dfmrac/loop.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

const double kPi = std::acos(-1.0);
const std::string kGolden = std::string(DFMRAC_SOURCE_DIR) + "/tests/data/loop/allmargin.toml";

// A SISO state space of L(s) = num / den, in controllable companion form (den monic, deg num < deg den).
StateSpace companion(const std::vector<double>& num, const std::vector<double>& den) {
  const int n = static_cast<int>(den.size()) - 1;  // den = [1, a_{n-1}, ..., a_0]
  StateSpace L;
  L.A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) L.A(i, i + 1) = 1.0;
  for (int j = 0; j < n; ++j) L.A(n - 1, j) = -den[static_cast<std::size_t>(n - j)];
  L.B = Eigen::MatrixXd::Zero(n, 1);
  L.B(n - 1, 0) = 1.0;
  L.C = Eigen::MatrixXd::Zero(1, n);
  for (std::size_t k = 0; k < num.size(); ++k) L.C(0, static_cast<Eigen::Index>(num.size() - 1 - k)) = num[k];
  L.D = Eigen::MatrixXd::Zero(1, 1);
  return L;
}

// MATLAB's allmargin documentation example, L(s) = 25 / (s^3 + 10 s^2 + 10 s + 10): gain margin 3.6 at
// sqrt(10) rad/s (exactly: L(j sqrt 10) = -25/90), phase margin 29.11 deg at 1.7844 rad/s, delay margin
// 0.2847 s, as published (to their printed digits).
TEST(Loop, TheAllmarginExampleHasItsPublishedMargins) {
  const SisoMargins m = siso_margins(companion({25.0}, {1.0, 10.0, 10.0, 10.0}), 1e-3, 1e3);
  ASSERT_EQ(m.gain_margins.size(), 1u);
  ASSERT_EQ(m.phase_margins_deg.size(), 1u);
  EXPECT_NEAR(m.gain_margin, 3.6, 1e-10);
  EXPECT_NEAR(m.gain_margin_rad_s, std::sqrt(10.0), 1e-10);
  EXPECT_NEAR(m.phase_margin_deg, 29.11, 0.005);
  EXPECT_NEAR(m.phase_margin_rad_s, 1.7844, 5e-5);
  EXPECT_NEAR(m.delay_margin_s, 0.2847, 5e-5);
  EXPECT_NEAR(m.delay_margin_s, m.phase_margin_deg * kPi / 180.0 / m.phase_margin_rad_s, 1e-12);
}

// The same loop from a scenario (u = -25 x1 on the companion plant, no law): the program's path
// through Problem gives the same margins.
TEST(Loop, TheScenarioOfTheGoldenLoopGivesTheSameMargins) {
  const LoopAnalysis a = loop_analysis(load_scenario(kGolden));
  ASSERT_TRUE(a.applicable) << a.reason;
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_NEAR(a.channels[0].margins.gain_margin, 3.6, 1e-10);
  EXPECT_NEAR(a.channels[0].margins.delay_margin_s, 0.2847, 5e-5);
  EXPECT_TRUE(a.closed_loop_stable);
}

// The simulated delay margin (margin.hpp's stability bisection, whole steps of 1 ms) of the same loop
// agrees with the frequency-domain 0.2847 s to 1e-3: with no adaptive law the two are one quantity.
TEST(Loop, TheSimulatedDelayMarginAgreesWithTheLinearOne) {
  const Problem p = load_scenario(kGolden, {"run.duration_s=800", "run.record_every_s=0.1"});
  const DelayMarginResult r = stability_delay_margin(p, 0, 1.0, {});
  ASSERT_TRUE(r.bracketed) << r.note;
  EXPECT_NEAR(r.margin_s, 0.2847, 1e-3);
}

// L = wn^2 / (s (s + 2 zeta wn)): no phase crossover (infinite gain margin); the gain crossover at
// wn sqrt(sqrt(1 + 4 zeta^4) - 2 zeta^2) with phase margin atan(2 zeta / that root).
TEST(Loop, TheSecondOrderLoopHasItsClosedFormPhaseMargin) {
  for (double zeta : {0.2, 0.5, 0.9}) {
    const double wn = 3.0, root = std::sqrt(std::sqrt(1.0 + 4.0 * std::pow(zeta, 4)) - 2.0 * zeta * zeta);
    const SisoMargins m = siso_margins(companion({wn * wn}, {1.0, 2.0 * zeta * wn, 0.0}), 1e-3, 1e3);
    EXPECT_TRUE(m.gain_margins.empty());
    EXPECT_TRUE(std::isinf(m.gain_margin));
    EXPECT_NEAR(m.phase_margin_rad_s, wn * root, 1e-9);
    EXPECT_NEAR(m.phase_margin_deg, std::atan(2.0 * zeta / root) * 180.0 / kPi, 1e-8);
  }
}

// L = k / s: |S - T| / 2 = 1/2 at every frequency, so the disk margin is alpha = 2: gains [0, inf) and
// 90 deg; the phase margin is 90 deg at k rad/s and the delay margin pi / (2 k).
TEST(Loop, TheIntegratorsDiskMarginIsTwo) {
  const SisoMargins m = siso_margins(companion({4.0}, {1.0, 0.0}), 1e-2, 1e3);
  EXPECT_NEAR(m.disk_alpha, 2.0, 1e-12);
  EXPECT_NEAR(m.disk_gain_low, 0.0, 1e-12);
  EXPECT_TRUE(std::isinf(m.disk_gain_high));  // (1 + alpha/2) / (1 - alpha/2): infinite at alpha = 2
  EXPECT_NEAR(m.disk_phase_deg, 90.0, 1e-10);
  EXPECT_NEAR(m.phase_margin_deg, 90.0, 1e-10);
  EXPECT_NEAR(m.delay_margin_s, kPi / 8.0, 1e-12);
}

// The disk margin of the golden loop against a dense scan of |S - T| / 2 (2e6 points, independent of
// the grid and golden-section search): alpha, the gain interval and the phase from alpha.
TEST(Loop, TheDiskMarginIsThePeakOfTheBalancedSensitivity) {
  const StateSpace L = companion({25.0}, {1.0, 10.0, 10.0, 10.0});
  const SisoMargins m = siso_margins(L, 1e-3, 1e3);
  double peak = 0.0;
  for (int i = 0; i <= 2000000; ++i) {
    const double w = 1e-3 * std::pow(1e6, i / 2e6);
    const std::complex<double> s(0.0, w), l = 25.0 / (s * s * s + 10.0 * s * s + 10.0 * s + 10.0);
    peak = std::max(peak, std::abs((1.0 - l) / (2.0 * (1.0 + l))));
  }
  EXPECT_NEAR(m.disk_alpha, 1.0 / peak, 1e-9);
  const double h = m.disk_alpha / 2.0;
  EXPECT_NEAR(m.disk_gain_low, (1.0 - h) / (1.0 + h), 1e-15);
  EXPECT_NEAR(m.disk_gain_high, (1.0 + h) / (1.0 - h), 1e-15);
  EXPECT_NEAR(m.disk_phase_deg, 2.0 * std::atan(h) * 180.0 / kPi, 1e-12);
  // The disk margin is never more than the classic ones allow: gain within [low, high], phase below PM.
  EXPECT_LT(m.disk_gain_high, m.gain_margin);
  EXPECT_LT(m.disk_phase_deg, m.phase_margin_deg);
}

// VI.A frozen at t: the plant pole a + b w(t) (the uncertainty at t) and the gain -(k1 - w_hat(t)) b:
// L(s) = b (1 + w_hat) / (s - (-1 + w(t))) for a = -1, b = 1, k1 = -1. Its crossover and phase margin
// in closed form, from the run's own w_hat(t); with --weights zero the nominal gain alone.
TEST(Loop, TheFrozenLoopOfARunIsThePlantAtTWithTheWeightsAtT) {
  const Problem p = test::load("vi_a_square.toml");
  int crossing = 0;
  for (double at : {4.0, 7.5, 12.0, 16.0}) {
    SCOPED_TRACE(at);
    LoopQuery q;
    q.at_s = at;
    const LoopAnalysis a = loop_analysis(p, q);
    ASSERT_TRUE(a.applicable) << a.reason;
    const double w = p.W0(0, 0) * p.w_signal(at), what = a.point.w_hat(0, 0);
    EXPECT_GT(std::abs(what), 0.1);  // the law acts
    const double k = 1.0 + what, pole = -1.0 + w;
    const SisoMargins& m = a.channels[0].margins;
    EXPECT_NEAR(a.spectral_abscissa, pole - k, 1e-12);
    if (std::abs(k) <= std::abs(pole)) {  // |L| < 1 everywhere: no gain crossover
      EXPECT_TRUE(m.phase_margins_deg.empty());
      continue;
    }
    ++crossing;
    const double wc = std::sqrt(k * k - pole * pole);
    const double pm = 180.0 + std::arg(k / std::complex<double>(-pole, wc)) * 180.0 / kPi;
    EXPECT_NEAR(m.phase_margin_rad_s, wc, 1e-9);
    EXPECT_NEAR(m.phase_margin_deg, pm > 180.0 ? pm - 360.0 : pm, 1e-8);
    q.weights = LoopQuery::Weights::kZero;
    const LoopAnalysis z = loop_analysis(p, q);
    EXPECT_NEAR(z.spectral_abscissa, pole - 1.0, 1e-12);
  }
  EXPECT_GE(crossing, 1);
}

// Loop at a time (VI.B has one input; the GTM six): closing channel j of L_j with unity feedback gives
// the full closed loop, and L_j equals the MIMO open loop's channel j with the others closed through
// (I + L_others)^-1, here checked as: the closed poles of every L_j are the closed loop's poles.
TEST(Loop, ClosingEachChannelsLoopGivesTheClosedLoop) {
  const Problem p = load_scenario(std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml",
                                  {"run.duration_s=3", "run.record_every_s=0.01"});
  LoopQuery q;
  q.weights = LoopQuery::Weights::kZero;
  const LoopAnalysis a = loop_analysis(p, q);
  ASSERT_TRUE(a.applicable) << a.reason;
  ASSERT_EQ(a.channels.size(), 6u);
  auto sorted = [](Eigen::VectorXcd v) {
    std::vector<std::complex<double>> s(v.data(), v.data() + v.size());
    std::sort(s.begin(), s.end(),
              [](auto x, auto y) { return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag(); });
    return s;
  };
  const auto want = sorted(a.closed_poles);
  for (const LoopChannel& c : a.channels) {
    const auto got = sorted((c.loop.A - c.loop.B * c.loop.C).eigenvalues());
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i)
      EXPECT_LT(std::abs(got[i] - want[i]), 1e-8 * (1.0 + std::abs(want[i])));
  }
}

// A servo of bandwidth b on the only channel multiplies the loop by b / (s + b), at every frequency.
TEST(Loop, AServoMultipliesTheLoopByItsLag) {
  const Problem bare = load_scenario(kGolden);
  const Problem servo = load_scenario(kGolden, {"actuators.channels=[{ bandwidth_rad_s = 20.0 }]"});
  LoopQuery q;
  q.omega_min = 0.01, q.omega_max = 100.0;
  const LoopAnalysis a = loop_analysis(bare, q), b = loop_analysis(servo, q);
  ASSERT_TRUE(a.applicable && b.applicable) << a.reason << b.reason;
  for (std::size_t i = 0; i < a.omega.size(); ++i) {
    const std::complex<double> lag = 20.0 / std::complex<double>(20.0, a.omega[i]);
    EXPECT_LT(std::abs(b.channels[0].response[i] - a.channels[0].response[i] * lag), 1e-12);
  }
  EXPECT_LT(b.channels[0].margins.phase_margin_deg, a.channels[0].margins.phase_margin_deg);
}

TEST(Loop, WhatItDoesNotCoverItSaysAndReportsNoNumber) {
  const LoopAnalysis l1 = loop_analysis(test::load("cl_step.toml", {"law.kind=l1"}));
  EXPECT_FALSE(l1.applicable);
  EXPECT_NE(l1.reason.find("l1"), std::string::npos);
  EXPECT_TRUE(l1.channels.empty());
  const LoopAnalysis delay = loop_analysis(load_scenario(kGolden, {"actuators.channels=[{ delay_s = 0.01 }]"}));
  EXPECT_FALSE(delay.applicable);
  EXPECT_NE(delay.reason.find("delay_s"), std::string::npos);
  const Problem p = load_scenario(kGolden);
  LoopPoint pt;
  pt.t_s = 1.0;
  pt.x = Eigen::VectorXd::Zero(3);
  pt.w_hat = Eigen::MatrixXd::Constant(3, 1, 0.0);
  pt.w_hat(0, 0) = 80.0;  // K_c = K1 - W_hat' = -105 on x1: 105 / 25 = 4.2 times the gain, beyond 3.6
  pt.d_hat = Eigen::VectorXd::Zero(1);
  const LoopAnalysis beyond = loop_analysis(p, pt);
  EXPECT_FALSE(beyond.applicable);
  EXPECT_FALSE(beyond.closed_loop_stable);
  EXPECT_NE(beyond.reason.find("unstable"), std::string::npos);
  EXPECT_TRUE(beyond.channels.empty());
}

// With run.step_check the run to the freeze time is also made at h/2; weights of a run that moves
// there are no result, so no margin is given (MRAC at Gamma = 1e5 on 2 ms steps: TV(u) moves 28 %).
TEST(Loop, ARunNotConvergedInTheStepHasNoMargins) {
  const std::vector<std::string> sets = {"run.step_check=true", "law.kind=mrac", "run.step_s=0.002"};
  std::vector<std::string> high = sets, low = sets;
  high.push_back("law.mrac.gamma=1e5");
  low.push_back("law.mrac.gamma=1e4");
  const LoopAnalysis moved = loop_analysis(test::load("vi_a_square.toml", high));
  EXPECT_FALSE(moved.applicable);
  EXPECT_NE(moved.reason.find("not converged in h = 0.002"), std::string::npos) << moved.reason;
  EXPECT_TRUE(moved.channels.empty());
  EXPECT_TRUE(loop_analysis(test::load("vi_a_square.toml", low)).applicable);
}

TEST(Loop, ABadQueryIsAnInputErrorNamingIt) {
  const Problem p = load_scenario(kGolden);
  auto message = [&](LoopQuery q) {
    try {
      loop_analysis(p, q);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  LoopQuery q;
  q.at_s = 0.0;
  EXPECT_NE(message(q).find("at_s = 0"), std::string::npos);
  q.at_s = 21.0;
  EXPECT_NE(message(q).find("at_s = 21"), std::string::npos);
  q.at_s = 1.0005;
  EXPECT_NE(message(q).find("at_s"), std::string::npos);
  q = LoopQuery{};
  q.omega_min = 10.0, q.omega_max = 1.0;
  EXPECT_NE(message(q).find("omega = [10, 1]"), std::string::npos);
  q = LoopQuery{};
  q.points = 1;
  EXPECT_NE(message(q).find("points = 1"), std::string::npos);
}

}  // namespace
}  // namespace dfmrac
