// Tuning: every algorithm family finds a known minimum through the file/variables/scales path;
// tuning VI.A lowers the cost and best.toml reproduces it exactly; 1 and 2 threads give identical
// histories; an interrupted run resumes to the same result; bad tuning files are rejected.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/tune.hpp"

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

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
}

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
         "[[scenario]]\nfile = \"" + kScenario + "\"\n"
         "set = [\"law.kind=none\", \"uncertainty.weights=[[0.0]]\", \"run.duration_s=5.0\", \"run.record_every_s=0.0\"]\n";
}

TEST(Tune, EveryAlgorithmFamilyReachesAKnownMinimum) {
  const std::vector<std::pair<std::string, int>> algos = {{"LN_BOBYQA", 150},  {"LN_SBPLX", 300},  {"LN_COBYLA", 1000},
                                                          {"LN_NELDERMEAD", 300}, {"GN_DIRECT_L", 400}, {"GN_CRS2_LM", 600},
                                                          {"GN_ISRES", 1500}, {"GN_MLSL_LDS", 800}};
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
  std::string s = "[tune]\nalgorithm = \"LN_BOBYQA\"\nevaluations = " + std::to_string(evaluations) +
                  "\n[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 5.0\nupper = 5000.0\nscale = \"log\"\nstart = 10.0\n"
                  "[[variable]]\nkey = \"law.dfmrac.tau_s\"\nlower = 0.001\nupper = 0.1\nscale = \"log\"\nstart = 0.05\nround = \"steps\"\n"
                  "[[scenario]]\nfile = \"" + kScenario + "\"\nset = [\"run.duration_s=10.0\"]\n";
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
  std::ofstream(d / "cut" / "history.csv.partial", std::ios::binary) << h.substr(0, pos + (h.find('\n', pos) - pos) / 2);
  TuneRunOptions o = quiet();
  o.resume = true;
  const TuneResult resumed = run_tune(spec, (d / "cut").string(), o);
  EXPECT_EQ(resumed.cached, 12);
  EXPECT_EQ(resumed.best_x, full.best_x);
  EXPECT_EQ(slurp(d / "cut" / "history.csv"), h);
  EXPECT_EQ(slurp(d / "cut" / "best.toml"), slurp(d / "full" / "best.toml"));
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
  EXPECT_NE(tune_error("[tune]\nalgoritm = \"LN_BOBYQA\"\n" + var + "lower = 1.0\nupper = 2.0\n" + sc).find("algoritm"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 2.0\nupper = 2.0\n" + sc).find("lower < upper"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 3.0\nupper = 2.0\n" + sc).find("lower < upper"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 0.0\nupper = 2.0\nscale = \"log\"\n" + sc).find("log scale"), std::string::npos);
  EXPECT_NE(tune_error("[tune]\nalgorithm = \"LN_NEWUOA2\"\n" + var + "lower = 1.0\nupper = 2.0\n" + sc).find("LN_NEWUOA2"),
            std::string::npos);
  EXPECT_NE(tune_error("[tune]\n" + var + "lower = 1.0\nupper = 2.0\n").find("[[scenario]]"), std::string::npos);
  // A variable whose start the scenario rejects (omega1 = 1.5 violates eq. 20).
  EXPECT_NE(tune_error("[tune]\n[[variable]]\nkey = \"law.dfmrac.omega1\"\nlower = 1.2\nupper = 2.0\n" + sc).find("omega1"),
            std::string::npos);
}

}  // namespace
}  // namespace dfmrac
