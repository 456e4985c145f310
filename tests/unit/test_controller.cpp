// The law as a component (issue 33): dfmrac::Controller stepped from an outside loop. Each test
// would fail if the controller were not the scenario's law: first-order convergence to the kernel's
// continuous run, the algebraic law (19) at every sample, repeatable resets, refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/controller.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

// The plant of a scenario, written here: xdot = A x + B Lambda (u + W(t)' sigma(x) + b) + Br r.
Eigen::VectorXd plant_rate(const Problem& p, double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  Eigen::VectorXd sigma(p.s()), r(p.rdim());
  p.basis.eval(x, sigma);
  for (int i = 0; i < p.rdim(); ++i) r(i) = p.r[static_cast<std::size_t>(i)](t);
  const Eigen::VectorXd delta = p.w_signal(t) * (p.W0.transpose() * sigma) + p.bias;
  return p.A * x + p.B * p.lambda.cwiseProduct(u + delta) + p.Br * r;
}

Eigen::VectorXd reference_at(const Problem& p, double t) {
  Eigen::VectorXd r(p.rdim());
  for (int i = 0; i < p.rdim(); ++i) r(i) = p.r[static_cast<std::size_t>(i)](t);
  return r;
}

// x at t = 0, every, 2 every, ... up to `until` from the sampled loop at sample time T: the
// controller's u held over each sample, the plant integrated by `substeps` RK4 steps per sample.
// `us` collects u at each recorded time.
std::vector<Eigen::VectorXd> sampled_run(const Problem& p, double T, double every, double until, int substeps = 4,
                                         std::vector<double>* us = nullptr) {
  Controller c(p, T);
  c.reset();
  Eigen::VectorXd x = p.x0;
  std::vector<Eigen::VectorXd> out;
  const long n = std::lround(until / T), stride = std::lround(every / T);
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * T;
    const Eigen::VectorXd u = c.step(t, x, reference_at(p, t));
    if (k % stride == 0) {
      out.push_back(x);
      if (us) us->push_back(u(0));
    }
    const double h = T / substeps;
    for (int j = 0; j < substeps; ++j) {
      const double s = t + j * h;
      const Eigen::VectorXd k1 = plant_rate(p, s, x, u), k2 = plant_rate(p, s + h / 2, x + h / 2 * k1, u),
                            k3 = plant_rate(p, s + h / 2, x + h / 2 * k2, u), k4 = plant_rate(p, s + h, x + h * k3, u);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  return out;
}

// max over the common times of |x_sampled - x_continuous|.
double distance(const std::vector<Eigen::VectorXd>& a, const SimulationResult& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, (a[i] - b.x.row(static_cast<Eigen::Index>(i)).transpose()).cwiseAbs().maxCoeff());
  return d;
}

void expect_first_order(const std::string& scenario, const std::vector<std::string>& sets) {
  const double until = 6.0, every = 0.02;
  std::vector<std::string> cont = sets;
  cont.insert(cont.end(), {"run.step_s=1e-4", "run.record_every_s=0.02", "run.duration_s=6.0"});
  const SimulationResult ref = simulate(test::load(scenario, cont));
  ASSERT_EQ(ref.status, SimulationResult::Status::kCompleted);
  const Problem p = test::load(scenario, sets);
  const double e1 = distance(sampled_run(p, 2e-3, every, until), ref),
               e2 = distance(sampled_run(p, 1e-3, every, until), ref),
               e3 = distance(sampled_run(p, 5e-4, every, until), ref);
  // Halving T halves the distance (first order: the held input and the held measurement).
  EXPECT_GT(e1 / e2, 1.5) << scenario << ": " << e1 << " " << e2 << " " << e3;
  EXPECT_LT(e1 / e2, 2.5) << scenario << ": " << e1 << " " << e2 << " " << e3;
  EXPECT_GT(e2 / e3, 1.5) << scenario << ": " << e1 << " " << e2 << " " << e3;
  EXPECT_LT(e2 / e3, 2.5) << scenario << ": " << e1 << " " << e2 << " " << e3;
  EXPECT_LT(e3, 0.05 * ref.x.cwiseAbs().maxCoeff()) << scenario;
  std::printf("%s: sampled at T = 2, 1, 0.5 ms: max distance %.3g, %.3g, %.3g\n", scenario.c_str(), e1, e2, e3);
}

TEST(Controller, ConvergesAtFirstOrderToTheContinuousLaw) {
  expect_first_order("vi_a_square.toml", {});                 // DF-MRAC, original row
  expect_first_order("vi_a_square.toml", {"law.kind=mrac"});  // MRAC (7)
  expect_first_order("vi_c.toml", {});                        // the input law (58)
  expect_first_order("vi_b.toml", {"law.dfmrac.modification=q", "law.dfmrac.kappa=0.05",
                                   "law.dfmrac.window_s=0.1"});  // a window row, Br r
}

