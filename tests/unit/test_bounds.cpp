// Theorem 1 / Corollaries 1-2 closed forms against the VI.A table of docs/theory.md section 6.
#include <gtest/gtest.h>

#include <cmath>

#include "dfmrac/bounds.hpp"
#include "dfmrac/error.hpp"
#include "support/matchers.hpp"

namespace dfmrac {
namespace {

BoundsDesign via() {
  BoundsDesign d;
  d.omega1 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  d.gamma2 = 200.0;
  d.tau_s = 0.01;
  d.Q = Eigen::MatrixXd::Constant(1, 1, 2.0);
  d.P = Eigen::MatrixXd::Constant(1, 1, 0.5);
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, 1.0);
  return d;
}

// The spec's table prints 3-4 significant digits: agree to 1e-3 relative, or to half a unit in
// the last printed digit where that is coarser.
void expect_rel(double got, double want, const char* what, double last_digit = 0.0) {
  EXPECT_TRUE(test::RelNear(got, want, 1e-3, 0.5 * last_digit)) << what;
}

TEST(Bounds, SpecTableRowOne) {
  const Theorem1Bounds b = theorem1_bounds(via(), 0.5, std::sqrt(2.0));
  expect_rel(b.psi1, 0.1386, "psi1");
  expect_rel(b.psi2, 5.121, "psi2");
  expect_rel(b.psi3, 4.661, "psi3");
  expect_rel(b.r, 1.726, "r");
  expect_rel(b.r_printed, 5.38, "r without tau", 0.01);
  expect_rel(b.eta, 7.32e-4, "eta", 1e-6);
  expect_rel(b.cr_printed, 0.0381, "cr printed", 1e-4);
  expect_rel(b.cr_ecr1, 1.46e-3, "cr E-CR1", 1e-5);
  expect_rel(b.cr_ecr2, 1.999, "cr E-CR2");
}

TEST(Bounds, SpecTableRowTwo) {
  const Theorem1Bounds b = theorem1_bounds(via(), 0.3, 1.5);
  expect_rel(b.psi1, 0.1011, "psi1");
  expect_rel(b.psi2, 3.503, "psi2");
  expect_rel(b.psi3, 6.068, "psi3");
  expect_rel(b.r, 1.287, "r");
  expect_rel(b.eta, 8.33e-4, "eta", 1e-6);
  expect_rel(b.cr_printed, 0.0814, "cr printed", 1e-4);
  expect_rel(b.cr_ecr1, 1.67e-3, "cr E-CR1", 1e-5);
  expect_rel(b.cr_ecr2, 1.998, "cr E-CR2");
}

TEST(Bounds, RigorousBoundOfSection44) {
  const RigorousBound rb = rigorous_bound(via());
  EXPECT_DOUBLE_EQ(rb.lambda, 4.0);
  EXPECT_NEAR(rb.d, 0.015207, 1e-6);
  EXPECT_NEAR(rb.e_bound, 0.0872, 1e-4);
  EXPECT_NEAR(psi1_infimum(via()), 0.0866, 1e-4);
}

TEST(Bounds, DomainViolationsNameTheCondition) {
  auto msg = [](double g1, double a) {
    try {
      theorem1_bounds(via(), g1, a);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg(0.2, 1.5).find("gamma1 = 0.2"), std::string::npos);  // gamma1 <= lambda_max = 0.25
  EXPECT_NE(msg(0.5, 2.5).find("alpha = 2.5"), std::string::npos);   // alpha >= 1/gamma1
  EXPECT_NE(msg(0.5, 1.0).find("alpha = 1"), std::string::npos);     // alpha <= 1
  BoundsDesign bad = via();
  bad.gamma2 = -1.0;
  EXPECT_THROW(theorem1_bounds(bad, 0.5, 1.4), InputError);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// Remark 5 reduces to r* > r. VI.A with gamma2 = 1 at (gamma1, alpha) = (0.5, 1.4): beta = 1/1.4 =
// 0.714 > lambda_min(P) = 0.5, so the printed sufficient radius is not r. By hand: delta* = 1.5,
// mu = 0.6, d = 2.25 / (0.5 * 0.6) = 7.5, Psi1^2 = 3.75, Psi2^2 = 7.5 / (0.4 / 1.4) = 26.25,
// r = sqrt((0.5 * 3.75 + 0.714286 * 0.01 * 26.25) / 0.5) = sqrt(4.125) = 2.0310,
// sqrt(alpha gamma2 lmax(P) Psi1^2 + tau Psi2^2) = sqrt(2.625 + 0.2625) = 1.6993.
TEST(Remark5, TheConditionIsRStarAboveRForBetaAboveLambdaMinP) {
  BoundsDesign d = via();
  d.gamma2 = 1.0;
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.4);
  EXPECT_NEAR(b.r, std::sqrt(4.125), 1e-12);
  const Remark5 at18 = remark5(d, b, 1.8);
  EXPECT_NEAR(at18.r_star_min_sufficient, std::sqrt(2.8875), 1e-12);
  EXPECT_FALSE(at18.beta_at_most_lambda_min_p);
  EXPECT_FALSE(at18.satisfied);  // 1.8 > 1.6993 but < r = 2.031
  EXPECT_TRUE(remark5(d, b, 2.04).satisfied);
  EXPECT_FALSE(remark5(d, b, 2.03).satisfied);
}

// gamma2 = 200: beta = 1/280 < lambda_min(P), where the sufficient radius is exactly r.
TEST(Remark5, TheSufficientRadiusIsRWhenBetaIsBelowLambdaMinP) {
  const BoundsDesign d = via();
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.4);
  const Remark5 r5 = remark5(d, b, 1.0);
  EXPECT_TRUE(r5.beta_at_most_lambda_min_p);
  EXPECT_NEAR(r5.r_star_min_sufficient, b.r, 1e-12 * b.r);
  EXPECT_EQ(remark5(d, b, b.r * (1 + 1e-9)).satisfied, true);
  EXPECT_EQ(remark5(d, b, b.r * (1 - 1e-9)).satisfied, false);
}

}  // namespace
}  // namespace dfmrac
