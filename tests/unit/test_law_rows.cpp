// Every weight law pinned by hand-checked numbers, at a state where every term is non-zero
// (Omega1 neither 0 nor I and not a multiple of I, gamma2 not 1, two columns with different gains).
//
// 1. The row solves of laws.hpp against values worked out by hand in the comments.
// 2. The kernel against eq. (19) at every grid point of a VI.B run (s = 3, the dynamic kernel):
//    W_hat(t_k) = Omega1 W_hat(t_k - tau) + [sigma e'PB + M] Gamma2 holds exactly at the grid
//    points, where the delayed value is a stored one. This is how the general-matrix Omega1 path
//    and the e row's |e| are checked inside the simulator.
#include <gtest/gtest.h>

#include <cmath>

#include "dfmrac/basis.hpp"
#include "dfmrac/sim/laws.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

using Eigen::Matrix2d;
using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::VectorXd;

// The common data: s = 2 basis functions, m = 2 channels.
//   Omega1 = [0.5 0.25; 0 0.5], W_d = [2 1; 4 -2], sigma = [1; -2], B'Pe = [3; -1], gamma2 = [0.5; 2]
//   Omega1 W_d = [0.5*2 + 0.25*4, 0.5*1 + 0.25*(-2); 0.5*4, 0.5*(-2)] = [2 0; 2 -1]
//   B'Pe o gamma2 = [1.5; -2];  sigma (B'Pe o gamma2)' = [1.5 -2; -3 4]
//   R = [3.5 -2; -1 3]
struct Row {
  Matrix2d omega1 = (Matrix2d() << 0.5, 0.25, 0.0, 0.5).finished();
  Matrix2d wd = (Matrix2d() << 2.0, 1.0, 4.0, -2.0).finished();
  Vector2d sigma{1.0, -2.0};
  Vector2d pbe{3.0, -1.0};
  Vector2d gamma2{0.5, 2.0};
  Matrix2d R = (Matrix2d() << 3.5, -2.0, -1.0, 3.0).finished();
};

void expect_near(const Matrix2d& got, const Matrix2d& want) {
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-14) << "got\n" << got << "\nwant\n" << want;
}

TEST(LawRows, OriginalWithAFullOmega1) {
  const Row d;
  Matrix2d w;
  laws::dfmrac_original(d.omega1, d.wd, d.sigma, d.pbe, d.gamma2, w);
  expect_near(w, d.R);
}

TEST(LawRows, SigmaModification) {
  // k = 0.25: column 0 divided by 1 + 0.25*0.5 = 1.125, column 1 by 1 + 0.25*2 = 1.5.
  const Row d;
  Matrix2d w = d.R;
  laws::solve_scalar_leak(w, 0.25, d.gamma2);
  expect_near(w, (Matrix2d() << 3.5 / 1.125, -2.0 / 1.5, -1.0 / 1.125, 3.0 / 1.5).finished());
}

TEST(LawRows, AlrWithASigmoidJacobian) {
  // Bipolar sigmoid at v = ln 4: (1 - 1/4) / (1 + 1/4) = 0.6, and (d g / dv)^2 = ((1 - 0.36)/2)^2 = 0.1024.
  Basis b;
  b.kind = Basis::Kind::kSigmoid;
  b.states = {1};
  Vector2d x{7.0, std::log(4.0)}, sigma, sdiag;
  b.eval(x, sigma);
  b.jacobian_gram_diagonal(sigma, sdiag);
  EXPECT_NEAR(sigma(0), 1.0, 0.0);
  EXPECT_NEAR(sigma(1), 0.6, 1e-15);
  EXPECT_NEAR(sdiag(0), 0.0, 0.0);
  EXPECT_NEAR(sdiag(1), 0.1024, 1e-15);
  // k = 0.5: W_ij = R_ij / (1 + k g_j S_ii); row 0 (the bias, S = 0) unchanged,
  // row 1: -1 / (1 + 0.5*0.5*0.1024) = -1 / 1.0256,  3 / (1 + 0.5*2*0.1024) = 3 / 1.1024.
  const Row d;
  Matrix2d w = d.R;
  laws::solve_alr(w, sdiag, 0.5, d.gamma2);
  expect_near(w, (Matrix2d() << 3.5, -2.0, -1.0 / 1.0256, 3.0 / 1.1024).finished());
}

