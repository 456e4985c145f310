// Tuning's mapping from the file to the scenarios, against hand values: for each mode (set, scale)
// and scale (linear, log, rounded to steps), the first evaluated point is the declared start in the
// scenario's units; each scenario's cost is its terms from the simulation; `combine` against hand
// sums.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

const std::string kScenario = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";

// gamma2 by scale (log), omega1 set (linear), tau_s set (log, whole steps), kappa set (linear).
const std::string kVariables =
    "[[variable]]\nkey = \"law.dfmrac.gamma2\"\nmode = \"scale\"\nscale = \"log\"\nlower = 0.1\nupper = 100.0\nstart = "
    "3.0\n"
    "[[variable]]\nkey = \"law.dfmrac.omega1\"\nlower = 0.0\nupper = 0.9\nstart = 0.3\n"
    "[[variable]]\nkey = \"law.dfmrac.tau_s\"\nscale = \"log\"\nround = \"steps\"\nlower = 0.002\nupper = 0.05\nstart "
    "= 0.012\n"
    "[[variable]]\nkey = \"law.dfmrac.kappa\"\nlower = 0.0\nupper = 0.01\nstart = 0.004\n";
const std::string kSets = "\"run.duration_s=3.0\", \"law.dfmrac.modification=sigma\"";

std::vector<std::string> row_of(const fs::path& csv, int row) {
  std::ifstream in(csv);
  std::string line;
  for (int i = 0; i <= row; ++i) std::getline(in, line);
  std::vector<std::string> cells;
  std::istringstream is(line);
  for (std::string c; std::getline(is, c, ',');) cells.push_back(c);
  return cells;
}

// The cost of one scenario, recomputed from the simulation's metrics: 2 int e^2 + 1e-3 TV(u) +
// 1e-6 int |du/dt|^2 (law sigma on VI.A, with the gains written out as plain --set values).
double hand_cost(const std::vector<std::string>& sets) {
  const SimulationResult r = simulate(load_scenario(kScenario, sets));
  EXPECT_TRUE(r.completed());
  return 2.0 * r.metrics.ise(0) + 1e-3 * r.metrics.tv_u + 1e-6 * r.metrics.udot2;
}
const std::string kCost = "[cost]\ntrack_weight = 2.0\ntv_weight = 1e-3\nudot_weight = 1e-6\n";

