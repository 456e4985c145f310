// The strongest check of the implementation (the Lyapunov identity of docs/theory.md section 2): along simulated VI.A
// trajectories, at every grid point with t >= tau,
//   Vdot = -e'Qe - beta rho |W~|^2 + beta alpha |Omega1 W~_d + Omega2|^2 - gamma2 |B'Pe|^2 |sigma|^2 - beta |W~_d|^2
// holds to rounding (docs/theory.md section 2), where Vdot = 2 e'P edot + beta (|W~|^2 - |W~_d|^2) and
// edot = Am e + B W~' sigma (16), and inequality (30) holds with no violation.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/bounds.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

void check_identity(const std::string& file, double gamma1, double alpha) {
  const Problem p = test::load(file);
  const SimulationResult r = simulate_every_step(p);
  ASSERT_TRUE(r.completed());
  const int N = p.tau_steps();
  const double om = p.law.omega1(0, 0), g2 = p.law.gamma2(0), Q = p.law.Q(0, 0), P = p.P(0, 0);
  const double Am = p.Am(0, 0), B = p.B(0, 0);
  BoundsDesign d;
  d.omega1 = p.law.omega1;
  d.gamma2 = g2;
  d.tau_s = p.law.tau_s;
  d.Q = p.law.Q;
  d.P = p.P;
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, 1.0);
  const Theorem1Bounds tb = theorem1_bounds(d, gamma1, alpha);
  const double beta = tb.beta, rho = tb.rho;
  double worst_identity = 0.0, worst_margin = INFINITY;
  for (std::size_t k = static_cast<std::size_t>(N); k < r.t.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k), j = static_cast<Eigen::Index>(k - N);
    const double x = r.x(i, 0), e = x - r.xm(i, 0);
    const double wt = r.w_true(i, 0) - r.w_hat(i, 0), wtd = r.w_true(j, 0) - r.w_hat(j, 0);
    const double omega2 = r.w_true(i, 0) - om * r.w_true(j, 0);
    const double sigma = x, pbe = B * P * e;
    const double edot = Am * e + B * wt * sigma;
    const double vdot = 2.0 * e * P * edot + beta * (wt * wt - wtd * wtd);
    const double rhs = -Q * e * e - beta * rho * wt * wt + beta * alpha * std::pow(om * wtd + omega2, 2) -
                       g2 * pbe * pbe * sigma * sigma - beta * wtd * wtd;
    const double scale = 1.0 + std::fabs(Q * e * e) + beta * (wt * wt + wtd * wtd) + g2 * pbe * pbe * sigma * sigma;
    worst_identity = std::max(worst_identity, std::fabs(vdot - rhs) / scale);
    const double bound30 = -tb.c1 * e * e - tb.c2 * wt * wt - tb.c3 * wtd * wtd + tb.d;
    worst_margin = std::min(worst_margin, bound30 - vdot);
  }
  EXPECT_LT(worst_identity, 1e-12) << file;
  EXPECT_GE(worst_margin, 0.0) << file << ": inequality (30) violated";
}

TEST(LyapunovIdentity, SquareWaveWeight) {
  check_identity("vi_a_square.toml", 0.5, std::sqrt(2.0));
  check_identity("vi_a_square.toml", 0.3, 1.5);
}
TEST(LyapunovIdentity, ChirpWeight) { check_identity("vi_a_chirp.toml", 0.5, std::sqrt(2.0)); }
TEST(LyapunovIdentity, NoiseWeight) { check_identity("vi_a_noise.toml", 0.3, 1.5); }

