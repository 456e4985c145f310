// Tuning: every algorithm family finds a known minimum through the file/variables/scales path;
// tuning VI.A lowers the cost and best.toml reproduces it exactly; 1 and 2 threads give identical
// histories; an interrupted run resumes to the same result; bad tuning files are rejected.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "dfmrac/analysis.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

const std::string kScenario = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";

fs::path workdir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("dfmrac_tune_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using test::slurp;

fs::path write_file(const fs::path& dir, const std::string& body) {
  const fs::path f = dir / "tune.toml";
  std::ofstream(f) << body;
  return f;
}

TuneRunOptions quiet(int threads = 0) {
  TuneRunOptions o;
  o.threads = threads;
  o.progress = false;
  return o;
}

// With no uncertainty and law none, e = 0 exactly when K1 = -1, K2 = 2 (the matching gains), so
// the tracking cost has its minimum, 0, there.
std::string known_minimum(const std::string& algorithm, int evaluations) {
  return "[tune]\nalgorithm = \"" + algorithm + "\"\nevaluations = " + std::to_string(evaluations) +
         "\nseed = 3\n"
         "[[variable]]\nkey = \"nominal.K1\"\nlower = -3.0\nupper = 1.0\nstart = 0.5\n"
         "[[variable]]\nkey = \"nominal.K2\"\nlower = 0.0\nupper = 4.0\nstart = 3.5\n"
         "[[scenario]]\nfile = \"" +
         kScenario +
         "\"\n"
         "set = [\"law.kind=none\", \"uncertainty.weights=[[0.0]]\", \"run.duration_s=2.0\", \"run.step_s=0.002\", "
         "\"run.record_every_s=0.0\"]\n";
}

TEST(Tune, EveryAlgorithmFamilyReachesAKnownMinimum) {
  const std::vector<std::pair<std::string, int>> algos = {
      {"LN_BOBYQA", 150},   {"LN_SBPLX", 300},   {"LN_COBYLA", 1000}, {"LN_NELDERMEAD", 300},
      {"GN_DIRECT_L", 400}, {"GN_CRS2_LM", 600}, {"GN_ISRES", 1500},  {"GN_MLSL_LDS", 800}};
  for (const auto& [algo, evals] : algos) {
    const fs::path d = workdir(algo);
    const TuneSpec spec = load_tune(write_file(d, known_minimum(algo, evals)).string());
    const TuneResult r = run_tune(spec, (d / "out").string(), quiet());
    const double tol = algo == "GN_ISRES" ? 0.1 : 0.03;
    EXPECT_NEAR(r.best_x[0], -1.0, tol) << algo;
    EXPECT_NEAR(r.best_x[1], 2.0, tol) << algo;
    EXPECT_LT(r.best.cost, r.start.cost * 1e-3) << algo;
    fs::remove_all(d);
  }
}

std::string via_tuning(int evaluations, bool two_scenarios) {
  std::string s =
      "[tune]\nalgorithm = \"LN_BOBYQA\"\nevaluations = " + std::to_string(evaluations) +
      "\n[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 5.0\nupper = 5000.0\nscale = \"log\"\nstart = 10.0\n"
      "[[variable]]\nkey = \"law.dfmrac.tau_s\"\nlower = 0.001\nupper = 0.1\nscale = \"log\"\nstart = 0.05\nround = "
      "\"steps\"\n"
      "[[scenario]]\nfile = \"" +
      kScenario + "\"\nset = [\"run.duration_s=10.0\"]\n";
  if (two_scenarios)
    s += "[[scenario]]\nfile = \"" + std::string(DFMRAC_SOURCE_DIR) +
         "/studies/scenarios/vi_a_chirp.toml\"\nset = [\"run.duration_s=10.0\"]\nweight = 2.0\n";
  return s + "[cost]\ntv_weight = 1e-4\n";
}

TEST(Tune, LowersTheCostAndBestFileReproducesItExactly) {
  const fs::path d = workdir("via");
  const TuneSpec spec = load_tune(write_file(d, via_tuning(40, false)).string());
  const TuneResult r = run_tune(spec, (d / "out").string(), quiet());
  EXPECT_LT(r.best.cost, 0.2 * r.start.cost);
  // tau is rounded to whole steps, never left off the grid
  EXPECT_NEAR(r.best_x[1] / 1e-3, std::round(r.best_x[1] / 1e-3), 1e-9);
  const Problem p = load_scenario((d / "out" / "best.toml").string());
  const SimulationResult s = simulate(p);
  const double cost = s.metrics.ise.sum() + 1e-4 * s.metrics.tv_u;
  EXPECT_EQ(cost, r.best.scenarios[0].cost);
  // Every number in best.toml is the shortest text that reads back to its double (0.007, not
  // toml++'s default 0.0070000000000000001), as in the CSV files (issue 31).
  std::istringstream best(slurp(d / "out" / "best.toml"));
  std::string text;  // the TOML, without the comment lines (which give the version, 0.2.0)
  for (std::string line; std::getline(best, line);)
    if (line.rfind('#', 0) != 0) text += line + "\n";
  const std::regex number(R"((^|[ \[,])(-?[0-9][0-9.eE+-]*)(?=[\],\n]|$))");
  int checked = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it) {
    std::string tok = (*it)[2];
    if (tok.find_first_of(".eE") == std::string::npos) continue;  // an integer
    const std::string shortest = format_number(std::stod(tok));
    if (tok.size() > 2 && tok.compare(tok.size() - 2, 2, ".0") == 0 && shortest.find('.') == std::string::npos)
      tok.resize(tok.size() - 2);  // TOML's 10.0 for the double 10
    EXPECT_EQ(tok, shortest);
    ++checked;
  }
  EXPECT_GT(checked, 5);
  fs::remove_all(d);
}

