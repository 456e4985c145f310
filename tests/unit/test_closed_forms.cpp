// Designs and bounds with no convenient identities, against numbers worked out by hand (in the
// comments) or an independent solve:
// - CARE/LQR with R not I and Q not diagonal: the scalar closed form, and for two states the
//   stable invariant subspace of the Hamiltonian from Eigen's eigensolver (not the library's
//   sign-function + Newton-Kleinman path).
// - Theorem 1 (c_i, d, Psi_i, r, the rates), the rigorous bound, Remark 5, Theorem 3 and
//   Theorem 4, each at two designs: one with beta below lambda_min(P), one with beta above it.
#include <gtest/gtest.h>

#include <cmath>

#include "dfmrac/analysis.hpp"
#include "dfmrac/bounds.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "support/matchers.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void expect_rel(double got, double want, double tol = 1e-12) { EXPECT_TRUE(test::RelNear(got, want, tol, tol)); }

TEST(Care, ScalarClosedFormWithRNotOne) {
  // 2 a X - X^2 b^2 / r + q = 0  =>  X = r (a + sqrt(a^2 + b^2 q / r)) / b^2, K = b X / r.
  // a = 0.5 (unstable), b = 2, q = 3, r = 0.25: X = 0.25 (0.5 + sqrt(0.25 + 48)) / 4.
  const double a = 0.5, b = 2.0, q = 3.0, r = 0.25;
  const double X = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
  const RiccatiSolution s = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                       MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
  expect_rel(s.X(0, 0), X, 1e-10);
  expect_rel(s.K(0, 0), b * X / r, 1e-10);
  EXPECT_LT(a - b * s.K(0, 0), 0.0);
}

TEST(Care, TwoStatesAgainstTheHamiltonianEigenvectors) {
  MatrixXd A(2, 2), B(2, 2), Q(2, 2), R(2, 2);
  A << 0.0, 1.0, 2.0, -0.5;  // unstable
  B << 1.0, 0.0, 0.5, 2.0;
  Q << 3.0, 1.0, 1.0, 2.0;  // not diagonal, positive definite
  R << 2.0, 0.5, 0.5, 1.0;  // not I, positive definite
  const MatrixXd Ri = R.inverse();
  MatrixXd H(4, 4);
  H << A, -B * Ri * B.transpose(), -Q, -A.transpose();
  Eigen::EigenSolver<MatrixXd> es(H);
  Eigen::MatrixXcd U(4, 2);
  int k = 0;
  for (int i = 0; i < 4; ++i)
    if (es.eigenvalues()(i).real() < 0.0) U.col(k++) = es.eigenvectors().col(i);
  ASSERT_EQ(k, 2);
  const MatrixXd X = (U.bottomRows(2) * U.topRows(2).inverse()).real();
  const RiccatiSolution s = solve_care(A, B, Q, R);
  EXPECT_LT((s.X - X).cwiseAbs().maxCoeff(), 1e-9 * X.norm());
  EXPECT_LT((s.K - Ri * B.transpose() * X).cwiseAbs().maxCoeff(), 1e-9 * s.K.norm());
  // R^-1 matters here: the gain without it is far off.
  EXPECT_GT((B.transpose() * X - Ri * B.transpose() * X).norm(), 0.5 * s.K.norm());
  EXPECT_LT(spectral_abscissa(A - B * s.K), 0.0);
}

// Design A: VI.A, Q = 2, P = 0.5, Omega1 = 0.5 (a = 0.25), gamma2 = 200, tau = 0.01 s, w* = 1,
// delta* = 1.5; at (gamma1, alpha) = (0.5, 1.5): mu = 0.5, rho = 0.5, beta = 1/300 < lambda_min(P).
BoundsDesign design_a() {
  BoundsDesign d;
  d.omega1 = MatrixXd::Constant(1, 1, 0.5);
  d.gamma2 = 200.0;
  d.tau_s = 0.01;
  d.Q = MatrixXd::Constant(1, 1, 2.0);
  d.P = MatrixXd::Constant(1, 1, 0.5);
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, 1.0);
  return d;
}

