#include "dfmrac/output/plot.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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
  std::string folder, trajectory, label, status;
  std::vector<std::string> state_titles, input_titles;  // "x_1: alpha (rad)"; empty: unnamed
  std::vector<std::string> overrides, columns;
  std::string scenario;
  double t_end = 0.0, duration = 0.0;
  int count(const std::string& prefix) const {
    return static_cast<int>(
        std::count_if(columns.begin(), columns.end(), [&](const std::string& c) { return c.rfind(prefix, 0) == 0; }));
  }
};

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
  const int height = 230 * rows;
  if (ext == ".png") return "pngcairo noenhanced size 1200," + std::to_string(height) + " font ',10'";
  if (ext == ".svg")
    return "svg noenhanced size 1200," + std::to_string(height) + " font 'sans,10' background '#ffffff'";
  if (ext == ".pdf") return "pdfcairo noenhanced size 8in," + format_number(2.3 * rows) + "in font ',8'";
  throw InputError("plot: --out = '" + one_line(out) + "': need a .png, .svg or .pdf file");
}

// One panel: `ys` columns of every run against t, the first solid and any second dashed.
void panel(std::ostringstream& gp, const std::vector<Run>& runs, const std::string& title,
           const std::vector<std::vector<std::string>>& ys, bool legend) {
  gp << "set title " << quoted(title, "a title") << "\n";
  gp << (legend ? "set key top right opaque box samplen 2\n" : "unset key\n");
  gp << "unset arrow\n";
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (runs[k].status != "completed")
      gp << "set arrow from " << format_number(runs[k].t_end) << ", graph 0 to " << format_number(runs[k].t_end)
         << ", graph 1 nohead dt 3 lw 1.5 lc rgb '" << kColours[k] << "'\n";
  std::string plot;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    for (std::size_t c = 0; c < ys[k].size(); ++c) {
      plot += plot.empty() ? "plot " : ", ";
      plot += quoted(runs[k].trajectory, "a trajectory path") + " using 1:(column(" + quoted(ys[k][c], "a column") +
              ")) with lines lw 1.4 dt " + std::to_string(c == 0 ? 1 : 2) + " lc rgb '" + kColours[k] + "'";
      plot += legend && c == 0 ? " title " + quoted(runs[k].label, "a label") : " notitle";
    }
  }
  if (legend && ys[0].size() > 1) plot += ", NaN with lines dt 2 lc rgb 'gray' title 'reference model (dashed)'";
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

// The run folders, of one size (states and inputs), each labelled by what sets it apart.
std::vector<Run> read_runs(const std::vector<std::string>& folders) {
  std::vector<Run> runs;
  for (const auto& f : folders) runs.push_back(read_run(f));
  const int n = runs[0].count("x_"), m = runs[0].count("u_");
  for (const Run& r : runs)
    if (r.count("x_") != n || r.count("u_") != m)
      throw InputError("plot: '" + r.folder + "' has " + std::to_string(r.count("x_")) + " states and " +
                       std::to_string(r.count("u_")) + " inputs, '" + runs[0].folder + "' " + std::to_string(n) +
                       " and " + std::to_string(m) + ": only runs of one size share panels");
  std::vector<std::vector<std::string>> overrides;
  std::vector<std::string> scenarios;
  for (const Run& r : runs) {
    overrides.push_back(r.overrides);
    scenarios.push_back(r.scenario);
  }
  const std::vector<std::string> labels = plot_labels(folders, overrides, scenarios);
  for (std::size_t k = 0; k < runs.size(); ++k) runs[k].label = labels[k];
  return runs;
}

// The gnuplot script that draws `runs` into `figure` with `terminal`: per state x_i with x_m,i and
// e_i, then u and W_hat; a note per diverged run.
std::string plot_script(const std::vector<Run>& runs, const std::string& terminal, const std::string& figure) {
  const int n = runs[0].count("x_"), rows = n + 1;
  double t_max = 0.0;
  for (const Run& r : runs) t_max = std::max(t_max, r.duration);
  std::ostringstream gp;
  gp << "set terminal " << terminal << "\nset output " << quoted(figure, "the output path") << "\n"
     << "set datafile separator comma\nset datafile columnheaders\nset grid lc rgb '#dddddd'\n"
     << "set xrange [0:" << format_number(t_max) << "]\nset xlabel 't (s)'\n"
     << "set multiplot layout " << rows << ",2\n";
  auto per_run = [&](auto names) {
    std::vector<std::vector<std::string>> ys;
    for (const Run& r : runs) ys.push_back(names(r));
    return ys;
  };
  // A note per diverged run at the top of the figure (screen coordinates), drawn with the first panel.
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (runs[k].status != "completed")
      gp << "set label " << k + 1 << " "
         << quoted(
                runs[k].label + ": " + runs[k].status + " at t = " + format_number(runs[k].t_end) + " s (dotted line)",
                "a note")
         << " at screen 0.01, screen " << format_number(1.0 - 0.1 / rows * (0.4 + static_cast<double>(k)))
         << " tc rgb '" << kColours[k] << "'\n";
  // The first run's labels name the panels (runs of one scenario share them).
  const Run& first = runs.front();
  auto named = [&](int i) {
    const std::size_t k = static_cast<std::size_t>(i - 1);
    return k < first.state_titles.size() && !first.state_titles[k].empty() ? ": " + first.state_titles[k]
                                                                           : std::string();
  };
  for (int i = 1; i <= n; ++i) {
    const std::string s = std::to_string(i);
    panel(gp, runs, "x_" + s + named(i) + " (solid) and x_m," + s + " (dashed)", per_run([&](const Run&) {
            return std::vector<std::string>{"x_" + s, "xm_" + s};
          }),
          i == 1);
    if (i == 1) gp << "unset label\n";
    panel(gp, runs, "e_" + s + " = x_" + s + " - x_m," + s + named(i),
          per_run([&](const Run&) { return std::vector<std::string>{"e_" + s}; }), false);
  }
  auto columns_from = [](const Run& r, const std::string& prefix) {
    std::vector<std::string> c;
    for (const auto& col : r.columns)
      if (col.rfind(prefix, 0) == 0) c.push_back(col);
    return c;
  };
  std::string inputs;
  for (const auto& name : first.input_titles) inputs += (inputs.empty() ? ": " : ", ") + name;
  panel(gp, runs, "u (every input" + inputs + ")", per_run([&](const Run& r) { return columns_from(r, "u_"); }), false);
  panel(gp, runs, "W_hat (every entry)", per_run([&](const Run& r) { return columns_from(r, "what_"); }), false);
  gp << "unset multiplot\nset output\n";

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

}  // namespace

void plot_runs(const std::vector<std::string>& folders, const std::string& out) {
  if (folders.empty()) throw InputError("plot: name at least one run folder");
  if (static_cast<int>(folders.size()) > kMaxPlotRuns)
    throw InputError("plot: " + std::to_string(folders.size()) + " runs: at most " + std::to_string(kMaxPlotRuns) +
                     " in one figure");
  const std::vector<Run> runs = read_runs(folders);
  const int rows = runs[0].count("x_") + 1;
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
  render(plot_script(runs, terminal, fs::absolute(tmp).string()), parent.empty() ? "." : parent.string(), tmp, out);
}

}  // namespace dfmrac
