// dfmrac batch FILE: many runs in parallel, a metrics table and plots.
#include "dfmrac/batch.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/output/plot.hpp"

namespace dfmrac::cli {
namespace {

struct BatchArgs {
  std::string file, out = "out";
  std::vector<std::string> sets;
  int threads = 0;
  bool step_check = false, no_figure = false;
};

// The default figure of a batch without a plot script: its runs as `dfmrac plot` draws them, in
// OUT/runs.png, when they fit one figure. Returns what the summary line says of it.
std::string default_figure(const BatchArgs& a, const BatchFile& b) {
  if (a.no_figure || !b.plot_script.empty()) return "";
  if (!gnuplot_on_path()) return "; no figure: gnuplot is not on PATH";
  if (static_cast<int>(b.runs.size()) > kMaxPlotRuns)
    return "; no figure: " + std::to_string(b.runs.size()) + " runs, more than the " + std::to_string(kMaxPlotRuns) +
           " of one figure (dfmrac plot draws a selection)";
  const std::string png = a.out + "/runs.png";
  try {
    plot_runs({a.out}, png);
  } catch (const InputError& e) {  // runs that one figure cannot hold (different plant sizes, say)
    return std::string("; no figure: ") + e.what();
  }
  return "; the figure " + png;
}

int batch_command(const BatchArgs& a, const Context& ctx) {
  std::vector<std::string> sets = a.sets;
  if (a.step_check) sets.push_back("run.step_check=true");
  const BatchFile b = load_batch(a.file);
  if (!a.no_figure && b.plot_script.empty()) check_output_file(a.out + "/runs.png");
  const BatchOutcome o = run_batch(b, a.out, a.threads, sets, ctx.command_line, ctx.executor);
  if (!ctx.rank0) return 0;
  const std::string figure = default_figure(a, b);
  std::printf("%s: %d runs completed, %d diverged; wrote %s/ (metrics.csv, metrics.md, one folder per run%s)%s\n",
              b.name.c_str(), o.completed, o.diverged, a.out.c_str(), b.plot_script.empty() ? "" : ", plots",
              figure.c_str());
  for (const auto& d : o.diverged_names) std::printf("  diverged: %s\n", d.c_str());
  return 0;  // a diverged run inside a study is a finding, reported in the table
}

}  // namespace

Command add_batch(CLI::App& app) {
  auto a = std::make_shared<BatchArgs>();
  Command c;
  c.spread = true;
  c.app = app.add_subcommand("batch", "Run a batch study of scenarios in parallel and tabulate the metrics");
  c.app->add_option("file", a->file, "Batch file (TOML)")->required();
  c.app->add_option("--set", a->sets, "Override a key in every run's scenario (repeatable)");
  c.app->add_option("--out", a->out, "Output folder (created if missing)")->capture_default_str();
  c.app->add_option("--threads", a->threads, "OpenMP threads, 1..1024 (default: OMP_NUM_THREADS or all cores)")
      ->check(thread_range());
  c.app->add_flag("--step-check", a->step_check, "Check every run at half the step (run.step_check)");
  c.app->add_flag("--no-figure", a->no_figure,
                  "Do not draw the default figure OUT/runs.png (drawn when batch.plot names no script)");
  c.run = [a](const Context& ctx) { return batch_command(*a, ctx); };
  return c;
}

}  // namespace dfmrac::cli
