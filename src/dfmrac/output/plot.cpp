#include "dfmrac/output/plot.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>

#include "dfmrac/config/input_files.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/scenario.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

// Okabe-Ito colours: distinguishable, also for colour-blind readers.
const char* const kColours[kMaxPlotRuns] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                            "#E69F00", "#56B4E9", "#000000", "#F0E442"};

struct Run {
  std::string folder, trajectory, label, status, caption;
  std::vector<std::string> state_titles, input_titles;  // "x_1: alpha (rad)"; empty: unnamed
  std::vector<std::string> overrides, columns;
  std::string scenario;
  double t_end = 0.0, duration = 0.0;
  std::vector<std::vector<double>> values;  // by column, read only to clip the panels (load_values)
  int count(const std::string& prefix) const {
    return static_cast<int>(
        std::count_if(columns.begin(), columns.end(), [&](const std::string& c) { return c.rfind(prefix, 0) == 0; }));
  }
};

// A column of a panel and its line: 1 solid, 2 dashed, 4 dash-dot.
struct Curve {
  std::string column;
  int dash = 1;
};
using Curves = std::vector<std::vector<Curve>>;  // per run

// A gnuplot single-quoted string: quotes doubled; control characters (which could end the
// string's line) are refused, so no text of the inputs becomes gnuplot commands.
std::string quoted(const std::string& text, const std::string& what) {
  std::string q = "'";
  for (char c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      throw InputError("plot: " + what + " '" + one_line(text) + "' holds a control character");
    q += c == '\'' ? std::string("''") : std::string(1, c);
  }
  return q + "'";
}

Run read_run(const std::string& folder) {
  Run r;
  r.folder = folder;
  const std::string summary = (fs::path(folder) / "summary.json").string();
  r.trajectory = fs::absolute(fs::path(folder) / "trajectory.csv").string();
  if (!fs::is_regular_file(summary) || !fs::is_regular_file(r.trajectory))
    throw InputError("plot: '" + folder +
                     "' is not a run folder (need summary.json and trajectory.csv, as simulate and batch write)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(summary));
    r.status = j.at("status").get<std::string>();
    r.t_end = j.at("t_end_s").get<double>();
    r.duration = j.at("duration_s").get<double>();
    r.scenario = j.at("provenance").at("scenario").get<std::string>();
    r.overrides = j.at("provenance").at("overrides").get<std::vector<std::string>>();
    if (j.contains("states"))
      for (const auto& st : j.at("states")) {
        std::string t = st.value("name", "");
        if (st.contains("unit") && !st.at("unit").get<std::string>().empty())
          t += " (" + st.at("unit").get<std::string>() + ")";
        r.state_titles.push_back(t);
      }
    if (j.contains("inputs")) r.input_titles = j.at("inputs").get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError("plot: '" + summary + "': not a dfmrac summary (" + e.what() + ")");
  }
  record_input_path(r.trajectory);
  std::ifstream is(r.trajectory);
  std::string header;
  if (!std::getline(is, header) || header.rfind("t,", 0) != 0)
    throw InputError("plot: '" + r.trajectory + "': not a dfmrac trajectory (its first line must be the header t,...)");
  std::stringstream ss(header);
  for (std::string c; std::getline(ss, c, ',');) r.columns.push_back(c);
  return r;
}

std::string terminal_for(const std::string& out, int rows) {
  const std::string ext = fs::path(out).extension().string();
  const int height = 230 * rows + 50;  // and the multiplot title
  if (ext == ".png") return "pngcairo noenhanced size 1200," + std::to_string(height) + " font ',10'";
  if (ext == ".svg")
    return "svg noenhanced size 1200," + std::to_string(height) + " font 'sans,10' background '#ffffff'";
  if (ext == ".pdf") return "pdfcairo noenhanced size 8in," + format_number(2.3 * rows) + "in font ',8'";
  throw InputError("plot: --out = '" + one_line(out) + "': need a .png, .svg or .pdf file");
}

