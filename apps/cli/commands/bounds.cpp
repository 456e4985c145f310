// dfmrac bounds SCENARIO: Theorem 1 / Corollaries 1-2 (Theorem 4 with the input law) of a scenario;
// the analysis is the library's (bounds_analysis, analysis.hpp).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/analysis.hpp"
#include "dfmrac/scenario.hpp"

namespace dfmrac::cli {
namespace {

struct BoundsArgs {
  std::string scenario;
  std::vector<std::string> sets;
  BoundsQuery query;  // given_point and given_r_star are set from the options' counts
  bool json = false;
};

}  // namespace

Command add_bounds(CLI::App& app) {
  auto a = std::make_shared<BoundsArgs>();
  Command c;
  c.app = app.add_subcommand("bounds",
                             "Theorem 1 / Corollary 1-2 bounds (Theorem 4 with the input law) of a DF-MRAC scenario");
  c.app->add_option("scenario", a->scenario, "Scenario file (TOML)")->required();
  c.app->add_option("--set", a->sets, "Override a scenario key (repeatable)");
  CLI::Option* gamma1 = c.app->add_option(
      "--gamma1", a->query.gamma1, "Analysis parameter gamma1 in (lambda_max(omega1'omega1), 1); default: argmin r");
  CLI::Option* alpha = c.app->add_option("--alpha", a->query.alpha, "Analysis parameter alpha in (1, 1/gamma1)");
  CLI::Option* r_star =
      c.app->add_option("--r-star", a->query.r_star, "Radius of the largest ball in D_q, for the Remark 5 conditions");
  c.app->add_flag("--json", a->json, "Print JSON instead of the table");
  c.check = [gamma1, alpha] {
    return gamma1->count() != alpha->count() ? std::string("--gamma1 and --alpha: give both or neither")
                                             : std::string();
  };
  c.run = [a, gamma1, r_star](const Context&) {
    a->query.given_point = gamma1->count() > 0;
    a->query.given_r_star = r_star->count() > 0;
    const BoundsAnalysis r = bounds_analysis(load_scenario(a->scenario, a->sets), a->scenario, a->query);
    std::fputs((a->json ? r.json : r.text).c_str(), stdout);
    return 0;
  };
  return c;
}

}  // namespace dfmrac::cli
