// dfmrac study FILE: a grid or sampled study, streamed to a resumable CSV.
#include "dfmrac/study.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/output/plot.hpp"

namespace dfmrac::cli {
namespace {

struct StudyArgs {
  std::string file, out;
  std::vector<std::string> sets;
  StudyRunOptions options;
  bool no_progress = false, no_figure = false;
};

int study_command(StudyArgs a, const Context& ctx) {
  a.options.progress = !a.no_progress;
  a.options.executor = ctx.executor;
  a.options.figure = !a.no_figure;
  std::string figure;
  a.options.figure_drawn = &figure;
  const StudySpec spec = load_study(a.file, a.sets);
  const std::string out_csv = a.out.empty() ? "out/" + spec.name + ".csv" : a.out;
  const long n = run_study(spec, out_csv, a.options);
  if (!ctx.rank0) return 0;
  std::string note;
  if (!figure.empty())
    note = " and the figure " + figure;
  else if (!a.no_figure && !gnuplot_on_path())
    note = " (no figure: gnuplot is not on PATH)";
  std::printf("%s: %ld of %ld points evaluated; wrote %s%s\n", spec.name.c_str(), n, spec.points(), out_csv.c_str(),
              note.c_str());
  return 0;
}

}  // namespace

Command add_study(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  Command c;
  c.spread = true;
  c.app = app.add_subcommand("study", "Evaluate a sweep study over a grid, in parallel, streamed to CSV");
  c.app->add_option("file", a->file, "Study file (TOML)")->required();
  c.app->add_option(
      "--set", a->sets,
      "Override a key of the study's scenario, after study.set, e.g. --set run.duration_s=5 (repeatable)");
  c.app->add_option("--out", a->out, "CSV to write (default: out/<study name>.csv)");
  c.app->add_option("--threads", a->options.threads, "OpenMP threads, 1..1024 (default: OMP_NUM_THREADS or all cores)")
      ->check(thread_range());
  c.app->add_flag("--resume", a->options.resume, "Continue an interrupted run from its .partial file");
  c.app->add_flag("--no-progress", a->no_progress, "Do not print progress on stderr");
  c.app->add_flag("--no-figure", a->no_figure, "Do not draw the default figure (OUT.png beside OUT.csv)");
  c.run = [a](const Context& ctx) { return study_command(*a, ctx); };
  return c;
}

}  // namespace dfmrac::cli
