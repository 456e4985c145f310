// dfmrac simulate SCENARIO: one run, written to DIR/trajectory.csv and DIR/summary.json.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/analysis.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac::cli {
namespace {

struct SimulateArgs {
  std::string scenario, out = "out";
  std::vector<std::string> sets;
  bool step_check = false;
};

// summary.json's "bounds" in one line: the bound where a theorem covers the run, and the last half's
// max|e| against it where the run completed; otherwise why there is none.
void print_bound(const Problem& p, const SimulationResult& res) {
  const BoundReport br = bound_report(p);
  if (!br.applicable) {
    std::printf("bound: none (%s: %s)\n", br.theorem.c_str(), br.reason.c_str());
    return;
  }
  const double last = res.metrics.max_e_last_half;
  if (res.completed() && !std::isnan(last))
    std::printf("bound: max|e| last half = %.4g %s the rigorous bound %.4g (%s)\n", last,
                last <= br.rigorous_e_bound ? "is within" : "EXCEEDS", br.rigorous_e_bound, br.theorem.c_str());
  else
    std::printf("bound: the rigorous bound %.4g (%s); not compared: the run did not complete\n", br.rigorous_e_bound,
                br.theorem.c_str());
}

int simulate_command(const SimulateArgs& a) {
  std::vector<std::string> sets = a.sets;
  if (a.step_check) sets.push_back("run.step_check=true");
  const Problem p = load_scenario(a.scenario, sets);
  ensure_writable_dir(a.out);
  const OutputLock lock(a.out);  // a second run on the same folder fails now, not after its work
  for (const char* f : {"trajectory.csv", "summary.json"}) check_output_file(a.out + "/" + f);
  const SimulationResult res = simulate(p);
  write_simulation(a.out, p, res, a.scenario, sets);
  const auto& m = res.metrics;
  char last_half[32] = "not reached";
  if (!std::isnan(m.max_e_last_half)) std::snprintf(last_half, sizeof last_half, "%.4g", m.max_e_last_half);
  std::printf("%s: %s, %ld steps to t = %.6g s; max|e| = %.4g, RMS e = %.4g, max|e| last half = %s, max|u| = %.4g\n",
              p.name.empty() ? a.scenario.c_str() : p.name.c_str(), SimulationResult::status_name(res.status),
              res.steps, res.t_end, m.max_e, m.rms_e, last_half, m.max_u);
  print_bound(p, res);
  if (res.step_check) std::printf("step check: %s\n", res.step_check->summary().c_str());
  std::printf("wrote %s/trajectory.csv and %s/summary.json\n", a.out.c_str(), a.out.c_str());
  if (!res.completed()) {
    std::fprintf(stderr, "dfmrac: %s\n", res.message.c_str());
    return kExitDiverged;
  }
  return 0;
}

}  // namespace

Command add_simulate(CLI::App& app) {
  auto a = std::make_shared<SimulateArgs>();
  Command c;
  c.app = app.add_subcommand("simulate", "Run one scenario; write DIR/trajectory.csv and DIR/summary.json");
  c.app->add_option("scenario", a->scenario, "Scenario file (TOML)")->required();
  c.app->add_option("--set", a->sets, "Override a scenario key, e.g. --set law.dfmrac.gamma2=300 (repeatable)");
  c.app->add_option("--out", a->out, "Output folder (created if missing)")->capture_default_str();
  c.app->add_flag("--step-check", a->step_check,
                  "Also run at half the step and report each metric's change (run.step_check)");
  c.run = [a](const Context&) { return simulate_command(*a); };
  return c;
}

}  // namespace dfmrac::cli