// Design B: Q = [4 1; 1 4] (eigenvalues 3, 5), P = diag(0.4, 2), Omega1 = [0 0.6; 0 0]
// (Omega1'Omega1 = diag(0, 0.36): a = 0.36, ||Omega1||_2 = 0.6), gamma2 = 0.5, tau = 0.1 s, w* = 2,
// delta* = 3.2; at (gamma1, alpha) = (0.5, 1.25): mu = 0.75, rho = 0.25, beta = 1.6, between
// lambda_min(P) = 0.4 and lambda_max(P) = 2.
BoundsDesign design_b() {
  BoundsDesign d;
  d.omega1 = (MatrixXd(2, 2) << 0.0, 0.6, 0.0, 0.0).finished();
  d.gamma2 = 0.5;
  d.tau_s = 0.1;
  d.Q = (MatrixXd(2, 2) << 4.0, 1.0, 1.0, 4.0).finished();
  d.P = (MatrixXd(2, 2) << 0.4, 0.0, 0.0, 2.0).finished();
  d.delta_star = BoundsDesign::delta_star_spectral(d.omega1, 2.0);
  return d;
}

TEST(DeltaStar, SpectralNormOfAFullRankOmega1) {
  // Omega1 = diag(0.6, 0.3): ||Omega1||_2 = 0.6 (the Frobenius norm would be sqrt(0.45) = 0.671),
  // so delta* = w* (1 + 0.6) = 3.2 for w* = 2.
  const MatrixXd O = (MatrixXd(2, 2) << 0.6, 0.0, 0.0, 0.3).finished();
  expect_rel(BoundsDesign::delta_star_spectral(O, 2.0), 3.2);
}

TEST(DeltaStar, AConstantWeightGivesTheExactDifference) {
  // VI.B: W constant = W0 = [1; 5; 0], Omega1 = 0.5 I, so ||W - Omega1 W|| = 0.5 sqrt(26).
  const BoundReport br = bound_report(test::load("vi_b.toml"));
  ASSERT_TRUE(br.applicable) << br.reason;
  expect_rel(br.delta_star, 0.5 * std::sqrt(26.0));
}

TEST(Theorem1Pinned, BetaBelowLambdaMinP) {
  const BoundsDesign d = design_a();
  expect_rel(d.delta_star, 1.5);
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.5);
  expect_rel(b.mu, 0.5);
  expect_rel(b.beta, 1.0 / 300.0);
  expect_rel(b.c1, 2.0);
  expect_rel(b.c2, 1.0 / 600.0);        // beta rho
  expect_rel(b.c3, 0.25 / 150.0);       // (0.5 - 0.25) / (0.5 200 1.5)
  expect_rel(b.d, 0.045);               // 2.25 / (0.5 200 0.5)
  expect_rel(b.psi1, 0.15);             // sqrt(0.045 / 2)
  expect_rel(b.psi2, std::sqrt(27.0));  // sqrt(0.045 600)
  expect_rel(b.psi3, std::sqrt(27.0));
  // r = sqrt((0.5 0.0225 + (1/300) 0.01 27) / min(0.5, 1/300)) = sqrt(0.01215 300) = sqrt(3.645)
  expect_rel(b.r, std::sqrt(3.645));
  expect_rel(b.r_printed, std::sqrt(30.375));  // without tau: (0.01125 + 0.09) 300
  // eta = beta rho / lambda_min(Q) = 1/1200; max(lambda_max(P), beta) = 0.5
  expect_rel(b.eta, 1.0 / 1200.0);
  expect_rel(b.cr_printed, 1.0 / (1201.0 * 0.0225));
  expect_rel(b.cr_ecr1, 2.0 / 1201.0);
  expect_rel(b.cr_ecr2, 2400.0 / 1201.0);
}

TEST(Theorem1Pinned, BetaAboveLambdaMinP) {
  const BoundsDesign d = design_b();
  expect_rel(d.delta_star, 3.2);
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.25);
  expect_rel(b.beta, 1.6);
  expect_rel(b.c1, 3.0);
  expect_rel(b.c2, 0.4);
  expect_rel(b.c3, 0.14 / 0.3125);  // (0.5 - 0.36) / (0.5 0.5 1.25)
  expect_rel(b.d, 10.24 / 0.1875);  // 3.2^2 / (0.5 0.5 0.75)
  expect_rel(b.psi1, 3.2 / 0.75);   // sqrt(10.24 / 0.5625)
  expect_rel(b.psi2, std::sqrt(10.24 / 0.075));
  expect_rel(b.psi3, std::sqrt(10.24 / 0.084));
  const double p1 = 10.24 / 0.5625, p2 = 10.24 / 0.075;
  // min(lambda_min(P), beta) = 0.4, max(lambda_max(P), beta) = 2
  expect_rel(b.r, std::sqrt((2.0 * p1 + 1.6 * 0.1 * p2) / 0.4));
  expect_rel(b.r_printed, std::sqrt((2.0 * p1 + 1.6 * p2) / 0.4));
  expect_rel(b.eta, 0.4 / 3.0);
  expect_rel(b.cr_printed, (0.4 / 3.0) / (2.0 * (1.0 + 0.4 / 3.0) * 2.0 * p1));
  expect_rel(b.cr_ecr1, 3.0 / 34.0);   // 3 (0.4/3) / (2 (1 + 0.4/3) 2)
  expect_rel(b.cr_ecr2, 45.0 / 68.0);  // 3 / (2 (1 + 0.4/3) 2)
}

