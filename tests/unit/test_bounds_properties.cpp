// Identities, monotonicity and limits of the bounds (docs/theory.md sections 2 and 4), the
// tightest-bound search against the analytic infima, and the bounds against simulation on seeded
// random admissible designs and weights (check 7).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dfmrac/analysis.hpp"
#include "dfmrac/bounds.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

BoundsDesign scalar_design(double omega, double gamma2, double tau, double q, double p, double w_star) {
  BoundsDesign d;
  d.omega1 = Eigen::MatrixXd::Constant(1, 1, omega);
  d.gamma2 = gamma2;
  d.tau_s = tau;
  d.Q = Eigen::MatrixXd::Constant(1, 1, q);
  d.P = Eigen::MatrixXd::Constant(1, 1, p);
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, w_star);
  return d;
}

BoundsDesign via() { return scalar_design(0.5, 200.0, 0.01, 2.0, 0.5, 1.0); }

TEST(BoundsProperties, PrintedFormsEqualSqrtDOverC) {
  std::mt19937_64 rng(11);
  std::mt19937 g(13);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const int s = 1 + k % 3;
    Eigen::MatrixXd O = test::uniform_matrix(s, s, g);
    O *= (0.05 + 0.9 * U(rng)) / norm2(O);
    BoundsDesign d = scalar_design(0.0, std::exp(std::log(1.0) + U(rng) * std::log(1e4)), 0.001 + 0.1 * U(rng),
                                   0.1 + 5 * U(rng), 0.1 + 3 * U(rng), 0.1 + 3 * U(rng));
    d.omega1 = O;
    d.delta_star = BoundsDesign::delta_star_spectral(O, 1.0 + U(rng));
    const double a = lambda_max_sym(O.transpose() * O);
    const double g1 = a + (1 - a) * (0.01 + 0.98 * U(rng));
    const double al = 1 + (1 / g1 - 1) * (0.01 + 0.98 * U(rng));
    const Theorem1Bounds b = theorem1_bounds(d, g1, al);
    const double dl = d.delta_star, lq = d.Q(0, 0), mu = 1 / g1 - al;
    const double lmin = lambda_min_sym(g1 * Eigen::MatrixXd::Identity(s, s) - O.transpose() * O);
    EXPECT_NEAR(b.psi1, dl / std::sqrt(g1 * d.gamma2 * mu * lq), 1e-12 * b.psi1);          // (35)
    EXPECT_NEAR(b.psi2, dl * std::sqrt(al / ((al - 1) * (1 - al * g1))), 1e-12 * b.psi2);  // (36)
    EXPECT_NEAR(b.psi3, dl * std::sqrt(al / (mu * lmin)), 1e-10 * b.psi3);                 // (37)
    EXPECT_NEAR(b.beta * (al + al * al / mu), 1.0 / (d.gamma2 * (1 - al * g1)), 1e-12 / (d.gamma2 * (1 - al * g1)));
    EXPECT_NEAR(b.psi1, std::sqrt(b.d / b.c1), 1e-14 * b.psi1);
  }
}

TEST(BoundsProperties, ScalingWithGamma2AndQ) {
  const Theorem1Bounds a = theorem1_bounds(via(), 0.5, 1.3);
  BoundsDesign d = via();
  d.gamma2 = 800.0;
  d.Q *= 3.0;
  d.P *= 3.0;
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.3);
  EXPECT_NEAR(a.psi1 * std::sqrt(200.0 * 2.0), b.psi1 * std::sqrt(800.0 * 6.0), 1e-12);  // Psi1 sqrt(gamma2 lq)
  EXPECT_NEAR(a.psi2, b.psi2, 1e-12 * a.psi2);
  EXPECT_NEAR(a.psi3, b.psi3, 1e-12 * a.psi3);
}

TEST(BoundsProperties, LimitsAtTheEndsOfTheDomain) {
  const BoundsDesign d = via();
  const double g1 = 0.5, hi = 1 / g1;
  const Theorem1Bounds near_hi = theorem1_bounds(d, g1, hi - 1e-9), mid = theorem1_bounds(d, g1, 1.4);
  const Theorem1Bounds near_lo = theorem1_bounds(d, g1, 1 + 1e-9);
  EXPECT_GT(near_hi.psi1, 1e3 * mid.psi1);
  EXPECT_GT(near_hi.psi2, 1e3 * mid.psi2);
  EXPECT_GT(near_hi.psi3, 1e3 * mid.psi3);
  EXPECT_GT(near_lo.psi2, 1e3 * mid.psi2);
  EXPECT_LT(near_lo.psi1, mid.psi1);                                      // Psi1 stays finite as alpha -> 1
  EXPECT_GT(theorem1_bounds(d, 0.25 + 1e-10, 1.5).psi3, 1e3 * mid.psi3);  // gamma1 -> lambda_max
}

