#pragma once
// Fixed-step RK4 simulation of a validated Problem (problem.hpp).
//
// DF-MRAC weights are algebraic in (x, e) and the stored history (19): they are evaluated at
// every RK stage from W_hat(t_k + c h - tau), read from a DelayLine by linear interpolation
// (docs/theory.md, section 1), and stored at the grid points. MRAC weights (7) are ODE states.
// A run that produces a non-finite value or ||x||_inf > run.divergence_limit ends with status
// kDiverged and the time it happened; it is an outcome, not an exception.
#include <Eigen/Dense>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dfmrac/problem.hpp"

namespace dfmrac {

/// Metrics over a window (the last half, the tail) are NaN when the run never reached that window
/// (a run that diverged earlier); writers print them as null (JSON) or an empty cell (CSV). A
/// diverged run's settling times are NaN too.
struct Metrics {
  double max_e = 0.0;             ///< max_t |e(t)| (Euclidean)
  double rms_e = 0.0;             ///< sqrt(mean_k |e_k|^2) over the grid
  double max_e_last_half = 0.0;   ///< max |e(t)| for t >= duration / 2
  double max_u = 0.0;             ///< max_t ||u(t)||_inf
  double tv_u = 0.0;              ///< sum_k ||u_{k+1} - u_k||_1 over the grid
  double udot2 = 0.0;             ///< sum_k ||u_{k+1} - u_k||_2^2 / h, the rectangle rule for int ||du/dt||^2 dt
  double max_e_tail = 0.0;        ///< max |e(t)| for t >= run.tail_start_s
  double max_w_tilde_tail = 0.0;  ///< max ||W(t) - W_hat(t)||_F for t >= run.tail_start_s
  double rms_w_tilde_tail = 0.0;  ///< sqrt(mean_k ||W_k - W_hat_k||_F^2) over the grid points of the tail
  double rms_w_tail = 0.0;        ///< sqrt(mean_k ||W_k||_F^2) over the same points (the scale of W_tilde)
  /// What the adaptive term leaves of the matched uncertainty, |Delta(x, t) - W_hat' sigma(x)| (Euclidean,
  /// over the m channels) at the grid points of the tail: its maximum and RMS. Defined for every plant,
  /// also when Delta is not in the estimator's basis (uncertainty.delta), where W~ is not.
  double max_residual_tail = 0.0, rms_residual_tail = 0.0;
  double limit_time_s = 0.0;  ///< time with some actuator channel on a position or rate limit (below)
  /// Per actuator channel (empty without actuators): the time on a position or rate limit, where a
  /// one-sided channel (min or max = 0, a spoiler) held at its rest position 0 does not count; the
  /// largest |command| (u) and the largest |deflection| (the position the plant sees).
  Eigen::VectorXd limit_time_by_channel_s, max_abs_command, max_abs_deflection;
  Eigen::VectorXd max_abs_e;   ///< max_t |e_i(t)| per state (for states in different units)
  Eigen::VectorXd ise;         ///< integral of e_i(t)^2 dt per state (rectangle rule on the grid)
  Eigen::VectorXd max_abs_x;   ///< max_t |x_i(t)| per state
  Eigen::VectorXd max_abs_xm;  ///< max_t |x_m,i(t)| per state (the reference model's own peak)
  /// With run.settle_band: per state, the last grid time at which |e_i| > band_i (0 if never), i.e.
  /// the time after which the plant stays within the band of the reference model; NaN ("never
  /// settled") when |e_i| > band_i at the last grid point or the run diverged. Else empty.
  Eigen::VectorXd settle_time_s;
  /// The step-response figures of merit per state, where every reference signal is a step or a
  /// constant (docs/scenarios.md, "Step-response figures of merit"): the overshoot (percent of the
  /// move), the 10-90 % rise time, the settling time into run.step_band of the move, and the peak
  /// time, each from the last step; NaN for a state the command does not move, a figure it never
  /// reached ("never" settled, no peak without overshoot), or a run that diverged first. Empty, with
  /// step_response_reason saying why, for any other command.
  Eigen::VectorXd step_overshoot_pct, step_rise_time_s, step_settling_time_s, step_peak_time_s;
  std::string step_response_reason;
};

/// The step check (run.step_check): the same run at h / 2, and how far each metric moved. A
/// result that changes when the step is halved is not converged in h, and is not a result.
struct StepCheck {
  double step_s = 0.0, tolerance = 0.0;  ///< h of the run checked; the largest change allowed
  /// Per metric, |m(h/2) - m(h)| / max(|m(h)|, |m(h/2)|, floor) (0 when all are 0); a time measured on
  /// the grid (limit_time_s, settle_time_s) first loses one step h, its resolution. The floor is 1e-10
  /// times the metric's scale (the reference model's peak for the e metrics, the RMS of W for W~ and
  /// the residual): below it a value is rounding, and two rounding errors have no meaningful ratio.
  std::vector<std::pair<std::string, double>> changes;
  double max_change = 0.0;  ///< the largest change, or infinity when one run has a number and the other none
  std::string worst;        ///< the metric of max_change
  std::string status_half;  ///< the status of the run at h / 2
  double t_end_half = 0.0;  ///< where the run at h / 2 ended
  bool converged = false;   ///< both runs ended alike and max_change <= tolerance
  /// "converged: max change 0.31 % (tv_u)" or "not converged in h = ...: ...".
  std::string summary() const;
};

/// Concurrent-learning MRAC's history stack at the end of a run (docs/theory.md section 11).
struct HistoryStackReport {
  int capacity = 0, size = 0;  ///< points it can hold, points it holds
  long replacements = 0;       ///< points replaced by the singular-value-maximising rule
  /// When the stack first spanned R^s (lambda_min(Omega) > 1e-10 trace(Omega)); NaN if never.
  double full_rank_time_s = NAN;
  double last_change_time_s = NAN;       ///< the last point taken: Omega is constant after it
  double lambda_min = 0.0;               ///< lambda_min(Omega) at the end
  double lambda_min_at_full_rank = 0.0;  ///< at full_rank_time_s: a lower bound ever after
  bool full_rank() const { return !std::isnan(full_rank_time_s); }
};

struct SimulationResult {
  enum class Status { kCompleted, kDiverged };
  Status status = Status::kCompleted;
  std::string message;  ///< empty when completed
  double t_end = 0.0;   ///< last grid time reached
  long steps = 0;       ///< steps taken
  Metrics metrics;

