// A study's default figure, OUT.png beside OUT.csv (study.hpp, StudyRunOptions::figure). A grid is
// drawn as tradeoff curves: each output against the first axis, one curve per value of the second
// (at most kCurves of them, spread over its values), the further axes at their first values. A
// sampled study is drawn as the histogram of each output over its samples. At most kOutputs
// outputs, those with a value somewhere; the panel titles say what was left out. The data go into
// the script as gnuplot data blocks, so the figure reads nothing but the study's own rows; a point
// without a value (a failed point, a window never reached) breaks its curve rather than joining its
// neighbours.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "dfmrac/linalg.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/output/plot.hpp"
#include "dfmrac/workflows/study_detail.hpp"

namespace dfmrac::detail {
namespace {

constexpr std::size_t kOutputs = 6, kCurves = 8, kBins = 20;
// Every output's values, by output and then by row (a study's rows are in index order), each CSV
// line parsed once; NaN where a cell is empty or not a number.
using Columns = std::vector<std::vector<double>>;
Columns output_columns(const StudySpec& spec, const std::string& csv) {
  Columns cols(spec.outputs.size());
  const std::size_t first = 1 + spec.axes.size();
  std::istringstream is(csv);
  std::string line;
  std::getline(is, line);  // the header
  while (std::getline(is, line)) {
    const std::vector<std::string> f = csv_fields(line);
    for (std::size_t k = 0; k < cols.size(); ++k) {
      const std::string cell = first + k < f.size() ? f[first + k] : "";
      char* end = nullptr;
      const double v = cell.empty() ? NAN : std::strtod(cell.c_str(), &end);
      cols[k].push_back(cell.empty() || *end != '\0' ? NAN : v);
    }
  }
  return cols;
}

// A log axis for positive values spread over at least `decades` decades.
bool spread_positive(const std::vector<double>& v, double decades) {
  double lo = INFINITY, hi = 0.0;
  for (double x : v) {
    if (std::isnan(x)) continue;
    if (!(x > 0.0)) return false;
    lo = std::min(lo, x), hi = std::max(hi, x);
  }
  return hi > 0.0 && hi >= lo * std::pow(10.0, decades);
}

// The outputs drawn: the first kOutputs with a finite value somewhere.
std::vector<std::size_t> drawn_outputs(const Columns& cols) {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < cols.size() && out.size() < kOutputs; ++k)
    if (std::any_of(cols[k].begin(), cols[k].end(), [](double x) { return std::isfinite(x); })) out.push_back(k);
  return out;
}

// Indices 0..n-1 thinned to at most kCurves, first and last kept.
std::vector<std::size_t> spread_indices(std::size_t n) {
  std::vector<std::size_t> idx;
  const std::size_t k = std::min(n, kCurves);
  for (std::size_t j = 0; j < k; ++j) idx.push_back(k == 1 ? 0 : j * (n - 1) / (k - 1));
  return idx;
}

std::string heading(const StudySpec& spec, std::size_t outputs_drawn, const std::string& what) {
  std::string t = "Study " + spec.name + ": " + what;
  if (outputs_drawn < spec.outputs.size())
    t += " (" + std::to_string(outputs_drawn) + " of its " + std::to_string(spec.outputs.size()) + " outputs)";
  return t;
}

// One panel per output: against axis 1, a curve per drawn value of axis 2, further axes at index 0.
std::string grid_body(const StudySpec& spec, const Columns& cols, const std::vector<std::size_t>& outputs) {
  const std::size_t n0 = spec.axes[0].values.size(), n1 = spec.axes.size() > 1 ? spec.axes[1].values.size() : 1;
  std::size_t inner = 1;  // rows between consecutive values of axis 2 (the axes after it)
  for (std::size_t a = 2; a < spec.axes.size(); ++a) inner *= spec.axes[a].values.size();
  const std::vector<std::size_t> curves = spread_indices(n1);
  std::string fixed;
  for (std::size_t a = 2; a < spec.axes.size(); ++a)
    fixed += (fixed.empty() ? "; " : ", ") + spec.axes[a].name + " = " + format_number(spec.axes[a].values[0]);
  std::ostringstream gp;
  gp << "set xlabel " << gnuplot_quoted(spec.axes[0].name, "an axis name") << "\n"
     << (spread_positive(spec.axes[0].values, 1.5) ? "set logscale x\n" : "unset logscale x\n");
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    std::vector<double> all;
    std::ostringstream plot;
    for (std::size_t c = 0; c < curves.size(); ++c) {
      gp << "$d" << o << "_" << c << " << EOD\n";
      for (std::size_t i = 0; i < n0; ++i) {
        const std::size_t row = (i * n1 + curves[c]) * inner;
        const std::vector<double>& v = cols[outputs[o]];
        const double y = row < v.size() ? v[row] : NAN;
        all.push_back(y);
        gp << (std::isfinite(y) ? format_number(spec.axes[0].values[i]) + " " + format_number(y) : "") << "\n";
      }
      gp << "EOD\n";
      const std::string label =
          spec.axes.size() > 1 ? spec.axes[1].name + " = " + format_number(spec.axes[1].values[curves[c]]) : "";
      plot << (c ? ", " : "plot ") << "$d" << o << "_" << c << " using 1:2 with linespoints pt 7 ps 0.4 lw 1.4 lc rgb '"
           << plot_colour(static_cast<int>(c)) << "' "
           << (label.empty() ? "notitle" : "title " + gnuplot_quoted(label, "a label"));
    }
    std::string title = spec.outputs[outputs[o]] + fixed;
    if (curves.size() < n1) title += " (" + std::to_string(curves.size()) + " of " + std::to_string(n1) + " curves)";
    gp << "set title " << gnuplot_quoted(title, "a title") << "\n"
       << (spread_positive(all, 3.0) ? "set logscale y\n" : "unset logscale y\n")
       << (o == 0 && spec.axes.size() > 1 ? "set key top right opaque box samplen 2\n" : "unset key\n") << plot.str()
       << "\n";
  }
  return gp.str();
}