TEST(Tune, OneAndTwoThreadsGiveIdenticalHistories) {
  const fs::path d = workdir("threads");
  const TuneSpec spec = load_tune(write_file(d, via_tuning(15, true)).string());
  run_tune(spec, (d / "t1").string(), quiet(1));
  run_tune(spec, (d / "t2").string(), quiet(2));
  EXPECT_EQ(slurp(d / "t1" / "history.csv"), slurp(d / "t2" / "history.csv"));
  EXPECT_EQ(slurp(d / "t1" / "best.toml"), slurp(d / "t2" / "best.toml"));
  fs::remove_all(d);
}

TEST(Tune, AnInterruptedRunResumesToTheSameResult) {
  const fs::path d = workdir("resume");
  const TuneSpec spec = load_tune(write_file(d, via_tuning(30, false)).string());
  const TuneResult full = run_tune(spec, (d / "full").string(), quiet());
  // The interrupted run left 12 complete rows and half of the 13th in history.csv.partial.
  const std::string h = slurp(d / "full" / "history.csv");
  std::size_t pos = 0;
  for (int i = 0; i < 13; ++i) pos = h.find('\n', pos) + 1;
  fs::create_directories(d / "cut");
  // As the stream holds them: the fingerprint line, the header, checked rows; the 13th cut.
  std::string stream = stream_head(tune_fingerprint(spec)) + h.substr(0, h.find('\n') + 1);
  for (std::size_t p = h.find('\n') + 1; p < pos; p = h.find('\n', p) + 1)
    stream += checked_row(h.substr(p, h.find('\n', p) - p + 1));
  const std::string row13 = checked_row(h.substr(pos, h.find('\n', pos) - pos + 1));
  std::ofstream(d / "cut" / "history.csv.partial", std::ios::binary) << stream << row13.substr(0, row13.size() / 2);
  TuneRunOptions o = quiet();
  o.resume = true;
  const TuneResult resumed = run_tune(spec, (d / "cut").string(), o);
  EXPECT_EQ(resumed.cached, 12);
  EXPECT_EQ(resumed.best_x, full.best_x);
  EXPECT_EQ(slurp(d / "cut" / "history.csv"), h);
  EXPECT_EQ(slurp(d / "cut" / "best.toml"), slurp(d / "full" / "best.toml"));
  fs::remove_all(d);
}

// K2 alone, K1 = -1 matched, law none, no uncertainty: x = (K2 / 2) xm exactly, so |e| = |K2/2 - 1|
// |xm|. The cost int |du/dt|^2 (u = x + K2 r) grows with K2; the settling constraint |e| <= 0.5
// (from 2 s on) needs |K2/2 - 1| max|xm| <= 0.5, i.e. K2 >= K2* = 2 (1 - 0.5 / max|xm|): the
// constrained optimum is K2*, on the constraint.
std::string settling_problem(const std::string& algorithm, int evaluations) {
  return "[tune]\nalgorithm = \"" + algorithm + "\"\nevaluations = " + std::to_string(evaluations) +
         "\n[[variable]]\nkey = \"nominal.K2\"\nlower = 0.2\nupper = 4.0\nstart = 3.5\n"
         "[[scenario]]\nfile = \"" +
         kScenario +
         "\"\n"
         "set = [\"law.kind=none\", \"uncertainty.weights=[[0.0]]\", \"nominal.K1=-1.0\", \"run.duration_s=12.0\"]\n"
         "[cost]\ntrack_weight = 0.0\nudot_weight = 1.0\n"
         "[[constraint]]\nkind = \"settling_time\"\nband = 0.5\nmax = 2.0\n";
}