TEST(RigorousPinned, KappaIsCappedAtLambdaMinQOverLambdaMaxP) {
  // Design A: lambda_min(Q)/lambda_max(P) = 4. At lambda = 1, kappa = 1; at lambda = 10, kappa = 4.
  const BoundsDesign d = design_a();
  const RigorousBound at1 = rigorous_bound_at(d, 1.0), at10 = rigorous_bound_at(d, 10.0);
  expect_rel(at1.kappa, 1.0);
  expect_rel(at1.d, 2.25 / (200.0 * (1.0 - 0.25 * std::exp(0.01))));
  expect_rel(at1.e_bound, std::sqrt(at1.d / 0.5));
  expect_rel(at10.kappa, 4.0);
  expect_rel(at10.d, 2.25 / (200.0 * (1.0 - 0.25 * std::exp(0.1))));
  expect_rel(at10.e_bound, std::sqrt(at10.d / (4.0 * 0.5)));
  // The best lambda: g(l) = l (1 - a e^{l tau}) still rises at the cap (g'(4) = 1 - 0.25 e^0.04 1.04 > 0).
  const RigorousBound best = rigorous_bound(d);
  expect_rel(best.lambda, 4.0);
  expect_rel(best.e_bound, std::sqrt(2.25 / (200.0 * (1.0 - 0.25 * std::exp(0.04))) / 2.0));
}

TEST(RigorousPinned, InteriorOptimumWhenTheDelayIsLong) {
  // Design B with tau = 2 s: the cap is 3/2 = 1.5 and g'(1.5) = 1 - 0.36 e^3 4 < 0, so the best
  // lambda solves 1 = 0.36 e^{2 l} (1 + 2 l) and maximises l (1 - 0.36 e^{2 l}).
  BoundsDesign d = design_b();
  d.tau_s = 2.0;
  const RigorousBound best = rigorous_bound(d);
  EXPECT_LT(best.lambda, 1.5);
  EXPECT_NEAR(0.36 * std::exp(2.0 * best.lambda) * (1.0 + 2.0 * best.lambda), 1.0, 1e-10);
  expect_rel(best.kappa, best.lambda);
  expect_rel(best.d, 10.24 / (0.5 * (1.0 - 0.36 * std::exp(2.0 * best.lambda))));
  expect_rel(best.e_bound, std::sqrt(best.d / (best.kappa * 0.4)));
  for (double l : {best.lambda - 1e-3, best.lambda + 1e-3}) EXPECT_GT(rigorous_bound_at(d, l).e_bound, best.e_bound);
}

TEST(Remark5Pinned, BothDesigns) {
  // Design A: tau Psi2^2 = 0.27, lambda_max(P) Psi1^2 = 0.01125.
  const BoundsDesign da = design_a();
  const Theorem1Bounds ba = theorem1_bounds(da, 0.5, 1.5);
  const Remark5 a = remark5(da, ba, 2.0);
  expect_rel(a.r_star_min_printed, std::sqrt(200.0 * 0.01125 + 0.27));
  expect_rel(a.r_star_min_sufficient, std::sqrt(1.5 * 200.0 * 0.01125 + 0.27));
  expect_rel(a.r_star_min_sufficient, ba.r);  // equal because beta <= lambda_min(P)
  expect_rel(a.beta_lower_printed, 0.01125 / (4.0 - 0.27));
  expect_rel(a.gamma2_upper_printed, (4.0 - 0.27) / 0.01125);
  EXPECT_TRUE(a.beta_at_most_lambda_min_p);
  EXPECT_TRUE(a.satisfied);  // 2 > sqrt(3.645) = 1.909
  EXPECT_FALSE(remark5(da, ba, 1.9).satisfied);
  // Design B: lambda_max(P) Psi1^2 = 2 p1, tau Psi2^2 = 0.1 p2; r = 12.068.
  const BoundsDesign db = design_b();
  const Theorem1Bounds bb = theorem1_bounds(db, 0.5, 1.25);
  const double p1 = 10.24 / 0.5625, p2 = 10.24 / 0.075;
  const Remark5 b = remark5(db, bb, 13.0);
  expect_rel(b.r_star_min_printed, std::sqrt(0.5 * 2.0 * p1 + 0.1 * p2));
  expect_rel(b.r_star_min_sufficient, std::sqrt(1.25 * 0.5 * 2.0 * p1 + 0.1 * p2));
  EXPECT_LT(b.r_star_min_sufficient, bb.r);  // beta > lambda_min(P): the printed radius is not r
  EXPECT_FALSE(b.beta_at_most_lambda_min_p);
  EXPECT_TRUE(b.satisfied);
  EXPECT_FALSE(remark5(db, bb, 12.0).satisfied);
}

