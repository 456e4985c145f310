// Identities that hold inside the kernel along a run, read from its state at every grid point.
//
// The Q row (docs/theory.md section 5, E15). Its filtered signals over the window [t - t_d, t] are
//   q(t) = int sigma,   c(t) = B^+ [e(t) - e(t - t_d) - Am int e] + int u_ad,   u_ad = W_hat' sigma.
// With matched uncertainty, Lambda = I and u = u_n - W_hat' sigma, the error obeys
//   e' = Am e + B (W' sigma - u_ad),
// so integrating over the window and applying B^+ (B of full column rank) gives c(t) = W' q(t)
// whenever W is constant over the window: c is the measured image of q through the true weights,
// which is what the row's term -k q (W_hat' q - c)' pulls W_hat towards. VI.B has constant
// weights W = [1, 5, 0]'. A wrong reconstruction (a missing term, a sign, the window misread) breaks
// the identity by the size of that term, checked below to be far above the tolerance.
//
// The composite row (docs/theory.md section 5). Its filters v_f' = lambda_f (v - v_f) of v = x, u
// and sigma make xi = lambda_f (x - x_f) - A x_f - B u_f - B W' sigma_f obey xi' = -lambda_f xi for a
// constant W (the plant's rate, filtered), and RK4 keeps that linear relation exactly, so from
// x(0) = 0 and zero filters c = B^+ [lambda_f (x - x_f) - A x_f] - u_f equals W' sigma_f to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/sim/kernel.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

constexpr int D = Eigen::Dynamic;
using K = detail::Kernel<D, D, D, D, D>;

struct QRowRun {
  double worst = 0.0;    // max_k |c_k - W' q_k| / max(1, |W' q_k|) over t_k >= t_d
  double max_wq = 0.0;   // max |W' q|: the identity is not checked on zeros
  double max_de = 0.0;   // max |B^+ (e(t) - e(t - t_d))|: the delayed error matters
  double max_uad = 0.0;  // max |int u_ad|: the adaptive term matters
  long checked = 0;
};

QRowRun run_q_row(const Problem& p) {
  const K::Model md(p);
  K::State st(md, p);
  K::start(md, st);
  const Eigen::MatrixXd bplus = p.B.completeOrthogonalDecomposition().pseudoInverse();
  const int s = p.s(), n = p.n(), m = p.m();
  const long window = p.window_steps();
  QRowRun out;
  for (long k = 0; k < p.steps(); ++k) {
    EXPECT_TRUE(K::step(md, st)) << "the run stopped at step " << k;
    if (st.k < window) continue;
    // st holds the grid point's q, c and the window's delayed entries; W(t) = W0 w(t).
    const double t = static_cast<double>(st.k) * p.run.step_s;
    const Eigen::VectorXd wq = (p.W0 * p.w_signal(t)).transpose() * st.q;
    out.worst = std::max(out.worst, (st.c - wq).norm() / std::max(1.0, wq.norm()));
    out.max_wq = std::max(out.max_wq, wq.norm());
    out.max_de = std::max(out.max_de, (bplus * (st.e - st.win_read.segment(s + n + m + s * m, n))).norm());
    out.max_uad = std::max(out.max_uad, (st.z.win.segment(s + n, m) - st.win_read.segment(s + n, m)).norm());
    ++out.checked;
  }
  return out;
}

TEST(QRow, CEqualsTheTrueWeightsTimesQAlongAConstantWeightRun) {
  for (const char* window : {"0.05", "0.2"}) {
    const Problem p = test::load("vi_b.toml", {"law.dfmrac.modification=q", "law.dfmrac.kappa=0.5",
                                               std::string("law.dfmrac.window_s=") + window});
    const QRowRun r = run_q_row(p);
    SCOPED_TRACE(std::string("window_s = ") + window);
    EXPECT_EQ(r.checked, p.steps() - p.window_steps() + 1);
    EXPECT_LT(r.worst, 1e-11);  // 1.0e-13 and 3.2e-13 measured: rounding
    // Each term of c is far larger than the tolerance, so dropping any one fails the check.
    EXPECT_GT(r.max_wq, 0.05);
    EXPECT_GT(r.max_de, 1e-3);
    EXPECT_GT(r.max_uad, 0.05);
  }
}