TEST(Tune, ConstraintsHoldAtTheBestPointForNativeAndPenaltyAlgorithms) {
  const Problem p = load_scenario(kScenario, {"law.kind=none", "uncertainty.weights=[[0.0]]", "run.duration_s=12.0"});
  const double k2_star = 2.0 * (1.0 - 0.5 / simulate(p).metrics.max_abs_xm(0));
  for (const std::string algo : {"LN_COBYLA", "LN_BOBYQA", "GN_DIRECT_L"}) {
    const fs::path d = workdir("settle_" + algo);
    const TuneSpec spec = load_tune(write_file(d, settling_problem(algo, 60)).string());
    EXPECT_EQ(native_constraints(spec), algo == "LN_COBYLA");
    const TuneResult r = run_tune(spec, (d / "out").string(), quiet());
    EXPECT_TRUE(r.best.feasible) << algo;
    EXPECT_LE(r.best.constraints[0], 0.0) << algo;
    EXPECT_GE(r.best_x[0], k2_star - 1e-9) << algo;  // never on the infeasible side
    EXPECT_LT(r.best_x[0], k2_star + 0.1) << algo;   // and close to the constrained optimum
    // Without the constraint the search runs to the lower bound, which violates it.
    std::string free_body = settling_problem(algo, 60);
    free_body = free_body.substr(0, free_body.find("[[constraint]]"));
    const TuneSpec free_spec = load_tune(write_file(d, free_body).string());
    const TuneResult f = run_tune(free_spec, (d / "free").string(), quiet());
    EXPECT_LT(f.best_x[0], k2_star - 0.5) << algo;
    fs::remove_all(d);
  }
}

TEST(Tune, ConstraintValuesAreTheClosedForms) {
  // K2 = 3: x = 1.5 xm, so the overshoot beyond the reference model's peak is 0.5.
  const fs::path d = workdir("overshoot");
  std::string body = settling_problem("LN_BOBYQA", 10);
  body += "[[constraint]]\nkind = \"overshoot\"\nmax = 0.25\n";
  const TuneSpec spec = load_tune(write_file(d, body).string());
  const TuneEvaluation ev = evaluate_tune(spec, {3.0});
  ASSERT_EQ(ev.constraints.size(), 2u);
  EXPECT_NEAR(ev.constraints[1], 0.5 / 0.25 - 1.0, 1e-9);
  EXPECT_FALSE(ev.feasible);
  // Penalised objective: J + 1e3 sum max(0, c)^2 over the violated constraints.
  double pen = 0.0;
  for (double c : ev.constraints) pen += c > 0.0 ? c * c : 0.0;
  EXPECT_DOUBLE_EQ(ev.objective, ev.cost + 1e3 * pen);
  fs::remove_all(d);
}

// Levenberg-Marquardt from a search that stopped early: on the known-minimum problem (a zero
// residual at K1 = -1, K2 = 2) it converges to the minimum that 8 BOBYQA evaluations do not reach.
TEST(Tune, LevenbergMarquardtRefinementReachesTheMinimum) {
  const fs::path d = workdir("refine");
  const std::string body = known_minimum("LN_BOBYQA", 8);
  const TuneResult coarse = run_tune(load_tune(write_file(d, body).string()), (d / "coarse").string(), quiet());
  EXPECT_GT(coarse.best.cost, 1e-4);
  const TuneSpec spec = load_tune(write_file(d, body + "[refine]\niterations = 30\n").string());
  const TuneResult r = run_tune(spec, (d / "refined").string(), quiet());
  EXPECT_GT(r.refine_evaluations, 0);
  EXPECT_EQ(r.evaluations, coarse.evaluations + r.refine_evaluations);
  EXPECT_LT(r.best.cost, 1e-10);
  EXPECT_NEAR(r.best_x[0], -1.0, 1e-4);
  EXPECT_NEAR(r.best_x[1], 2.0, 1e-4);
  // The least-squares part it minimises is the tracking cost: the residuals' squares sum to it.
  std::vector<double> res;
  const TuneEvaluation ev = evaluate_tune(spec, {-0.5, 2.5}, &res);
  double ss = 0.0;
  for (double v : res) ss += v * v;
  EXPECT_NEAR(ss, ev.cost, 1e-9 * ev.cost);
  fs::remove_all(d);
}

