// L1 adaptive control (docs/theory.md section 12): the L1 norm against closed forms; along runs,
// the loop approaches its reference system at least like 1 / sqrt(Gamma) and its control stays
// filtered as Gamma grows (MRAC's does not); the projection keeps the estimates in their sets;
// the condition is reported only where its assumptions hold; bad input is named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dfmrac/controller.hpp"
#include "dfmrac/convergence.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/sim/laws.hpp"
#include "dfmrac/simulator.hpp"
#include "support/reference_csv.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

// 1/(s + 1): g = e^-t, ||g||_1 = 1. s/((s + 1)(s + 2)): g = 2 e^-2t - e^-t changes sign at ln 2,
// and each side has area 1/4, so ||g||_1 = 1/2 (its integral, 0, would be the H-inf gain at 0).
// Two outputs: the larger row sum. Not Hurwitz: refused.
TEST(L1Norm, ClosedForms) {
  EXPECT_NEAR(l1_norm(Eigen::MatrixXd::Constant(1, 1, -1.0), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1)),
              1.0, 1e-6);
  Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 0.0, 1.0, -2.0, -3.0;
  B << 0.0, 1.0;
  C << 0.0, 1.0;
  EXPECT_NEAR(l1_norm(A, B, C), 0.5, 1e-6);
  Eigen::MatrixXd C2(2, 2);
  C2 << 1.0, 0.0, 0.0, 1.0;  // outputs 1/(s^2 + 3 s + 2) (area 1/2, positive) and the one above
  EXPECT_NEAR(l1_norm(A, B, C2), 0.5, 1e-6);
  C2 << 3.0, 0.0, 0.0, 1.0;
  EXPECT_NEAR(l1_norm(A, B, C2), 1.5, 1e-6);
  A(1, 0) = 2.0;
  EXPECT_THROW(l1_norm(A, B, C), InputError);
}

// The projection (docs/theory.md section 12) in the boundary layer sqrt(1 + eps) >= |theta| / theta_max
// > 1: along theta = |theta| e1 it scales an outward y1 by 1 - f and leaves an inward y as it is (the
// estimate may always move back into the set); inside the set it never acts. For any true theta* in
// the set it satisfies (theta_hat - theta*)'(Proj(theta_hat, y) - y) <= 0, the Lyapunov argument's need.
TEST(L1Projection, ActsOnlyOnOutwardRatesInTheBoundaryLayer) {
  const double tm = 1.0, eps = 0.1;
  const Eigen::Vector2d layer(1.02, 0.0), inside(0.5, 0.0);
  const double f = ((1.0 + eps) * layer.squaredNorm() - tm * tm) / (eps * tm * tm);
  ASSERT_GT(f, 0.0);
  Eigen::Vector2d y(1.0, 1.0);
  laws::project(layer, tm, eps, y);
  EXPECT_NEAR(y(0), 1.0 - f, 1e-15);
  EXPECT_EQ(y(1), 1.0);
  y << -1.0, 1.0;  // inward
  laws::project(layer, tm, eps, y);
  EXPECT_EQ(y, Eigen::Vector2d(-1.0, 1.0));
  y << 1.0, 1.0;
  laws::project(inside, tm, eps, y);
  EXPECT_EQ(y, Eigen::Vector2d(1.0, 1.0));
  EXPECT_NEAR(laws::project(1.02, tm, eps, 1.0), 1.0 - f, 1e-15);
  EXPECT_EQ(laws::project(1.02, tm, eps, -1.0), -1.0);
  EXPECT_EQ(laws::project(-1.02, tm, eps, 1.0), 1.0);
  std::mt19937 g(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int acted = 0;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d hat = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * (1.0 + 0.0488 * (u(g) + 1.0) / 2.0);
    Eigen::Vector3d star(u(g), u(g), u(g));
    if (star.norm() > tm) star *= tm / star.norm() * std::fabs(u(g));
    const Eigen::Vector3d y0(u(g), u(g), u(g));
    Eigen::Vector3d py = y0;
    laws::project(hat, tm, eps, py);
    acted += py != y0;
    EXPECT_LE((hat - star).dot(py - y0), 1e-12) << k;
  }
  EXPECT_GT(acted, 5000);  // about half of the draws point outward
}