// The inequality behind the rigorous bound (docs/theory.md section 3), along VI.A runs: with the
// weighted functional V_l = e'Pe + beta I, I = int_{t-tau}^t e^{-l (t-s)} |W~(s)|^2 ds, beta = 1/gamma2,
//   V_l' = 2 e'P e' + beta (|W~|^2 - e^{-l tau} |W~_d|^2) - l beta I <= -kappa V_l + d_l
// at every grid point, with the library's lambda, kappa and d_l, and d_l as derived there:
// delta*^2 / (gamma2 (1 - a e^{l tau})), a = omega1^2. Returns the smallest margin d_l - (V_l' + kappa V_l)
// over the run divided by d_l (>= 0 when the inequality holds); `d_scale` scales d_l for the control.
double rigorous_margin(const std::string& file, double d_scale, const std::vector<std::string>& sets = {}) {
  const Problem p = test::load(file, sets);
  const SimulationResult r = simulate_every_step(p);
  EXPECT_TRUE(r.completed());
  BoundsDesign d;
  d.omega1 = p.law.omega1;
  d.gamma2 = p.law.gamma2(0);
  d.tau_s = p.law.tau_s;
  d.Q = p.law.Q;
  d.P = p.P;
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, 1.0);
  const RigorousBound rb = rigorous_bound(d);
  const double om = p.law.omega1(0, 0), g2 = p.law.gamma2(0), P = p.P(0, 0), Am = p.Am(0, 0), B = p.B(0, 0);
  const double lam = rb.lambda, tau = p.law.tau_s, h = p.run.step_s, beta = 1.0 / g2;
  const double d_l = d.delta_star * d.delta_star / (g2 * (1.0 - om * om * std::exp(lam * tau)));
  EXPECT_NEAR(rb.d, d_l, 1e-12 * d_l);
  EXPECT_NEAR(rb.kappa, std::min(p.law.Q(0, 0) / P, lam), 1e-12);
  EXPECT_NEAR(rb.e_bound, std::sqrt(d_l / (rb.kappa * P)), 1e-12);
  const int N = p.tau_steps();
  auto wt2 = [&](std::size_t k) {
    const double w = r.w_true(static_cast<Eigen::Index>(k), 0) - r.w_hat(static_cast<Eigen::Index>(k), 0);
    return w * w;
  };
  double worst = INFINITY;
  for (std::size_t k = static_cast<std::size_t>(N); k < r.t.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const double x = r.x(i, 0), e = x - r.xm(i, 0);
    const double edot = Am * e + B * (r.w_true(i, 0) - r.w_hat(i, 0)) * x;  // (16), sigma = x
    double integral = 0.0;  // trapezoid over the window, weight e^{-l (t - s)}
    for (int j = 0; j <= N; ++j) {
      const double wgt = std::exp(-lam * j * h) * ((j == 0 || j == N) ? 0.5 : 1.0);
      integral += wgt * wt2(k - static_cast<std::size_t>(j)) * h;
    }
    const double V = e * P * e + beta * integral;
    const double Vdot = 2.0 * e * P * edot +
                        beta * (wt2(k) - std::exp(-lam * tau) * wt2(k - static_cast<std::size_t>(N))) -
                        lam * beta * integral;
    worst = std::min(worst, (d_scale * d_l - (Vdot + rb.kappa * V)) / d_l);
  }
  return worst;
}

TEST(LyapunovIdentity, RigorousBoundInequalityHoldsAlongRuns) {
  for (const char* f : {"vi_a_square.toml", "vi_a_chirp.toml", "vi_a_noise.toml"})
    EXPECT_GE(rigorous_margin(f, 1.0), 0.0) << f;
}

// Remark 9's projection onto |W_hat|_F <= r adds (2/gamma2) <W~, W_hat0 - Pi(W_hat0)> <= 0 to V' when
// the ball holds W(t) (docs/theory.md section 5): the rigorous inequality still holds. At r = w* = 1
// the projection is active (W_hat peaks at 1.25 without it); below w* no bound is reported.
TEST(LyapunovIdentity, RigorousBoundInequalityHoldsWithTheProjection) {
  const std::vector<std::string> sets = {"law.dfmrac.projection_radius=1.0"};
  EXPECT_GE(rigorous_margin("vi_a_square.toml", 1.0, sets), 0.0);
  const Problem p = test::load("vi_a_square.toml", sets);
  const SimulationResult r = simulate(p);
  EXPECT_NEAR(r.w_hat.cwiseAbs().maxCoeff(), 1.0, 1e-15);
  EXPECT_GT(simulate(test::load("vi_a_square.toml")).w_hat.cwiseAbs().maxCoeff(), 1.2);
  const BoundReport br = bound_report(p);
  EXPECT_TRUE(br.applicable) << br.reason;
  EXPECT_NE(br.law_row.find("projection"), std::string::npos) << br.law_row;
  const BoundReport small = bound_report(test::load("vi_a_square.toml", {"law.dfmrac.projection_radius=0.9"}));
  EXPECT_FALSE(small.applicable);
  EXPECT_NE(small.reason.find("law.dfmrac.projection_radius = 0.9"), std::string::npos) << small.reason;
}