TEST(BoundsProperties, ArgminPsi2IsOneOverSqrtGamma1) {
  for (double g1 : {0.3, 0.5, 0.8}) {
    double best = INFINITY, arg = 0;
    for (int k = 1; k < 200000; ++k) {
      const double al = 1 + (1 / g1 - 1) * k / 200000.0;
      const double v = theorem1_bounds(via(), g1, al).psi2;
      if (v < best) best = v, arg = al;
    }
    EXPECT_NEAR(arg, 1 / std::sqrt(g1), 1e-4);
    EXPECT_NEAR(best, 1.5 / (1 - std::sqrt(g1)), 1e-8);
  }
  EXPECT_NEAR(theorem1_bounds(via(), 0.5, std::sqrt(2.0)).psi2, 5.1213, 1e-4);
}

TEST(BoundsProperties, PrintedRateOptimumIsTheClosedFormAlphaStar) {
  const double g1 = 0.5, b = 1 + 200.0 * 2.0;
  const double astar = (g1 + std::sqrt(g1 * (b - 1) * (b - g1))) / (b * g1);
  EXPECT_NEAR(astar, 1.41406, 1e-5);
  double best = -1, arg = 0, prev1 = -1, prev2 = INFINITY;
  for (int k = 1; k < 100000; ++k) {
    const double al = 1 + (1 / g1 - 1) * k / 100000.0;
    const Theorem1Bounds t = theorem1_bounds(via(), g1, al);
    if (t.cr_printed > best) best = t.cr_printed, arg = al;
    EXPECT_GT(t.cr_ecr1, prev1);  // E-CR1 rises monotonically
    EXPECT_LT(t.cr_ecr2, prev2);  // E-CR2 falls monotonically
    prev1 = t.cr_ecr1;
    prev2 = t.cr_ecr2;
  }
  EXPECT_NEAR(arg, astar, 1e-4);
  // The scan's maximum is the value at alpha*, which beats its neighbours.
  const double at_star = theorem1_bounds(via(), g1, astar).cr_printed;
  EXPECT_NEAR(best, at_star, 1e-9 * at_star);
  EXPECT_GT(at_star, theorem1_bounds(via(), g1, astar - 1e-3).cr_printed);
  EXPECT_GT(at_star, theorem1_bounds(via(), g1, astar + 1e-3).cr_printed);
  // E-CR2 = lambda_min(Q) / (2 (1 + eta) lambda_max(P)) with eta = beta (alpha - 1) / lambda_min(Q),
  // beta = 1/(gamma2 alpha): at alpha = 1.999, eta = 0.999 / (2 200 1.999); as alpha -> 1, 2.
  EXPECT_NEAR(theorem1_bounds(via(), g1, 1.999).cr_ecr2, 2.0 / (1.0 + 0.999 / (2.0 * 200.0 * 1.999)), 1e-12);
  EXPECT_NEAR(theorem1_bounds(via(), g1, 1 + 1e-6).cr_ecr2, 2.0, 1e-6);
}

TEST(BoundsProperties, DimensionTestCorrectedRatesDoNotDependOnWStar) {
  const BoundsDesign a = scalar_design(0.5, 200, 0.01, 2, 0.5, 1.0), b = scalar_design(0.5, 200, 0.01, 2, 0.5, 7.0);
  const Theorem1Bounds ta = theorem1_bounds(a, 0.5, 1.3), tb = theorem1_bounds(b, 0.5, 1.3);
  EXPECT_DOUBLE_EQ(ta.cr_ecr1, tb.cr_ecr1);
  EXPECT_DOUBLE_EQ(ta.cr_ecr2, tb.cr_ecr2);
  EXPECT_NEAR(ta.cr_printed / tb.cr_printed, 49.0, 1e-9);  // printed scales as 1/w*^2
}

TEST(BoundsProperties, RIsNonIncreasingInGamma2AndThenConstant) {
  double prev = INFINITY;
  const double al = 1.3;
  for (double g2 = 0.1; g2 < 1e4; g2 *= 1.2) {
    BoundsDesign d = via();
    d.gamma2 = g2;
    const double r = theorem1_bounds(d, 0.5, al).r;
    EXPECT_LE(r, prev * (1 + 1e-12));
    if (g2 * al * 0.5 >= 1.0 && prev < INFINITY && (g2 / 1.2) * al * 0.5 >= 1.0) {
      EXPECT_NEAR(r, prev, 1e-12 * r);
    }
    prev = r;
  }
}