TEST(TuneMapping, TheFirstEvaluatedPointIsTheDeclaredStartInTheScenariosUnits) {
  const fs::path d = fs::temp_directory_path() / ("dfmrac_tune_mapping_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string body = "[tune]\nalgorithm = \"LN_BOBYQA\"\nevaluations = 2\n" + kVariables + kCost +
                           "[[scenario]]\nfile = \"" + kScenario + "\"\nset = [" + kSets + "]\n";
  std::ofstream(d / "tune.toml") << body;
  const TuneSpec spec = load_tune((d / "tune.toml").string());
  TuneRunOptions o;
  o.progress = false;
  const TuneResult r = run_tune(spec, (d / "out").string(), o);
  // Physical values: gamma2 factor 3 (the scenario's 200 becomes 600), omega1 0.3, tau 0.012 s
  // (12 steps), kappa 0.004.
  const std::vector<double> want = {3.0, 0.3, 0.012, 0.004};
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(r.start_x[i], want[i], 1e-12 * want[i]) << i;
  const std::vector<std::string> head = row_of(d / "out" / "history.csv", 0),
                                 first = row_of(d / "out" / "history.csv", 1);
  ASSERT_EQ(head[2], "u_1");
  // On the cube: the log variables at ln(start/lower)/ln(upper/lower), the linear ones proportionally.
  EXPECT_NEAR(std::stod(first[2]), std::log(30.0) / std::log(1000.0), 1e-12);
  EXPECT_NEAR(std::stod(first[3]), 0.3 / 0.9, 1e-12);
  EXPECT_NEAR(std::stod(first[4]), std::log(6.0) / std::log(25.0), 1e-12);
  EXPECT_NEAR(std::stod(first[5]), 0.4, 1e-12);
  EXPECT_EQ(head[6], "law.dfmrac.gamma2");
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(std::stod(first[6 + i]), want[i], 1e-12 * want[i]) << i;
  // What reached the scenario: gamma2 = 200 x 3, the others as given.
  const std::vector<std::string> ov = tune_overrides(spec, 0, r.start_x);
  ASSERT_EQ(ov.size(), 4u);
  EXPECT_EQ(ov[0].substr(0, ov[0].find('=')), "law.dfmrac.gamma2");
  EXPECT_NEAR(std::stod(ov[0].substr(ov[0].find('=') + 1)), 600.0, 1e-9);
  const double cost = hand_cost({"run.duration_s=3.0", "law.dfmrac.modification=sigma", "law.dfmrac.gamma2=600",
                                 "law.dfmrac.omega1=0.3", "law.dfmrac.tau_s=0.012", "law.dfmrac.kappa=0.004"});
  EXPECT_NEAR(r.start.cost, cost, 1e-12 * cost);
  ASSERT_EQ(head[10], "cost");
  EXPECT_NEAR(std::stod(first[10]), cost, 1e-12 * cost);
  fs::remove_all(d);
}

TEST(TuneMapping, CombineRulesAgainstHandSums) {
  // Two scenarios, weights 1 and 3, differing in the reference's period.
  const std::string scen = "[[scenario]]\nfile = \"" + kScenario + "\"\nset = [" + kSets +
                           "]\nweight = 1.0\n"
                           "[[scenario]]\nfile = \"" +
                           kScenario + "\"\nset = [" + kSets + ", \"reference.signals.period_s=4.0\"]\nweight = 3.0\n";
  const std::vector<double> x = {3.0, 0.3, 0.012, 0.004};
  const std::vector<std::string> gains = {"law.dfmrac.gamma2=600", "law.dfmrac.omega1=0.3", "law.dfmrac.tau_s=0.012",
                                          "law.dfmrac.kappa=0.004"};
  std::vector<std::string> s1 = {"run.duration_s=3.0", "law.dfmrac.modification=sigma"}, s2 = s1;
  s2.push_back("reference.signals.period_s=4.0");
  s1.insert(s1.end(), gains.begin(), gains.end());
  s2.insert(s2.end(), gains.begin(), gains.end());
  const double c1 = hand_cost(s1), c2 = hand_cost(s2);
  ASSERT_GT(std::abs(c1 - c2), 0.1 * c1);  // the rules give different answers
  const std::pair<const char*, double> rules[] = {
      {"mean", (1.0 * c1 + 3.0 * c2) / 4.0}, {"max", std::max(c1, c2)}, {"weighted", 1.0 * c1 + 3.0 * c2}};
  for (const auto& [rule, want] : rules) {
    const TuneSpec spec =
        parse_tune("[tune]\ncombine = \"" + std::string(rule) + "\"\n" + kVariables + kCost + scen, "t.toml");
    const TuneEvaluation ev = evaluate_tune(spec, x);
    ASSERT_EQ(ev.scenarios.size(), 2u);
    EXPECT_NEAR(ev.scenarios[0].cost, c1, 1e-12 * c1) << rule;
    EXPECT_NEAR(ev.scenarios[1].cost, c2, 1e-12 * c2) << rule;
    EXPECT_NEAR(ev.cost, want, 1e-12 * want) << rule;
  }
}

TEST(TuneMapping, DivergenceRanksBelowEveryCompletedPoint) {
  // K1 = +2 makes x' = x + ...: the run diverges at t_end < T. The point has no cost (its run never
  // covered [0, T]) and the objective F (1 + (2 - t_end / T)), whatever error it gathered first.
  const std::string body = "[tune]\n[[variable]]\nkey = \"nominal.K1\"\nlower = -3.0\nupper = 3.0\nstart = 2.0\n" +
                           kCost + "divergence_floor = 50.0\n[[scenario]]\nfile = \"" + kScenario +
                           "\"\nset = [\"law.kind=none\", \"run.duration_s=30.0\", \"nominal.K2=2.0\"]\n";
  const TuneSpec spec = parse_tune(body, "t.toml");
  const SimulationResult r =
      simulate(load_scenario(kScenario, {"law.kind=none", "run.duration_s=30.0", "nominal.K2=2.0", "nominal.K1=2.0"}));
  ASSERT_FALSE(r.completed());
  ASSERT_LT(r.t_end, 25.0);
  const TuneEvaluation ev = evaluate_tune(spec, {2.0});
  EXPECT_TRUE(ev.scenarios[0].diverged);
  EXPECT_TRUE(ev.diverged());
  EXPECT_TRUE(std::isnan(ev.cost));
  EXPECT_TRUE(std::isnan(ev.scenarios[0].cost));
  EXPECT_TRUE(std::isnan(ev.scenarios[0].track) && std::isnan(ev.scenarios[0].tv) && std::isnan(ev.scenarios[0].udot) &&
              std::isnan(ev.scenarios[0].limit));
  EXPECT_DOUBLE_EQ(ev.scenarios[0].end_fraction, r.t_end / 30.0);
  EXPECT_NEAR(ev.objective, 50.0 * (1.0 + 2.0 - r.t_end / 30.0), 1e-12 * ev.objective);
  // A diverging run ends later at K1 = 1.5: it ranks above the K1 = 2 point, below any completed one.
  const TuneEvaluation later = evaluate_tune(spec, {1.5});
  ASSERT_TRUE(later.diverged());
  EXPECT_GT(later.scenarios[0].end_fraction, ev.scenarios[0].end_fraction);
  EXPECT_LT(later.objective, ev.objective);
  EXPECT_GT(later.objective, 50.0);
  // A stable K1 completes with an objective below the floor.
  const TuneEvaluation done = evaluate_tune(spec, {-1.0});
  ASSERT_FALSE(done.diverged());
  EXPECT_LT(done.objective, 50.0);
  EXPECT_EQ(done.objective, done.cost);
}

TEST(TuneMapping, ACompletedPointAtTheDivergenceFloorIsRefused) {
  // With the floor below a completed point's cost, divergence would not rank last: an error names the key.
  const std::string body = "[tune]\n[[variable]]\nkey = \"nominal.K1\"\nlower = -3.0\nupper = 3.0\nstart = -1.0\n" +
                           kCost + "divergence_floor = 1e-9\n[[scenario]]\nfile = \"" + kScenario +
                           "\"\nset = [\"law.kind=none\", \"nominal.K2=2.0\"]\n";
  const TuneSpec spec = parse_tune(body, "t.toml");
  try {
    evaluate_tune(spec, {-1.0});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cost.divergence_floor = 1e-09"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_tune("[tune]\n[[variable]]\nkey = \"nominal.K1\"\nlower = -3.0\nupper = 3.0\n" + kCost +
                              "divergence_floor = 0.0\n[[scenario]]\nfile = \"" + kScenario + "\"\n",
                          "t.toml"),
               InputError);
}