TEST(LyapunovIdentity, RigorousBoundInequalityIsTight) {
  // On the square-wave run V_l' + kappa V_l reaches 73 % of d_l (margin 0.27 d_l): with 70 % of
  // d_l the check fails, so the test above would catch a d_l (or kappa) wrong by 30 %.
  EXPECT_LT(rigorous_margin("vi_a_square.toml", 0.7), 0.0);
}

TEST(LyapunovIdentity, FailsWhenTheDelayIsOffByOneStep) {
  // The same check with W_hat(t - tau - h) in place of W_hat(t - tau) must break the identity:
  // this is what makes the test able to catch a delay-line indexing error.
  const Problem p = test::load("vi_a_square.toml");
  const SimulationResult r = simulate_every_step(p);
  const int N = p.tau_steps() + 1;
  const double om = p.law.omega1(0, 0), P = p.P(0, 0);
  double worst = 0.0;
  for (std::size_t k = static_cast<std::size_t>(N); k < r.t.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k), j = static_cast<Eigen::Index>(k - N);
    const double x = r.x(i, 0), e = x - r.xm(i, 0);
    // W_hat_k - Omega1 W_hat_{k-N} - gamma2 sigma e P B is zero only for the true delay.
    worst = std::max(worst, std::fabs(r.w_hat(i, 0) - om * r.w_hat(j, 0) - p.law.gamma2(0) * x * e * P));
  }
  EXPECT_GT(worst, 1e-3);
}

