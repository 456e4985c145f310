// The step check (run.step_check): a result that changes when the step is halved is not a result.
// It is the run again at h / 2, compared metric by metric; studies, batches and tuning runs mark
// a point that is not converged and never show it as a plain result.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "support/files.hpp"
#include "support/test_util.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

double change_of(const StepCheck& c, const std::string& name) {
  for (const auto& [n, v] : c.changes)
    if (n == name) return v;
  ADD_FAILURE() << "no metric " << name;
  return NAN;
}

double rel(double a, double b) { return std::fabs(b - a) / std::max(std::fabs(a), std::fabs(b)); }

TEST(StepCheck, ChangesAreThoseOfTheRunAtHalfTheStep) {
  const Problem p = test::load("vi_a_square.toml", {"run.step_check=true"});
  const SimulationResult r = simulate(p);
  ASSERT_TRUE(r.step_check.has_value());
  const Problem half = test::load("vi_a_square.toml", {"run.step_s=5e-4"});
  EXPECT_EQ(half.tau_steps(), 2 * p.tau_steps());  // tau stays a whole number of steps
  const SimulationResult h2 = simulate(half);
  const StepCheck& c = *r.step_check;
  EXPECT_DOUBLE_EQ(change_of(c, "max_e"), rel(r.metrics.max_e, h2.metrics.max_e));
  EXPECT_DOUBLE_EQ(change_of(c, "tv_u"), rel(r.metrics.tv_u, h2.metrics.tv_u));
  EXPECT_DOUBLE_EQ(change_of(c, "rms_w_tilde_tail"), rel(r.metrics.rms_w_tilde_tail, h2.metrics.rms_w_tilde_tail));
  EXPECT_EQ(change_of(c, "limit_time_s"), 0.0);  // no actuators: 0 at both steps
  double worst = 0.0;
  for (const auto& [n, v] : c.changes) worst = std::max(worst, v);
  EXPECT_EQ(c.max_change, worst);
  EXPECT_TRUE(c.converged) << c.summary();
  EXPECT_LE(c.max_change, p.run.step_tolerance);
  // The check itself does not change the run at h.
  const SimulationResult plain = simulate(test::load("vi_a_square.toml"));
  EXPECT_EQ(plain.metrics.max_e, r.metrics.max_e);
  EXPECT_FALSE(plain.step_check.has_value());
}

// MRAC at Gamma = 1e6 needs a step far below 1 ms (docs/cli.md: 2e-4 for 1e4 already): its TV(u) moves
// by a third when h is halved.
TEST(StepCheck, HighGainMracAtOneMillisecondIsNotConverged) {
  const SimulationResult r =
      simulate(test::load("vi_a_square.toml", {"law.kind=mrac", "law.mrac.gamma=1e6", "run.step_check=true"}));
  ASSERT_TRUE(r.completed());
  const StepCheck& c = *r.step_check;
  EXPECT_FALSE(c.converged);
  EXPECT_EQ(c.worst, "tv_u");
  EXPECT_GT(c.max_change, 0.2);
  EXPECT_NE(c.summary().find("not converged in h = 0.001: tv_u moves by"), std::string::npos) << c.summary();
  // A tolerance above the change accepts it: the verdict is the tolerance's, not a fixed rule.
  const SimulationResult loose = simulate(test::load(
      "vi_a_square.toml", {"law.kind=mrac", "law.mrac.gamma=1e6", "run.step_check=true", "run.step_tolerance=0.9"}));
  EXPECT_EQ(loose.step_check->converged, loose.step_check->max_change <= 0.9);
}

using test::slurp;

TEST(StepCheck, AStudyRowThatIsNotConvergedSaysSo) {
  const test::TempDir dir("step");
  std::ofstream(dir / "s.toml")
      << "[study]\nname = \"g\"\nkind = \"simulation\"\nscenario = \"" << test::scenario_path("vi_a_square.toml")
      << "\"\nset = [\"law.kind=mrac\", \"run.step_check=true\", \"run.duration_s=10.0\"]\n"
         "outputs = [\"max_e\", \"step_change\"]\n[[axis]]\nname = \"law.mrac.gamma\"\nvalues = [1e4, 1e6]\n";
  StudyRunOptions o;
  o.progress = false;
  run_study(load_study((dir / "s.toml").string()), (dir / "g.csv").string(), o);
  std::istringstream rows(slurp(dir / "g.csv"));
  std::string header, a, b;
  std::getline(rows, header);
  std::getline(rows, a);
  std::getline(rows, b);
  EXPECT_EQ(header, "index,law.mrac.gamma,max_e,step_change,status");
  EXPECT_EQ(a.substr(a.rfind(',') + 1), "completed") << a;
  EXPECT_NE(b.find(",not converged in h = 0.001: tv_u moves by"), std::string::npos) << b;
}

TEST(StepCheck, ATuningPointNotConvergedIsInfeasible) {
  const test::TempDir dir("step");
  std::ofstream(dir / "t.toml")
      << "[tune]\nevaluations = 2\n[[variable]]\nkey = \"law.mrac.gamma\"\nlower = 1e3\nupper = 1e7\n"
         "scale = \"log\"\nstart = 1e4\n[[scenario]]\nfile = \""
      << test::scenario_path("vi_a_square.toml")
      << "\"\nset = [\"law.kind=mrac\", \"run.step_check=true\", \"run.duration_s=10.0\"]\n";
  const TuneSpec spec = load_tune((dir / "t.toml").string());
  ASSERT_TRUE(spec.scenarios[0].step_check);
  const TuneEvaluation low = evaluate_tune(spec, {1e4}), high = evaluate_tune(spec, {1e6});
  EXPECT_TRUE(low.feasible);
  EXPECT_LE(low.scenarios[0].step_ratio, 1.0);
  EXPECT_FALSE(high.feasible);  // it tracks better, but its numbers are not converged in h
  EXPECT_LT(high.cost, low.cost);
  EXPECT_GT(high.scenarios[0].step_ratio, 1.0);
}

}  // namespace
}  // namespace dfmrac