const std::string kStep = "cl_step.toml";
const std::vector<std::string> kL1 = {"law.kind=\"l1\"", "run.step_s=1e-4", "run.duration_s=10.0",
                                      "run.tail_start_s=5.0"};

std::vector<std::string> with(std::vector<std::string> sets, const std::vector<std::string>& more) {
  sets.insert(sets.end(), more.begin(), more.end());
  return sets;
}

SimulationResult run(const std::vector<std::string>& more) { return simulate(test::load(kStep, with(kL1, more))); }

// The reference system is the same controller with the true parameters and no adaptation
// (gamma = 0, theta0 = W, omega0 = Lambda = 1, sigma0 = b = 0).
TEST(L1, TheLoopApproachesItsReferenceSystemAtLeastLikeOneOverSqrtGamma) {
  const SimulationResult ref = run({"law.l1.gamma=0.0", "law.l1.theta0=[[0.5], [-0.3]]"});
  ASSERT_TRUE(ref.completed());
  double previous_x = INFINITY, previous_u = INFINITY, first_x = 0.0, last_x = 0.0;
  for (double gamma : {1e2, 1e3, 1e4}) {
    const SimulationResult r = run({"law.l1.gamma=" + std::to_string(gamma)});
    ASSERT_TRUE(r.completed()) << gamma;
    const double dx = (r.x - ref.x).cwiseAbs().maxCoeff(), du = (r.u - ref.u).cwiseAbs().maxCoeff();
    EXPECT_LE(dx * std::sqrt(gamma), previous_x) << "Gamma = " << gamma;
    EXPECT_LE(du * std::sqrt(gamma), previous_u) << "Gamma = " << gamma;
    previous_x = dx * std::sqrt(gamma);
    previous_u = du * std::sqrt(gamma);
    (gamma == 1e2 ? first_x : last_x) = dx;
  }
  EXPECT_LT(last_x, first_x / 10.0);  // two decades of Gamma: at least one of error
  EXPECT_GT(first_x, 1e-4);           // and the difference is there to shrink
}

// With a square-wave W the law adapts at every switch. Raising Gamma a hundredfold leaves L1's total
// variation of u within 10 % over 30 s (the filter sets u's bandwidth), while MRAC's grows more than
// fivefold.
TEST(L1, TheControlStaysFilteredAsGammaGrows) {
  const std::string square = "uncertainty.signal={kind=\"square\", amplitude=1.0, period_s=4.0}";
  auto tv = [&](const std::string& law, const std::string& key, double gamma) {
    const SimulationResult r = simulate(test::load(kStep, with(kL1, {law, square, key + "=" + std::to_string(gamma),
                                                                     "run.duration_s=30.0", "run.tail_start_s=15.0"})));
    EXPECT_TRUE(r.completed()) << law << " " << gamma;
    return r.metrics.tv_u;
  };
  const double l1_low = tv("law.kind=\"l1\"", "law.l1.gamma", 1e2),
               l1_high = tv("law.kind=\"l1\"", "law.l1.gamma", 1e4);
  const double mrac_low = tv("law.kind=\"mrac\"", "law.mrac.gamma", 1e2);
  const double mrac_high = tv("law.kind=\"mrac\"", "law.mrac.gamma", 1e4);
  EXPECT_LT(std::fabs(l1_high / l1_low - 1.0), 0.1) << l1_low << " -> " << l1_high;
  EXPECT_GT(mrac_high / mrac_low, 5.0) << mrac_low << " -> " << mrac_high;
}