// Several starts run at once on two threads; the history is the same as on one, also for the
// stochastic CRS2 (NLopt's generator is per thread, seeded per start) and with the refinement.
TEST(Tune, ParallelStartsAndRefinementGiveIdenticalHistoriesOnOneAndTwoThreads) {
  const fs::path d = workdir("starts");
  std::string body = via_tuning(31, false);
  body.replace(body.find("LN_BOBYQA"), 9, "GN_CRS2_LM");
  body.replace(body.find("evaluations = 31"), 16, "evaluations = 31\nstarts = 3");
  body += "[refine]\niterations = 2\n";
  const TuneSpec spec = load_tune(write_file(d, body).string());
  const TuneResult r1 = run_tune(spec, (d / "t1").string(), quiet(1));
  run_tune(spec, (d / "t2").string(), quiet(2));
  EXPECT_EQ(slurp(d / "t1" / "history.csv"), slurp(d / "t2" / "history.csv"));
  EXPECT_EQ(slurp(d / "t1" / "best.toml"), slurp(d / "t2" / "best.toml"));
  EXPECT_GT(r1.refine_evaluations, 0);
  // Resuming from the history with its rows in any order (the .partial is written as they come)
  // gives the same files.
  const std::string h = slurp(d / "t1" / "history.csv");
  std::vector<std::string> rows;
  std::size_t pos = h.find('\n') + 1;
  for (std::size_t next; (next = h.find('\n', pos)) != std::string::npos; pos = next + 1)
    rows.push_back(h.substr(pos, next - pos + 1));
  std::string shuffled = stream_head(tune_fingerprint(spec)) + h.substr(0, h.find('\n') + 1);
  for (std::size_t i = rows.size() / 2; i-- > 0;) shuffled += checked_row(rows[i]);  // the first half, reversed
  fs::create_directories(d / "cut");
  std::ofstream(d / "cut" / "history.csv.partial", std::ios::binary) << shuffled;
  TuneRunOptions o = quiet(2);
  o.resume = true;
  run_tune(spec, (d / "cut").string(), o);
  EXPECT_EQ(slurp(d / "cut" / "history.csv"), h);
  fs::remove_all(d);
}

// Multi-start: every start begins at its own point of the cube (none at another's, none at the
// declared start), and the reported best is the best row of the history, not the last one.
TEST(Tune, EachStartBeginsAtItsOwnPointAndTheBestIsTheLowestObjectiveSeen) {
  const fs::path d = workdir("distinct");
  std::string body = known_minimum("LN_NELDERMEAD", 41);
  body.replace(body.find("seed = 3"), 8, "seed = 3\nstarts = 4");
  const TuneSpec spec = load_tune(write_file(d, body).string());
  const TuneResult r = run_tune(spec, (d / "out").string(), quiet(1));
  std::istringstream h(slurp(d / "out" / "history.csv"));
  std::string line;
  std::getline(h, line);  // evaluation,start,u_1,u_2,nominal.K1,nominal.K2,cost,objective,feasible,...
  std::map<int, std::vector<double>> first_u;
  double lowest = INFINITY;
  std::vector<double> lowest_x;
  while (std::getline(h, line)) {
    std::vector<double> f;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) f.push_back(std::stod(cell));
    ASSERT_GE(f.size(), 9u) << line;
    if (first_u.count(static_cast<int>(f[1])) == 0 || f[0] == 1.0)
      first_u[f[0] == 1.0 ? -1 : static_cast<int>(f[1])] = {f[2], f[3]};  // -1: the declared start
    ASSERT_EQ(f[8], 1.0) << "no constraint: every point is feasible";
    if (f[7] < lowest) {
      lowest = f[7];
      lowest_x = {f[4], f[5]};
    }
  }
  ASSERT_EQ(first_u.size(), 5u) << "the declared start and starts 0..3";
  for (auto a = first_u.begin(); a != first_u.end(); ++a)
    for (auto b = std::next(a); b != first_u.end(); ++b)
      if (a->first != -1 || b->first != 0) {  // start 0 begins at the declared start
        EXPECT_NE(a->second, b->second) << "starts " << a->first << " and " << b->first;
      }
  EXPECT_EQ(first_u[-1], first_u[0]);
  EXPECT_EQ(r.best.objective, lowest);
  EXPECT_EQ(r.best_x, lowest_x);
  fs::remove_all(d);
}

std::string tune_error(const std::string& body) {
  const fs::path d = workdir("bad");
  try {
    load_tune(write_file(d, body).string());
  } catch (const InputError& e) {
    fs::remove_all(d);
    return e.what();
  }
  fs::remove_all(d);
  return "";
}

