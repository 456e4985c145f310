// The tuning's default figure, OUT/tuning.png, drawn when the tuning file names no plot script: the
// cost of every evaluation with the best feasible one so far, then for each scenario the states of
// the cost at the start point and the best point beside the reference model. Any plant size: the
// states drawn are the cost's (cost.states, else all), at most kStates per scenario, and at most
// kScenarios scenarios; the title says what was left out. The y range of a state's panel is the best
// run's and the reference model's, so that a start run that diverged does not flatten it (its panel
// title says so).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "dfmrac/linalg.hpp"
#include "dfmrac/output/plot.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace dfmrac::tune_detail {
namespace {

constexpr std::size_t kStates = 4, kScenarios = 4;

// "[lo:hi]" around the values, padded by 10 % (a flat line gets a range of its own).
std::string padded(double lo, double hi) {
  const double pad = hi > lo ? 0.1 * (hi - lo) : 0.1 * std::max(std::abs(hi), 1e-3);
  return "[" + format_number(lo - pad) + ":" + format_number(hi + pad) + "]";
}

void cost_panel(std::ostringstream& gp, double min_cost) {
  gp << "set title 'cost of each evaluation (points) and the best feasible so far (line)'\n"
     << "set xlabel 'evaluation'\nset ylabel 'cost'\nset key top right opaque box\nset autoscale xy\n"
     << (min_cost > 0.0 ? "set logscale y\n" : "unset logscale y\n") << "best = 1e300\n"
     << "plot 'history.csv' using 'evaluation':'cost' with points pt 7 ps 0.5 lc rgb '#777777' title 'evaluated', \\\n"
     << "     '' using 'evaluation':(best = (column('feasible') == 1 && column('objective') == column('objective') && "
        "\\\n"
     << "       column('objective') < best ? column('objective') : best), best < 1e300 ? best : NaN) \\\n"
     << "     with lines lw 2 lc rgb '#0072B2' title 'best feasible so far'\n"
     << "unset logscale y\nset xlabel 't (s)'\n";
}

void state_panel(std::ostringstream& gp, std::size_t k, const FigureScenario& sc, std::size_t j, bool legend) {
  const std::string i = std::to_string(sc.states[j] + 1), f = std::to_string(k + 1);
  std::string title = "scenario " + f + " (" + sc.label + "): x_" + i;
  if (!sc.start_completed) title += "; the start diverged at t = " + format_number(sc.start_t_end) + " s";
  if (!sc.best_completed) title += "; the best point diverged at t = " + format_number(sc.best_t_end) + " s";
  gp << "set title " << gnuplot_quoted(title, "a scenario label") << "\n"
     << (legend ? "set key top right opaque box samplen 2\n" : "unset key\n") << "set ylabel 'x_" << i << "'\n"
     << "set yrange " << padded(sc.lo[j], sc.hi[j]) << "\n"
     << "plot 'best/trajectory_" << f << ".csv' using 't':'xm_" << i
     << "' with lines lc rgb 'black' dt 2 title 'reference model', \\\n"
     << "     'start/trajectory_" << f << ".csv' using 't':'x_" << i
     << "' with lines lw 1.2 lc rgb '#D55E00' title 'start', \\\n"
     << "     'best/trajectory_" << f << ".csv' using 't':'x_" << i
     << "' with lines lw 1.5 lc rgb '#009E73' title 'best'\n";
}

}  // namespace

std::vector<int> figure_states(const TuneSpec& spec, int n) {
  std::vector<int> states = spec.cost.states;
  if (states.empty())
    for (int i = 0; i < n; ++i) states.push_back(i);
  if (states.size() > kStates) states.resize(kStates);
  return states;
}

void add_figure_ranges(FigureScenario& sc, const SimulationResult& best) {
  for (int i : sc.states) {
    double lo = INFINITY, hi = -INFINITY;
    for (Eigen::Index s = 0; s < best.x.rows(); ++s)
      for (const double v : {best.x(s, i), best.xm(s, i)})
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (!(lo <= hi)) lo = -1.0, hi = 1.0;  // nothing finite: any range
    sc.lo.push_back(lo);
    sc.hi.push_back(hi);
  }
}

std::string tuning_figure(const std::vector<FigureScenario>& scenarios, double min_cost, int& rows) {
  const std::size_t shown = std::min(scenarios.size(), kScenarios);
  std::size_t panels = 1;
  for (std::size_t k = 0; k < shown; ++k) panels += scenarios[k].states.size();
  const int cols = panels > 1 ? 2 : 1;
  rows = static_cast<int>((panels + 1) / 2);
  std::string title = "Tuning: the cost, and the states of the cost at the start and best points";
  if (shown < scenarios.size())
    title += " (the first " + std::to_string(shown) + " of " + std::to_string(scenarios.size()) + " scenarios)";
  std::ostringstream gp;
  gp << "set datafile separator comma\nset datafile columnheaders\nset grid lc rgb '#dddddd'\n"
     << "set multiplot layout " << rows << "," << cols << " title " << gnuplot_quoted(title, "a title") << "\n";
  cost_panel(gp, min_cost);
  for (std::size_t k = 0; k < shown; ++k)
    for (std::size_t j = 0; j < scenarios[k].states.size(); ++j) state_panel(gp, k, scenarios[k], j, k == 0 && j == 0);
  gp << "unset multiplot\n";
  return gp.str();
}

}  // namespace dfmrac::tune_detail