// The projection keeps |theta_hat| within sqrt(1 + eps) theta_max, even when the truth lies outside
// the set (W = 3 against theta_max = 1): the estimate stays bounded instead of following it.
TEST(L1, TheProjectionKeepsTheEstimatesInTheirSets) {
  const Problem p = test::load(kStep, with(kL1, {"uncertainty.weights=[[3.0], [0.0]]", "law.l1.gamma=1e4"}));
  const SimulationResult r = simulate_every_step(p);
  ASSERT_TRUE(r.completed());
  const double outer = std::sqrt(1.0 + p.law.l1_epsilon) * p.law.l1_theta_max;
  double largest = 0.0;
  for (Eigen::Index k = 0; k < r.w_hat.rows(); ++k) largest = std::max(largest, r.w_hat.row(k).norm());
  EXPECT_LE(largest, outer * (1.0 + 1e-6));
  EXPECT_GT(largest, 0.95 * p.law.l1_theta_max);  // it pressed against the set
  const L1Report rep = l1_report(p);
  EXPECT_FALSE(rep.applicable);
  EXPECT_NE(rep.reason.find("true theta"), std::string::npos) << rep.reason;
}

TEST(L1, TheConditionIsReportedOnlyWhereItsAssumptionsHold) {
  const L1Report ok = l1_report(test::load(kStep, kL1));
  ASSERT_TRUE(ok.applicable) << ok.reason;
  EXPECT_NEAR(ok.lipschitz, std::sqrt(2.0) * std::sqrt(1.1) * 1.0, 1e-12);
  EXPECT_NEAR(ok.condition, ok.norm_g * ok.lipschitz, 1e-15);
  EXPECT_LT(ok.condition, 1.0);
  // A slower filter lets more of the uncertainty through: ||G||_L1 grows as k falls, towards
  // ||(sI - Am)^-1 B||_L1 (C = 0). With theta_max = 2 (L twice as large) the fast filter still meets
  // the condition and the slow one does not.
  const L1Report wide = l1_report(test::load(kStep, with(kL1, {"law.l1.theta_max=2.0"})));
  const L1Report slow = l1_report(test::load(kStep, with(kL1, {"law.l1.theta_max=2.0", "law.l1.k=0.05"})));
  EXPECT_TRUE(wide.applicable) << wide.reason;
  EXPECT_GT(slow.norm_g, 2.0 * ok.norm_g);
  EXPECT_FALSE(slow.applicable);
  EXPECT_NE(slow.reason.find(">= 1"), std::string::npos) << slow.reason;
  // Every omega in the range counts: with k = 4 the condition holds at omega = 2 (omega k = 8) and
  // fails at omega = 0.5 (omega k = 2, ||G||_L1 L = 1.21).
  const L1Report mid = l1_report(test::load(kStep, with(kL1, {"law.l1.theta_max=2.0", "law.l1.k=4.0"})));
  EXPECT_FALSE(mid.applicable);
  EXPECT_NEAR(mid.condition, 1.2104, 1e-3);
  const L1Report top =
      l1_report(test::load(kStep, with(kL1, {"law.l1.theta_max=2.0", "law.l1.k=8.0", "law.l1.omega=[0.5, 2.0]"})));
  EXPECT_TRUE(top.applicable) << top.reason;  // omega k in [4, 16]: below 1 everywhere
  const std::vector<std::pair<std::vector<std::string>, std::string>> broken = {
      {{"uncertainty.signal={kind=\"square\", amplitude=1.0, period_s=4.0}"}, "not constant"},
      {{"plant.lambda=[0.52]", "law.l1.theta_max=3.0"}, "plant.lambda is outside"},
      {{"actuators.channels=[{bandwidth_rad_s = 50.0}]"}, "actuators"},
      {{"uncertainty.bias=[1.0]"}, "sigma = Lambda b"},
      {{"uncertainty.states=[2]", "uncertainty.weights=[[0.3]]", "law.l1.theta0=[[0.0]]"}, "basis is not sigma = x"}};
  for (const auto& [sets, words] : broken) {
    const L1Report r = l1_report(test::load(kStep, with(kL1, sets)));
    EXPECT_FALSE(r.applicable) << sets[0];
    EXPECT_NE(r.reason.find(words), std::string::npos) << sets[0] << ": " << r.reason;
  }
}