TEST(TuneMapping, OvershootIsRelativeToTheReferenceModelsPeak) {
  // K2 = 3 with a reference of amplitude 2: x = 1.5 xm, the peak of xm is about 2, and the overshoot
  // (max|x| - max|xm|) / max|xm| is 0.5, not the absolute 1.
  const std::string body =
      "[tune]\n[[variable]]\nkey = \"nominal.K2\"\nlower = 0.0\nupper = 4.0\nstart = 3.0\n"
      "[[constraint]]\nkind = \"overshoot\"\nmax = 0.25\n[[scenario]]\nfile = \"" +
      kScenario +
      "\"\nset = [\"law.kind=none\", \"uncertainty.weights=[[0.0]]\", \"nominal.K1=-1.0\", "
      "\"reference.signals.amplitude=2.0\", \"run.duration_s=12.0\"]\n";
  const TuneEvaluation ev = evaluate_tune(parse_tune(body, "t.toml"), {3.0});
  ASSERT_EQ(ev.constraints.size(), 1u);
  EXPECT_NEAR(ev.constraints[0], 0.5 / 0.25 - 1.0, 1e-9);
}

TEST(TuneMapping, TheTrackingTermSumsOnlyTheListedStates) {
  // VI.B has two states; cost.states = [2] tracks the second only: track = int e_2^2 dt.
  const std::string vib = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_b.toml";
  const std::string body =
      "[tune]\n[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 1.0\nupper = 400.0\nstart = 50.0\n"
      "[cost]\nstates = [2]\n[[scenario]]\nfile = \"" +
      vib + "\"\nset = [\"run.duration_s=4.0\"]\n";
  const TuneEvaluation ev = evaluate_tune(parse_tune(body, "t.toml"), {50.0});
  const SimulationResult r = simulate(load_scenario(vib, {"run.duration_s=4.0", "law.dfmrac.gamma2=50"}));
  ASSERT_GT(r.metrics.ise(0), 0.1 * r.metrics.ise(1));  // the first state's term is not negligible
  EXPECT_NEAR(ev.scenarios[0].track, r.metrics.ise(1), 1e-12 * r.metrics.ise(1));
}