TEST(BoundsProperties, TightestSearchLandsOnTheAnalyticInfima) {
  for (double omega : {0.0, 0.3, 0.5, 0.8}) {
    const BoundsDesign d = scalar_design(omega, 200, 0.01, 2, 0.5, 1.0);
    const TightestBound t1 = tightest_bound(d, BoundObjective{});
    EXPECT_NEAR(t1.value, psi1_infimum(d), 1e-6 * psi1_infimum(d)) << omega;
    BoundObjective p2;
    p2.w_psi1 = 0;
    p2.w_psi2 = 1;
    const TightestBound t2 = tightest_bound(d, p2);
    const double inf2 = d.delta_star / (1 - std::fabs(omega));  // gamma1 -> a, alpha = 1/sqrt(gamma1)
    EXPECT_NEAR(t2.value, inf2, 1e-5 * inf2) << omega;          // the margin 1e-12 costs sqrt(1e-12) at omega = 0
  }
}

TEST(BoundsProperties, RigorousBoundBeatsEveryAdmissibleLambda) {
  const BoundsDesign d = scalar_design(0.7, 50, 0.2, 2, 0.5, 1.0);  // lambda constrained by ln(1/a)/tau
  const RigorousBound best = rigorous_bound(d);
  const double sup = std::log(1 / 0.49) / 0.2;
  for (int k = 1; k < 1000; ++k) EXPECT_GE(rigorous_bound_at(d, sup * k / 1000.0).e_bound, best.e_bound * (1 - 1e-12));
  EXPECT_THROW(rigorous_bound_at(d, sup * 1.01), InputError);
}

// Seeded random admissible scalar designs and weights: the simulated tail max|e| stays below the
// rigorous bound (4.4) and below Psi1 at the tightest (gamma1, alpha) for r.
TEST(BoundsAgainstSimulation, RandomDesignsAndWeights) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const char* kinds[] = {"square", "noise", "sine", "piecewise"};
  for (int k = 0; k < 16; ++k) {
    const double Lp = -2 + 3 * U(rng), Am = -(1 + 3 * U(rng)), q = 0.5 + 3.5 * U(rng);
    const double omega = -0.9 + 1.8 * U(rng), gamma2 = std::exp(std::log(20.0) + U(rng) * std::log(25.0));
    const int N = std::vector<int>{1, 5, 20}[static_cast<std::size_t>(k % 3)];
    const std::string kind = kinds[k % 4];
    std::string sig = "uncertainty.signal={kind=\"" + kind + "\", amplitude=1.0";
    if (kind == "square") sig += ", period_s=" + std::to_string(0.2 + 6 * U(rng));
    if (kind == "noise") sig += ", hold_s=0.05, seed=" + std::to_string(k + 1);
    if (kind == "sine") sig += ", freq_rad_s=" + std::to_string(0.5 + 30 * U(rng));
    if (kind == "piecewise") {
      sig += ", hold_s=0.7, values=[";
      for (int i = 0; i < 30; ++i) sig += (i ? "," : "") + std::to_string(2 * U(rng) - 1);
      sig += "]";
    }
    sig += "}";
    const Problem p =
        test::load("vi_a_square.toml",
                   {"plant.A=[[" + std::to_string(Lp) + "]]", "reference.Am=[[" + std::to_string(Am) + "]]",
                    "reference.Bm=[[" + std::to_string(-Am) + "]]", "law.Q=[[" + std::to_string(q) + "]]",
                    "law.dfmrac.omega1=" + std::to_string(omega), "law.dfmrac.gamma2=" + std::to_string(gamma2),
                    "law.dfmrac.tau_s=" + std::to_string(N * 1e-3), sig, "run.tail_start_s=10.0"});
    BoundsDesign d;
    std::string why;
    ASSERT_TRUE(theorem1_design(p, d, why)) << why;
    BoundObjective by_r;
    by_r.w_psi1 = 0;
    by_r.w_r = 1;
    const double psi1 = tightest_bound(d, by_r).at.psi1, rig = rigorous_bound(d).e_bound;
    const SimulationResult r = simulate(p);
    ASSERT_TRUE(r.completed()) << k;
    EXPECT_LT(r.metrics.max_e_tail, rig) << "case " << k;
    EXPECT_LT(r.metrics.max_e_tail, psi1) << "case " << k;
  }
}

}  // namespace
}  // namespace dfmrac