TEST(QRow, TheIdentityFailsWhenTheTrueWeightsChangeWithinTheWindow) {
  // With W(t) = W0 w(t) a square wave the identity holds only while W is constant over the whole
  // window: here the check is expected to fail, so it is not vacuous.
  const Problem p =
      test::load("vi_b.toml", {"law.dfmrac.modification=q", "law.dfmrac.kappa=0.5", "law.dfmrac.window_s=0.2",
                               "uncertainty.signal={kind=\"square\", amplitude=1.0, period_s=2.0}"});
  EXPECT_GT(run_q_row(p).worst, 1e-3);
}

struct CompositeRun {
  double identity = 0.0;  // max_k |c_k - W' sigma_f,k| / max(1, |W' sigma_f,k|)
  double solve = 0.0;     // max_k of the residual of W_hat = R - k gamma2 sigma_f (W_hat' sigma_f - c)'
  double max_wsf = 0.0, max_what = 0.0;
};

CompositeRun run_composite(const Problem& p) {
  const K::Model md(p);
  K::State st(md, p);
  K::start(md, st);
  const int N = p.tau_steps();
  const double k = p.law.kappa, g = p.law.gamma2(0);
  const Eigen::MatrixXd PB = p.P * p.B;
  std::vector<Eigen::MatrixXd> what(1, st.what);
  CompositeRun out;
  for (long i = 0; i < p.steps(); ++i) {
    EXPECT_TRUE(K::step(md, st)) << "the run stopped at step " << i;
    what.push_back(st.what);
    const double t = static_cast<double>(st.k) * p.run.step_s;
    const Eigen::VectorXd wsf = (p.W0 * p.w_signal(t)).transpose() * st.q;
    out.identity = std::max(out.identity, (st.c - wsf).norm() / std::max(1.0, wsf.norm()));
    out.max_wsf = std::max(out.max_wsf, wsf.norm());
    out.max_what = std::max(out.max_what, st.what.norm());
    if (st.k < N) continue;
    Eigen::VectorXd sigma(p.s());
    p.basis.eval(st.z.x, sigma);
    const Eigen::MatrixXd R =
        p.law.omega1 * what[static_cast<std::size_t>(st.k - N)] + g * sigma * (PB.transpose() * st.e).transpose();
    const Eigen::MatrixXd rhs = R - k * g * st.q * (st.what.transpose() * st.q - st.c).transpose();
    out.solve = std::max(out.solve, (st.what - rhs).norm() / std::max(1.0, st.what.norm()));
  }
  return out;
}

// W = [1, 5, 2]' so that every entry of sigma_f = [1, x, x_i]_f enters W' sigma_f.
const std::vector<std::string> kComposite = {"law.dfmrac.modification=composite", "law.dfmrac.kappa=0.1",
                                             "law.dfmrac.filter_rad_s=10.0",
                                             "uncertainty.weights=[[1.0], [5.0], [2.0]]", "run.duration_s=10.0"};

TEST(CompositeRow, ThePredictorGivesTheTrueWeightsTimesTheFilteredRegressor) {
  for (const char* omega1 : {"0.5", "1.0"}) {
    std::vector<std::string> sets = kComposite;
    sets.push_back(std::string("law.dfmrac.omega1=") + omega1);
    const CompositeRun r = run_composite(test::load("vi_b.toml", sets));
    SCOPED_TRACE(std::string("omega1 = ") + omega1);
    EXPECT_LT(r.identity, 1e-11);
    EXPECT_LT(r.solve, 1e-10);  // the kernel's W_hat solves the row's implicit equation (1.4e-12 measured)
    EXPECT_GT(r.max_wsf, 0.5);
    EXPECT_GT(r.max_what, 0.5);
  }
}

// With a reference feed-through that reaches the input space (B^+ Br != 0; VI.B's Br = [0; 1] does
// not), the predictor must subtract Br r_f: without it c is off by B^+ Br r_f, of the size of r.
TEST(CompositeRow, ThePredictorSubtractsTheFilteredReferenceFeedThrough) {
  std::vector<std::string> sets = kComposite;
  sets.push_back("plant.Br=[[0.5], [1.0]]");
  const Problem p = test::load("vi_b.toml", sets);
  ASSERT_GT((p.B.completeOrthogonalDecomposition().pseudoInverse() * p.Br).norm(), 0.4);
  const CompositeRun r = run_composite(p);
  EXPECT_LT(r.identity, 1e-11);
  EXPECT_GT(r.max_wsf, 0.5);
}