// Theorem 4's rigorous form (docs/theory.md, section 5) along VI.C runs (Lambda = 0.1, the input law
// on): with l the library's lambda, beta = 1/gamma2, beta_d = 1/gamma_d, d = 1 - 1/Lambda, D~ = d - d_hat,
//   V_l = e'Pe + beta Lambda I_W + beta_d Lambda I_D,  I_X = int_{t - tau}^t e^{-l (t - s)} X~(s)^2 ds,
//   V_l' = 2 e'P e' + beta Lambda (W~^2 - e^{-l tau} W~_d^2) + beta_d Lambda (D~^2 - e^{-l tau_d} D~_d^2)
//          - l (beta Lambda I_W + beta_d Lambda I_D),   e' = Am e + B Lambda (W~ sigma + D~ u_n)   (57)
// satisfies V_l' <= -kappa V_l + d_l at every grid point. Returns the smallest margin over d_l;
// `d_scale` scales d_l for the control. `sets` vary the run.
double theorem4_margin(const std::vector<std::string>& sets, double d_scale) {
  const Problem p = test::load("vi_c.toml", sets);
  const SimulationResult r = simulate_every_step(p);
  EXPECT_TRUE(r.completed());
  const BoundReport br = bound_report(p);
  EXPECT_TRUE(br.applicable) << br.reason;
  EXPECT_EQ(br.theorem, BoundReport::kTheorem4);
  BoundsDesign d;
  InputChannels in;
  std::string why;
  EXPECT_TRUE(theorem4_design(p, d, in, why)) << why;
  const RigorousBound rb = rigorous_bound(d, in);
  EXPECT_EQ(rb.e_bound, br.rigorous_e_bound);
  const double lam = rb.lambda, h = p.run.step_s, P = p.P(0, 0), Am = p.Am(0, 0), B = p.B(0, 0);
  const double L = p.lambda(0), dd = 1.0 - 1.0 / L, beta = 1.0 / p.law.gamma2(0), beta_d = 1.0 / p.law.gamma_d(0);
  const double om = p.law.omega1(0, 0), phi = p.law.phi_d(0);
  // d_l by hand: W part with lambda_max(Lambda) = L, the channel with delta_d* = |d| |1 - phi|.
  const double d_l = L * d.delta_star * d.delta_star * beta / (1.0 - om * om * std::exp(lam * p.law.tau_s)) +
                     L * std::pow(std::fabs(dd) * std::fabs(1.0 - phi), 2) * beta_d /
                         (1.0 - phi * phi * std::exp(lam * p.law.tau_d_s));
  EXPECT_NEAR(rb.d, d_l, 1e-12 * d_l);
  const int N = p.tau_steps(), Nd = static_cast<int>(std::lround(p.law.tau_d_s / h));
  auto wt = [&](std::size_t k) {
    return r.w_true(static_cast<Eigen::Index>(k), 0) - r.w_hat(static_cast<Eigen::Index>(k), 0);
  };
  auto dt = [&](std::size_t k) { return dd - r.d_hat(static_cast<Eigen::Index>(k), 0); };
  auto window = [&](std::size_t k, int n, auto&& f) {  // trapezoid, weight e^{-l (t - s)}
    double sum = 0.0;
    for (int j = 0; j <= n; ++j)
      sum += std::exp(-lam * j * h) * ((j == 0 || j == n) ? 0.5 : 1.0) *
             std::pow(f(k - static_cast<std::size_t>(j)), 2) * h;
    return sum;
  };
  double worst = INFINITY;
  for (std::size_t k = static_cast<std::size_t>(std::max(N, Nd)); k < r.t.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const double x = r.x(i, 0), e = x - r.xm(i, 0);
    const double un = p.K1(0, 0) * x + p.K2(0, 0) * r.r(i, 0);
    const double edot = Am * e + B * L * (wt(k) * x + dt(k) * un);
    const double IW = window(k, N, wt), ID = window(k, Nd, dt);
    const double V = e * P * e + beta * L * IW + beta_d * L * ID;
    const double Vdot = 2.0 * e * P * edot +
                        beta * L * (std::pow(wt(k), 2) - std::exp(-lam * p.law.tau_s) * std::pow(wt(k - N), 2)) +
                        beta_d * L * (std::pow(dt(k), 2) - std::exp(-lam * p.law.tau_d_s) * std::pow(dt(k - Nd), 2)) -
                        lam * (beta * L * IW + beta_d * L * ID);
    worst = std::min(worst, (d_scale * d_l - (Vdot + rb.kappa * V)) / d_l);
  }
  return worst;
}

TEST(LyapunovIdentity, Theorem4RigorousInequalityHoldsAlongVICRuns) {
  EXPECT_GE(theorem4_margin({}, 1.0), 0.0);
  EXPECT_GE(theorem4_margin({"law.input.phi=0.0"}, 1.0), 0.0);
  EXPECT_GE(theorem4_margin({"plant.lambda=[0.5]", "law.input.gamma=5.0", "law.input.tau_s=0.02"}, 1.0), 0.0);
}

TEST(LyapunovIdentity, Theorem4RigorousInequalityIsTight) {
  // On the VI.C run V_l' + kappa V_l reaches 59 % of d_l (margin 0.41 d_l): with 55 % of d_l the
  // check fails, so the test above catches a d_l too small by half (e.g. without the channel's term,
  // 97 % of d_l here); the hand value of d_l above pins it exactly.
  EXPECT_LT(theorem4_margin({}, 0.55), 0.0);
  EXPECT_GE(theorem4_margin({}, 0.6), 0.0);
}

TEST(LyapunovIdentity, Theorem4BoundHoldsInTheTail) {
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{}, {"law.input.phi=0.0"}, {"plant.lambda=[0.5]", "law.input.gamma=5.0"}}) {
    const Problem p = test::load("vi_c.toml", sets);
    const SimulationResult r = simulate(p);
    ASSERT_TRUE(r.completed());
    EXPECT_LE(r.metrics.max_e_last_half, bound_report(p).rigorous_e_bound);
  }
}

