// dfmrac loop SCENARIO: the linear loop with the adaptive weights frozen (loop.hpp): gain, phase,
// delay and disk margins per input channel, and with --json the state-space arrays for
// python-control and the frequency response.
#include "dfmrac/loop.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/scenario.hpp"

namespace dfmrac::cli {
namespace {

struct LoopArgs {
  std::string scenario, weights = "adaptive";
  std::vector<std::string> sets;
  std::vector<double> omega;
  LoopQuery query;
  bool json = false;
};

}  // namespace

Command add_loop(CLI::App& app) {
  auto a = std::make_shared<LoopArgs>();
  Command c;
  c.app = app.add_subcommand("loop", "Gain, phase, delay and disk margins of the loop with the weights frozen");
  c.app->add_option("scenario", a->scenario, "Scenario file (TOML)")->required();
  c.app->add_option("--set", a->sets, "Override a scenario key (repeatable)");
  CLI::Option* at = c.app->add_option("--at", a->query.at_s,
                                      "Freeze time in (0, run.duration_s], whole steps (default: the run's end)");
  c.app->add_option("--weights", a->weights, "adaptive (W_hat, D_hat at --at) or zero (the nominal controller)");
  c.app->add_option("--omega", a->omega, "Frequency range MIN MAX in rad/s (default: from the loop's eigenvalues)")
      ->expected(2);
  c.app->add_option("--points", a->query.points, "Frequency-response points in the JSON (default 200)");
  c.app->add_flag("--json", a->json, "Print JSON (margins, state-space arrays, frequency response)");
  c.check = [a, at] {
    if (at->count() && std::isnan(a->query.at_s)) return std::string("--at = nan: need a time in (0, run.duration_s]");
    if (a->weights != "adaptive" && a->weights != "zero")
      return "--weights = \"" + a->weights + "\": need \"adaptive\" or \"zero\"";
    return std::string();
  };
  c.run = [a](const Context&) {
    a->query.weights = a->weights == "zero" ? LoopQuery::Weights::kZero : LoopQuery::Weights::kAdaptive;
    if (a->omega.size() == 2) a->query.omega_min = a->omega[0], a->query.omega_max = a->omega[1];
    const LoopAnalysis r = loop_analysis(load_scenario(a->scenario, a->sets), a->query);
    std::fputs((a->json ? loop_json(r, true, true) : loop_text(r, a->scenario)).c_str(), stdout);
    return 0;
  };
  return c;
}

}  // namespace dfmrac::cli
