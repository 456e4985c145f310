#pragma once
// Internals shared by the tuning rooms, not part of the API: reading the file (tune_spec.cpp),
// evaluating a point (tune_evaluate.cpp), the history and its replay (tune_history.cpp), the NLopt
// starts (tune_search.cpp), the Ceres refinement (tune_refine.cpp), where evaluations and starts
// are computed (tune_parallel.cpp: this process's threads or MPI ranks) and the outputs
// (tune_report.cpp). run_tune (tune.cpp) joins them.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dfmrac/executor.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/tune.hpp"

namespace dfmrac::tune_detail {

/// Shortest exact decimal form (history rows, overrides, reports).
std::string num(double v);
/// The scenario's Problem with these overrides, from its table parsed once (or from its text, for a
/// TuneScenario made by hand).
Problem build_scenario(const TuneScenario& sc, const std::vector<std::string>& overrides);
/// The band a settling_time constraint sets for a state (its only band if it lists no states, i.e.
/// all of them), or 0 if it does not cover the state.
double settle_band_of(const TuneConstraint& c, int state);

/// NLopt's algorithms by the names a tuning file uses.
bool is_nlopt_algorithm(const std::string& name);
std::string nlopt_algorithm_names();

/// Set when the history cannot be written (a full disk): every search stops as on Ctrl-C.
extern std::atomic<bool> g_write_failed;
bool stop_now();

// --- One scenario at a point, and the point from its scenarios (tune_evaluate.cpp) ---
struct ScenarioOutcome {
  ScenarioCost cost;
  std::vector<double> residuals;  ///< the refinement's, when asked for
  std::string error;              ///< why the scenario could not be built or run; "" if it ran
};
/// Scenario s at the physical point x (never throws: an error is in the outcome).
/// A delay_margin constraint's bisection top in scenario p: max_delay_s, or 2 min_s rounded up to
/// whole steps of p's run.step_s.
double delay_margin_top(const TuneConstraint& con, const Problem& p);
ScenarioOutcome evaluate_scenario(const TuneSpec& spec, std::size_t s, const std::vector<double>& x, bool residuals);
/// The point's evaluation from its scenarios' outcomes (moved from), combined in scenario order;
/// throws InputError with the first scenario's error. evaluate_tune is the two in one process.
TuneEvaluation combine_scenarios(const TuneSpec& spec, std::vector<ScenarioOutcome>& outcomes,
                                 std::vector<double>* residuals);

/// One evaluated point, in the order it is written to history.csv.
struct Record {
  int start = 0;  ///< the start it belongs to (the declared start point is start 0's); -1: the refinement
  std::vector<double> u, x;
  TuneEvaluation ev;
};

// --- History (tune_history.cpp) ---
std::string history_header(const TuneSpec& spec);
std::string history_row(const TuneSpec& spec, int eval, int start, const std::vector<double>& u,
                        const std::vector<double>& x, const TuneEvaluation& ev);
/// Reads a history row back (false: a field is missing or not a number); u and ev as written.
bool parse_history_row(const TuneSpec& spec, const std::string& line, std::vector<double>& u, TuneEvaluation& ev);
using ReplayCache = std::map<std::vector<double>, TuneEvaluation>;
/// The evaluations of an earlier run of the same inputs, from OUT/history.csv.partial (checked row
/// by row) or from a finished OUT/history.csv (checked whole against metadata.json). Refuses
/// (InputError) a history of other inputs or a damaged one; a last row cut short is dropped.
ReplayCache replay_cache(const TuneSpec& spec, const std::string& partial_text, const std::string& partial,
                         const std::filesystem::path& out, const Fingerprint& now, const std::string& header);

// --- Search (tune_search.cpp) ---
/// What the searches share: the spec, the .partial stream (rows in the order they are made;
/// history.csv is rewritten in start order), where the work is computed.
struct Shared {
  const TuneSpec* spec = nullptr;
  PartialStream* hist = nullptr;       ///< null on a process that does not write (an MPI worker)
  const Executor* executor = nullptr;  ///< where evaluations and starts are computed
  std::string inputs;                  ///< the run's fingerprint, for the executor's other processes
  std::string write_error;
  std::chrono::steady_clock::time_point t0;
  bool progress = true;
  std::atomic<int> made{0};
  double best_cost = INFINITY, last_report = 0.0;  // the first line after progress_interval()

  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  /// Streams the record to the .partial history and reports progress (thread-safe; nothing on a
  /// process without the history).
  void log(const Record& r);
};

// --- Where evaluations and starts are computed (tune_parallel.cpp) ---
/// The evaluations of the physical points xs (and their refinement residuals if `residuals`), in
/// order: each point's scenarios are items of one executor request, so they spread over the
/// threads and, under MPI, the ranks. The same values as evaluate_tune at each point.
std::vector<TuneEvaluation> evaluate_points(Shared& shared, const std::vector<std::vector<double>>& xs,
                                            std::vector<std::vector<double>>* residuals);

/// What one NLopt start made: its records in order, how many came from the replay cache, why it
/// stopped, and its error ("" if none).
struct StartOutcome {
  std::vector<Record> records;
  int cached = 0;
  std::string stop, error;
};
/// Runs start k (tune_search.cpp), answering from `cache` where it can; logs its records through
/// `shared` as it makes them.
/// `spread`: its evaluations as executor requests (a lone start under MPI); otherwise on this
/// process's threads (one of several starts).
StartOutcome run_start(const TuneSpec& spec, Shared& shared, const ReplayCache& cache, int k, bool spread);
/// Starts 0..starts-1 as items of one executor request (the replayed history travels with it), so
/// that under MPI the starts run on different ranks; the outcomes in start order.
std::vector<StartOutcome> run_starts(const TuneSpec& spec, Shared& shared, const ReplayCache& cache);

/// On an MPI worker: computes the items of rank 0's requests (points' scenarios, starts) until the
/// command ends.
void serve_tune(const TuneSpec& spec, Shared& shared);

struct SearchOutcome {
  std::vector<Record> records;  ///< the declared start first, then each start's records in start order
  int cached = 0;               ///< answered from the replay cache
  TuneStop stop = TuneStop::kEvaluationBudget;
};
/// Evaluates the declared start, then runs the NLopt starts (in parallel when there are several).
SearchOutcome run_search(const TuneSpec& spec, Shared& shared, ReplayCache& cache);

/// a is better than b: completed before diverged, then feasible before infeasible, then the lower
/// objective (for feasible completed points the objective is the cost).
bool better(const TuneEvaluation& a, const TuneEvaluation& b);
/// Index of the best record.
std::size_t best_record(const std::vector<Record>& records);

// --- Refinement (tune_refine.cpp) ---
struct RefineOutcome {
  std::vector<Record> records;  ///< every point the refinement evaluated, in order
  double from = 0.0;            ///< the objective it started from
  std::string report;
};
/// The refinement's parameters p of the free variables `free` (indices into u): the unit-cube point
/// u0 with u[free[j]] = (1 + sin p_j) / 2, inside the cube for every p.
std::vector<double> refine_unit_point(const std::vector<double>& u0, const std::vector<std::size_t>& free,
                                      const double* p);
/// The 2 nf points of a central difference at p with step h: p + h e_0, p - h e_0, p + h e_1, ...
std::vector<std::vector<double>> central_difference_points(const double* p, std::size_t nf, double h);
/// The Jacobian from the residual vectors at those points, row-major as Ceres wants it:
/// J[q * nf + j] = (r_q(p + h e_j) - r_q(p - h e_j)) / (2 h).
void central_difference_jacobian(const std::vector<std::vector<double>>& rs, double h, double* J);
/// Ceres Levenberg-Marquardt from `best` on the residuals of tune.hpp; `records` are the search's.
RefineOutcome refine(const TuneSpec& spec, Shared& shared, const Record& best, const std::vector<Record>& records);

// --- Outputs (tune_report.cpp) ---
std::string report(const TuneSpec& spec, const TuneResult& r);
/// scenarios.csv: per scenario its file, overrides, weight, and the cost and divergence at the
/// start and best points (what the plot step labels its panels with).
std::string scenarios_csv(const TuneSpec& spec, const TuneResult& r);
/// The best gains as a scenario file of the first scenario (file references rebased to `out`).
std::string best_toml(const TuneSpec& spec, const TuneResult& r, const std::filesystem::path& out);

// --- The default figure (tune_figure.cpp) ---
/// One scenario's panels in OUT/tuning.png: its label, the states drawn (0-based) and each one's y
/// range (the best run's and the reference model's finite values), and how its two runs ended.
struct FigureScenario {
  std::string label;
  std::vector<int> states;
  std::vector<double> lo, hi;
  bool start_completed = true, best_completed = true;
  double start_t_end = 0.0, best_t_end = 0.0;
};
/// The states a scenario of an n-state plant shows: cost.states (else all), at most four.
std::vector<int> figure_states(const TuneSpec& spec, int n);
/// Appends the y range of each of sc.states from the best run.
void add_figure_ranges(FigureScenario& sc, const SimulationResult& best);
/// The figure's gnuplot body (plot.hpp's draw_figure, run in OUT: it reads history.csv and
/// start/, best/ trajectory_<k>.csv); `rows` is set to its number of panel rows. The cost axis is
/// logarithmic when every cost is > 0 (`min_cost`).
std::string tuning_figure(const std::vector<FigureScenario>& scenarios, double min_cost, int& rows);

}  // namespace dfmrac::tune_detail

namespace dfmrac {

/// What a tuning history is tied to: the tuning file as parsed (less tune.evaluations and
/// tune.time_limit_s, which a resume may raise), every scenario with its overrides and data files,
/// the program (output/fingerprint.hpp).
Fingerprint tune_fingerprint(const TuneSpec& spec);

}  // namespace dfmrac
