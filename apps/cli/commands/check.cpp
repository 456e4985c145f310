// dfmrac check FILE: validate any input file without running it.
#include "dfmrac/workflows/check.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"

namespace dfmrac::cli {
namespace {

struct CheckArgs {
  std::string file;
  std::vector<std::string> sets;
};

}  // namespace

Command add_check(CLI::App& app) {
  auto a = std::make_shared<CheckArgs>();
  Command c;
  c.app = app.add_subcommand("check", "Validate a scenario, study, tuning, batch or margin file without running it");
  c.app->add_option("file", a->file, "Any input file (TOML); its kind is found from its tables")->required();
  c.app->add_option("--set", a->sets,
                    "Override a key as the file's command does: of the scenario (a scenario; a study's; every run of a "
                    "batch or margin study) or of a tuning file (repeatable)");
  c.run = [a](const Context&) {
    const CheckReport r = check_file(a->file, a->sets);
    std::printf("%s: a valid %s file: %s\n", a->file.c_str(), r.kind.c_str(), r.summary.c_str());
    return 0;
  };
  return c;
}

}  // namespace dfmrac::cli