// One panel: each run's curves against t; `yrange` (gnuplot's "[lo:hi]", or "" for its own) clips a
// diverged run's blow-up; `absolute` draws |y| on a log scale.
void panel(std::ostringstream& gp, const std::vector<Run>& runs, const std::string& title, const Curves& curves,
           bool legend, const std::string& yrange, bool absolute = false) {
  gp << "set title " << quoted(title, "a title") << "\n";
  gp << (legend ? "set key top right opaque box samplen 2\n" : "unset key\n");
  gp << "unset arrow\n" << (yrange.empty() ? "set autoscale y\n" : "set yrange " + yrange + "\n");
  gp << (absolute ? "set logscale y\nset format y '%g'\n" : "unset logscale y\nset format y '% h'\n");
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (runs[k].status != "completed")
      gp << "set arrow from " << format_number(runs[k].t_end) << ", graph 0 to " << format_number(runs[k].t_end)
         << ", graph 1 nohead dt 3 lw 1.5 lc rgb '" << kColours[k] << "'\n";
  std::string plot;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    for (std::size_t c = 0; c < curves[k].size(); ++c) {
      const std::string col = "column(" + quoted(curves[k][c].column, "a column") + ")";
      plot += plot.empty() ? "plot " : ", ";
      plot += quoted(runs[k].trajectory, "a trajectory path") + " using 1:(" + (absolute ? "abs(" + col + ")" : col) +
              ") with lines lw 1.4 dt " + std::to_string(curves[k][c].dash) + " lc rgb '" + kColours[k] + "'";
      plot += legend && c == 0 ? " title " + quoted(runs[k].label, "a label") : " notitle";
    }
  }
  if (legend && curves[0].size() > 1) plot += ", NaN with lines dt 2 lc rgb 'gray' title 'reference model (dashed)'";
  gp << plot << "\n";
}

}  // namespace

std::vector<std::string> plot_labels(const std::vector<std::string>& folders,
                                     const std::vector<std::vector<std::string>>& overrides,
                                     const std::vector<std::string>& scenarios) {
  std::vector<std::string> labels;
  const bool same_scenario =
      std::all_of(scenarios.begin(), scenarios.end(), [&](const std::string& s) { return s == scenarios.front(); });
  for (std::size_t k = 0; k < folders.size(); ++k) {
    std::string label = same_scenario ? "" : fs::path(scenarios[k]).filename().string();
    for (const std::string& o : overrides[k]) {
      const bool everywhere = std::all_of(overrides.begin(), overrides.end(), [&](const std::vector<std::string>& os) {
        return std::find(os.begin(), os.end(), o) != os.end();
      });
      if (!everywhere || folders.size() == 1) label += (label.empty() ? "" : ", ") + o;
    }
    labels.push_back(label.empty() ? fs::path(folders[k]).filename().string() : label);
  }
  return labels;
}

namespace {

// The run folders of `folders` with their captions: a run folder as it is (no caption), a batch's
// output folder (metrics.csv, no summary.json) as its runs in their order, with their captions.
std::vector<std::pair<std::string, std::string>> run_folders(const std::vector<std::string>& folders) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& f : folders) {
    const fs::path metrics = fs::path(f) / "metrics.csv";
    if (fs::is_regular_file(fs::path(f) / "summary.json") || !fs::is_regular_file(metrics)) {
      out.emplace_back(f, "");
      continue;
    }
    std::istringstream lines(read_text_file(metrics.string()));
    std::string line;
    std::getline(lines, line);
    const std::vector<std::string> head = csv_fields(line);
    const auto name = std::find(head.begin(), head.end(), "name") - head.begin();
    const auto caption = std::find(head.begin(), head.end(), "caption") - head.begin();
    if (name == static_cast<long>(head.size()))
      throw InputError("plot: '" + metrics.string() + "': not a batch's metrics.csv (no name column)");
    while (std::getline(lines, line)) {
      const std::vector<std::string> row = csv_fields(line);
      if (static_cast<std::size_t>(name) >= row.size()) continue;
      out.emplace_back((fs::path(f) / row[static_cast<std::size_t>(name)]).string(),
                       static_cast<std::size_t>(caption) < row.size() ? row[static_cast<std::size_t>(caption)] : "");
    }
  }
  return out;
}