TEST(Tune, BadTuningFilesNameTheProblem) {
  const std::string var = "[[variable]]\nkey = \"law.dfmrac.gamma2\"\n";
  const std::string sc = "[[scenario]]\nfile = \"" + kScenario + "\"\n";
  EXPECT_NE(tune_error("[tune]\nalgoritm = \"LN_BOBYQA\"\n" + var + "lower = 1.0\nupper = 2.0\n" + sc).find("algoritm"),
            std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 2.0\nupper = 2.0\n" + sc).find("lower < upper"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 3.0\nupper = 2.0\n" + sc).find("lower < upper"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 0.0\nupper = 2.0\nscale = \"log\"\n" + sc).find("log scale"),
            std::string::npos);
  EXPECT_NE(
      tune_error("[tune]\nalgorithm = \"LN_NEWUOA2\"\n" + var + "lower = 1.0\nupper = 2.0\n" + sc).find("LN_NEWUOA2"),
      std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 1.0\nupper = 2.0\n").find("[[scenario]]"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\ncombine = \"max\"\n" + var + "lower = 1.0\nupper = 2.0\n" + sc + "[refine]\n")
                .find("sum of squares"),
            std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 1.0\nupper = 2.0\n" + sc +
                       "[[constraint]]\nkind = \"overshot\"\nmax = 1.0\n")
                .find("overshot"),
            std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 1.0\nupper = 2.0\n" + sc +
                       "[[constraint]]\nkind = \"overshoot\"\nmax = -1.0\n")
                .find("constraint[1].max = -1"),
            std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 1.0\nupper = 2.0\n" + sc +
                       "[[constraint]]\nkind = \"settling_time\"\nmax = 1.0\n")
                .find("needs the band"),
            std::string::npos);
  const std::string settle = "[[constraint]]\nkind = \"settling_time\"\nmax = 1.0\n";
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 1.0\nupper = 2.0\n" + sc + settle + "band = 0.1\n" + settle +
                       "states = [1]\nband = 0.2\n")
                .find("state 1 already has band 0.1 from constraint[1]"),
            std::string::npos);
  // A variable whose start the scenario rejects (omega1 = 1.5 violates eq. 20).
  EXPECT_NE(
      tune_error("[tune]\n[[variable]]\nkey = \"law.dfmrac.omega1\"\nlower = 1.2\nupper = 2.0\n" + sc).find("omega1"),
      std::string::npos);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// Issue 10: round = "steps" applies to a variable's default start too. tau in [0.0101, 0.0202] has
