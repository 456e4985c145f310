#pragma once
// Gain tuning with NLopt against the simulated tracking cost (issue 5).
//
// A tuning file:
//   [tune]       name, algorithm (GN_DIRECT_L, GN_CRS2_LM, GN_ISRES, GN_MLSL_LDS, LN_BOBYQA,
//                LN_SBPLX, LN_COBYLA, LN_NELDERMEAD), local_algorithm (for MLSL; default
//                LN_BOBYQA), evaluations, time_limit_s, seed, starts, combine = "mean" | "max" |
//                "weighted", plot (gnuplot script, relative to the file)
//   [[variable]] key (a scenario key), lower, upper, scale = "linear" | "log", start,
//                mode = "set" (the value replaces the key) | "scale" (the scenario's own value,
//                a number or an array, is multiplied by it), round = "none" | "steps" (rounded to a
//                whole number of run.step_s, as tau must be; stated in the file, never silent)
//   [[scenario]] file (relative to the tuning file), set = [...], weight
//   [cost]       track_weight, states (1-based; default all), tv_weight (total variation of u),
//                limit_weight (time on an actuator limit), divergence_penalty
//
// Per scenario: J = track_weight sum_{i in states} int e_i^2 dt + tv_weight TV(u)
//                   + limit_weight t_limit + [diverged] divergence_penalty (2 - t_end/T).
// The scenario costs are combined by their weights (mean: normalised weighted mean; max: the worst;
// weighted: the weighted sum). NLopt sees the variables on the unit cube (log or linear maps), one
// point at a time; the two cores work inside each evaluation (the scenarios, with OpenMP, combined
// in a fixed order), so 1 and 2 threads give identical histories. Starts run one after another.
#include <string>
#include <vector>

namespace dfmrac {

struct TuneVariable {
  std::string key;
  double lower = 0.0, upper = 0.0, start = 0.0;  ///< start < lower: the middle of the range
  bool log = false, scale_mode = false, round_steps = false;
};

struct TuneScenario {
  std::string path, text;
  std::vector<std::string> overrides;
  double weight = 1.0;
};

struct TuneCost {
  double track_weight = 1.0, tv_weight = 0.0, limit_weight = 0.0, divergence_penalty = 1e3;
  std::vector<int> states;  ///< 0-based; empty: all
};

struct TuneSpec {
  std::string name, path, algorithm = "LN_BOBYQA", local_algorithm = "LN_BOBYQA", combine = "mean", plot_script;
  int evaluations = 100, starts = 1;
  double time_limit_s = 3600.0;
  unsigned long seed = 1;
  std::vector<TuneVariable> variables;
  std::vector<TuneScenario> scenarios;
  TuneCost cost;
};

TuneSpec load_tune(const std::string& path);

/// The cost of one scenario and its terms.
struct ScenarioCost {
  double cost = 0.0, track = 0.0, tv = 0.0, limit = 0.0;
  bool diverged = false;
};

struct TuneEvaluation {
  double cost = 0.0;
  std::vector<ScenarioCost> scenarios;
};

/// The --set overrides that put the physical variable values `x` into scenario `s`.
std::vector<std::string> tune_overrides(const TuneSpec& spec, std::size_t s, const std::vector<double>& x);

/// Physical values from the unit cube (with the stated rounding).
std::vector<double> to_physical(const TuneSpec& spec, const std::vector<double>& u);

/// Cost of the physical point x over the scenario set (OpenMP over scenarios). Pure.
TuneEvaluation evaluate_tune(const TuneSpec& spec, const std::vector<double>& x);

struct TuneResult {
  std::vector<double> best_x, start_x;
  TuneEvaluation best, start;
  int evaluations = 0, cached = 0;
  std::string stop_reason;
};

struct TuneRunOptions {
  int threads = 0;
  bool resume = false, progress = true;
};

/// Runs the search and writes OUT/best.toml (the first scenario with the best gains, a file that
/// `dfmrac simulate` accepts), OUT/history.csv (every evaluation, its cost and terms), OUT/report.md
/// (the cost breakdown at the start and best points), and, when a plot script is given, the
/// start/best trajectories of the first scenario and the plots. Ctrl-C or the time limit stop the
/// search and still write the best point so far. --resume replays OUT/history.csv(.partial).
TuneResult run_tune(const TuneSpec& spec, const std::string& out_dir, const TuneRunOptions& options);

}  // namespace dfmrac
