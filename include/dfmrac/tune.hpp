#pragma once
// Gain tuning with NLopt against the simulated tracking cost.
//
// load_tune reads a tuning file (every key: docs/schema.md, `dfmrac schema tune`) into a validated
// TuneSpec; evaluate_tune is the pure cost of one physical point; run_tune searches, refines and
// writes the outputs, resumably. The cost, the divergence rank, the constraints, the refinement's
// residuals and how the work is spread are stated in docs/tuning.md; the guarantees callers rely on:
// - a point where any scenario diverges ranks below every completed point, and a completed point's
//   objective must stay below cost.divergence_floor (an InputError otherwise);
// - a constraint holds in every scenario, and where Theorem 1 does not cover a scenario a
//   rigorous_bound constraint is infeasible, never satisfied;
// - the history has the same bytes on 1 and 2 threads and under MPI.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "dfmrac/executor.hpp"
#include "dfmrac/scenario.hpp"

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
  /// Filled by parse_tune: the scenario parsed once (each evaluation builds from a copy of its
  /// table), and for each mode = "scale" variable the scenario's own value at its key.
  std::shared_ptr<const ParsedScenario> parsed;
  std::vector<std::vector<double>> scale_base;
  bool step_check = false;  ///< the scenario (at the start point) has run.step_check
};

struct TuneCost {
  double track_weight = 1.0, tv_weight = 0.0, udot_weight = 0.0, limit_weight = 0.0, divergence_floor = 1e6,
         constraint_penalty = 1e3;
  std::vector<int> states;  ///< 0-based; empty: all
};

struct TuneConstraint {
  /// kStepOvershoot, kRiseTime, kStepSettlingTime: the step-response figures of merit (percent,
  /// seconds; simulator.hpp, Metrics::step_*), NaN (infeasible) where a listed state has none.
  enum class Kind {
    kOvershoot,
    kSettlingTime,
    kRigorousBound,
    kDelayMargin,
    kStepOvershoot,
    kRiseTime,
    kStepSettlingTime
  };
  /// The normalised violation c of a point where Theorem 1 does not cover some scenario: finite, so
  /// that every NLopt algorithm and the penalty can use it, and far beyond any covered point's.
  static constexpr double kNotCovered = 1e3;
  Kind kind = Kind::kOvershoot;
  std::vector<int> states;   ///< 0-based; empty: the cost's states (or all)
  std::vector<double> band;  ///< settling time: one per listed state (or one for all)
  double max = 0.0;          ///< the limit: the largest value allowed (delay_margin: the smallest, min_s)
  int channel = 0;           ///< delay_margin: 0-based input channel
  double tolerance = 0.0;    ///< delay_margin: the largest max_t |e_i| of a run that counts as OK
  double max_delay_s = 0.0;  ///< delay_margin: the bisection's upper end (0: 2 min_s, whole steps)
  /// True for a lower limit (delay_margin): the worst scenario is the smallest value.
  bool at_least() const { return kind == Kind::kDelayMargin; }
  /// A step-response figure of merit (step_overshoot, rise_time, step_settling_time).
  bool step_figure() const {
    return kind == Kind::kStepOvershoot || kind == Kind::kRiseTime || kind == Kind::kStepSettlingTime;
  }
  std::string name() const {
    switch (kind) {
      case Kind::kOvershoot:
        return "overshoot";
      case Kind::kSettlingTime:
        return "settling_time";
      case Kind::kRigorousBound:
        return "rigorous_bound";
      case Kind::kDelayMargin:
        return "delay_margin";
      case Kind::kStepOvershoot:
        return "step_overshoot";
      case Kind::kRiseTime:
        return "rise_time";
      case Kind::kStepSettlingTime:
        return "step_settling_time";
    }
    return "?";
  }
};

struct TuneRefine {
  bool enabled = false;
  int iterations = 20;
  double fd_step = 1e-4;  ///< central-difference step on the unit cube
};

struct TuneSpec {
  std::string text;  ///< the tuning file's text (for the resume fingerprint)
  std::string name, path, algorithm = "LN_BOBYQA", local_algorithm = "LN_BOBYQA", combine = "mean", plot_script;
  int evaluations = 100, starts = 1;
  double time_limit_s = 3600.0;
  unsigned long seed = 1;
  std::vector<TuneVariable> variables;
  double round_step_s = 0.0;  ///< run.step_s of the first scenario, for round = "steps" (parse_tune)
  std::vector<TuneScenario> scenarios;
  TuneCost cost;
  std::vector<TuneConstraint> constraints;
  TuneRefine refine;
};