// the midpoint 0.01515 (15.15 steps of 1 ms): loading used to fail on it; the first evaluated point
// is the start rounded to 15 steps.
TEST(Tune, ADefaultStartIsRoundedToWholeSteps) {
  const fs::path d = workdir("round_start");
  const std::string body =
      "[tune]\nevaluations = 2\n[[variable]]\nkey = \"law.dfmrac.tau_s\"\nlower = 0.0101\n"
      "upper = 0.0202\nround = \"steps\"\n[[scenario]]\nfile = \"" +
      kScenario + "\"\nset = [\"run.duration_s=1.0\"]\n";
  const TuneSpec spec = load_tune(write_file(d, body).string());
  EXPECT_DOUBLE_EQ(spec.variables[0].start, 0.01515);
  EXPECT_NEAR(to_physical(spec, start_on_cube(spec))[0], 0.015, 1e-15);
  const TuneResult r = run_tune(spec, (d / "out").string(), quiet());
  EXPECT_NEAR(r.start_x[0], 0.015, 1e-15);
  fs::remove_all(d);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// --set on a tuning file changes its own keys before it is read (the command's --set); a scenario
// path stays relative to the file.
TEST(Tune, OverridesChangeTheTuningFilesOwnKeys) {
  const fs::path d = workdir("set");
  const fs::path f = d / "t.toml";
  fs::copy_file(kScenario, d / "sc.toml");
  std::ofstream(f) << "[tune]\nalgorithm = \"LN_BOBYQA\"\nevaluations = 5\n"
                      "[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 10.0\nupper = 1000.0\n"
                      "[[scenario]]\nfile = \"sc.toml\"\n";
  const TuneSpec t =
      load_tune(f.string(), {"tune.algorithm=\"LN_SBPLX\"", "tune.evaluations=17", "variable[1].upper=500.0"});
  EXPECT_EQ(t.algorithm, "LN_SBPLX");
  EXPECT_EQ(t.evaluations, 17);
  EXPECT_EQ(t.variables[0].upper, 500.0);
  EXPECT_EQ(fs::path(t.scenarios[0].path), d / "sc.toml");
  try {
    load_tune(f.string(), {"tune.evaluatons=3"});
    ADD_FAILURE() << "a misspelt key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("evaluatons"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

// A best value on a variable's bound is flagged in the report and in best.toml: the known minimum
// K1 = -1 (known_minimum) lies outside K1 in [-3, -1.5], so the search ends on the upper bound.
TEST(Tune, ABestValueOnABoundIsFlagged) {
  const fs::path d = workdir("bound");
  const fs::path f = write_file(d, known_minimum("LN_BOBYQA", 60));
  const TuneResult r = run_tune(load_tune(f.string(), {"variable[1].upper=-1.5", "variable[1].start=-2.5"}),
                                (d / "out").string(), quiet());
  ASSERT_EQ(r.best_x[0], -1.5);
  const std::string note = "At a bound: nominal.K1 = -1.5 (upper)";
  EXPECT_NE(slurp(d / "out" / "report.md").find(note), std::string::npos);
  EXPECT_NE(slurp(d / "out" / "report.md").find("| upper |"), std::string::npos);
  EXPECT_EQ(slurp(d / "out" / "report.md").find("nominal.K2 = "), std::string::npos);  // K2 is inside its range
  EXPECT_NE(slurp(d / "out" / "best.toml").find("# " + note), std::string::npos);
  fs::remove_all(d);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// Issue 13, certified tuning: a gamma2 search on VI.A against int e^2 + 1e-2 TV(u), whose optimum
// (a low gamma2) has a rigorous bound above 0.05.
std::string certified_problem(double max_bound, const std::string& scenario_sets = "") {
  return "[tune]\nalgorithm = \"LN_COBYLA\"\nevaluations = 80\nseed = 1\n"
         "[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 5.0\nupper = 5000.0\nscale = \"log\"\nstart = 200.0\n"
         "[[scenario]]\nfile = \"" +
         kScenario + "\"\nset = [\"run.duration_s=10.0\"" + scenario_sets +
         "]\n"
         "[cost]\ntrack_weight = 1.0\ntv_weight = 1e-2\n"
         "[[constraint]]\nkind = \"rigorous_bound\"\nmax = " +
         std::to_string(max_bound) + "\n";
}

TEST(Tune, RigorousBoundConstraintIsTheoremOnesBound) {
  const fs::path d = workdir("rigorous");
  const TuneSpec spec = load_tune(write_file(d, certified_problem(0.05)).string());
  const TuneEvaluation at200 = evaluate_tune(spec, {200.0}), at800 = evaluate_tune(spec, {800.0});
  const BoundReport br = bound_report(load_scenario(kScenario, {"run.duration_s=10.0", "law.dfmrac.gamma2=200.0"}));
  ASSERT_TRUE(br.applicable);
  EXPECT_EQ(at200.scenarios[0].constraints[0], br.rigorous_e_bound);
  EXPECT_NEAR(br.rigorous_e_bound, 0.0872, 1e-4);  // docs/theory.md section 3
  EXPECT_DOUBLE_EQ(at200.constraints[0], br.rigorous_e_bound / 0.05 - 1.0);
  EXPECT_FALSE(at200.feasible);
  // d_lambda is proportional to 1/gamma2 and lambda does not depend on it: 4 x gamma2 halves the bound.
  EXPECT_NEAR(at800.scenarios[0].constraints[0], br.rigorous_e_bound / 2.0, 1e-12);
  EXPECT_TRUE(at800.feasible);
  fs::remove_all(d);
}

TEST(Tune, CertifiedTuningMeetsTheBoundThatTheFreeOptimumMisses) {
  const fs::path d = workdir("certified");
  const TuneResult c =
      run_tune(load_tune(write_file(d, certified_problem(0.05)).string()), (d / "c").string(), quiet());
  const TuneResult f = run_tune(load_tune(write_file(d, certified_problem(1e6)).string()), (d / "f").string(), quiet());
  const double bound_c = c.best.scenarios[0].constraints[0], bound_f = f.best.scenarios[0].constraints[0];
  EXPECT_TRUE(c.best.feasible);
  EXPECT_LE(bound_c, 0.05 * (1.0 + 1e-9));
  EXPECT_GT(bound_c, 0.049);  // the constraint is active: the cost pulls gamma2 down onto it
  EXPECT_GT(bound_f, 0.06);   // without it the optimum's bound is well above 0.05
  EXPECT_LT(f.best.cost, c.best.cost);
  EXPECT_NE(slurp(d / "c" / "report.md").find("| rigorous_bound | all | 0.05 |"), std::string::npos);
  fs::remove_all(d);
}

TEST(Tune, AScenarioTheTheoremDoesNotCoverIsInfeasibleWithItsReason) {
  const fs::path d = workdir("uncovered");
  // Under MRAC no DF-MRAC theorem applies: the bound is NaN, the point infeasible, the report says why.
  std::string body = certified_problem(0.05, ", \"law.kind=mrac\"");
  body.replace(body.find("law.dfmrac.gamma2"), 17, "law.mrac.gamma");
  const TuneSpec spec = load_tune(write_file(d, body).string());
  const TuneEvaluation ev = evaluate_tune(spec, {200.0});
  EXPECT_TRUE(std::isnan(ev.scenarios[0].constraints[0]));
  EXPECT_EQ(ev.constraints[0], TuneConstraint::kNotCovered);
  EXPECT_FALSE(ev.feasible);
  TuneSpec small = spec;
  small.evaluations = 3;
  run_tune(small, (d / "out").string(), quiet());
  const std::string report = slurp(d / "out" / "report.md");
  EXPECT_NE(report.find("not covered (scenario 1: "), std::string::npos) << report;
  EXPECT_NE(slurp(d / "out" / "history.csv").find(",nan"), std::string::npos);
  // states and bands mean nothing for a bound on |e|.
  EXPECT_NE(tune_error(certified_problem(0.05) + "states = [1]\n").find("give no states"), std::string::npos);
  EXPECT_NE(tune_error(certified_problem(0.05) + "band = 0.1\n").find("only a settling_time constraint takes a band"),
            std::string::npos);
  fs::remove_all(d);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// Issue 13, a delay-margin constraint: a gamma2 search on VI.A whose tracking optimum is a high
// gain, which the margin of the input channel limits (a larger gamma2 tolerates less delay).
std::string margin_problem(const std::string& constraint) {
  return "[tune]\nalgorithm = \"LN_COBYLA\"\nevaluations = 60\nseed = 1\n"
         "[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 5.0\nupper = 5000.0\nscale = \"log\"\nstart = 100.0\n"
         "[[scenario]]\nfile = \"" +
         kScenario +
         "\"\nset = [\"run.duration_s=10.0\", \"run.record_every_s=0.0\"]\n"
         "[[constraint]]\nkind = \"delay_margin\"\n" +
         constraint;
}

// Measured with `dfmrac margin` (tolerance 0.1, 10 s runs): 0.022, 0.018, 0.015, 0.009, 0 s at
// gamma2 = 10, 50, 100, 200, 2000.
const std::string kMargin = "channel = 1\nmin_s = 0.015\ntolerance = 0.1\n";

TEST(Tune, DelayMarginConstraintIsTheMarginBisection) {
  const fs::path d = workdir("margin");
  const TuneSpec spec = load_tune(write_file(d, margin_problem(kMargin)).string());
  for (double gamma2 : {50.0, 2000.0}) {
    SCOPED_TRACE(gamma2);
    const TuneEvaluation ev = evaluate_tune(spec, {gamma2});
    const Problem p = load_scenario(
        kScenario, {"run.duration_s=10.0", "run.record_every_s=0.0", "law.dfmrac.gamma2=" + std::to_string(gamma2)});
    const DelayMarginResult m = delay_margin(p, 0, 0.03, 0.1, {});  // max_delay_s: 2 min_s
    EXPECT_EQ(ev.scenarios[0].constraints[0], m.margin_s);
    EXPECT_DOUBLE_EQ(ev.constraints[0], 1.0 - m.margin_s / 0.015);
    EXPECT_EQ(ev.feasible, m.margin_s >= 0.015);
  }
  const double low = evaluate_tune(spec, {50.0}).scenarios[0].constraints[0];
  const double high = evaluate_tune(spec, {2000.0}).scenarios[0].constraints[0];
  EXPECT_GE(low, 0.015);  // a low gain meets the constraint, a high one does not
  EXPECT_LT(high, 0.015);
  fs::remove_all(d);
}

TEST(Tune, DelayMarginTuningStopsAtTheSmallestMarginAllowed) {
  const fs::path d = workdir("margin_run");
  // A second constraint whose bisection stops at 0.01 s, below the margin: the report gives a lower bound.
  const std::string capped =
      "[[constraint]]\nkind = \"delay_margin\"\nchannel = 1\nmin_s = 0.005\nmax_delay_s = 0.01\ntolerance = 0.1\n";
  const TuneResult r =
      run_tune(load_tune(write_file(d, margin_problem(kMargin) + capped).string()), (d / "out").string(), quiet());
  EXPECT_TRUE(r.best.feasible);
  EXPECT_GE(r.best.scenarios[0].constraints[0], 0.015);
  // The tracking cost falls as gamma2 rises, so the constraint stops the search: the best gain is
  // above the start's half and below 200 (margin 0.009).
  EXPECT_GT(r.best_x[0], 50.0);
  EXPECT_LT(r.best_x[0], 200.0);
  const std::string report = slurp(d / "out" / "report.md");
  EXPECT_NE(report.find("| delay_margin | channel 1 | at least 0.015 |"), std::string::npos) << report;
  EXPECT_NE(report.find("| delay_margin | channel 1 | at least 0.005 | >= 0.01 (no failure up to max_delay_s) | "
                        ">= 0.01 (no failure up to max_delay_s) | yes |"),
            std::string::npos)
      << report;
  fs::remove_all(d);
}

TEST(Tune, BadDelayMarginConstraintsAreNamed) {
  EXPECT_NE(tune_error(margin_problem(kMargin + "max = 1.0\n"))
                .find("constraint[1].max: a delay_margin constraint takes min_s"),
            std::string::npos);
  EXPECT_NE(tune_error(margin_problem("min_s = 0.02\ntolerance = 0.1\n")).find("constraint[1].channel"),
            std::string::npos);
  EXPECT_NE(
      tune_error(margin_problem("channel = 1\nmin_s = 0.02\ntolerance = 0.0\n")).find("constraint[1].tolerance = 0"),
      std::string::npos);
  EXPECT_NE(tune_error(margin_problem(kMargin + "max_delay_s = 0.01\n")).find("need a finite value >= min_s"),
            std::string::npos);
  std::string overshoot = certified_problem(0.05);
  overshoot.replace(overshoot.find("rigorous_bound"), 14, "overshoot");
  EXPECT_NE(tune_error(overshoot + "channel = 1\n").find("only a delay_margin constraint takes channel"),
            std::string::npos);
  // A channel the scenario does not have: named when the file is loaded, before any output exists.
  EXPECT_NE(
      tune_error(margin_problem("channel = 2\nmin_s = 0.02\ntolerance = 0.1\n")).find("constraint[1].channel = 2: "),
      std::string::npos);
  // A top delay over half the run cannot show a margin (run.duration_s = 20 s in the scenario).
  EXPECT_NE(tune_error(margin_problem(kMargin + "max_delay_s = 10.5\n"))
                .find("constraint[1].max_delay_s = 10.5: need at most half"),
            std::string::npos);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// The step-response constraints are the simulator's figures of merit at the candidate: the
// second-order plant (tests/data/step) overshoots 25.4 %, and state 2, which the step does not move,
// has no figure, so a constraint on it is infeasible (NaN), never met.
TEST(Tune, StepResponseConstraintsAreTheFiguresOfMerit) {
  const fs::path d = workdir("step");
  const std::string so = std::string(DFMRAC_SOURCE_DIR) + "/tests/data/step/second_order.toml";
  auto spec_with = [&](const std::string& constraint) {
    return load_tune(write_file(d,
                                "[tune]\nalgorithm = \"LN_BOBYQA\"\nevaluations = 5\n"
                                "[[variable]]\nkey = \"run.step_band\"\nlower = 0.01\nupper = 0.05\nstart = 0.02\n"
                                "[[scenario]]\nfile = \"" +
                                    so + "\"\n[[constraint]]\n" + constraint)
                         .string());
  };
  const Metrics m = simulate(load_scenario(so, {"run.step_band=0.03"})).metrics;
  const TuneEvaluation over = evaluate_tune(spec_with("kind = \"step_overshoot\"\nstates = [1]\nmax = 30.0\n"), {0.03});
  EXPECT_EQ(over.scenarios[0].constraints[0], m.step_overshoot_pct(0));
  EXPECT_TRUE(over.feasible);
  const TuneEvaluation tight =
      evaluate_tune(spec_with("kind = \"step_overshoot\"\nstates = [1]\nmax = 20.0\n"), {0.03});
  EXPECT_FALSE(tight.feasible);
  EXPECT_DOUBLE_EQ(tight.constraints[0], m.step_overshoot_pct(0) / 20.0 - 1.0);
  const TuneEvaluation rise = evaluate_tune(spec_with("kind = \"rise_time\"\nstates = [1]\nmax = 1.0\n"), {0.03});
  EXPECT_EQ(rise.scenarios[0].constraints[0], m.step_rise_time_s(0));
  const TuneEvaluation settle =
      evaluate_tune(spec_with("kind = \"step_settling_time\"\nstates = [1]\nmax = 5.0\n"), {0.03});
  EXPECT_EQ(settle.scenarios[0].constraints[0], m.step_settling_time_s(0));
  const TuneEvaluation none = evaluate_tune(spec_with("kind = \"rise_time\"\nstates = [2]\nmax = 1.0\n"), {0.03});
  EXPECT_TRUE(std::isnan(none.scenarios[0].constraints[0]));
  EXPECT_FALSE(none.feasible);
  // Under the penalty (BOBYQA) it ranks below the covered infeasible point and above divergence (the
  // floor, 1e6), where c = 1000 alone would make 1e9.
  EXPECT_GT(none.objective, tight.objective);
  EXPECT_LT(none.objective, 1e6);
  fs::remove_all(d);
}

}  // namespace
}  // namespace dfmrac