  // Recorded samples, one row per sample (every run.record_every_s, and the last grid point).
  std::vector<double> t;
  Eigen::MatrixXd r, x, xm, u;    ///< samples x rdim, n, n, m (u: the commanded input)
  Eigen::MatrixXd act;            ///< samples x m: the actuator positions (empty without actuators)
  Eigen::MatrixXd w_hat, w_true;  ///< samples x (s m), column-major vec of the s x m matrices
  Eigen::MatrixXd d_hat;          ///< samples x q (zero unless the input law is on)
  // Per sample, the control-activity metrics over the recorded interval that ends there (0 at
  // t = 0): they sum to metrics.udot2, metrics.tv_u and metrics.limit_time_s.
  std::vector<double> udot2, tv_u, limit_s;

  std::optional<StepCheck> step_check;              ///< with run.step_check
  std::optional<HistoryStackReport> history_stack;  ///< with law.kind = "cl_mrac"

  bool completed() const { return status == Status::kCompleted; }
  static const char* status_name(Status s) { return s == Status::kCompleted ? "completed" : "diverged"; }
};

/// What a run records besides its metrics, which use every grid point whatever it records.
enum class Recording {
  kSamples,  ///< a sample every run.record_every_s (and the last grid point)
  kEnds,     ///< t = 0 and the last grid point only (a study's rows need no more)
};

/// Runs the problem. `problem` must have been validated. With run.step_check it runs it again at
/// h / 2 (every whole-step quantity stays whole) and fills step_check.
SimulationResult simulate(const Problem& problem, Recording recording = Recording::kSamples);

/// The step check of `at_h`, the result of simulate(problem) at the problem's own step.
StepCheck check_step(const Problem& problem, const SimulationResult& at_h);

/// simulate() of each problem, with the same results to the byte (docs/testing.md, "Lanes"): problems
/// that share a lane structure (VI.A's scalar row: the same law kind and step, any numbers) run
/// together in the lanes of the CPU's vector registers (4 with AVX2, 8 with AVX-512), the others one
/// by one. DFMRAC_LANES=scalar in the environment runs every one on the scalar kernel.
std::vector<SimulationResult> simulate_all(const std::vector<Problem>& problems,
                                           Recording recording = Recording::kSamples);

/// The same with every grid point recorded, whatever run.record_every_s says (for checks that
/// need each step, e.g. the Lyapunov identity along trajectories).
SimulationResult simulate_every_step(const Problem& problem);

}  // namespace dfmrac
