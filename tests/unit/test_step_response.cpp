// The step-response figures of merit (simulator.hpp, Metrics::step_*; src/dfmrac/sim/step_response.hpp)
// against the closed forms of a second-order system, and what they are where they are undefined.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include "dfmrac/batch.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "support/files.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

const std::string kSecondOrder = std::string(DFMRAC_SOURCE_DIR) + "/tests/data/step/second_order.toml";
const double kPi = std::acos(-1.0), kWn = 2.0, kZeta = 0.4;
const double kWd = kWn * std::sqrt(1.0 - kZeta * kZeta);

// The unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), t from the step.
double y(double t) {
  return 1.0 -
         std::exp(-kZeta * kWn * t) * (std::cos(kWd * t) + kZeta / std::sqrt(1.0 - kZeta * kZeta) * std::sin(kWd * t));
}

// The root of f in [a, b] (f(a), f(b) of opposite signs), by bisection.
double root(const std::function<double(double)>& f, double a, double b) {
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    ((f(m) > 0.0) == (f(a) > 0.0) ? a : b) = m;
  }
  return 0.5 * (a + b);
}

// The first time y reaches `level`, by a scan in 1e-4 s and bisection.
double first_reach(double level) {
  double t = 0.0;
  while (y(t + 1e-4) < level) t += 1e-4;
  return root([&](double s) { return y(s) - level; }, t, t + 1e-4);
}

// The last time |y - 1| = band, scanning back from `end`.
double last_exit(double band, double end) {
  double t = end;
  while (std::abs(y(t - 1e-4) - 1.0) <= band) t -= 1e-4;
  return root([&](double s) { return std::abs(y(s) - 1.0) - band; }, t - 1e-4, t);
}

TEST(StepResponse, TheSecondOrderFiguresAreTheirClosedForms) {
  const SimulationResult r = simulate(load_scenario(kSecondOrder));
  ASSERT_TRUE(r.completed());
  const Metrics& m = r.metrics;
  ASSERT_EQ(m.step_overshoot_pct.size(), 2);
  // The overshoot exp(-zeta pi / sqrt(1 - zeta^2)) (25.4 %), at the peak time pi / wd, from the step.
  EXPECT_NEAR(m.step_overshoot_pct(0), 100.0 * std::exp(-kZeta * kPi / std::sqrt(1.0 - kZeta * kZeta)), 1e-4);
  EXPECT_NEAR(m.step_peak_time_s(0), kPi / kWd, 1e-3);  // the peak is a grid point's
  // 10-90 % rise and 2 % settling by their definitions, on the analytic response. The rise time is a
  // difference of two crossings (to interpolation, 1e-6); the settling time is from the step, which on
  // a grid point enters the last RK4 stage before it: about h/6 early, within h/4.
  EXPECT_NEAR(m.step_rise_time_s(0), first_reach(0.9) - first_reach(0.1), 1e-6);
  EXPECT_NEAR(m.step_settling_time_s(0), last_exit(0.02, 11.0), 2.5e-4);
  // x2 = x1' starts and ends at 0: the command does not move it, so it has no figures.
  EXPECT_TRUE(std::isnan(m.step_overshoot_pct(1)) && std::isnan(m.step_settling_time_s(1)));
}

TEST(StepResponse, TheBandIsTheScenariosAndAWiderBandSettlesSooner) {
  const SimulationResult r = simulate(load_scenario(kSecondOrder, {"run.step_band=0.05"}));
  EXPECT_NEAR(r.metrics.step_settling_time_s(0), last_exit(0.05, 11.0), 2.5e-4);
  EXPECT_LT(last_exit(0.05, 11.0), last_exit(0.02, 11.0));
}

TEST(StepResponse, ARunThatHasNotSettledByItsEndNeverSettled) {
  // The 2 % band is entered last at 1 + 4.6 s; a run that ends 3.5 s after the step is still outside
  // it at its last point (|y(3.5) - 1| = 0.04): "never", not the run's end.
  const double at_end = std::abs(y(3.5) - 1.0);
  ASSERT_GT(at_end, 0.02);
  const SimulationResult r = simulate(load_scenario(kSecondOrder, {"run.duration_s=4.5"}));
  EXPECT_TRUE(std::isnan(r.metrics.step_settling_time_s(0)));
  EXPECT_NEAR(r.metrics.step_rise_time_s(0), first_reach(0.9) - first_reach(0.1), 1e-6);  // it did rise
}