TEST(Controller, TheSampleAndHoldModeIsTheLoopAroundTheController) {
  // run.sample_hold: the kernel's plant with the input held, the sampled controller inside, equals
  // this file's own loop (one RK4 step of the plant per sample) to round-off, for each law kind.
  for (const auto& [scenario, sets] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"vi_a_square.toml", {}},
           {"vi_a_square.toml", {"law.kind=mrac"}},
           {"vi_c.toml", {}},
           {"vi_b.toml", {"law.dfmrac.modification=q", "law.dfmrac.kappa=0.05", "law.dfmrac.window_s=0.1"}}}) {
    std::vector<std::string> all = sets;
    all.insert(all.end(), {"run.sample_hold=true", "run.duration_s=6.0", "run.record_every_s=0.02"});
    const Problem p = test::load(scenario, all);
    const SimulationResult r = simulate(p);
    ASSERT_EQ(r.status, SimulationResult::Status::kCompleted) << scenario;
    std::vector<double> us;
    const std::vector<Eigen::VectorXd> loop = sampled_run(p, p.run.step_s, 0.02, 6.0, 1, &us);
    ASSERT_EQ(loop.size(), r.t.size()) << scenario;
    double dx = 0.0, du = 0.0;
    for (std::size_t i = 0; i < loop.size(); ++i) {
      dx = std::max(dx, (loop[i] - r.x.row(static_cast<Eigen::Index>(i)).transpose()).cwiseAbs().maxCoeff());
      du = std::max(du, std::fabs(us[i] - r.u(static_cast<Eigen::Index>(i), 0)));
    }
    EXPECT_LT(dx, 1e-12) << scenario;
    EXPECT_LT(du, 1e-11) << scenario;
    // no theorem here covers a sampled law: no bound is reported for it
    EXPECT_FALSE(bound_report(p).applicable) << scenario;
    if (scenario == "vi_a_square.toml" && sets.empty()) {  // the original row: only the sampling is outside Theorem 1
      EXPECT_NE(bound_report(p).reason.find("run.sample_hold"), std::string::npos) << bound_report(p).reason;
    }
    // and it is not the continuous run: the held input moves it at first order in h
    std::vector<std::string> cont = sets;
    cont.insert(cont.end(), {"run.duration_s=6.0", "run.record_every_s=0.02"});
    const SimulationResult c = simulate(test::load(scenario, cont));
    EXPECT_GT((c.x - r.x).cwiseAbs().maxCoeff(), 1e-5) << scenario;
  }
}

TEST(Controller, TheAlgebraicLawHoldsAtEverySample) {
  // VI.A: W_k = omega W_{k - N} + gamma2 x_k P b e_k, e_k = x_k - x_m(t_k), N = tau / T.
  const Problem p = test::load("vi_a_square.toml");
  Controller c(p);
  c.reset();
  const double T = c.sample_time(), P = p.P(0, 0), b = p.B(0, 0);
  const long N = std::lround(p.law.tau_s / T);
  std::vector<double> w;
  double xm = 0.0, x = 0.3, worst = 0.0, largest = 0.0;
  for (long k = 0; k < 3000; ++k) {
    const double t = static_cast<double>(k) * T;
    x = 0.3 * std::cos(1.3 * t) + 0.1;  // any measurement: the law does not care where x comes from
    const double u = c.step(t, Eigen::VectorXd::Constant(1, x), reference_at(p, t))(0);
    const double wk = c.weights()(0, 0);
    const double want = 0.5 * (k >= N ? w[static_cast<std::size_t>(k - N)] : 0.0) + 200.0 * x * P * b * (x - xm);
    worst = std::max(worst, std::fabs(wk - want));
    largest = std::max(largest, std::fabs(wk));
    EXPECT_NEAR(u, p.K1(0, 0) * x + p.K2(0, 0) * reference_at(p, t)(0) - wk * x, 1e-12);
    w.push_back(wk);
    xm = c.reference_state()(0);
  }
  EXPECT_LT(worst, 1e-12 * largest);
  EXPECT_GT(largest, 0.1);
}

TEST(Controller, ResetRepeatsTheSameBytes) {
  const Problem p = test::load("vi_b.toml", {"law.kind=mrac"});
  Controller c(p);
  auto run = [&] {
    c.reset();
    std::vector<double> us;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
    for (long k = 0; k < 500; ++k) {
      x(0) = std::sin(0.01 * static_cast<double>(k));
      us.push_back(c.step(static_cast<double>(k) * c.sample_time(), x, reference_at(p, 0.0))(0));
    }
    return us;
  };
  const std::vector<double> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  EXPECT_EQ(c.samples(), 500);
}

std::string message_of(Controller& c, double t, const Eigen::VectorXd& x, const Eigen::VectorXd& r) {
  try {
    c.step(t, x, r);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Controller, RefusesWhatItCannotStep) {
  const Problem p = test::load("vi_a_square.toml");
  Controller c(p);
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(1);
  EXPECT_NE(message_of(c, 0.5, one, one).find("need the next sample time k T = 0"), std::string::npos);
  EXPECT_NE(message_of(c, 0.0, Eigen::VectorXd::Ones(2), one).find("x has 2 entries: need 1"), std::string::npos);
  EXPECT_NE(message_of(c, 0.0, one, Eigen::VectorXd::Ones(3)).find("r has 3 entries: need 1"), std::string::npos);
  EXPECT_NE(message_of(c, 0.0, Eigen::VectorXd::Constant(1, NAN), one).find("x at t = 0 is not finite"),
            std::string::npos);
  EXPECT_EQ(c.samples(), 0);  // nothing was stepped
  EXPECT_EQ(message_of(c, 0.0, one, one), "");
  EXPECT_EQ(c.samples(), 1);
  try {
    Controller bad(p, 0.003);  // tau = 10 ms is not a whole number of 3 ms
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("law.dfmrac.tau_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dfmrac
