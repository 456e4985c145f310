// `dfmrac check`: each kind of file is recognised and read as its command reads it, every
// scenario it names built, so a bad run inside a batch or a margin study is found without running.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "dfmrac/error.hpp"
#include "dfmrac/workflows/check.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

std::string src(const std::string& rel) { return std::string(DFMRAC_SOURCE_DIR) + "/" + rel; }

std::string error_of(const std::string& path, const std::vector<std::string>& sets = {}) {
  try {
    (void)check_file(path, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Check, EveryKindIsRecognisedAndSummarised) {
  const CheckReport s = check_file(src("studies/scenarios/vi_a_square.toml"));
  EXPECT_EQ(s.kind, "scenario");
  EXPECT_EQ(s.summary, "1 state, 1 input, law dfmrac, original row, 20000 steps; Theorem 1 covers it");
  EXPECT_NE(check_file(src("studies/scenarios/vi_a_square.toml"), {"plant.lambda=0.5"})
                .summary.find("no bound applies: plant.lambda"),
            std::string::npos);
  EXPECT_EQ(check_file(src("studies/tradeoff/psi_vs_alpha.toml")).summary,
            "a bounds study, a grid of 4491 points over 3 axes, 20 outputs");
  EXPECT_EQ(check_file(src("studies/robustness/vi_a_designs.toml")).summary,
            "a simulation study, 1000 samples (latin_hypercube) of 5 variables, 6 outputs");
  EXPECT_EQ(check_file(src("studies/tuning/via_dfmrac.toml")).kind, "tune");
  EXPECT_EQ(check_file(src("studies/gtm/gtm.toml")).summary, "23 runs, a plot step");
  EXPECT_EQ(check_file(src("studies/gtm/margins.toml")).summary, "15 runs x 2 channels, delays up to 0.5 s");
}

// The tutorial's files (docs/tutorial.md) stay valid, and its plant stays inside Theorem 1.
TEST(Check, TheTutorialsFilesAreValid) {
  EXPECT_EQ(check_file(src("examples/pitch.toml")).summary,
            "2 states, 1 input, law dfmrac, original row, 24000 steps; Theorem 1 covers it");
  EXPECT_EQ(check_file(src("examples/pitch_lqr.toml")).summary,
            "3 states, 1 input, law dfmrac, original row, 24000 steps; Theorem 1 covers it");
  EXPECT_EQ(check_file(src("examples/pitch_sweep.toml")).summary,
            "a simulation study, a grid of 15 points over 2 axes, 4 outputs");
  EXPECT_EQ(check_file(src("examples/pitch_tune.toml")).kind, "tune");
}

TEST(Check, ABadRunOfABatchOrAnOverrideIsFoundWithoutRunning) {
  const fs::path dir = fs::temp_directory_path() / ("dfmrac_check_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string batch = (dir / "b.toml").string();
  std::ofstream(batch) << "[[run]]\nname = \"a\"\nscenario = \"" << src("studies/scenarios/vi_a_square.toml")
                       << "\"\n[[run]]\nname = \"b\"\nscenario = \"" << src("studies/scenarios/vi_a_square.toml")
                       << "\"\nset = [\"law.dfmrac.tau_s=0.0105\"]\n";
  EXPECT_NE(error_of(batch).find("law.dfmrac.tau_s = 0.0105"), std::string::npos) << error_of(batch);
  EXPECT_NE(error_of(src("studies/scenarios/vi_a_square.toml"), {"law.dfmrac.omega1=2"}).find("omega1"),
            std::string::npos);
  // --set as the file's command reads it (issue 31): a study's scenario key, a tuning file's key.
  EXPECT_EQ(error_of(src("studies/tradeoff/psi_vs_alpha.toml"), {"law.dfmrac.gamma2=1"}), "");
  EXPECT_NE(error_of(src("studies/robustness/vi_a_designs.toml"), {"law.dfmrac.gamma2=-5"})
                .find("law.dfmrac.gamma2[1] = -5: need > 0"),
            std::string::npos)
      << error_of(src("studies/robustness/vi_a_designs.toml"), {"law.dfmrac.gamma2=-5"});
  EXPECT_NE(check_file(src("studies/tuning/via_dfmrac.toml"), {"tune.evaluations=5"}).summary.find("5 evaluations"),
            std::string::npos);
  EXPECT_NE(error_of(src("studies/margins/delayed_first_order.toml"), {"run.step_s=-1"}).find("run.step_s"),
            std::string::npos);
  fs::remove_all(dir);
}

// Every study the repository ships passes check, its points built as above.
TEST(Check, EveryShippedStudyBuildsItsPoints) {
  int studies = 0;
  for (const auto& e : fs::recursive_directory_iterator(src("studies"))) {
    if (e.path().extension() != ".toml") continue;
    std::ifstream is(e.path());
    const std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
    if (text.find("[study]") == std::string::npos) continue;
    ++studies;
    EXPECT_EQ(error_of(e.path().string()), "") << e.path();
  }
  EXPECT_GE(studies, 20);
}

// A study's points are built at point 0 and at each grid value (a sampled variable's extremes), so that an axis value
// the scenario refuses is found by check, not by the rows of a run (issue 31).
TEST(Check, AStudyAxisValueTheScenarioRefusesIsFoundWithoutRunning) {
  const fs::path dir = fs::temp_directory_path() / ("dfmrac_check_axis_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string grid = (dir / "grid.toml").string(), sampled = (dir / "sampled.toml").string();
  const std::string head = "[study]\nname = \"s\"\nkind = \"simulation\"\nscenario = \"" +
                           src("studies/scenarios/vi_a_square.toml") + "\"\noutputs = [\"max_e\"]\n";
  // tau = 0.0105 s is not a whole number of steps of 1 ms: the grid's last tau cannot be built.
  std::ofstream(grid) << head << "[[axis]]\nname = \"tau_s\"\nvalues = [0.01, 0.02, 0.0105]\n"
                      << "[[axis]]\nname = \"gamma2\"\nvalues = [100.0, 200.0]\n";
  EXPECT_EQ(error_of(grid),
            "study s: the point with tau_s = 0.0105 cannot be built: " + src("studies/scenarios/vi_a_square.toml") +
                ": law.dfmrac.tau_s = 0.0105: need a whole number of steps of run.step_s = 0.001 (ratio is 10.5)")
      << error_of(grid);
  // A sampled Omega1 whose upper end leaves (0, 1]: found at the variable's largest sample.
  std::ofstream(sampled) << head << "[sampling]\nmethod = \"monte_carlo\"\ncount = 50\nseed = 3\n"
                         << "[[variable]]\nname = \"omega1\"\ndistribution = \"uniform\"\nlow = 0.5\nhigh = 1.5\n";
  EXPECT_NE(error_of(sampled).find("study s: the point with omega1 = 1."), std::string::npos) << error_of(sampled);
  // The same study with its values inside: the summary as before.
  std::ofstream(grid) << head << "[[axis]]\nname = \"tau_s\"\nvalues = [0.01, 0.02]\n";
  EXPECT_EQ(check_file(grid).summary, "a simulation study, a grid of 2 points over 1 axis, 1 output");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dfmrac