TEST(Theorem3Pinned, DSAddsKappaSStarWStarSquared) {
  expect_rel(theorem3_d(0.045, 0.01, 0.25, 3.0), 0.045 + 0.01 * 0.25 * 9.0);
  expect_rel(theorem3_d(54.6, 0.2, 1.0, 0.5), 54.6 + 0.2 * 0.25);
}

TEST(Theorem4Pinned, OneAndTwoChannels) {
  // Design A, lambda = 0.1, phi = 0.5, gamma_d = 50, delta_d = 4.5, (gamma1_i, alpha_i) = (0.5, 1.5):
  // d_W = d lambda_max = 0.0045; mu_i = 0.5; d_i = (1.5 + 2.25/0.5) / (50 1.5) 0.1 4.5^2 = 0.08 2.025.
  // c2_i = (alpha_i - 1)/(gamma_d alpha_i) lambda_i = 0.5/75 0.1; c3_i = 0.1/75 (1 - 0.25/0.5) = 0.05/75.
  const BoundsDesign d = design_a();
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.5);
  VectorXd lam(1), phi(1), gd(1), dd(1), g1(1), al(1), td(1);
  lam << 0.1;
  phi << 0.5;
  gd << 50.0;
  dd << 4.5;
  g1 << 0.5;
  al << 1.5;
  td << 0.01;
  const Theorem4Bounds one = theorem4_bounds(d, {lam, phi, gd, td, dd}, 0.5, 1.5, g1, al);
  expect_rel(one.d_w, 0.0045);
  expect_rel(one.d_input, 0.162);
  expect_rel(one.psi1, std::sqrt((0.0045 + 0.162) / 2.0));
  expect_rel(one.c1, 2.0);
  expect_rel(one.c2, b.c2 * 0.1);  // lambda_min(Lambda) = 0.1
  expect_rel(one.c3, b.c3 * 0.1);
  expect_rel(one.c2_i(0), 0.5 / 75.0 * 0.1);
  expect_rel(one.c3_i(0), 0.05 / 75.0);
  // A second channel: lambda = 0.5, phi = 0.9, gamma_d = 10, delta_d = 1, (0.9, 1.05):
  // mu = 1/0.9 - 1.05 = 0.055/0.9; (1.05 + 1.05^2/mu) / (10 1.05) 0.5 = 10/11. d_W = 0.045 0.5.
  // c2_i = 0.05/10.5 0.5, c3_i = 0.5/10.5 (1 - 0.81/0.9) = 0.05/10.5; c2 and c3 take lambda_min = 0.1.
  VectorXd lam2(2), phi2(2), gd2(2), dd2(2), g12(2), al2(2), td2(2);
  lam2 << 0.1, 0.5;
  phi2 << 0.5, 0.9;
  gd2 << 50.0, 10.0;
  dd2 << 4.5, 1.0;
  g12 << 0.5, 0.9;
  al2 << 1.5, 1.05;
  td2 << 0.01, 0.02;
  const Theorem4Bounds two = theorem4_bounds(d, {lam2, phi2, gd2, td2, dd2}, 0.5, 1.5, g12, al2);
  expect_rel(two.d_w, 0.0225);
  expect_rel(two.d_input, 0.162 + 10.0 / 11.0);
  expect_rel(two.d_i(1), 10.0 / 11.0);
  expect_rel(two.psi1, std::sqrt((0.0225 + 0.162 + 10.0 / 11.0) / 2.0));
  expect_rel(two.c2, b.c2 * 0.1);
  expect_rel(two.c2_i(1), 0.05 / 10.5 * 0.5);
  expect_rel(two.c3_i(1), 0.05 / 10.5);
  EXPECT_THROW(theorem4_bounds(d, {lam, phi, gd, td, dd}, 0.5, 1.5, VectorXd::Constant(1, 0.25), al), InputError);
}

