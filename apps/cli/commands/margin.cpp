// dfmrac margin FILE: delay margins by simulation.
#include "dfmrac/margin.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"

namespace dfmrac::cli {
namespace {

struct MarginArgs {
  std::string file, out = "out";
  std::vector<std::string> sets;
  int threads = 0;
};

int margin_command(const MarginArgs& a, const Context& ctx) {
  const MarginStudy ms = load_margin_study(a.file, a.sets);
  run_margin_study(ms, a.out, a.threads, ctx.executor);
  std::printf("%s: %zu runs x %zu channels; wrote %s/margins.csv and margins.md\n", ms.name.c_str(), ms.runs.size(),
              ms.channels.size(), a.out.c_str());
  return 0;
}

}  // namespace

Command add_margin(CLI::App& app) {
  auto a = std::make_shared<MarginArgs>();
  Command c;
  c.spread = true;
  c.app = app.add_subcommand("margin", "Delay margins by simulation (bisection per channel), in parallel");
  c.app->add_option("file", a->file, "Margin study file (TOML)")->required();
  c.app->add_option("--set", a->sets, "Override a key of every run's scenario, after its own set (repeatable)");
  c.app->add_option("--out", a->out, "Output folder (margins.csv, margins.md)")->capture_default_str();
  c.app->add_option("--threads", a->threads, "OpenMP threads, 1..1024")->check(thread_range());
  c.run = [a](const Context& ctx) { return margin_command(*a, ctx); };
  return c;
}

}  // namespace dfmrac::cli
