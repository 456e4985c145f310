// dfmrac plot RUN...: one figure of up to 8 run folders (gnuplot).
#include "dfmrac/output/plot.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/error.hpp"

namespace dfmrac::cli {
namespace {

struct PlotArgs {
  std::vector<std::string> runs;
  std::string out;
  std::vector<int> states;  // 1-based, as the command line gives them
  PlotOptions options;
};

int plot_command(const PlotArgs& a) {
  if (a.out.empty() && a.runs.size() > 1) throw InputError("plot: several runs: name the figure with --out");
  const std::string figure = a.out.empty() ? a.runs[0] + "/plot.png" : a.out;
  PlotOptions o = a.options;
  for (int s : a.states) o.states.push_back(s - 1);
  const int drawn = plot_runs(a.runs, figure, o);
  std::printf("wrote %s (%d run%s)\n", figure.c_str(), drawn, drawn == 1 ? "" : "s");
  return 0;
}

}  // namespace

Command add_plot(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  Command c;
  c.app = app.add_subcommand("plot", "Draw x with x_m, e, u and W_hat of one or several run folders (gnuplot)");
  c.app
      ->add_option("runs", a->runs,
                   "Run folders written by simulate or batch, or a batch's output folder (at most 8 runs)")
      ->required();
  c.app->add_option("--out", a->out, "Figure to write: .png, .svg or .pdf (default: RUN/plot.png for one run)");
  c.app->add_option("--states", a->states, "The states to draw, 1-based (default: all), e.g. --states 1,3")
      ->delimiter(',');
  c.app->add_option("--from", a->options.from_s, "The window's start, s (default 0)");
  c.app->add_option("--to", a->options.to_s, "The window's end, s (default: the longest run's end)");
  c.app->add_flag("--log-error", a->options.log_error, "Draw |e_i| on a log scale");
  c.run = [a](const Context&) { return plot_command(*a); };
  return c;
}

}  // namespace dfmrac::cli