TEST(LawRows, Optimal) {
  // M0 = [-1 0.5; 0 -2], k = 0.1, |sigma|^2 = 5, so k |sigma|^2 = 0.5 and M0 Gamma2 = [-0.5 1; 0 -4].
  // z = sigma'R (I - 0.5 M0 Gamma2)^-1 = [5.5 -8] [1.25 -0.5; 0 3]^-1 = [5.5 -8] [0.8 2/15; 0 1/3]
  //   = [4.4, 11/15 - 40/15] = [4.4, -29/15];  z M0 Gamma2 = [-2.2, 4.4 + 116/15] = [-2.2, 182/15]
  // W = R + k sigma z M0 Gamma2 = R + [-0.22 18.2/15; 0.44 -36.4/15] = [3.28 -59/75; -0.56 43/75]
  const Row d;
  const Matrix2d M0 = (Matrix2d() << -1.0, 0.5, 0.0, -2.0).finished();
  Matrix2d w = d.R, mm;
  Eigen::PartialPivLU<Matrix2d> lu(2);
  Vector2d z, zt;
  laws::solve_optimal(w, d.sigma, M0, 0.1, d.gamma2, lu, mm, z, zt);
  expect_near(w, (Matrix2d() << 3.28, -59.0 / 75.0, -0.56, 43.0 / 75.0).finished());
}

TEST(LawRows, Q) {
  // q = [1; 2] (|q|^2 = 5), c = [2; -1], k = 0.2, so a_j = k g_j = [0.1; 0.4].
  // Column 0: b = R_:0 + 0.1*2 q = [3.7; -0.6], q'b = 2.5, W_:0 = b - 0.1*2.5/(1 + 0.5) q = b - q/6.
  // Column 1: b = R_:1 + 0.4*(-1) q = [-2.4; 2.2], q'b = 2, W_:1 = b - 0.4*2/(1 + 2) q = [-8/3; 5/3].
  const Row d;
  Matrix2d w = d.R;
  laws::solve_q(w, Vector2d(1.0, 2.0), Vector2d(2.0, -1.0), 0.2, d.gamma2);
  expect_near(w, (Matrix2d() << 3.7 - 1.0 / 6.0, -8.0 / 3.0, -0.6 - 1.0 / 3.0, 5.0 / 3.0).finished());
}

TEST(LawRows, MracRateWithLeakage) {
  // dW = diag(gamma) (sigma (B'Pe)' - leak W), gamma = [2; 3], leak = 0.5, W = W_d:
  // sigma (B'Pe)' = [3 -1; -6 2], minus 0.5 W = [2 -1.5; -8 3], rows scaled: [4 -3; -24 9].
  const Row d;
  Matrix2d dw;
  laws::mrac_rate(Vector2d(2.0, 3.0), d.sigma, d.pbe, 0.5, d.wd, dw);
  expect_near(dw, (Matrix2d() << 4.0, -3.0, -24.0, 9.0).finished());
}

// --- The kernel against eq. (19) at every grid point -------------------------------------------

struct GridCheck {
  double worst = 0.0;  // max over grid points of |W_k - expected_k| / max(1, |W_k|)
  double moved = 0.0;  // max |W_hat|: the check is not on zeros
};

// expected(k) gets R_k and the grid point's e_k; it applies the row's solve.
template <class Solve>
GridCheck check_grid(const Problem& p, Solve solve) {
  const SimulationResult res = simulate_every_step(p);
  EXPECT_TRUE(res.completed()) << res.message;
  const int s = p.s(), m = p.m(), N = p.tau_steps();
  const MatrixXd PB = p.P * p.B;
  GridCheck g;
  for (Eigen::Index k = N; k < static_cast<Eigen::Index>(res.t.size()); ++k) {
    const VectorXd x = res.x.row(k).transpose(), e = x - res.xm.row(k).transpose();
    VectorXd sigma(s);
    p.basis.eval(x, sigma);
    const MatrixXd wd = Eigen::Map<const MatrixXd>(res.w_hat.row(k - N).eval().data(), s, m);
    const MatrixXd w = Eigen::Map<const MatrixXd>(res.w_hat.row(k).eval().data(), s, m);
    MatrixXd R = p.law.omega1 * wd + sigma * (PB.transpose() * e).cwiseProduct(p.law.gamma2).transpose();
    solve(R, sigma, e);
    g.worst = std::max(g.worst, (w - R).cwiseAbs().maxCoeff() / std::max(1.0, w.cwiseAbs().maxCoeff()));
    g.moved = std::max(g.moved, w.cwiseAbs().maxCoeff());
  }
  return g;
}

