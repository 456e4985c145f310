// Remarks 3, 6 and 7 of the paper tested gain-matched on VI.B (constant W = [1, 5, 0]', sigma =
// [1, x, x_i], a PI nominal controller): DF-MRAC with Omega1 = I is the delayed form of MRAC at
// Gamma = gamma2 / tau (docs/theory.md section 1), and each claim is checked at that matched gain.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

using Sets = std::vector<std::string>;

SimulationResult run_b(Sets sets) {
  const SimulationResult r = simulate(test::load("vi_b.toml", sets));
  EXPECT_TRUE(r.completed()) << r.message;
  return r;
}

// W(t) = W(t - tau) + gamma2 f(t) sums f over the points t - k tau: a Riemann sum of MRAC's
// (gamma2 / tau) int f, whose error is O(tau) at fixed Gamma = gamma2 / tau. The gap to MRAC halves
// with tau (first order), so DF-MRAC with Omega1 = I is MRAC's integrator, not another law.
TEST(Remark3, DfmracWithOmega1IdentityConvergesToMracAtFirstOrderInTau) {
  const Sets common = {"run.duration_s=10.0", "run.step_s=1e-4", "run.record_every_s=0.01"};
  Sets mrac = common;
  mrac.insert(mrac.end(), {"law.kind=\"mrac\"", "law.mrac.gamma=200.0"});
  const SimulationResult ref = run_b(mrac);
  std::vector<double> gap;
  for (const double tau : {0.02, 0.01, 0.005}) {
    Sets df = common;
    df.insert(df.end(), {"law.dfmrac.omega1=1.0", "law.dfmrac.tau_s=" + std::to_string(tau),
                         "law.dfmrac.gamma2=" + std::to_string(200.0 * tau)});
    const SimulationResult r = run_b(df);
    ASSERT_EQ(r.x.rows(), ref.x.rows());
    gap.push_back((r.x - ref.x).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(gap[0], 0.01);  // the gap is real at tau = 20 ms, not round-off
  for (std::size_t i = 1; i < gap.size(); ++i) {
    EXPECT_GT(gap[i - 1] / gap[i], 1.7) << "tau halved, step " << i;
    EXPECT_LT(gap[i - 1] / gap[i], 2.3) << "tau halved, step " << i;
  }
}

// Remark 7 attributes MRAC's slow first transient (Fig. 11, Gamma = 20 and 200) to its integrator.
// Gain-matched it is the gain: over the slow part of the first phase (max |e| on [2.5, 5] s), MRAC
// at Gamma = gamma2 / tau = 2e4 is 30 times better than at 20, and the integrating DF-MRAC
// (Omega1 = I) beats the paper's Omega1 = 0.5 by two orders of magnitude.
TEST(Remark7, TheSlowTransientIsTheGainNotTheIntegrator) {
  const Sets phase = {"run.duration_s=5.0", "run.tail_start_s=2.5"};
  auto slow = [&](Sets sets) {
    sets.insert(sets.end(), phase.begin(), phase.end());
    return run_b(sets).metrics.max_e_tail;
  };
  const double mrac20 = slow({"law.kind=\"mrac\"", "law.mrac.gamma=20.0", "run.step_s=1e-4"});
  const double mrac2e4 = slow({"law.kind=\"mrac\"", "law.mrac.gamma=20000.0", "run.step_s=1e-4"});
  const double df_half = slow({"law.dfmrac.omega1=0.5"});
  const double df_integrator = slow({"law.dfmrac.omega1=1.0"});
  EXPECT_GT(mrac20, 0.2);  // Fig. 11's slow error is there at the paper's gain
  EXPECT_LT(mrac2e4, mrac20 / 20.0);
  EXPECT_LT(df_integrator, df_half / 100.0);
  EXPECT_LT(df_integrator, mrac2e4);
}

double rel_w_tilde(Sets sets) { return run_b(sets).metrics.rms_w_tilde_tail / std::sqrt(26.0); }  // |W| = sqrt(26)

// Remark 6 under Theorem 2 (Omega1 = I, constant W): with a persistently exciting reference W_hat
// converges to W; with a constant reference, which leaves sigma constant, e -> 0 but W_hat stops
// short of W. At gamma2 = 0.2 (Gamma_eq = 20).
TEST(Remark6, PersistentExcitationMakesTheWeightErrorVanish) {
  const Sets th2 = {"law.dfmrac.omega1=1.0", "law.dfmrac.gamma2=0.2", "run.duration_s=80.0"};
  auto windowed = [&](const std::string& ref, double from) {
    Sets s = th2;
    s.push_back("reference.signals=" + ref);
    s.push_back("run.tail_start_s=" + std::to_string(from));
    return rel_w_tilde(s);
  };
  const std::string sine = "{kind=\"sine\", amplitude=1.0, freq_rad_s=1.0}",
                    constant = "{kind=\"constant\", amplitude=1.0}";
  const double pe10 = windowed(sine, 10.0), pe70 = windowed(sine, 70.0);
  EXPECT_LT(pe70, pe10 / 5.0);
  EXPECT_LT(pe70, 0.01);
  const double c10 = windowed(constant, 10.0), c70 = windowed(constant, 70.0);
  EXPECT_GT(c70, 0.1);
  EXPECT_NEAR(c70, c10, 1e-3 * c10);  // stuck
}

// With Omega1 = omega I (|omega| < 1) W_hat is a short weighted sum of sigma(t - k tau) (k tau within
// about tau / (1 - omega)), nearly parallel to sigma(t), and tracking makes W_hat' sigma = W' sigma:
// W_hat is the projection sigma sigma' W / |sigma|^2 of W on sigma, not W (s = 3 here; for VI.A's
// scalar sigma the two coincide, which is why Figs. 5, 8 and 10 look close).
TEST(Remark6, WithForgettingTheEstimateIsTheProjectionOfWOnSigma) {
  const SimulationResult r = run_b({"law.dfmrac.omega1=0.5", "run.record_every_s=0.001"});
  const Eigen::Vector3d W(1.0, 5.0, 0.0);
  double gap2 = 0.0, proj2 = 0.0, tilde2 = 0.0;
  for (Eigen::Index k = 0; k < r.x.rows(); ++k) {
    if (r.t[static_cast<std::size_t>(k)] < 10.0) continue;
    const Eigen::Vector3d sigma(1.0, r.x(k, 0), r.x(k, 1));
    const Eigen::Vector3d proj = sigma * sigma.dot(W) / sigma.squaredNorm();
    const Eigen::Vector3d what = r.w_hat.row(k).transpose();
    gap2 += (what - proj).squaredNorm();
    proj2 += proj.squaredNorm();
    tilde2 += (what - W).squaredNorm();
  }
  EXPECT_LT(std::sqrt(gap2 / proj2), 0.03);
  EXPECT_GT(std::sqrt(tilde2 / proj2), 0.5);
}

}  // namespace
}  // namespace dfmrac