// The concatenation of `parts`, in one string.
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string s;
  for (std::string_view p : parts) s.append(p);
  return s;
}

// A legend label of at most 60 characters (a longer one overflows the legend box).
std::string fitted(const std::string& label) { return label.size() <= 60 ? label : label.substr(0, 57) + "..."; }

// The run folders, of one size (states and inputs), each labelled by its caption or by what sets it apart.
std::vector<Run> read_runs(const std::vector<std::string>& folders) {
  const std::vector<std::pair<std::string, std::string>> named = run_folders(folders);
  if (static_cast<int>(named.size()) > kMaxPlotRuns)
    throw InputError("plot: " + std::to_string(named.size()) + " runs: at most " + std::to_string(kMaxPlotRuns) +
                     " in one figure (name a batch's run folders one by one to choose)");
  std::vector<Run> runs;
  for (const auto& [folder, caption] : named) {
    runs.push_back(read_run(folder));
    runs.back().caption = caption;
  }
  const int n = runs[0].count("x_"), m = runs[0].count("u_");
  for (const Run& r : runs)
    if (r.count("x_") != n || r.count("u_") != m)
      throw InputError("plot: '" + r.folder + "' has " + std::to_string(r.count("x_")) + " states and " +
                       std::to_string(r.count("u_")) + " inputs, '" + runs[0].folder + "' " + std::to_string(n) +
                       " and " + std::to_string(m) + ": only runs of one size share panels");
  std::vector<std::vector<std::string>> overrides;
  std::vector<std::string> scenarios, paths;
  for (const Run& r : runs) {
    overrides.push_back(r.overrides);
    scenarios.push_back(r.scenario);
    paths.push_back(r.folder);
  }
  const std::vector<std::string> labels = plot_labels(paths, overrides, scenarios);
  for (std::size_t k = 0; k < runs.size(); ++k)
    runs[k].label = fitted(runs[k].caption.empty() ? labels[k] : runs[k].caption);
  return runs;
}

// Every column of r's trajectory, as numbers (an empty cell: NaN).
void load_values(Run& r) {
  r.values.assign(r.columns.size(), {});
  std::istringstream lines(read_text_file(r.trajectory));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::size_t start = 0;
    for (std::size_t c = 0; c < r.columns.size(); ++c) {
      const std::size_t comma = std::min(line.find(',', start), line.size());
      const std::string cell = line.substr(start, comma - start);
      r.values[c].push_back(cell.empty() ? NAN : std::strtod(cell.c_str(), nullptr));
      start = comma + 1;
    }
  }
}

// The y range of a panel when some run diverged: that of the completed runs' curves over the window,
// padded by 5 %, as gnuplot's "[lo:hi]"; "" (gnuplot's own range) when none diverged or none completed.
std::string clipped(const std::vector<Run>& runs, const Curves& curves, double from, double to, bool absolute) {
  const bool any_diverged = std::any_of(runs.begin(), runs.end(), [](const Run& r) { return r.status != "completed"; });
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t k = 0; k < runs.size() && any_diverged; ++k) {
    const Run& r = runs[k];
    if (r.status != "completed" || r.values.empty()) continue;
    const std::vector<double>& t = r.values[0];
    for (const Curve& c : curves[k]) {
      const auto col = std::find(r.columns.begin(), r.columns.end(), c.column) - r.columns.begin();
      for (std::size_t i = 0; i < t.size(); ++i) {
        const double y = absolute ? std::fabs(r.values[static_cast<std::size_t>(col)][i])
                                  : r.values[static_cast<std::size_t>(col)][i];
        if (t[i] < from || t[i] > to || !std::isfinite(y) || (absolute && y <= 0.0)) continue;
        lo = std::min(lo, y), hi = std::max(hi, y);
      }
    }
  }
  if (!(lo <= hi)) return "";
  if (absolute) return "[" + format_number(lo / 2.0) + ":" + format_number(hi * 2.0) + "]";
  const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(1e-12, 0.05 * std::fabs(hi));
  return "[" + format_number(lo - pad) + ":" + format_number(hi + pad) + "]";
}