TEST(TuneMapping, ACompletedPointRanksAboveADivergedOneWhateverTheirFeasibility) {
  // Lexicographic: completed first, then feasible, then the objective.
  TuneEvaluation completed_infeasible, diverged_feasible, completed_feasible;
  completed_infeasible.feasible = false;
  completed_infeasible.objective = 1e3;
  completed_infeasible.scenarios.resize(1);
  diverged_feasible.objective = 1.0;
  diverged_feasible.scenarios.resize(1);
  diverged_feasible.scenarios[0].diverged = true;
  completed_feasible.objective = 2e3;
  completed_feasible.scenarios.resize(1);
  EXPECT_TRUE(tune_detail::better(completed_infeasible, diverged_feasible));
  EXPECT_FALSE(tune_detail::better(diverged_feasible, completed_infeasible));
  EXPECT_TRUE(tune_detail::better(completed_feasible, completed_infeasible));
}

TEST(TuneMapping, TheReportGivesADivergedScenarioNoCostAndNoTerms) {
  // K1 = 2 diverges, K1 = -1 completes: the report's start row says when the run diverged and leaves
  // its terms empty (they would cover [0, t_end) only); the combined cost says how many diverged.
  const std::string body = "[tune]\n[[variable]]\nkey = \"nominal.K1\"\nlower = -3.0\nupper = 3.0\nstart = 2.0\n" +
                           kCost + "[[scenario]]\nfile = \"" + kScenario +
                           "\"\nset = [\"law.kind=none\", \"run.duration_s=30.0\", \"nominal.K2=2.0\"]\n";
  const TuneSpec spec = parse_tune(body, "t.toml");
  TuneResult r;
  r.start_x = {2.0};
  r.best_x = {-1.0};
  r.start = evaluate_tune(spec, r.start_x);
  r.best = evaluate_tune(spec, r.best_x);
  ASSERT_TRUE(r.start.diverged());
  ASSERT_FALSE(r.best.diverged());
  const std::string md = tune_detail::report(spec, r);
  EXPECT_NE(md.find("start none (1 of 1 scenarios diverged), best " + tune_detail::num(r.best.cost)), std::string::npos)
      << md;
  const std::string row = "| diverged at t = " + tune_detail::num(r.start.scenarios[0].end_fraction) + " T | " +
                          tune_detail::num(r.best.cost) + " | better: completes |  | " +
                          tune_detail::num(r.best.scenarios[0].track) + " |  | ";
  EXPECT_NE(md.find(row), std::string::npos) << md;
  EXPECT_EQ(md.find("worse than the start"), std::string::npos) << md;
}

