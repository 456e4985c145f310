// The GTM T2 damage cases (Section VII): the loaded models, the LQR design, the integrators, the
// actuators (limits, pure delay) and the delay-margin search on a loop with a closed-form margin.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac {
namespace {

std::string gtm(const std::string& f) { return std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/" + f; }
std::string data(const std::string& f) { return std::string(DFMRAC_SOURCE_DIR) + "/data/gtm/" + f; }
const char* kScaled = "law.dfmrac.gamma2=[32828.0, 3282.8, 32828.0, 32828.0, 164140.0, 32828.0]";

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  return {ev.data(), ev.data() + ev.size()};
}

bool has_eigenvalue(const Eigen::MatrixXd& A, std::complex<double> want, double tol) {
  for (auto v : eigenvalues(A))
    if (std::abs(v - want) < tol) return true;
  return false;
}

TEST(GtmData, NominalModesMatchTheDataReadme) {
  const Eigen::MatrixXd A = detail::read_matrix_csv(data("nominal_A.csv"), "A");
  ASSERT_EQ(A.rows(), 8);
  EXPECT_TRUE(has_eigenvalue(A, -9.64, 0.01));    // roll
  EXPECT_TRUE(has_eigenvalue(A, -0.050, 0.002));  // spiral
  // short period 9.88 rad/s, zeta 0.45; Dutch roll 8.40 rad/s, zeta 0.13; phugoid 0.187 rad/s, zeta 0.19
  for (auto [wn, z] : {std::pair{9.88, 0.45}, std::pair{8.40, 0.13}, std::pair{0.187, 0.19}})
    EXPECT_TRUE(has_eigenvalue(A, {-z * wn, wn * std::sqrt(1 - z * z)}, 0.02 * wn)) << wn;
}

TEST(GtmData, VerticalTailOffHasTheUnstableRealPole) {
  const Eigen::MatrixXd A = detail::read_matrix_csv(data("vertical_tail_off_A.csv"), "A");
  EXPECT_TRUE(has_eigenvalue(A, 4.87, 0.01));
  const Eigen::MatrixXd B = detail::read_matrix_csv(data("vertical_tail_off_B.csv"), "B");
  EXPECT_EQ(B.col(2).cwiseAbs().maxCoeff(), 0.0);  // the rudder column is gone
}

TEST(GtmDesign, RiccatiResidualIsSmallAndTheNominalLoopIsHurwitz) {
  const Problem p = load_scenario(gtm("gtm_nominal.toml"), {"law.kind=none"});
  ASSERT_EQ(p.n(), 9);
  EXPECT_LT(spectral_abscissa(p.Am), -0.01);  // Am = A + B G K1 on the nominal model
  // The LQR itself, re-solved: residual of the CARE.
  Eigen::VectorXd q(9);
  q << 1e-4, 1e-2, 1e-3, 60, 30, 15, 10, 10, 10;
  const RiccatiSolution s = solve_care(p.A, p.B * p.G, q.asDiagonal(), Eigen::MatrixXd::Identity(3, 3));
  EXPECT_LT(s.residual, 1e-10);
  EXPECT_LT((p.K1 + s.K).norm(), 1e-8 * s.K.norm());
  EXPECT_LT(spectral_abscissa(p.A - p.B * p.G * s.K), 0.0);
}

TEST(GtmDesign, CareMatchesTheScalarClosedForm) {
  // x' = a x + b u, cost q x^2 + r u^2: X = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  const double a = 0.7, b = 2.0, q = 3.0, r = 0.5;
  const RiccatiSolution s = solve_care(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                                       Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r));
  EXPECT_NEAR(s.X(0, 0), r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b), 1e-12);
}