// Two inputs (issue 34): two copies of the second-order plant side by side, one input each. G is block
// diagonal, so its L1 norm is one copy's, at every omega, and L grows with s = 4 (sqrt(4) against
// sqrt(2)); coupling the copies through B raises the norm; a channel whose truth leaves its set is named.
// Two copies of the step plant, one input each.
const std::string kTwin = R"(
[plant]
A = [[0.0, 1.0, 0.0, 0.0], [-1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, -1.0]]
B = [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]
[uncertainty]
basis = "linear"
weights = [[0.5, 0.0], [-0.3, 0.0], [0.0, 0.5], [0.0, -0.3]]
signal = { kind = "constant", amplitude = 1.0 }
[reference]
Am = [[0.0, 1.0, 0.0, 0.0], [-4.0, -2.8, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -4.0, -2.8]]
Bm = [[0.0, 0.0], [4.0, 0.0], [0.0, 0.0], [0.0, 4.0]]
signals = [{ kind = "step", amplitude = 1.0 }, { kind = "step", amplitude = -0.5 }]
[law]
kind = "l1"
Q = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
[law.l1]
gamma = 10000.0
k = [20.0, 20.0]
theta_max = 1.0
sigma_max = 0.5
omega = [0.5, 2.0]
theta0 = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
sigma0 = [0.0, 0.0]
omega0 = [1.0, 1.0]
[run]
duration_s = 2.0
step_s = 1e-3
)";

TEST(L1, TheConditionForSeveralInputs) {
  const std::string& twin = kTwin;
  const L1Report one = l1_report(test::load(kStep, kL1));
  const L1Report two = l1_report(parse_scenario(twin, "twin"));
  ASSERT_TRUE(one.applicable) << one.reason;
  ASSERT_TRUE(std::isfinite(two.norm_g)) << two.reason;
  EXPECT_NEAR(two.norm_g, one.norm_g, 1e-12);
  EXPECT_NEAR(two.lipschitz, std::sqrt(4.0) * std::sqrt(1.1), 1e-12);
  EXPECT_NEAR(two.condition, one.norm_g * two.lipschitz, 1e-12);
  EXPECT_EQ(two.applicable, two.condition < 1.0);
  // Input 2 also drives the first copy: row 2 of G gains a second column, the norm grows.
  const L1Report coupled =
      l1_report(parse_scenario(twin, "twin", {"plant.B=[[0.0, 0.0], [1.0, 0.5], [0.0, 0.0], [0.0, 1.0]]"}));
  EXPECT_GT(coupled.norm_g, two.norm_g * 1.05) << coupled.reason;
  const L1Report far = l1_report(
      parse_scenario(twin, "twin", {"uncertainty.weights=[[0.5, 0.0], [-0.3, 0.0], [0.0, 2.5], [0.0, -0.3]]"}));
  EXPECT_FALSE(far.applicable);
  EXPECT_NE(far.reason.find("the true theta of input 2"), std::string::npos) << far.reason;
}

// An allocation G maps only the nominal gains onto the plant's inputs (u = G K1 x + u_f, the filter
// on G K2 r; docs/theory.md section 12). With an invertible G the matching gains give G K1 = B^+ (Am - A)
// and G K2 = B^+ Bm, which are the gains of the same plant without an allocation: the two runs are the
// same run, and the condition (theta with (G K1)') the same condition. A kernel that used K1 or K2 alone
// would differ by G^-1.
TEST(L1, AnAllocationActsThroughTheNominalGainsOnly) {
  const std::vector<std::string> sets = {"plant.lambda=[0.9, 1.1]", "run.duration_s=3.0"};
  const Problem plain = parse_scenario(kTwin, "twin", sets);
  const Problem mixed = parse_scenario(kTwin, "twin", with(sets, {"allocation.G=[[2.0, 0.5], [0.0, 1.0]]"}));
  ASSERT_GT((mixed.K1 - plain.K1).norm(), 0.1);  // the virtual gains differ
  const SimulationResult a = simulate(plain), b = simulate(mixed);
  ASSERT_TRUE(a.completed() && b.completed());
  ASSERT_EQ(a.t.size(), b.t.size());
  EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.u - b.u).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(a.u.cwiseAbs().maxCoeff(), 0.5);  // the inputs move
  const L1Report ra = l1_report(plain), rb = l1_report(mixed);
  ASSERT_TRUE(ra.applicable) << ra.reason;  // the true theta, (Lambda - 1) (G K1)' + Lambda W, is inside the set
  EXPECT_TRUE(rb.applicable) << rb.reason;
  EXPECT_NEAR(ra.condition, rb.condition, 1e-9);
}