TEST(CompositeRow, ThePredictorIdentityFailsForATimeVaryingWeightOrAnInitialState) {
  std::vector<std::string> square = kComposite;
  square.push_back("uncertainty.signal={kind=\"square\", amplitude=1.0, period_s=2.0}");
  EXPECT_GT(run_composite(test::load("vi_b.toml", square)).identity, 1e-3);
  // xi(0) = lambda_f x(0) decays as exp(-lambda_f t): the identity is off by B^+ xi(t) at first.
  std::vector<std::string> start = kComposite;
  start.push_back("plant.x0=[0.5, 0.0]");
  start.push_back("reference.xm0=[0.5, 0.0]");
  EXPECT_GT(run_composite(test::load("vi_b.toml", start)).identity, 1.0);
}

// Why the row exists (Lavretsky's composite adaptation): with the integrator Omega1 = I the
// prediction error drives W_hat to W; the original row only to the projection of W on sigma.
TEST(CompositeRow, WithTheIntegratorTheEstimateConvergesToW) {
  auto rel = [](const std::string& kappa) {
    const SimulationResult r = simulate(test::load(
        "vi_b.toml", {"law.dfmrac.omega1=1.0", "law.dfmrac.modification=composite", "law.dfmrac.kappa=" + kappa,
                      "law.dfmrac.filter_rad_s=10.0", "run.tail_start_s=10.0"}));
    EXPECT_TRUE(r.completed());
    return r.metrics.rms_w_tilde_tail / r.metrics.rms_w_tail;
  };
  EXPECT_GT(rel("0.0"), 0.9);
  EXPECT_LT(rel("0.1"), 0.02);
}

// A matrix Omega1 with distinct entries, pinned against a second run of the same system (issue 37):
// relabelling the basis (uncertainty.states [2, 1] for [1, 2], with W0's rows and Omega1's diagonal
// permuted alike) is the same closed loop, so x and u agree to rounding. A kernel that took Omega1 as
// the scalar omega1(0, 0) would use 0.3 in one run and 0.8 in the other.
TEST(KernelIdentities, RelabellingTheBasisWithItsMatrixOmega1IsTheSameRun) {
  const std::string plant =
      "[plant]\nA = [[-1.0, 0.2], [0.0, -1.5]]\nB = [[1.0, 0.0], [0.0, 1.0]]\n[uncertainty]\nbasis = \"linear\"\n"
      "signal = {kind = \"square\", amplitude = 1.0, period_s = 3.0}\n[reference]\nAm = [[-2.0, 0.0], [0.0, -3.0]]\n"
      "Bm = [[2.0, 0.0], [0.0, 3.0]]\nsignals = [{kind = \"square\", amplitude = 1.0, period_s = 4.0}, "
      "{kind = \"sine\", amplitude = 0.5, freq_rad_s = 2.0}]\n[law]\nkind = \"dfmrac\"\nQ = [[2.0, 0.0], [0.0, 1.0]]\n"
      "[law.dfmrac]\ngamma2 = 100.0\ntau_s = 0.01\n[run]\nduration_s = 6.0\nstep_s = 1e-3\n";
  const SimulationResult a =
      simulate(parse_scenario(plant, "<a>",
                              {"uncertainty.states=[1, 2]", "uncertainty.weights=[[0.8, -0.3], [0.4, 0.6]]",
                               "law.dfmrac.omega1=[[0.3, 0.0], [0.0, 0.8]]"}));
  const SimulationResult b =
      simulate(parse_scenario(plant, "<b>",
                              {"uncertainty.states=[2, 1]", "uncertainty.weights=[[0.4, 0.6], [0.8, -0.3]]",
                               "law.dfmrac.omega1=[[0.8, 0.0], [0.0, 0.3]]"}));
  ASSERT_TRUE(a.completed() && b.completed());
  EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-12 * a.x.cwiseAbs().maxCoeff());
  EXPECT_LT((a.u - b.u).cwiseAbs().maxCoeff(), 1e-12 * a.u.cwiseAbs().maxCoeff());
  // And Omega1's entries matter: both 0.3 is another run.
  const SimulationResult c =
      simulate(parse_scenario(plant, "<c>",
                              {"uncertainty.states=[1, 2]", "uncertainty.weights=[[0.8, -0.3], [0.4, 0.6]]",
                               "law.dfmrac.omega1=[[0.3, 0.0], [0.0, 0.3]]"}));
  EXPECT_GT((a.x - c.x).cwiseAbs().maxCoeff(), 1e-4);
}

}  // namespace
}  // namespace dfmrac