/// `overrides` ("key=value", as the command's --set) change the tuning file's own keys before it is
/// read: tune.algorithm, tune.evaluations, cost.tv_weight, variable[1].upper (1-based), ... Relative paths in
/// the file stay relative to the file.
TuneSpec load_tune(const std::string& path, const std::vector<std::string>& overrides = {});
/// Parses tuning text, with `overrides` as load_tune's; `path` names it in messages and is the folder
/// scenario files are relative to.
TuneSpec parse_tune(const std::string& text, const std::string& path, const std::vector<std::string>& overrides = {});

/// The cost of one scenario and its terms.
struct ScenarioCost {
  /// NaN where the run diverged (it never covered [0, T]).
  double cost = 0.0, track = 0.0, tv = 0.0, udot = 0.0, limit = 0.0;
  bool diverged = false;
  double end_fraction = 1.0;  ///< t_end / T: when the run ended, as a fraction of its duration
  /// The value of each constraint in this scenario; NaN where there is none (a rigorous bound no
  /// theorem gives, a state that never settled within the run).
  std::vector<double> constraints;
  double duration_s = 0.0;  ///< T (not in the history): ranks a scenario that never settled
  /// With run.step_check: the step check's largest relative change over its tolerance (> 1: not
  /// converged in h, and the point is infeasible); NaN without a check.
  double step_ratio = std::nan("");
};

struct TuneEvaluation {
  double cost = 0.0;  ///< the combined cost J (NaN if a scenario diverged)
  /// What the search minimises: J, plus the constraint penalty where it applies; for a point where a
  /// scenario diverged, the divergence rank F (1 + ...) above.
  double objective = 0.0;
  std::vector<double> constraints;  ///< c_k = worst value / max - 1 (<= 0: satisfied)
  bool feasible = true;
  std::vector<ScenarioCost> scenarios;
  bool diverged() const {
    return std::any_of(scenarios.begin(), scenarios.end(), [](const ScenarioCost& c) { return c.diverged; });
  }
};

/// The --set overrides that put the physical variable values `x` into scenario `s`.
std::vector<std::string> tune_overrides(const TuneSpec& spec, std::size_t s, const std::vector<double>& x);

/// Physical values from the unit cube (with the stated rounding).
/// The declared start points of the variables on the unit cube (log or linear per variable).
std::vector<double> start_on_cube(const TuneSpec& spec);
std::vector<double> to_physical(const TuneSpec& spec, const std::vector<double>& u);

/// Cost of the physical point x over the scenario set (OpenMP over scenarios unless called inside a
/// parallel region). Pure. With `residuals`, also the refinement's residual vector (see above).
TuneEvaluation evaluate_tune(const TuneSpec& spec, const std::vector<double>& x,
                             std::vector<double>* residuals = nullptr);

/// True when the algorithm takes the constraints natively (COBYLA, ISRES).
bool native_constraints(const TuneSpec& spec);

/// Why a tuning run stopped.
enum class TuneStop { kEvaluationBudget, kConverged, kTimeLimit, kInterrupted, kError };
/// "evaluation budget", "converged", "time limit", "interrupted" or "error" (report.md, metadata.json).
const char* stop_name(TuneStop stop);

struct TuneResult {
  std::vector<double> best_x, start_x;
  TuneEvaluation best, start;
  int evaluations = 0, cached = 0;
  int refine_evaluations = 0;  ///< of `evaluations`, made by the refinement
  double refine_from = 0.0;    ///< the objective the refinement started from (if it ran)
  TuneStop stop = TuneStop::kEvaluationBudget;
  std::string refine_report;
  /// The default figure drawn (OUT/tuning.png), or "" (a plot script was given, TuneRunOptions::figure
  /// was off, or gnuplot is not on PATH).
  std::string figure;
};

struct TuneRunOptions {
  int threads = 0;
  bool resume = false, progress = true;
  /// Where the evaluations and starts are computed (executor.hpp); null: this process's threads.
  /// Under MPI every rank calls run_tune: rank 0 runs the search and writes, the others serve it.
  const Executor* executor = nullptr;
  /// Without a plot script (tune.plot), also draw the default figure OUT/tuning.png when gnuplot is
  /// on PATH: the cost per evaluation and, per scenario, the cost's states at the start and best
  /// points (at most 4 of each). The program turns it on (`--no-figure` turns it off).
  bool figure = false;
};

/// Runs the search and writes OUT/best.toml (the first scenario with the best gains, a file that
/// `dfmrac simulate` accepts), OUT/history.csv (every evaluation, its cost and terms), OUT/report.md
/// (the cost breakdown at the start and best points), and, when a plot script is given or the
/// default figure is on, scenarios.csv, the start/best trajectories of every scenario and the figure. Ctrl-C or the
/// time limit stop the search and still write the best point so far. --resume replays OUT/history.csv(.partial).
TuneResult run_tune(const TuneSpec& spec, const std::string& out_dir, const TuneRunOptions& options);

}  // namespace dfmrac