// The kernel against tests/reference/l1/l1.py, an independent implementation of the predictor,
// the projection-based laws and the filter in plain Python, at every recorded sample; in the second
// case the truth lies outside the set and the projection acts.
TEST(L1, MatchesTheIndependentReference) {
  for (const char* name : {"l1_step", "l1_step_projected"}) {
    const test::ReferenceCsv ref =
        test::read_reference_csv(std::string(DFMRAC_SOURCE_DIR) + "/tests/reference/l1/" + name + ".csv");
    const Problem p = test::load(ref.scenario, ref.sets);
    ASSERT_EQ(p.law.kind, LawOptions::Kind::kL1) << name;
    const SimulationResult r = simulate(p);
    ASSERT_TRUE(r.completed()) << name;
    ASSERT_EQ(ref.rows.size(), r.t.size()) << name;
    double worst = 0.0, largest = 0.0;
    for (std::size_t row = 0; row < ref.rows.size(); ++row) {
      const std::vector<double>& v = ref.rows[row];
      ASSERT_EQ(v.size(), 6u) << name;
      const auto k = static_cast<Eigen::Index>(row);
      EXPECT_NEAR(r.t[row], v[0], 1e-12);
      worst = std::max({worst, std::fabs(r.x(k, 0) - v[1]), std::fabs(r.x(k, 1) - v[2]), std::fabs(r.u(k, 0) - v[3]),
                        std::fabs(r.w_hat(k, 0) - v[4]), std::fabs(r.w_hat(k, 1) - v[5])});
      largest = std::max(largest, std::hypot(v[4], v[5]));
    }
    EXPECT_LT(worst, 1e-9) << name;
    EXPECT_GT(largest, 0.02) << name;  // theta_hat adapts
  }
}

TEST(L1, BadSettingsAreNamed) {
  auto error_of = [](const std::vector<std::string>& sets) {
    try {
      test::load(kStep, with(kL1, sets));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of({"law.l1.gamma=-1.0"}).find("law.l1.gamma = -1"), std::string::npos);
  EXPECT_NE(error_of({"law.l1.k=0.0"}).find("law.l1.k"), std::string::npos);
  EXPECT_NE(error_of({"law.l1.theta_max=0.0"}).find("law.l1.theta_max = 0"), std::string::npos);
  EXPECT_NE(error_of({"law.l1.omega=[2.0, 1.0]"}).find("law.l1.omega = [2, 1]"), std::string::npos);
  EXPECT_NE(error_of({"law.l1.omega=[1.0]"}).find("need [omega_min, omega_max]"), std::string::npos);
  EXPECT_NE(error_of({"law.l1.theta0=[[5.0], [0.0]]"}).find("law.l1.theta0"), std::string::npos);
  EXPECT_NE(error_of({"law.l1.omega0=[3.0]"}).find("law.l1.omega0[1] = 3"), std::string::npos);
  EXPECT_NE(error_of({"run.sample_hold=true"}).find("run.sample_hold = true"), std::string::npos);
  EXPECT_NE(error_of({"law.input.enabled=true", "law.input.phi=0.5", "law.input.gamma=1.0", "law.input.tau_s=0.01"})
                .find("law.input"),
            std::string::npos);
  // Checked with another law too.
  EXPECT_NE(error_of({"law.kind=\"mrac\"", "law.l1.gamma=-1.0"}).find("law.l1.gamma = -1"), std::string::npos);
}

}  // namespace
}  // namespace dfmrac