TEST(GtmDesign, IntegratorsRemoveTheSteadyRateErrorForSteps) {
  const std::vector<std::string> steps = {"law.kind=none",
                                          "reference.signals[1]={kind=\"step\", amplitude=0.05, time_s=1.0}",
                                          "reference.signals[2]={kind=\"step\", amplitude=0.02, time_s=1.0}"};
  const Problem p = load_scenario(gtm("gtm_nominal.toml"), steps);
  // The equilibrium of the nominal closed loop for constant commands has p = p_cmd, q = q_cmd,
  // r = 0 exactly (the integrator rows of (A + B G K1) x + Br r = 0 say so).
  Eigen::Vector3d cmd(0.05, 0.02, 0.0);
  const Eigen::VectorXd xss = -(p.A + p.B * p.G * p.K1).partialPivLu().solve(p.Br * cmd);
  EXPECT_NEAR(xss(3), 0.05, 1e-12);
  EXPECT_NEAR(xss(4), 0.02, 1e-12);
  EXPECT_NEAR(xss(5), 0.0, 1e-12);
  // The simulated loop (with servos and one-sided spoilers) approaches it; its slowest modes are
  // slow (time constant ~ 60 s), so the error shrinks from 40 s to 120 s.
  auto p_error = [&](double T) {
    std::vector<std::string> s = steps;
    s.push_back("run.duration_s=" + std::to_string(T));
    const SimulationResult r = simulate(load_scenario(gtm("gtm_nominal.toml"), s));
    const auto last = static_cast<Eigen::Index>(r.t.size() - 1);
    return std::fabs(r.x(last, 3) - 0.05) + std::fabs(r.x(last, 4) - 0.02) + std::fabs(r.x(last, 5));
  };
  const double e40 = p_error(40.0), e120 = p_error(120.0);
  EXPECT_LT(e40, 2e-3);
  EXPECT_LT(e120, 0.5 * e40);
}

TEST(GtmActuators, PositionAndRateLimitsAreNeverExceeded) {
  // The high-gain run saturates hard: commands reach thousands of degrees.
  const Problem p =
      load_scenario(gtm("gtm_left_wingtip.toml"), {kScaled, "run.record_every_s=0.0", "run.duration_s=10.0"});
  const SimulationResult r = simulate(p);
  ASSERT_TRUE(r.completed());
  EXPECT_GT(r.metrics.max_u, 100.0);
  for (int i = 0; i < p.m(); ++i) {
    const Actuator& a = p.actuators[static_cast<std::size_t>(i)];
    EXPECT_GE(r.act.col(i).minCoeff(), a.min) << i;
    EXPECT_LE(r.act.col(i).maxCoeff(), a.max) << i;
    double fastest = 0.0;
    for (Eigen::Index k = 1; k < r.act.rows(); ++k)
      fastest = std::max(fastest, std::fabs(r.act(k, i) - r.act(k - 1, i)));
    EXPECT_LE(fastest, a.rate_limit * p.run.step_s * (1 + 1e-9)) << i;
  }
}

TEST(GtmActuators, APureDelayOfKStepsShiftsTheInputByExactlyKSteps) {
  const int k = 37;
  const std::string base = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";
  Problem p = load_scenario(base, {"law.kind=none", "run.record_every_s=0.0", "run.duration_s=2.0"});
  Actuator a;
  a.delay_s = k * p.run.step_s;
  p.actuators = {a};
  p.validate();
  const SimulationResult r = simulate(p);
  ASSERT_TRUE(r.completed());
  for (Eigen::Index i = 0; i < r.act.rows(); ++i) EXPECT_EQ(r.act(i, 0), i < k ? 0.0 : r.u(i - k, 0)) << i;
}

TEST(DelayMargin, BracketsTheClosedFormMarginOfADelayedFirstOrderLoop) {
  // x' = u, u = -2 x(t - d): stable iff d < pi/4 (s = -2 e^{-s d} crosses at w = 2).
  Problem p = load_scenario(
      std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml",
      {"law.kind=none", "plant.A=[[0.0]]", "uncertainty.weights=[[0.0]]", "plant.x0=[1.0]", "reference.xm0=[1.0]",
       "reference.signals={kind=\"constant\", amplitude=0.0}", "run.duration_s=60.0"});
  ASSERT_NEAR(p.K1(0, 0), -2.0, 1e-12);
  const DelayMarginResult m = delay_margin(p, 0, 1.5, 2.0, {});
  EXPECT_TRUE(m.bracketed) << m.note;
  EXPECT_NEAR(m.margin_s, std::acos(0.0) / 2.0, 0.04);  // pi/4, up to the tolerance's effect
  // The reported margin is the last passing delay, to the step: checked by simulating it and the
  // next step's delay directly (complete and max|e| <= 2, then not).
  auto ok_with_delay = [&](double d) {
    Problem q = p;
    Actuator a;
    a.delay_s = d;
    q.actuators = {a};
    q.validate();
    const SimulationResult r = simulate(q);
    return r.completed() && r.metrics.max_abs_e(0) <= 2.0;
  };
  EXPECT_TRUE(ok_with_delay(m.margin_s));
  EXPECT_FALSE(ok_with_delay(m.margin_s + p.run.step_s));
}