// Per scenario, the report compares the best point with the start and names every scenario the best
// point made worse (issue 31: a robust tuning's mean can hide one scenario 7,500 times worse).
TEST(TuneMapping, TheReportFlagsAScenarioTheBestPointMadeWorse) {
  const std::string sc = "[[scenario]]\nfile = \"" + kScenario + "\"\n";
  const TuneSpec spec = parse_tune(
      "[tune]\n[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 10.0\nupper = 1000.0\n" + kCost + sc + sc + sc,
      "t.toml");
  TuneResult r;
  r.start_x = {100.0};
  r.best_x = {200.0};
  for (TuneEvaluation* ev : {&r.start, &r.best}) ev->scenarios.resize(3);
  r.start.scenarios[0].cost = 2.0, r.best.scenarios[0].cost = 0.5;     // better: 0.25
  r.start.scenarios[1].cost = 0.007, r.best.scenarios[1].cost = 52.5;  // 7,500 times worse
  r.start.scenarios[2].cost = 1.0, r.best.scenarios[2].diverged = true;
  r.best.scenarios[2].end_fraction = 0.5;
  const std::string md = tune_detail::report(spec, r);
  EXPECT_NE(md.find("| 2 | 0.5 | 0.25 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 0.007 | 52.5 | " + tune_detail::num(52.5 / 0.007) + " (WORSE) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1 | diverged at t = 0.5 T | WORSE: diverges |"), std::string::npos) << md;
  EXPECT_NE(md.find("The best point is worse than the start in: "), std::string::npos) << md;
  EXPECT_NE(md.find(tune_detail::num(52.5 / 0.007) + " x the start's cost); "), std::string::npos) << md;
  EXPECT_NE(md.find("(WORSE: diverges)."), std::string::npos) << md;
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// The refinement's Jacobian, through its own parametrisation and differences, against the analytic
// slope: three variables, the middle one fixed (rounded to steps), r(u) = (u0^2 + 3 u2,
// sin(u2) u0, exp(u0), u1) so dr/dp_j = dr/du_{free j} cos(p_j) / 2, with central differences
// accurate to O(h^2).
TEST(TuneRefine, TheFiniteDifferenceJacobianIsTheAnalyticSlope) {
  const std::vector<double> u0 = {0.2, 0.7, 0.4};
  const std::vector<std::size_t> free = {0, 2};
  const double p[2] = {0.3, -0.9};
  auto residuals = [](const std::vector<double>& u) {
    return std::vector<double>{u[0] * u[0] + 3.0 * u[2], std::sin(u[2]) * u[0], std::exp(u[0]), u[1]};
  };
  const std::vector<double> u = tune_detail::refine_unit_point(u0, free, p);
  ASSERT_EQ(u.size(), 3u);
  EXPECT_DOUBLE_EQ(u[0], 0.5 * (1.0 + std::sin(0.3)));
  EXPECT_EQ(u[1], 0.7);
  EXPECT_DOUBLE_EQ(u[2], 0.5 * (1.0 + std::sin(-0.9)));
  const double du0 = 0.5 * std::cos(0.3), du2 = 0.5 * std::cos(-0.9);
  const double want[4][2] = {{2.0 * u[0] * du0, 3.0 * du2},
                             {std::sin(u[2]) * du0, std::cos(u[2]) * u[0] * du2},
                             {std::exp(u[0]) * du0, 0.0},
                             {0.0, 0.0}};
  for (double h : {1e-3, 1e-4}) {
    std::vector<std::vector<double>> rs;
    for (const auto& pk : tune_detail::central_difference_points(p, 2, h)) {
      ASSERT_EQ(pk.size(), 2u);
      rs.push_back(residuals(tune_detail::refine_unit_point(u0, free, pk.data())));
    }
    ASSERT_EQ(rs.size(), 4u);
    double J[8];
    tune_detail::central_difference_jacobian(rs, h, J);
    for (int q = 0; q < 4; ++q)
      for (int j = 0; j < 2; ++j) EXPECT_NEAR(J[q * 2 + j], want[q][j], 2.0 * h * h) << "dr_" << q << "/dp_" << j;
  }
}

}  // namespace
}  // namespace dfmrac