// One histogram per output over the samples; the title gives the samples without a value.
std::string histogram_body(const StudySpec& spec, const Columns& cols, const std::vector<std::size_t>& outputs) {
  std::ostringstream gp;
  gp << "set style fill solid 0.6 border -1\nunset logscale xy\nunset key\nset ylabel 'samples'\n";
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const std::vector<double>& v = cols[outputs[o]];
    const std::string& name = spec.outputs[outputs[o]];
    double lo = INFINITY, hi = -INFINITY;
    std::size_t missing = 0;
    for (double x : v)
      if (std::isfinite(x))
        lo = std::min(lo, x), hi = std::max(hi, x);
      else
        ++missing;
    const double width = hi > lo ? (hi - lo) / kBins : 1.0;
    std::vector<std::size_t> count(kBins, 0);
    for (double x : v)
      if (std::isfinite(x)) ++count[std::min(kBins - 1, static_cast<std::size_t>((x - lo) / width))];
    gp << "$h" << o << " << EOD\n";
    for (std::size_t b = 0; b < kBins; ++b) gp << format_number(lo + (b + 0.5) * width) << " " << count[b] << "\n";
    gp << "EOD\n";
    std::string title = name + ": " + std::to_string(v.size() - missing) + " samples";
    if (missing) title += ", " + std::to_string(missing) + " without a value";
    gp << "set title " << gnuplot_quoted(title, "a title") << "\nset xlabel " << gnuplot_quoted(name, "a name")
       << "\nset boxwidth " << format_number(width) << "\nplot $h" << o << " using 1:2 with boxes lc rgb '"
       << plot_colour(0) << "'\n";
  }
  return gp.str();
}

}  // namespace

std::string study_figure(const StudySpec& spec, const std::string& csv, int& rows) {
  const Columns cols = output_columns(spec, csv);
  const std::vector<std::size_t> outputs = drawn_outputs(cols);
  if (outputs.empty() || spec.axes.empty()) return "";
  rows = static_cast<int>((outputs.size() + 1) / 2);
  const bool sampled = spec.sampling != nullptr;
  std::ostringstream gp;
  gp << "set grid lc rgb '#dddddd'\nset multiplot layout " << rows << "," << (outputs.size() > 1 ? 2 : 1) << " title "
     << gnuplot_quoted(heading(spec, outputs.size(),
                               sampled ? "each output over the samples" : "each output against " + spec.axes[0].name),
                       "a title")
     << "\n"
     << (sampled ? histogram_body(spec, cols, outputs) : grid_body(spec, cols, outputs)) << "unset multiplot\n";
  return gp.str();
}

}  // namespace dfmrac::detail
