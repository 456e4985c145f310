// The weight laws: each Table 1 implicit solve satisfies its defining equation, and Remark 3:
// DF-MRAC with Omega1 = I, gamma2 = Gamma h, tau = h is right-endpoint Euler MRAC, exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "dfmrac/basis.hpp"
#include "dfmrac/sim/history.hpp"
#include "dfmrac/sim/laws.hpp"
#include "support/matchers.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Data {
  MatrixXd R;
  VectorXd sigma, gamma2, q, c;
  MatrixXd M0;
  double k = 0.7;
};

Data random_data(int s, int m, unsigned seed) {
  std::mt19937 g(seed);
  Data d;
  d.R = test::uniform_matrix(s, m, g);
  d.sigma = test::uniform_vector(s, g);
  d.gamma2 = test::uniform_vector(m, g).cwiseAbs().array() + 0.5;
  d.q = test::uniform_vector(s, g);
  d.c = test::uniform_vector(m, g);
  // M0 = B' P Am^{-1} B for a random stable Am: its symmetric part is negative definite.
  const int n = m + 1;
  MatrixXd Am = test::uniform_matrix(n, n, g) - 3.0 * MatrixXd::Identity(n, n);
  const MatrixXd B = test::uniform_matrix(n, m, g);
  // Solve Am' P + P Am = -I by fixed-point-free Kronecker form.
  MatrixXd K(n * n, n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      K.block(i * n, j * n, n, n) = (i == j ? 1.0 : 0.0) * Am.transpose() + Am(j, i) * MatrixXd::Identity(n, n);
  VectorXd rhs = -Eigen::Map<const VectorXd>(MatrixXd::Identity(n, n).eval().data(), n * n);
  VectorXd v = K.partialPivLu().solve(rhs);
  const MatrixXd P = Eigen::Map<MatrixXd>(v.data(), n, n);
  d.M0 = B.transpose() * P * Am.inverse() * B;
  return d;
}

TEST(ImplicitSolve, SigmaAndE) {
  const Data d = random_data(4, 3, 1);
  MatrixXd W = d.R;
  laws::solve_scalar_leak(W, d.k, d.gamma2);
  // W = R + (-k W) Gamma2
  EXPECT_TRUE(test::MatrixNear(W, d.R - d.k * W * d.gamma2.asDiagonal(), 1e-14));
}

TEST(ImplicitSolve, AlrWithTheSigmoidBasisJacobian) {
  const Data d = random_data(4, 3, 2);
  Basis b;
  b.kind = Basis::Kind::kSigmoid;
  b.states = {0, 2, 4};
  std::mt19937 g(12);
  const VectorXd x = test::uniform_vector(5, g) * 3.0;
  MatrixXd J(4, 5);
  b.jacobian(x, J);
  const MatrixXd S = J * J.transpose();  // the full sigma_x sigma_x'
  VectorXd sd(4), sig(4);
  b.eval(x, sig);
  b.jacobian_gram_diagonal(sig, sd);
  EXPECT_TRUE(test::MatrixNear(MatrixXd(sd.asDiagonal()), S, 1e-15));  // it is diagonal
  EXPECT_LE(sd.maxCoeff(), 0.25);                                      // s* = 1/4 (Remark 10)
  MatrixXd W = d.R;
  laws::solve_alr(W, sd, d.k, d.gamma2);
  EXPECT_TRUE(test::MatrixNear(W, d.R - d.k * S * W * d.gamma2.asDiagonal(), 1e-14));
}

TEST(ImplicitSolve, Optimal) {
  const Data d = random_data(4, 2, 3);
  MatrixXd W = d.R, mm(2, 2);
  VectorXd z(2), zt(2);
  Eigen::PartialPivLU<MatrixXd> lu(2);
  laws::solve_optimal(W, d.sigma, d.M0, d.k, d.gamma2, lu, mm, z, zt);
  const MatrixXd M = d.k * d.sigma * d.sigma.transpose() * W * d.M0;
  EXPECT_TRUE(test::MatrixNear(W, d.R + M * d.gamma2.asDiagonal(), 1e-13));
}

TEST(ImplicitSolve, Q) {
  const Data d = random_data(6, 3, 4);
  MatrixXd W = d.R;
  laws::solve_q(W, d.q, d.c, d.k, d.gamma2);
  const MatrixXd M = -d.k * d.q * (W.transpose() * d.q - d.c).transpose();
  EXPECT_TRUE(test::MatrixNear(W, d.R + M * d.gamma2.asDiagonal(), 1e-13));
}

// A sampled-data loop: scalar plant x' = -x + (u + w x) advanced by forward Euler with u held,
// reference model xm' = -2 xm + 2 r, P = 0.5, PB = 0.5, sigma = x.
struct Loop {
  double x = 0.0, xm = 0.0;
  void advance(double h, double r, double w_hat, double w_true) {
    const double u = -x + 2.0 * r - w_hat * x;
    const double dx = -x + (u + w_true * x), dxm = -2.0 * xm + 2.0 * r;
    x += h * dx;
    xm += h * dxm;
  }
};

TEST(Remark3, DfmracWithUnitOmegaIsRightEndpointEulerMracExactly) {
  // Powers of two make gamma2 = Gamma h exact, so the sequences must agree to the last bit.
  const double h = 1.0 / 1024.0, Gamma = 128.0, gamma2 = Gamma * h;
  Eigen::Matrix<double, 1, 1> omega1, sigma, pbe, g2, w_mrac, w_df, wd, rate;
  omega1 << 1.0;
  g2 << gamma2;
  const Eigen::Matrix<double, 1, 1> gam = Eigen::Matrix<double, 1, 1>::Constant(Gamma);
  const double zero = 0.0;
  DelayLine line(1, 1, &zero);
  Loop a, b;
  w_mrac.setZero();
  w_df.setZero();
  line.push(w_df.data());
  for (int k = 1; k <= 8192; ++k) {
    const double t = (k - 1) * h, r = std::sin(t) > 0 ? 1.0 : -1.0, wt = std::cos(3 * t);
    a.advance(h, r, w_mrac(0), wt);
    b.advance(h, r, w_df(0), wt);
    // MRAC (7), right-endpoint Euler: W_{k} = W_{k-1} + h Gamma sigma(x_k) e_k P B
    sigma << a.x;
    pbe << 0.5 * (a.x - a.xm);
    laws::mrac_rate(gam, sigma, pbe, 0.0, w_mrac, rate);
    w_mrac += h * rate;
    // DF-MRAC (19)-(21) with the library's delay line
    sigma << b.x;
    pbe << 0.5 * (b.x - b.xm);
    line.read(1.0, wd.data());
    laws::dfmrac_original(omega1, wd, sigma, pbe, g2, w_df);
    line.push(w_df.data());
    ASSERT_EQ(w_df(0), w_mrac(0)) << "k = " << k;
    ASSERT_EQ(b.x, a.x) << "k = " << k;
  }
  EXPECT_GT(std::fabs(w_df(0)), 1e-3);  // the weights did move
}

TEST(Remark3, DelayOfNStepsIsNInterleavedIntegratorsWithGainGamma2OverTau) {
  // With tau = N h and Omega1 = I, W_k = W_{k-N} + gamma2 G_k = W_{k-N} + tau (gamma2/tau) G_k.
  const int N = 5;
  const double gamma2 = 0.3, tau = N * 1e-3;
  Eigen::Matrix<double, 1, 1> omega1, sigma, pbe, g2, w, wd;
  omega1 << 1.0;
  g2 << gamma2;
  const double zero = 0.0;
  DelayLine line(N, 1, &zero);
  line.push(&zero);
  std::vector<double> hist = {0.0};
  for (int k = 1; k < 200; ++k) {
    const double G = std::sin(0.1 * k) * 0.5;  // a regressor sequence sigma e' P B
    sigma << std::sin(0.1 * k);
    pbe << 0.5;
    line.read(1.0, wd.data());
    laws::dfmrac_original(omega1, wd, sigma, pbe, g2, w);
    line.push(w.data());
    const double prev = k - N >= 0 ? hist[static_cast<std::size_t>(k - N)] : 0.0;
    hist.push_back(prev + tau * (gamma2 / tau) * G);
    EXPECT_NEAR(w(0), hist.back(), 1e-15) << "k = " << k;
  }
}

}  // namespace
}  // namespace dfmrac
