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
};

int plot_command(const PlotArgs& a) {
  if (a.out.empty() && a.runs.size() > 1) throw InputError("plot: several runs: name the figure with --out");
  const std::string figure = a.out.empty() ? a.runs[0] + "/plot.png" : a.out;
  plot_runs(a.runs, figure);
  std::printf("wrote %s (%zu run%s)\n", figure.c_str(), a.runs.size(), a.runs.size() == 1 ? "" : "s");
  return 0;
}

}  // namespace

Command add_plot(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  Command c;
  c.app = app.add_subcommand("plot", "Draw x with x_m, e, u and W_hat of one or several run folders (gnuplot)");
  c.app->add_option("runs", a->runs, "Run folders written by simulate or batch (at most 8)")->required();
  c.app->add_option("--out", a->out, "Figure to write: .png, .svg or .pdf (default: RUN/plot.png for one run)");
  c.run = [a](const Context&) { return plot_command(*a); };
  return c;
}

}  // namespace dfmrac::cli
