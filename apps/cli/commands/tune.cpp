// dfmrac tune FILE: a gain search against the simulated cost, resumable.
#include "dfmrac/tune.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/output/plot.hpp"

namespace dfmrac::cli {
namespace {

struct TuneArgs {
  std::string file, out = "out";
  std::vector<std::string> sets;
  TuneRunOptions options;
  bool no_progress = false, no_figure = false;
};

// A point's cost as the report gives it: none where a scenario diverged (no cost, not a number).
std::string cost_text(double cost) {
  if (std::isnan(cost)) return "none (a scenario diverged)";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", cost);
  return buf;
}

// What the line says of the default figure: its name, or why there is none.
std::string figure_note(const std::string& figure, bool not_asked) {
  if (!figure.empty()) return ", " + std::filesystem::path(figure).filename().string();
  return not_asked || gnuplot_on_path() ? "" : " (no figure: gnuplot is not on PATH)";
}

int tune_command(TuneArgs a, const Context& ctx) {
  a.options.progress = !a.no_progress;
  a.options.figure = !a.no_figure;
  a.options.executor = ctx.executor;
  const TuneSpec ts = load_tune(a.file, a.sets);
  const TuneResult r = run_tune(ts, a.out, a.options);
  if (!ctx.rank0) return 0;
  std::printf(
      "%s: %d evaluations (%d of them a point already evaluated, answered from the history), stopped on %s; cost %s "
      "-> %s; wrote %s/best.toml, history.csv, "
      "report.md%s\n",
      ts.name.c_str(), r.evaluations, r.cached, stop_name(r.stop), cost_text(r.start.cost).c_str(),
      cost_text(r.best.cost).c_str(), a.out.c_str(),
      figure_note(r.figure, a.no_figure || !ts.plot_script.empty()).c_str());
  if (r.stop == TuneStop::kInterrupted) {
    std::fprintf(stderr,
                 "dfmrac: interrupted after %d evaluations; the best so far is written, and --resume continues\n",
                 r.evaluations);
    return kExitInterrupted;
  }
  return 0;
}

}  // namespace

Command add_tune(CLI::App& app) {
  auto a = std::make_shared<TuneArgs>();
  Command c;
  c.spread = true;
  c.app = app.add_subcommand("tune", "Search gains with NLopt against the simulated tracking cost");
  c.app->add_option("file", a->file, "Tuning file (TOML)")->required();
  c.app->add_option("--out", a->out, "Output folder (best.toml, history.csv, report.md, plots)")->capture_default_str();
  c.app->add_option("--threads", a->options.threads, "OpenMP threads (inside each cost evaluation), 1..1024")
      ->check(thread_range());
  c.app->add_option("--set", a->sets,
                    "Override a key of the tuning file, e.g. --set tune.evaluations=300 (repeatable)");
  c.app->add_flag("--resume", a->options.resume, "Replay OUT/history.csv(.partial) and continue");
  c.app->add_flag("--no-progress", a->no_progress, "Do not print progress on stderr");
  c.app->add_flag("--no-figure", a->no_figure,
                  "Do not draw the default figure OUT/tuning.png (drawn when tune.plot names no script)");
  c.run = [a](const Context& ctx) { return tune_command(*a, ctx); };
  return c;
}

}  // namespace dfmrac::cli
