// dfmrac: the command-line front end. Thin: parse arguments, call the library, map outcomes
// to exit codes (see README, "Exit codes"):
//   0 success, 1 internal error, 2 bad input, 3 output could not be written, 4 diverged run.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "dfmrac/batch.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/version.hpp"

namespace {

constexpr int kExitInternal = 1, kExitInput = 2, kExitIo = 3, kExitDiverged = 4;

std::string joined_command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

int cmd_simulate(const std::string& scenario, const std::vector<std::string>& sets, const std::string& out) {
  const dfmrac::Problem p = dfmrac::load_scenario(scenario, sets);
  const dfmrac::SimulationResult res = dfmrac::simulate(p);
  dfmrac::write_simulation(out, p, res, scenario, sets);
  const auto& m = res.metrics;
  std::printf("%s: %s, %ld steps to t = %.6g s; max|e| = %.4g, RMS e = %.4g, max|e| last half = %.4g, max|u| = %.4g\n",
              p.name.empty() ? scenario.c_str() : p.name.c_str(), dfmrac::SimulationResult::status_name(res.status),
              res.steps, res.t_end, m.max_e, m.rms_e, m.max_e_last_half, m.max_u);
  std::printf("wrote %s/trajectory.csv and %s/summary.json\n", out.c_str(), out.c_str());
  if (!res.completed()) {
    std::fprintf(stderr, "dfmrac: %s\n", res.message.c_str());
    return kExitDiverged;
  }
  return 0;
}

int cmd_batch(const std::string& file, const std::vector<std::string>& sets, const std::string& out, int threads,
              const std::string& command_line) {
  const dfmrac::BatchFile b = dfmrac::load_batch(file);
  const dfmrac::BatchOutcome o = dfmrac::run_batch(b, out, threads, sets, command_line);
  std::printf("%s: %d runs completed, %d diverged; wrote %s/ (metrics.csv, metrics.md, one folder per run%s)\n",
              b.name.c_str(), o.completed, o.diverged, out.c_str(), b.plot_script.empty() ? "" : ", plots");
  for (const auto& d : o.diverged_names) std::printf("  diverged: %s\n", d.c_str());
  return 0;  // a diverged run inside a study is a finding, reported in the table
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dfmrac: derivative-free model reference adaptive control toolkit (Yucelen & Calise 2011)"};
  app.set_version_flag("--version", std::string(dfmrac::kVersion) + " (" + dfmrac::kGitCommit + ")");
  app.require_subcommand(1);

  std::string scenario, out = "out", batch_file;
  std::vector<std::string> sets;
  int threads = 0;

  CLI::App* sim = app.add_subcommand("simulate", "Run one scenario; write DIR/trajectory.csv and DIR/summary.json");
  sim->add_option("scenario", scenario, "Scenario file (TOML)")->required();
  sim->add_option("--set", sets, "Override a scenario key, e.g. --set law.dfmrac.gamma2=300 (repeatable)");
  sim->add_option("--out", out, "Output folder (created if missing)")->capture_default_str();

  CLI::App* bat = app.add_subcommand("batch", "Run a batch study of scenarios in parallel and tabulate the metrics");
  bat->add_option("file", batch_file, "Batch file (TOML)")->required();
  bat->add_option("--set", sets, "Override a key in every run's scenario (repeatable)");
  bat->add_option("--out", out, "Output folder (created if missing)")->capture_default_str();
  bat->add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitInput;
  }

  try {
    if (*sim) return cmd_simulate(scenario, sets, out);
    if (*bat) return cmd_batch(batch_file, sets, out, threads, joined_command_line(argc, argv));
  } catch (const dfmrac::InputError& e) {
    std::fprintf(stderr, "dfmrac: %s\n", e.what());
    return kExitInput;
  } catch (const dfmrac::IoError& e) {
    std::fprintf(stderr, "dfmrac: %s\n", e.what());
    return kExitIo;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dfmrac: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitInternal;
}
