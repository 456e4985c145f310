#pragma once
// `dfmrac plot`: one figure of several simulate or batch run folders (RUN/trajectory.csv and
// RUN/summary.json) without writing a gnuplot script. For n states it has n + 1 rows of two
// panels: x_i with x_m,i (dashed) and e_i for each state, then u and the weights W_hat. Each run has
// one colour; the legend names it by the overrides in which the runs differ (or by its folder); a
// diverged run's divergence time is marked in every panel with a note. gnuplot draws it (run without
// a shell, io.hpp); the figure is written whole or not at all.
#include <string>
#include <vector>

namespace dfmrac {

/// At most this many runs in one figure (one distinguishable colour each).
constexpr int kMaxPlotRuns = 8;

/// Draws `runs` into `out` (.png, .svg or .pdf, from its extension). InputError for a folder that
/// is not a run (no readable summary.json or trajectory.csv), runs of different sizes, more than
/// kMaxPlotRuns runs or another extension; IoError if gnuplot fails or `out` cannot be written.
void plot_runs(const std::vector<std::string>& runs, const std::string& out);

/// The legend label of each run: the overrides (provenance.overrides, and the scenario file when
/// the runs' scenarios differ) that not every run shares, joined by ", "; the folder name when
/// there are none. `overrides[k]` and `scenarios[k]` are run k's.
std::vector<std::string> plot_labels(const std::vector<std::string>& folders,
                                     const std::vector<std::vector<std::string>>& overrides,
                                     const std::vector<std::string>& scenarios);

}  // namespace dfmrac
