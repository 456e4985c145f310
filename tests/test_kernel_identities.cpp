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
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dfmrac/kernel.hpp"
#include "test_util.hpp"

namespace dfmrac {
namespace {

constexpr int D = Eigen::Dynamic;
using K = detail::Kernel<D, D, D, D, D>;

struct QRowRun {
  double worst = 0.0;      // max_k |c_k - W' q_k| / max(1, |W' q_k|) over t_k >= t_d
  double max_wq = 0.0;     // max |W' q|: the identity is not checked on zeros
  double max_de = 0.0;     // max |B^+ (e(t) - e(t - t_d))|: the delayed error matters
  double max_uad = 0.0;    // max |int u_ad|: the adaptive term matters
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
  const Problem p = test::load("vi_b.toml", {"law.dfmrac.modification=q", "law.dfmrac.kappa=0.5",
                                             "law.dfmrac.window_s=0.2",
                                             "uncertainty.signal={kind=\"square\", amplitude=1.0, period_s=2.0}"});
  EXPECT_GT(run_q_row(p).worst, 1e-3);
}

}  // namespace
}  // namespace dfmrac
