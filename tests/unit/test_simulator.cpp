// The simulator on the Section VI examples: Theorem 2, the rigorous ultimate bound of spec
// section 4.4, step-size convergence, divergence as an outcome, every Table 1 row.
#include <gtest/gtest.h>

#include <cmath>

#include "dfmrac/analysis.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

using test::load;

const char* kConstantW = "uncertainty.signal={kind=\"constant\", amplitude=1.0}";

double final_abs_e(const SimulationResult& r) {
  const auto last = static_cast<Eigen::Index>(r.t.size() - 1);
  return (r.x.row(last) - r.xm.row(last)).norm();
}

TEST(Theorem2, UnitOmegaAndConstantWeightDriveTheErrorToZero) {
  const SimulationResult r = simulate(load("vi_a_square.toml", {kConstantW, "law.dfmrac.omega1=1.0"}));
  ASSERT_TRUE(r.completed());
  EXPECT_LT(final_abs_e(r), 1e-8);  // Theorem 2 (docs/theory.md section 1): about 2e-12 at 20 s
  // With Omega1 = 0.5, Omega2 = 0.5 W != 0 leaves a residual error (about 0.005).
  const SimulationResult half = simulate(load("vi_a_square.toml", {kConstantW}));
  EXPECT_GT(final_abs_e(half), 1e-3);
  EXPECT_LT(final_abs_e(half), 1e-2);
}

TEST(UltimateBound, VIAErrorStaysBelowTheRigorousBoundForEveryWeightShape) {
  for (const char* f : {"vi_a_square.toml", "vi_a_chirp.toml", "vi_a_noise.toml"}) {
    const Problem p = load(f);
    const BoundReport br = bound_report(p);
    ASSERT_TRUE(br.applicable) << br.reason;
    EXPECT_NEAR(br.rigorous_e_bound, 0.0872, 1e-4);
    EXPECT_NEAR(br.psi1_inf, 0.0866, 1e-4);
    const SimulationResult r = simulate(p);
    ASSERT_TRUE(r.completed()) << f;
    EXPECT_LT(r.metrics.max_e_last_half, br.rigorous_e_bound) << f;
  }
}

