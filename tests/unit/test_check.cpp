// `dfmrac check`: each kind of file is recognised and read as its command reads it, every
// scenario it names built, so a bad run inside a batch or a margin study is found without running.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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
  EXPECT_NE(error_of(src("studies/tradeoff/psi_vs_alpha.toml"), {"law.dfmrac.gamma2=1"})
                .find("a study file takes no overrides"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dfmrac