// The tolerance is on every state's max |e_i|, not on the Euclidean |e|. Two states driven by one
// input, x1' = x2' = u = -(x1 + x2)(t - d), stay equal, so e1 = e2 is the one-state loop's error:
// the two-state margin at tolerance T is the one-state margin at T, whereas a Euclidean test would
// give the one-state margin at T / sqrt(2), more than a step shorter here.
TEST(DelayMargin, TheToleranceBoundsEachStatesErrorNotTheEuclideanNorm) {
  const std::vector<std::string> one_state = {
      "law.kind=none",       "plant.A=[[0.0]]",       "uncertainty.weights=[[0.0]]",
      "plant.x0=[1.0]",      "reference.xm0=[1.0]",   "reference.signals={kind=\"constant\", amplitude=0.0}",
      "run.duration_s=60.0", "run.record_every_s=0.0"};
  const Problem p1 = load_scenario(std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml", one_state);
  const Problem p2 = parse_scenario(
      "[plant]\nA = [[0.0, 0.0], [0.0, 0.0]]\nB = [[1.0], [1.0]]\nx0 = [1.0, 1.0]\n"
      "[uncertainty]\nweights = [[0.0], [0.0]]\n"
      "[reference]\nAm = [[-2.0, 0.0], [0.0, -2.0]]\nBm = [[1.0], [1.0]]\nxm0 = [1.0, 1.0]\n"
      "signals = {kind = \"constant\", amplitude = 0.0}\n"
      "[nominal]\nK1 = [[-1.0, -1.0]]\nK2 = [[0.0]]\n[law]\nkind = \"none\"\n"
      "[run]\nduration_s = 60.0\nstep_s = 1e-3\nrecord_every_s = 0.0\n",
      "<two equal states>");
  const double tolerance = 1.3;
  const DelayMarginResult both = delay_margin(p2, 0, 1.5, tolerance, {});
  const DelayMarginResult first = delay_margin(p2, 0, 1.5, tolerance, {0});
  const DelayMarginResult single = delay_margin(p1, 0, 1.5, tolerance, {});
  const DelayMarginResult euclidean = delay_margin(p1, 0, 1.5, tolerance / std::sqrt(2.0), {});
  ASSERT_TRUE(both.bracketed && single.bracketed && euclidean.bracketed) << both.note << single.note << euclidean.note;
  EXPECT_EQ(both.margin_s, single.margin_s);
  EXPECT_EQ(first.margin_s, single.margin_s);
  EXPECT_GT(single.margin_s - euclidean.margin_s, 10 * p1.run.step_s);  // the test can tell the norms apart
}

// The stability margin of the same loop: past d* = pi/4 the root pair crosses with growth rate
// Re ds/dd = w^2 / (1 + w^2 d*^2) = 1.15 per second of delay, so the envelope over a quarter of the
// 60 s run (15 s) grows by kGrowth = 1.1 at d* + 0.0055 s: the margin lies in [d* - h, d* + 0.01].
// The tolerance margin of the same loop is set by its 2.0 error bound instead.
TEST(DelayMargin, TheStabilityMarginIsTheClosedFormCrossing) {
  const Problem p = load_scenario(
      std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml",
      {"law.kind=none", "plant.A=[[0.0]]", "uncertainty.weights=[[0.0]]", "plant.x0=[1.0]", "reference.xm0=[1.0]",
       "reference.signals={kind=\"constant\", amplitude=0.0}", "run.duration_s=60.0"});
  const double d_star = std::acos(0.0) / 2.0;
  const DelayMarginResult s = stability_delay_margin(p, 0, 1.5, {});
  EXPECT_TRUE(s.bracketed) << s.note;
  EXPECT_GE(s.margin_s, d_star - p.run.step_s);
  EXPECT_LE(s.margin_s, d_star + 0.01);
  // Far from the crossing each side is clear: decaying at 0.7 s, growing at 0.9 s.
  EXPECT_EQ(stability_delay_margin(p, 0, 0.7, {}).note, "no failure up to max_delay_s");
  const Problem q = load_scenario(std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml",
                                  {"law.kind=none", "run.duration_s=0.01", "run.record_every_s=0.01"});
  EXPECT_THROW(stability_delay_margin(q, 0, 0.005, {}), InputError);  // 2 samples: no envelope
}

TEST(GtmClaims, DamageDegradesTheNominalLoopAndDfmracRecovers) {
  // Left wingtip: DF-MRAC + ALR (printed gains) cuts the roll-rate error at least 2.5-fold (0.37 -> 0.12 rad/s).
  const SimulationResult lw_nom = simulate(load_scenario(gtm("gtm_left_wingtip.toml"), {"law.kind=none"}));
  const SimulationResult lw_alr = simulate(load_scenario(gtm("gtm_left_wingtip.toml")));
  ASSERT_TRUE(lw_nom.completed() && lw_alr.completed());
  EXPECT_GT(lw_nom.metrics.max_abs_e(3), 2.5 * lw_alr.metrics.max_abs_e(3));
  // Vertical tail: the nominal loop diverges; DF-MRAC + ALR with the scaled gains stays bounded.
  EXPECT_FALSE(simulate(load_scenario(gtm("gtm_vertical_tail.toml"), {"law.kind=none"})).completed());
  const SimulationResult vt = simulate(load_scenario(gtm("gtm_vertical_tail.toml"), {kScaled}));
  ASSERT_TRUE(vt.completed());
  EXPECT_LT(vt.metrics.max_abs_e.segment(3, 3).maxCoeff(), 0.01);
}

TEST(GtmDesignStates, WithoutTheGravityTermsTheFullAircraftRunsAsTheReducedOne) {
  // plant.design_states keeps the ninth-order design on the 8-state aircraft; the left-out roll and
  // pitch attitude feed back only through the gravity terms of u', v', w'. With those zeroed, the
  // designed states follow the reduced plant's run (printed gains: not a chaotic run) to rounding;
  // with them, the spiral and phugoid change the run.
  const std::vector<std::string> full = {"plant.keep_states=[1, 2, 3, 4, 5, 6, 7, 8]",
                                         "plant.design_states=[1, 2, 3, 4, 5, 6]"};
  const SimulationResult reduced = simulate(load_scenario(gtm("gtm_left_wingtip.toml")));
  Problem p = load_scenario(gtm("gtm_left_wingtip.toml"), full);
  ASSERT_EQ(p.n(), 11);
  const SimulationResult with_gravity = simulate(p);
  for (int i = 0; i < 3; ++i)
    for (int j = 6; j < 8; ++j) p.A(i, j) = p.damage.A(i, j) = 0.0;
  const SimulationResult without = simulate(p);
  ASSERT_TRUE(reduced.completed() && without.completed() && with_gravity.completed());
  double gap = 0.0;
  for (auto [a, b] : {std::pair{0, 0}, std::pair{1, 1}, std::pair{2, 2}, std::pair{3, 3}, std::pair{4, 4},
                      std::pair{5, 5}, std::pair{6, 8}, std::pair{7, 9}, std::pair{8, 10}})
    gap = std::max(gap, (reduced.x.col(a) - without.x.col(b)).cwiseAbs().maxCoeff());
  EXPECT_LT(gap, 1e-12);
  EXPECT_GT((reduced.x.col(1) - with_gravity.x.col(1)).cwiseAbs().maxCoeff(), 1.0);  // v, ft/s
  EXPECT_GT(with_gravity.x.col(6).cwiseAbs().maxCoeff(), 0.5);                       // phi, rad
}

}  // namespace
}  // namespace dfmrac