TEST(Numerics, HalvingTheStepConverges) {
  // h, h/2, h/4 on the chirp case: the differences are small and shrink at least linearly (the
  // square-wave r and the interpolated delay limit the order below RK4's 4).
  const SimulationResult a = simulate(load("vi_a_chirp.toml"));
  const SimulationResult b = simulate(load("vi_a_chirp.toml", {"run.step_s=5e-4"}));
  const SimulationResult c = simulate(load("vi_a_chirp.toml", {"run.step_s=2.5e-4"}));
  ASSERT_EQ(a.t.size(), b.t.size());
  ASSERT_EQ(a.t.size(), c.t.size());
  const double d1 = (a.x - b.x).cwiseAbs().maxCoeff(), d2 = (b.x - c.x).cwiseAbs().maxCoeff();
  EXPECT_LT(d1, 1e-3);
  EXPECT_LT(d2, 0.6 * d1);
  EXPECT_LT((b.w_hat - c.w_hat).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(Divergence, IsAnOutcomeWithTheTime) {
  // An unstable plant with no adaptation and a large weight leaves the limit quickly.
  const SimulationResult r = simulate(
      load("vi_a_square.toml", {"law.kind=none", "uncertainty.weights=[[30.0]]", "run.divergence_limit=100.0"}));
  EXPECT_EQ(r.status, SimulationResult::Status::kDiverged);
  EXPECT_GT(r.t_end, 0.0);
  EXPECT_LT(r.t_end, 2.0);
  EXPECT_NE(r.message.find("run.divergence_limit"), std::string::npos) << r.message;
}

TEST(Laws, EveryTableOneRowRunsOnVIBAndTracks) {
  for (const char* mod : {"none", "sigma", "e", "alr", "optimal", "q", "composite", "k"}) {
    std::vector<std::string> sets = {std::string("law.dfmrac.modification=") + mod, "law.dfmrac.kappa=0.002",
                                     "law.dfmrac.window_s=0.1", "law.dfmrac.filter_rad_s=10.0"};
    const SimulationResult r = simulate(load("vi_b.toml", sets));
    ASSERT_TRUE(r.completed()) << mod << ": " << r.message;
    EXPECT_LT(r.metrics.max_e, 0.1) << mod;
  }
}

TEST(Laws, MracWithModificationsTracks) {
  for (const char* mod : {"none", "sigma", "e"}) {
    const SimulationResult r = simulate(
        load("vi_a_square.toml", {"law.kind=mrac", std::string("law.mrac.modification=") + mod, "law.mrac.kappa=0.1"}));
    ASSERT_TRUE(r.completed()) << mod;
    EXPECT_LT(r.metrics.max_e_last_half, 0.3) << mod;
  }
}

TEST(InputLaw, ImprovesTrackingUnderInputUncertainty) {
  // VI.C: Fig. 14 (with eq. 58) against Fig. 13 (eq. 19 only).
  const SimulationResult without = simulate(load("vi_c.toml", {"law.input.enabled=false"}));
  const SimulationResult with = simulate(load("vi_c.toml"));
  ASSERT_TRUE(without.completed());
  ASSERT_TRUE(with.completed());
  EXPECT_LT(with.metrics.max_e_last_half, 0.5 * without.metrics.max_e_last_half);
}

// The control-activity and response metrics agree with what the every-step recording shows, and
// with closed forms: with law none, no uncertainty and K2 = 3 (K1 = -1 matched), x = 1.5 xm exactly,
// so the overshoot beyond the reference model's peak is 0.5 and |e| = 0.5 |xm|.
TEST(Metrics, UdotOvershootAndSettlingMatchTheRecordingAndClosedForms) {
  const Problem p = load("vi_a_square.toml", {"law.kind=none", "uncertainty.weights=[[0.0]]", "nominal.K1=-1.0",
                                              "nominal.K2=3.0", "run.duration_s=12.0", "run.settle_band=0.25"});
  const SimulationResult r = simulate_every_step(p);
  ASSERT_TRUE(r.completed());
  const Metrics& m = r.metrics;
  double udot2 = 0.0, sum_intervals = 0.0, last_exceed = 0.0, max_x = 0.0, max_xm = 0.0;
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    if (k > 0)
      udot2 +=
          std::pow(r.u(static_cast<Eigen::Index>(k), 0) - r.u(static_cast<Eigen::Index>(k) - 1, 0), 2) / p.run.step_s;
    sum_intervals += r.udot2[k];
    const auto i = static_cast<Eigen::Index>(k);
    if (std::abs(r.x(i, 0) - r.xm(i, 0)) > 0.25) last_exceed = r.t[k];
    max_x = std::max(max_x, std::abs(r.x(i, 0)));
    max_xm = std::max(max_xm, std::abs(r.xm(i, 0)));
  }
  EXPECT_NEAR(m.udot2, udot2, 1e-9 * udot2);
  EXPECT_NEAR(m.udot2, sum_intervals, 1e-9 * udot2);
  // u = x + 3 r jumps by 3 x 2 at each switch of r (t = 5, 10 s): two jumps of (6)^2 / h dominate.
  EXPECT_GT(m.udot2, 0.99 * 2.0 * 36.0 / p.run.step_s);
  EXPECT_EQ(m.max_abs_x(0), max_x);
  EXPECT_EQ(m.max_abs_xm(0), max_xm);
  EXPECT_NEAR(m.max_abs_x(0) / m.max_abs_xm(0) - 1.0, 0.5, 1e-9);
  // |e| = 0.5 |xm| > 0.25 exactly while |xm| > 0.5; xm = 1 - 2 exp(-2 (t - 10)) after the switch at
  // t = 10 s, and |xm| stays above 0.5 from t = 10 + ln(4)/2 on: the last exceedance is the end, so
  // the state never settled within the run (NaN), not "settled at t = 12 s".
  EXPECT_NEAR(last_exceed, 12.0, 1e-12);
  EXPECT_TRUE(std::isnan(m.settle_time_s(0)));
  // Matched gains, no uncertainty and x(0) = 1: e = exp(-2 t), so it leaves the band 0.1 for good at
  // t = ln(10) / 2, well before the end: a settling time, to one step.
  const SimulationResult settles = simulate(load(
      "vi_a_square.toml", {"law.kind=none", "uncertainty.weights=[[0.0]]", "plant.x0=[1.0]", "run.settle_band=0.1"}));
  EXPECT_NEAR(settles.metrics.settle_time_s(0), std::log(10.0) / 2.0, 1e-3);
  const SimulationResult tight =
      simulate(load("vi_a_square.toml", {"law.kind=none", "uncertainty.weights=[[0.0]]", "run.settle_band=1e-9"}));
  EXPECT_EQ(tight.metrics.settle_time_s(0), 0.0);  // matched gains: x = xm, never outside any band
  EXPECT_EQ(tight.metrics.max_abs_x(0), tight.metrics.max_abs_xm(0));
}

TEST(Reproducibility, SameScenarioAndSeedGiveIdenticalResults) {
  const Problem p = load("vi_a_noise.toml");
  const SimulationResult a = simulate(p), b = simulate(p);
  EXPECT_EQ(trajectory_csv(p, a), trajectory_csv(p, b));
  EXPECT_EQ(summary_json(p, a, "x", {}), summary_json(p, b, "x", {}));
  const Problem q = load("vi_a_noise.toml", {"uncertainty.signal.seed=2"});
  EXPECT_NE(trajectory_csv(q, simulate(q)), trajectory_csv(p, a));
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// Issue 10: each setting Theorem 1 does not cover makes the bound not applicable, with its reason.
TEST(BoundApplicability, EachUncoveredSettingIsNamed) {
  const std::string sc = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"actuators.channels=[{delay_s=0.01}]"}, "actuators.channels[1]"},
      {{"actuators.channels=[{min=-5.0, max=5.0}]"}, "actuators.channels[1]"},
      {{"actuators.channels=[{bandwidth_rad_s=50.0}]"}, "actuators.channels[1]"},
      {{"damage={time_s=1.0, A=[[-1.5]], B=[[1.0]]}"}, "damage switch"},
      {{"plant.d0=[0.1]"}, "plant.d0"},
      {{"uncertainty.bias=[0.1]"}, "bias"},
      {{"plant.lambda=[0.5]"}, "plant.lambda"},
      {{"law.dfmrac.modification=\"sigma\"", "law.dfmrac.kappa=0.1"}, "original law"},
      {{"law.kind=\"mrac\""}, "law.kind"},
  };
  ASSERT_TRUE(bound_report(load_scenario(sc, {})).applicable);
  for (const auto& [sets, why] : cases) {
    const BoundReport br = bound_report(load_scenario(sc, sets));
    EXPECT_FALSE(br.applicable) << sets[0];
    EXPECT_NE(br.reason.find(why), std::string::npos) << sets[0] << ": " << br.reason;
  }
}

// A run that ends before its last half has no last-half metric (NaN, null in JSON), not 0.
TEST(BoundApplicability, AWindowTheRunNeverReachedIsNaN) {
  const std::string sc = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";
  const SimulationResult r = simulate(load_scenario(sc, {"run.divergence_limit=0.5"}));
  ASSERT_FALSE(r.completed());
  EXPECT_LT(r.t_end, 10.0);
  EXPECT_TRUE(std::isnan(r.metrics.max_e_last_half));
  EXPECT_TRUE(std::isnan(r.metrics.max_e_tail));
  EXPECT_TRUE(std::isnan(r.metrics.max_w_tilde_tail));
  EXPECT_TRUE(std::isnan(r.metrics.rms_w_tilde_tail));
  EXPECT_TRUE(std::isnan(r.metrics.rms_w_tail));
  EXPECT_GT(r.metrics.max_e, 0.0);
}

}  // namespace
}  // namespace dfmrac
