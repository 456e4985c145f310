#pragma once
// `dfmrac plot`: one figure of several simulate or batch run folders (RUN/trajectory.csv and
// RUN/summary.json; a batch's output folder stands for its runs, labelled by their captions) without
// writing a gnuplot script. For each state drawn it has a row of two panels, x_i with x_m,i (dashed)
// and e_i, then a row with u and the weights W_hat (solid) beside the true W (dash-dot). Each run has
// one colour; the legend names it by its caption, or by the overrides in which the runs differ (or
// by its folder). A diverged run's divergence time is marked in every panel and named above them,
// and the panels' ranges are the completed runs', so that its blow-up does not flatten them. gnuplot
// draws it (run without a shell, io.hpp); the figure is written whole or not at all.
#include <string>
#include <vector>

namespace dfmrac {

/// At most this many runs in one figure (one distinguishable colour each).
constexpr int kMaxPlotRuns = 8;

/// What to draw: the states (0-based; empty: all), the time window [from_s, to_s] (to_s < 0: to the
/// longest run's end), and |e_i| on a log scale.
struct PlotOptions {
  std::vector<int> states;
  double from_s = 0.0, to_s = -1.0;
  bool log_error = false;
};

/// Draws `runs` into `out` (.png, .svg or .pdf, from its extension). InputError for a folder that
/// is neither a run nor a batch's output (no readable summary.json and trajectory.csv, or
/// metrics.csv), runs of different sizes, more than kMaxPlotRuns runs, a state or window outside the
/// runs, or another extension; IoError if gnuplot fails or `out` cannot be written.
/// Returns the number of runs drawn.
int plot_runs(const std::vector<std::string>& runs, const std::string& out, const PlotOptions& options = {});

/// The colour of curve k (Okabe-Ito, distinguishable also for colour-blind readers; repeats after
/// kMaxPlotRuns), as `plot` gives each run: other figures use the same palette.
const char* plot_colour(int k);

/// True when a `gnuplot` program is on PATH: the commands draw their default figures only then.
bool gnuplot_on_path();

/// Draws one figure, whole or not at all: `body` is a gnuplot script without its `set terminal` and
/// `set output`, which are set here from `out`'s extension (.png, .svg or .pdf) for a figure `rows`
/// panels high. gnuplot runs without a shell in `dir` (empty: `out`'s folder), so that the body's
/// relative data paths are from there. `out` must be a new or regular file that no run reads
/// (check_output_file). InputError for another extension; IoError if gnuplot fails, and then `out`
/// is as it was.
void draw_figure(const std::string& body, int rows, const std::string& out, const std::string& dir = "");

/// A gnuplot single-quoted string of `text` (InputError naming `what` if it holds a control
/// character, so no input text can become gnuplot commands).
std::string gnuplot_quoted(const std::string& text, const std::string& what);

/// The legend label of each run: the overrides (provenance.overrides, and the scenario file when
/// the runs' scenarios differ) that not every run shares, joined by ", "; the folder name when
/// there are none. `overrides[k]` and `scenarios[k]` are run k's.
std::vector<std::string> plot_labels(const std::vector<std::string>& folders,
                                     const std::vector<std::vector<std::string>>& overrides,
                                     const std::vector<std::string>& scenarios);

}  // namespace dfmrac