TEST(LyapunovIdentity, Theorem4IsReportedOnlyWhereItsAssumptionsHold) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"law.input.kappa=0.1"}, "law.input.kappa > 0: the leakage of (69) is outside Theorem 4"},
      {{"law.input.phi=1.0"}, "law.input.phi = 1 (Remark 11): Theorem 4's bound needs |phi| < 1"},
      {{"law.input.enabled=false"}, "plant.lambda is not 1 and the input-uncertainty law is off"},
      {{"law.dfmrac.modification=sigma", "law.dfmrac.kappa=0.1"}, "original law"},
      {{"plant.d0=[0.1]"}, "plant.d0 is not 0"}};
  for (const auto& [sets, reason] : cases) {
    const BoundReport br = bound_report(test::load("vi_c.toml", sets));
    EXPECT_FALSE(br.applicable) << sets[0];
    EXPECT_NE(br.reason.find(reason), std::string::npos) << sets[0] << ": " << br.reason;
  }
  const BoundReport ok = bound_report(test::load("vi_c.toml"));
  ASSERT_TRUE(ok.applicable);
  EXPECT_EQ(ok.law_row, BoundReport::kLawRowInput);
  ASSERT_EQ(ok.delta_d_star.size(), 1);
  EXPECT_DOUBLE_EQ(ok.delta_d_star(0), 4.5);  // |1 - 1/0.1| |1 - 0.5|
}

// Theorem 3 (docs/theory.md section 5) along VI.A runs. A row M = -kappa S W_hat adds to the cross
// term of V' (V = e'Pe + beta int_{t-tau}^t |W~|^2, beta = 1/(gamma2 alpha)) the amount
//   -2 <W~, M> = 2 kappa <W~, S W> - 2 kappa <W~, S W~> <= kappa <W, S W> - kappa <W~, S W~> <= kappa s* w*^2,
// so (30) holds with c1, c2, c3 unchanged and d_S = d + kappa s* w*^2. Returns the smallest margin
// -c1 e^2 - c2 |W~|^2 - c3 |W~_d|^2 + d_eff - V' over the run, for a one-state run with any basis.
double margin30(const Problem& p, const Theorem1Bounds& tb, double d_eff, double c1) {
  const SimulationResult r = simulate_every_step(p);
  EXPECT_TRUE(r.completed());
  const int N = p.tau_steps();
  const double P = p.P(0, 0), Am = p.Am(0, 0), B = p.B(0, 0);
  Eigen::VectorXd x(1), sigma(p.s());
  double worst = INFINITY;
  for (Eigen::Index i = N; i < static_cast<Eigen::Index>(r.t.size()); ++i) {
    x(0) = r.x(i, 0);
    const double e = x(0) - r.xm(i, 0);
    p.basis.eval(x, sigma);
    const Eigen::VectorXd wt = (r.w_true.row(i) - r.w_hat.row(i)).transpose();
    const Eigen::VectorXd wtd = (r.w_true.row(i - N) - r.w_hat.row(i - N)).transpose();
    const double edot = Am * e + B * wt.dot(sigma);  // (16)
    const double vdot = 2.0 * e * P * edot + tb.beta * (wt.squaredNorm() - wtd.squaredNorm());
    const double rhs = -c1 * e * e - tb.c2 * wt.squaredNorm() - tb.c3 * wtd.squaredNorm() + d_eff;
    worst = std::min(worst, rhs - vdot);
  }
  return worst;
}

struct Theorem3Case {
  Problem p;
  Theorem1Bounds tb;
  double d_s;
};

// gamma1 = 0.5, alpha = sqrt(2); w* = |W0|_F (the weight signals here have amplitude 1).
Theorem3Case theorem3_case(const std::vector<std::string>& sets, double s_star) {
  Theorem3Case c{test::load("vi_a_square.toml", sets), {}, 0.0};
  const double w_star = c.p.W0.norm();
  BoundsDesign d;
  d.omega1 = c.p.law.omega1;
  d.gamma2 = c.p.law.gamma2(0);
  d.tau_s = c.p.law.tau_s;
  d.Q = c.p.law.Q;
  d.P = c.p.P;
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, w_star);
  c.tb = theorem1_bounds(d, 0.5, std::sqrt(2.0));
  c.d_s = theorem3_d(c.tb.d, c.p.law.kappa, s_star, w_star);
  return c;
}

