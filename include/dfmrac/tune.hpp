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
//                udot_weight (integral of |du/dt|^2), limit_weight (time on an actuator limit),
//                divergence_floor, constraint_penalty
//   [[constraint]] kind = "overshoot" | "settling_time" | "rigorous_bound" | "delay_margin", states
//                (1-based; default the cost's), max, band (settling_time: |x_i - x_m,i| band, a number
//                or one per listed state; rigorous_bound takes neither states nor band);
//                delay_margin: channel (1-based), min_s, tolerance, max_delay_s (instead of max)
//   [refine]     iterations, fd_step: after the search, Ceres Levenberg-Marquardt from the best
//                point on the residual vector (below); needs combine = "mean" or "weighted"
//
// Per scenario: J = track_weight sum_{i in states} int e_i^2 dt + tv_weight TV(u)
//                   + udot_weight int |du/dt|^2 dt + limit_weight t_limit.
// The scenario costs are combined by their weights (mean: normalised weighted mean; max: the worst;
// weighted: the weighted sum). Divergence ranks lexicographically: a point where any scenario
// diverges has no cost (NaN: its run never covered [0, T]) and the objective
//   F (1 + sum_{diverged s} (2 - t_end,s / T_s) / N)   (F = divergence_floor, N scenarios),
// which orders diverged points by how many scenarios diverge and how early, never by the error they
// accumulate first; every completed point's objective must stay below F (checked at each
// evaluation: an InputError names the key otherwise), so a completed point always ranks first.
//
// Constraints hold in every scenario: overshoot = max_i max(0, max_t|x_i| / max_t|x_m,i| - 1) (how
// far the plant goes beyond the reference model's own peak; for a step command and a reference model
// that does not overshoot, the classic percent overshoot / 100), settling_time = max_i of the last
// time |x_i - x_m,i| > band_i (the run's duration if it diverged), rigorous_bound = Theorem 1's
// rigorous bound on limsup |e| (docs/theory.md section 3) at the candidate's gains, where the theorem
// covers the scenario; where it does not, the value is NaN ("nan" in the history, "not covered" with
// the reason in the report) and the point is infeasible (c = kNotCovered); delay_margin = the
// simulated delay margin of the channel (margin.hpp: bisection over whole steps up to max_delay_s, a
// run OK when it completes with max_t |e_i| <= tolerance on the listed states, all by default), with
// the smallest over the scenarios the worst and c = 1 - value / min_s. With c = value / max - 1 <= 0,
// COBYLA and ISRES take them as NLopt inequality constraints; every other algorithm minimises
// J + constraint_penalty sum max(0, c)^2. The best point is the feasible one with the lowest J, or,
// if none is feasible, the one with the lowest penalised J.
//
// NLopt sees the variables on the unit cube (log or linear maps), one point at a time. The two cores
// work inside each evaluation (the scenarios, with OpenMP) or, with starts > 1, on different starts
// at once (each start with a fixed budget and its own seed); the history is written in start order,
// so 1 and 2 threads give identical files. Under MPI (docs/cluster.md) the same work spreads over
// the ranks: one start's evaluations each send their scenarios (and the refinement its Jacobian's
// points) to the ranks, several starts run on different ranks; the history has the same bytes.
//
// Refinement: residuals r = [sqrt(w_s track_weight dt) e_i(t_k); sqrt(w_s tv_weight TV_k);
// sqrt(w_s udot_weight U_k); sqrt(w_s limit_weight L_k)] over the recorded samples t_k
// (run.record_every_s, interval dt) of every scenario, with TV_k, U_k, L_k the total variation of u,
// the integral of |du/dt|^2 and the time on a limit over the interval ending at t_k: |r|^2 is the
// cost with its tracking term sampled at the t_k and its control terms exact. Divergence and the
// constraints are not in it. The cube is mapped by u = (1 + sin p) / 2 (no bound handling needed;
// a variable on a bound starts fd_step inside); the Jacobian by central differences of step fd_step in p,
// its columns computed in parallel. Variables with round = "steps" are held fixed. Every point it
// evaluates is a history row (start = -1); the best-point rule above picks from all rows, so the
// refinement can only improve the reported best.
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
  enum class Kind { kOvershoot, kSettlingTime, kRigorousBound, kDelayMargin };
  /// The normalised violation c of a point where Theorem 1 does not cover some scenario: finite, so
  /// that every NLopt algorithm and the penalty can use it, and far beyond any covered point's.
  static constexpr double kNotCovered = 1e3;
  Kind kind = Kind::kOvershoot;
  std::vector<int> states;  ///< 0-based; empty: the cost's states (or all)
  std::vector<double> band; ///< settling time: one per listed state (or one for all)
  double max = 0.0;           ///< the limit: the largest value allowed (delay_margin: the smallest, min_s)
  int channel = 0;            ///< delay_margin: 0-based input channel
  double tolerance = 0.0;     ///< delay_margin: the largest max_t |e_i| of a run that counts as OK
  double max_delay_s = 0.0;   ///< delay_margin: the bisection's upper end (0: 2 min_s, whole steps)
  /// True for a lower limit (delay_margin): the worst scenario is the smallest value.
  bool at_least() const { return kind == Kind::kDelayMargin; }
  std::string name() const {
    switch (kind) {
      case Kind::kOvershoot: return "overshoot";
      case Kind::kSettlingTime: return "settling_time";
      case Kind::kRigorousBound: return "rigorous_bound";
      case Kind::kDelayMargin: return "delay_margin";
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
/// read: tune.algorithm, tune.evaluations, cost.tv_weight, variable[0].upper, ... Relative paths in
/// the file stay relative to the file.
TuneSpec load_tune(const std::string& path, const std::vector<std::string>& overrides = {});
/// Parses tuning text; `path` names it in messages and is the folder scenario files are relative to.
TuneSpec parse_tune(const std::string& text, const std::string& path);

/// The cost of one scenario and its terms.
struct ScenarioCost {
  /// NaN where the run diverged (it never covered [0, T]).
  double cost = 0.0, track = 0.0, tv = 0.0, udot = 0.0, limit = 0.0;
  bool diverged = false;
  double end_fraction = 1.0;        ///< t_end / T: when the run ended, as a fraction of its duration
  /// The value of each constraint in this scenario; NaN where there is none (a rigorous bound no
  /// theorem gives, a state that never settled within the run).
  std::vector<double> constraints;
  double duration_s = 0.0;          ///< T (not in the history): ranks a scenario that never settled
  /// With run.step_check: the step check's largest relative change over its tolerance (> 1: not
  /// converged in h, and the point is infeasible); NaN without a check.
  double step_ratio = std::nan("");
};

struct TuneEvaluation {
  double cost = 0.0;                ///< the combined cost J (NaN if a scenario diverged)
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
TuneEvaluation evaluate_tune(const TuneSpec& spec, const std::vector<double>& x, std::vector<double>* residuals = nullptr);

/// True when the algorithm takes the constraints natively (COBYLA, ISRES).
bool native_constraints(const TuneSpec& spec);

struct TuneResult {
  std::vector<double> best_x, start_x;
  TuneEvaluation best, start;
  int evaluations = 0, cached = 0;
  int refine_evaluations = 0;      ///< of `evaluations`, made by the refinement
  double refine_from = 0.0;        ///< the objective the refinement started from (if it ran)
  std::string stop_reason, refine_report;
};

struct TuneRunOptions {
  int threads = 0;
  bool resume = false, progress = true;
  /// Where the evaluations and starts are computed (executor.hpp); null: this process's threads.
  /// Under MPI every rank calls run_tune: rank 0 runs the search and writes, the others serve it.
  const Executor* executor = nullptr;
};

/// Runs the search and writes OUT/best.toml (the first scenario with the best gains, a file that
/// `dfmrac simulate` accepts), OUT/history.csv (every evaluation, its cost and terms), OUT/report.md
/// (the cost breakdown at the start and best points), and, when a plot script is given, the
/// start/best trajectories of the first scenario and the plots. Ctrl-C or the time limit stop the
/// search and still write the best point so far. --resume replays OUT/history.csv(.partial).
TuneResult run_tune(const TuneSpec& spec, const std::string& out_dir, const TuneRunOptions& options);

}  // namespace dfmrac