// The columns of r that start with `prefix`, each drawn with `dash`.
std::vector<Curve> curves_of(const Run& r, const std::string& prefix, int dash) {
  std::vector<Curve> c;
  for (const auto& col : r.columns)
    if (col.rfind(prefix, 0) == 0) c.push_back({col, dash});
  return c;
}

// What the figure's top line says: each diverged run, when it diverged, and its dotted line.
std::string divergence_notes(const std::vector<Run>& runs) {
  std::string notes;
  for (const Run& r : runs)
    if (r.status != "completed")
      notes += (notes.empty() ? "" : "; ") + r.label + ": " + r.status + " at t = " + format_number(r.t_end) +
               " s (dotted line; the ranges are the completed runs')";
  return notes;
}

// The gnuplot script that draws `runs`: per state drawn x_i with x_m,i and e_i, then u and W_hat with
// the true W, over the window [from, to].
std::string plot_script(const std::vector<Run>& runs, const std::vector<int>& states, double from, double to,
                        bool log_error) {
  const int rows = static_cast<int>(states.size()) + 1;
  std::ostringstream gp;
  gp << "set datafile separator comma\nset datafile columnheaders\nset grid lc rgb '#dddddd'\n"
     << "set xrange [" << format_number(from) << ":" << format_number(to) << "]\nset xlabel 't (s)'\n"
     << "set multiplot layout " << rows << ",2 title " << quoted(divergence_notes(runs), "a note") << "\n";
  auto per_run = [&](auto of) {
    Curves c;
    for (const Run& r : runs) c.push_back(of(r));
    return c;
  };
  auto draw = [&](const std::string& title, const Curves& c, bool legend, bool absolute = false) {
    panel(gp, runs, title, c, legend, clipped(runs, c, from, to, absolute), absolute);
  };
  // The first run's labels name the panels (runs of one scenario share them).
  const Run& first = runs.front();
  auto named = [&](int i) {
    const std::size_t k = static_cast<std::size_t>(i - 1);
    return k < first.state_titles.size() && !first.state_titles[k].empty() ? ": " + first.state_titles[k]
                                                                           : std::string();
  };
  for (std::size_t row = 0; row < states.size(); ++row) {
    const int i = states[row] + 1;
    const std::string s = std::to_string(i);
    draw(cat({"x_", s, named(i), " (solid) and x_m,", s, " (dashed)"}), per_run([&](const Run&) {
           return std::vector<Curve>{{"x_" + s, 1}, {"xm_" + s, 2}};
         }),
         row == 0);
    draw(cat({log_error ? cat({"|e_", s, "| (log scale), e_"}) : "e_", s, " = x_", s, " - x_m,", s, named(i)}),
         per_run([&](const Run&) {
           return std::vector<Curve>{{"e_" + s, 1}};
         }),
         false, log_error);
  }
  std::string inputs;
  for (const auto& name : first.input_titles) inputs += (inputs.empty() ? ": " : ", ") + name;
  draw("u (every input" + inputs + ")", per_run([&](const Run& r) { return curves_of(r, "u_", 1); }), false);
  const bool truth = first.count("w_") > 0;  // no true W where uncertainty.delta is the truth
  draw(truth ? "W_hat (solid) and the true W (dash-dot), every entry" : "W_hat (every entry)",
       per_run([&](const Run& r) {
         std::vector<Curve> c = curves_of(r, "what_", 1), w = curves_of(r, "w_", 4);
         c.insert(c.end(), w.begin(), w.end());
         return c;
       }),
       false);
  gp << "unset multiplot\n";
  return gp.str();
}