TEST(Theorem3AlongRuns, SigmaRowHoldsWithDSAndNeedsItsExtraTerm) {
  // sigma row: S = I, s* = 1. d = 0.0384 at (gamma1, alpha) = (0.5, sqrt 2). At kappa = 0.5
  // (d_S = 0.538) the margin is 0.287, and with plain d it is -0.213: the run uses 0.25 of the
  // kappa s* w*^2 = 0.5 that Theorem 3 adds (at kappa = 0.05 plain d still holds, by 0.011).
  for (const char* kappa : {"0.05", "0.5"}) {
    const Theorem3Case c =
        theorem3_case({"law.dfmrac.modification=sigma", std::string("law.dfmrac.kappa=") + kappa}, 1.0);
    EXPECT_GE(margin30(c.p, c.tb, c.d_s, c.tb.c1), 0.0) << "kappa = " << kappa;
  }
  const Theorem3Case c = theorem3_case({"law.dfmrac.modification=sigma", "law.dfmrac.kappa=0.5"}, 1.0);
  EXPECT_LT(margin30(c.p, c.tb, c.tb.d, c.tb.c1), 0.0) << "plain d should not suffice";
}

TEST(Theorem3AlongRuns, AlrRowWithTheSigmoidBasisHoldsWithDS) {
  // ALR row with sigma = [1, bipolar(x)]: S = diag(0, bipolar'(x)^2), s* = 1/4 (E13). Here the extra
  // term stays small (the row shrinks only the x weight, and kappa W_hat_x tends to R_x/(gamma2 S)
  // as kappa grows), so plain d holds too (margin 0.039 of d = 0.048, at kappa = 2 and at 20); without
  // d the inequality fails, so the check depends on d's size.
  const std::vector<std::string> sets = {"uncertainty.basis=\"sigmoid\"", "uncertainty.weights=[[0.5], [1.0]]",
                                         "law.dfmrac.modification=alr", "law.dfmrac.kappa=2.0"};
  const Theorem3Case c = theorem3_case(sets, 0.25);
  EXPECT_GE(margin30(c.p, c.tb, c.d_s, c.tb.c1), 0.0);
  EXPECT_LT(margin30(c.p, c.tb, 0.0, c.tb.c1), 0.0);
}

// The e row, S = |e| I, has no bound s* (Remark 9), but its extra term is linear in |e|:
// -2 <W~, M> <= kappa |e| w*^2, and -c1 |e|^2 + kappa w*^2 |e| <= -(c1/2) |e|^2 + kappa^2 w*^4 / (2 c1).
// So (30) holds with c1/2 and d_e = d + kappa^2 w*^4 / (2 c1), without a projection and with one
// (which only adds a term <= 0); plain (c1, d) fails at kappa = 2, where the row shrinks W_hat.
TEST(Theorem3AlongRuns, ERowHoldsWithHalfC1AndDE) {
  for (const char* radius : {"inf", "1.0"}) {
    const Theorem3Case c = theorem3_case(
        {"law.dfmrac.modification=e", "law.dfmrac.kappa=2.0", std::string("law.dfmrac.projection_radius=") + radius},
        0.0);
    const double w_star = 1.0, d_e = c.tb.d + std::pow(2.0 * w_star * w_star, 2) / (2.0 * c.tb.c1);
    EXPECT_GE(margin30(c.p, c.tb, d_e, 0.5 * c.tb.c1), 0.0) << "radius " << radius;
    EXPECT_LT(margin30(c.p, c.tb, c.tb.d, c.tb.c1), 0.0) << "radius " << radius << ": plain d should not suffice";
  }
}

}  // namespace
}  // namespace dfmrac