// The rigorous Theorem 4 bound (docs/theory.md, section 5) by hand. Design A (a = 0.25, tau =
// 0.01, gamma2 = 200, lambda_min(Q)/lambda_max(P) = 4, lambda_min(P) = 0.5, delta* = 1.5) with the VI.C
// channel lambda = 0.1, phi = 0.5, gamma_d = 50, tau_d = 0.01: delta_d* = 9 0.5 = 4.5, and at lambda = 4
// (e^{0.04} = 1.0408108) both window factors are 1 - 0.25 1.0408108 = 0.7397973:
//   d_4 = (0.1 2.25/200 + 0.1 20.25/50)/0.7397973 = 0.041625/0.7397973 = 0.0562654,
//   limsup |e| <= sqrt(0.0562654/(4 0.5)) = 0.167728.
// g(l) = l (1 - 0.25 e^{0.01 l}) still grows at l = 4 (g'(4) = 1 - 0.25 e^{0.04} 1.04 = 0.73 > 0) and kappa
// stops at 4, so the best lambda is 4 itself.
TEST(Theorem4Pinned, RigorousBoundByHandAndItsOptimum) {
  const BoundsDesign d = design_a();
  const InputChannels in = InputChannels::constant_lambda(VectorXd::Constant(1, 0.1), VectorXd::Constant(1, 0.5),
                                                          VectorXd::Constant(1, 50.0), 0.01);
  expect_rel(in.delta_star(0), 4.5);
  const RigorousBound at4 = rigorous_bound_at(d, in, 4.0);
  expect_rel(at4.d, 0.041625 / (1.0 - 0.25 * std::exp(0.04)));
  expect_rel(at4.kappa, 4.0);
  EXPECT_NEAR(at4.e_bound, 0.167728, 1e-6);
  const RigorousBound best = rigorous_bound(d, in);
  EXPECT_NEAR(best.lambda, 4.0, 1e-9);
  EXPECT_NEAR(best.e_bound, at4.e_bound, 1e-12);
  for (double l : {0.5, 1.0, 2.0, 3.0, 3.9, 4.5, 10.0})  // the optimum is no worse than any other lambda
    EXPECT_LE(best.e_bound, rigorous_bound_at(d, in, l).e_bound * (1.0 + 1e-12)) << l;
  // inf Psi1 = sqrt((0.1 2.25/(200 0.75) + 0.1 20.25/(50 0.75))/2)
  expect_rel(psi1_infimum(d, in), std::sqrt((0.1 * 2.25 / 150.0 + 0.1 * 20.25 / 37.5) / 2.0));
  // Two channels, lambda = (0.1, 0.5), phi = (0.5, 0), gamma_d = (50, 10), at l = 2: the W part takes
  // lambda_max(Lambda) = 0.5; the second channel's delta_d* = |1 - 2| |1 - 0| = 1 and its window
  // factor is 1 (phi = 0): d_2 = (0.5 2.25/200 + 0.1 20.25/50)/(1 - 0.25 e^{0.02}) + 0.5/10.
  VectorXd l2(2), p2(2), g2(2);
  l2 << 0.1, 0.5;
  p2 << 0.5, 0.0;
  g2 << 50.0, 10.0;
  const InputChannels two = InputChannels::constant_lambda(l2, p2, g2, 0.01);
  expect_rel(two.delta_star(1), 1.0);
  expect_rel(rigorous_bound_at(d, two, 2.0).d,
             (0.5 * 2.25 / 200.0 + 0.1 * 20.25 / 50.0) / (1.0 - 0.25 * std::exp(0.02)) + 0.05);
  // phi^2 e^{lambda tau_d} < 1 bounds lambda: ln(4)/0.01 = 138.6 for both windows here.
  EXPECT_THROW(rigorous_bound_at(d, in, 139.0), InputError);
}

TEST(Theorem4Pinned, WithoutChannelsItIsTheorem1) {
  const BoundsDesign d = design_a();
  const InputChannels none;
  const RigorousBound a = rigorous_bound(d), b = rigorous_bound(d, none);
  EXPECT_NEAR(b.e_bound, a.e_bound, 1e-9 * a.e_bound);
  EXPECT_NEAR(rigorous_bound_at(d, none, 2.0).e_bound, rigorous_bound_at(d, 2.0).e_bound, 1e-15);
  expect_rel(psi1_infimum(d, none), psi1_infimum(d));
}

}  // namespace
}  // namespace dfmrac