Problem vi_b_with(const std::vector<std::string>& sets) {
  std::vector<std::string> all = {"run.duration_s=6", "law.dfmrac.tau_s=0.02"};
  all.insert(all.end(), sets.begin(), sets.end());
  Problem p = test::load("vi_b.toml", all);
  // A full Omega1 (||.||_2 < 1, not a multiple of I): the kernel's general-matrix path.
  p.law.omega1 = (MatrixXd(3, 3) << 0.5, 0.2, 0.0, -0.1, 0.6, 0.1, 0.0, 0.3, 0.4).finished();
  p.validate();
  return p;
}

TEST(LawRows, KernelFollowsEq19WithAFullOmega1AtEveryGridPoint) {
  const GridCheck g = check_grid(vi_b_with({}), [](MatrixXd&, const VectorXd&, const VectorXd&) {});
  EXPECT_LT(g.worst, 1e-12);
  EXPECT_GT(g.moved, 0.5);
}

TEST(LawRows, KernelSigmaAndERowsAtEveryGridPoint) {
  const double k = 0.003;
  const GridCheck gs = check_grid(vi_b_with({"law.dfmrac.modification=sigma", "law.dfmrac.kappa=0.003"}),
                                  [&](MatrixXd& R, const VectorXd&, const VectorXd&) { R /= 1.0 + k * 200.0; });
  EXPECT_LT(gs.worst, 1e-12);
  EXPECT_GT(gs.moved, 0.5);
  const GridCheck ge =
      check_grid(vi_b_with({"law.dfmrac.modification=e", "law.dfmrac.kappa=0.03"}),
                 [&](MatrixXd& R, const VectorXd&, const VectorXd& e) { R /= 1.0 + 0.03 * e.norm() * 200.0; });
  EXPECT_LT(ge.worst, 1e-12);
  EXPECT_GT(ge.moved, 0.5);
}

// Remark 9's projection after the e row's solve: W_hat = R / (1 + k |e| gamma2), then scaled back
// onto |W_hat|_F <= 2 where it is outside (VI.B's W_hat reaches 5 without it).
TEST(LawRows, KernelERowWithTheProjectionAtEveryGridPoint) {
  const GridCheck g =
      check_grid(vi_b_with({"law.dfmrac.modification=e", "law.dfmrac.kappa=0.03", "law.dfmrac.projection_radius=2.0"}),
                 [&](MatrixXd& R, const VectorXd&, const VectorXd& e) {
                   R /= 1.0 + 0.03 * e.norm() * 200.0;
                   if (R.norm() > 2.0) R *= 2.0 / R.norm();
                 });
  EXPECT_LT(g.worst, 1e-12);
  EXPECT_GT(g.moved, 1.9);
  EXPECT_LE(g.moved, 2.0 + 1e-12);
  EXPECT_GT(check_grid(vi_b_with({"law.dfmrac.modification=e", "law.dfmrac.kappa=0.03"}),
                       [](MatrixXd&, const VectorXd&, const VectorXd&) {})
                .moved,
            3.0);
}

TEST(LawRows, KernelAlrAndOptimalRowsAtEveryGridPoint) {
  // bias_linear: S = diag(0, 1, 1), so the bias row is not leaked and the others are.
  const GridCheck ga =
      check_grid(vi_b_with({"law.dfmrac.modification=alr", "law.dfmrac.kappa=0.004"}),
                 [](MatrixXd& R, const VectorXd&, const VectorXd&) { R.bottomRows(2) /= 1.0 + 0.004 * 200.0; });
  EXPECT_LT(ga.worst, 1e-12);
  EXPECT_GT(ga.moved, 0.5);
  const Problem po = vi_b_with({"law.dfmrac.modification=optimal", "law.dfmrac.kappa=0.002"});
  // m = 1: M0 = B'P Am^-1 B is a scalar; z = sigma'W = sigma'R / (1 - k |sigma|^2 M0 gamma2) and
  // W = R + k gamma2 M0 sigma z (docs/theory.md section 7).
  const double m0 = (po.B.transpose() * po.P * po.Am.inverse() * po.B)(0, 0);
  EXPECT_LT(m0, 0.0);
  const GridCheck go = check_grid(po, [&](MatrixXd& R, const VectorXd& sigma, const VectorXd&) {
    const double z = sigma.dot(R.col(0)) / (1.0 - 0.002 * sigma.squaredNorm() * m0 * 200.0);
    R.col(0) += 0.002 * 200.0 * m0 * z * sigma;
  });
  EXPECT_LT(go.worst, 1e-12);
  EXPECT_GT(go.moved, 0.5);
}

}  // namespace
}  // namespace dfmrac