// Runs `script` (gnuplot, without a shell) in `dir`; the figure it drew at `tmp` replaces `out`
// only when it succeeded.
void render(const std::string& script_text, const std::string& dir, const std::string& tmp, const std::string& out) {
  char script[] = "/tmp/dfmrac_plot_script_XXXXXX";
  const int sfd = ::mkstemp(script);
  if (sfd < 0) throw IoError(std::string("plot: cannot create a temporary script (") + std::strerror(errno) + ")");
  ::close(sfd);
  register_temporary(script);
  {
    std::ofstream os(script);
    os << script_text;
  }
  try {
    run_plot_step(script, dir);
  } catch (...) {
    ::unlink(script);
    unregister_temporary(script);
    ::unlink(tmp.c_str());
    unregister_temporary(tmp);
    throw;
  }
  ::unlink(script);
  unregister_temporary(script);
  // mkstemp made it 0600; a figure is as readable as the program's other outputs (0644).
  if (std::rename(tmp.c_str(), out.c_str()) != 0 || ::chmod(out.c_str(), 0644) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    unregister_temporary(tmp);
    throw IoError("plot: cannot write '" + out + "' (" + why + ")");
  }
  unregister_temporary(tmp);
}

// The states to draw (0-based, each within the runs' n), checked.
std::vector<int> plot_states(const PlotOptions& o, int n) {
  std::vector<int> states = o.states;
  if (states.empty())
    for (int i = 0; i < n; ++i) states.push_back(i);
  for (int i : states)
    if (i < 0 || i >= n)
      throw InputError("plot: --states " + std::to_string(i + 1) + ": the runs have states 1.." + std::to_string(n));
  return states;
}

}  // namespace

std::string gnuplot_quoted(const std::string& text, const std::string& what) { return quoted(text, what); }

const char* plot_colour(int k) { return kColours[k % kMaxPlotRuns]; }

bool gnuplot_on_path() { return !find_on_path("gnuplot").empty(); }

void draw_figure(const std::string& body, int rows, const std::string& out, const std::string& dir) {
  const std::string terminal = terminal_for(out, rows);
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty()) ensure_writable_dir(parent.string());
  check_output_file(out);
  // gnuplot writes a temporary beside OUT, renamed over it only when gnuplot succeeded.
  std::string tmp = out + ".tmp.XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) throw IoError("plot: cannot create a temporary beside '" + out + "' (" + std::strerror(errno) + ")");
  ::close(fd);
  register_temporary(tmp);
  const std::string head =
      "set terminal " + terminal + "\nset output " + quoted(fs::absolute(tmp).string(), "the output path") + "\n";
  render(head + body + "set output\n", dir.empty() ? (parent.empty() ? "." : parent.string()) : dir, tmp, out);
}

int plot_runs(const std::vector<std::string>& folders, const std::string& out, const PlotOptions& o) {
  if (folders.empty()) throw InputError("plot: name at least one run folder");
  if (static_cast<int>(folders.size()) > kMaxPlotRuns)
    throw InputError("plot: " + std::to_string(folders.size()) + " runs: at most " + std::to_string(kMaxPlotRuns) +
                     " in one figure");
  std::vector<Run> runs = read_runs(folders);
  const std::vector<int> states = plot_states(o, runs[0].count("x_"));
  double longest = 0.0;
  for (const Run& r : runs) longest = std::max(longest, r.duration);
  const double to = o.to_s < 0.0 ? longest : o.to_s;
  if (!(o.from_s >= 0.0 && o.from_s < to))
    throw InputError("plot: --from " + format_number(o.from_s) + " --to " + format_number(to) +
                     ": need 0 <= from < to (the runs last " + format_number(longest) + " s)");
  if (std::any_of(runs.begin(), runs.end(), [](const Run& r) { return r.status != "completed"; }))
    for (Run& r : runs)
      if (r.status == "completed") load_values(r);
  draw_figure(plot_script(runs, states, o.from_s, to, o.log_error), static_cast<int>(states.size()) + 1, out);
  return static_cast<int>(runs.size());
}

}  // namespace dfmrac