TEST(StepResponse, AResponseWithoutOvershootHasNoPeakTime) {
  // zeta = 1.25 (2 zeta wn = 5): overdamped, it never passes the target.
  const SimulationResult r = simulate(
      load_scenario(kSecondOrder, {"plant.A=[[0.0, 1.0], [-4.0, -5.0]]", "reference.Am=[[0.0, 1.0], [-4.0, -5.0]]"}));
  EXPECT_EQ(r.metrics.step_overshoot_pct(0), 0.0);
  EXPECT_TRUE(std::isnan(r.metrics.step_peak_time_s(0)));
  EXPECT_GT(r.metrics.step_rise_time_s(0), 0.0);
}

TEST(StepResponse, OnlyAStepCommandHasThem) {
  const SimulationResult sq = simulate(test::load("vi_a_square.toml"));
  EXPECT_EQ(sq.metrics.step_overshoot_pct.size(), 0);
  EXPECT_NE(sq.metrics.step_response_reason.find("reference.signals[1] is not a step"), std::string::npos);
  // A step at or after the run's end moves nothing within it.
  const SimulationResult late = simulate(load_scenario(kSecondOrder, {"reference.signals.time_s=12.0"}));
  EXPECT_EQ(late.metrics.step_overshoot_pct.size(), 0);
  EXPECT_NE(late.metrics.step_response_reason.find("not before the run's end"), std::string::npos);
  // A run that diverges has no figures (they would be the blow-up's).
  const SimulationResult gone = simulate(load_scenario(kSecondOrder, {"uncertainty.weights=[[10.0], [10.0]]"}));
  ASSERT_FALSE(gone.completed());
  EXPECT_TRUE(std::isnan(gone.metrics.step_overshoot_pct(0)));
}

// A batch with step_response = true tabulates the listed states' figures, as the simulator gives them
// (%.6g), with an empty cell where a figure is undefined (x2, which the step does not move).
TEST(StepResponse, ABatchTabulatesThemForTheListedStates) {
  test::TempDir dir("step_batch");
  std::ofstream(dir.path() / "b.toml") << "[batch]\nname = \"b\"\nstates = [1, 2]\nstep_response = true\n"
                                          "[[run]]\nname = \"so\"\nscenario = \""
                                       << kSecondOrder << "\"\n";
  run_batch(load_batch((dir.path() / "b.toml").string()), (dir.path() / "out").string(), 1, {}, "test");
  const std::string csv = test::slurp(dir.path() / "out" / "metrics.csv");
  const std::string head = csv.substr(0, csv.find('\n')), row = csv.substr(csv.find('\n') + 1);
  EXPECT_NE(head.find(",step_overshoot_pct_1,step_rise_time_s_1,step_settling_time_s_1,step_peak_time_s_1,"
                      "step_overshoot_pct_2,"),
            std::string::npos)
      << head;
  const Metrics m = simulate(load_scenario(kSecondOrder)).metrics;
  char want[128];
  std::snprintf(want, sizeof want, ",%.6g,%.6g,%.6g,%.6g,,,,\n", m.step_overshoot_pct(0), m.step_rise_time_s(0),
                m.step_settling_time_s(0), m.step_peak_time_s(0));
  EXPECT_NE(row.find(want), std::string::npos) << row << " wants " << want;
  std::ofstream(dir.path() / "c.toml") << "[batch]\nstep_response = true\n[[run]]\nname = \"so\"\nscenario = \""
                                       << kSecondOrder << "\"\n";
  try {
    load_batch((dir.path() / "c.toml").string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("batch.step_response: needs batch.states"), std::string::npos) << e.what();
  }
}

TEST(StepResponse, ABandOutsideZeroToOneIsRefused) {
  for (const char* band : {"0.0", "1.0", "-0.1", "nan"}) {
    try {
      load_scenario(kSecondOrder, {std::string("run.step_band=") + band});
      ADD_FAILURE() << band;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("run.step_band"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dfmrac
