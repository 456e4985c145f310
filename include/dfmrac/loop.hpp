#pragma once
// Linear loop analysis with the adaptive weights frozen (docs/theory.md section 13).
//
// At a freeze time t the run's plant is linearised about its state x(t): A(t) (the damaged A after
// damage.time_s) plus the matched uncertainty B Lambda W(t)' sigma_x(x(t)), with the servos of
// [actuators] as states (their limits are left out: a small-signal loop). The controller is
// u = K_c x with K_c = G (I - D_hat(t)) K1 - W_hat(t)' sigma_x(x(t)), the weights frozen at their
// values at t (or at zero: the nominal controller on the same plant). Broken at the command of
// input channel j, with the other channels closed, the loop is the SISO L_j(s) = C (sI - A)^-1 B,
// in the negative-feedback convention (the closed loop is v = -L v).
//
// The frozen loop is not the adaptive loop: DF-MRAC's weight is algebraic in e (a feedback of its
// own) and MRAC's integrates. The margins here are those of the linear time-invariant loop at t;
// the delay margin that `dfmrac margin` simulates is that of the adaptive loop. They agree where
// the weights move little over the loop's crossover period (the golden loop of the tests, a
// law-free design) and differ elsewhere.
#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "dfmrac/problem.hpp"

namespace dfmrac {

/// L(s) = C (sI - A)^-1 B + D, the arrays python-control's `control.ss(A, B, C, D)` takes.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  /// L(j omega), one complex matrix (outputs x inputs) per call.
  Eigen::MatrixXcd response(double omega_rad_s) const;
};

/// The classic margins of a SISO loop L (MATLAB allmargin's definitions): at each phase crossover
/// (L(j w) real and negative) the gain margin 1 / |L|; at each gain crossover (|L(j w)| = 1) the
/// phase margin 180 deg + arg L, in (-180, 180], and the delay margin PM / w (plus 2 pi / w when PM
/// < 0); the disk margin alpha = 1 / max_w |(1 - L) / (2 (1 + L))| (the balanced disk, skew 0) with
/// the gain interval and phase it guarantees. Crossovers are found on a logarithmic grid of
/// frequencies and refined by bisection to 1e-12 relative; a crossover between two grid points that
/// are 1.3 % apart and back again is not seen.
struct SisoMargins {
  std::vector<double> gain_margins, phase_crossover_rad_s;                       ///< one per phase crossover
  std::vector<double> phase_margins_deg, delay_margins_s, gain_crossover_rad_s;  ///< one per gain crossover
  /// The summary values: the gain margin of smallest |log GM|, the phase margin of smallest |PM|, the
  /// smallest delay margin, with their frequencies; infinity where there is no crossover in
  /// [omega_min, omega_max] (a crossover outside the range is not seen).
  double gain_margin = INFINITY, gain_margin_rad_s = NAN;
  double phase_margin_deg = INFINITY, phase_margin_rad_s = NAN;
  double delay_margin_s = INFINITY, delay_margin_rad_s = NAN;
  double disk_alpha = 0.0, disk_rad_s = NAN;  ///< the disk margin and where |S - T| / 2 peaks
  double disk_gain_low = 0.0, disk_gain_high = 0.0, disk_phase_deg = 0.0;
};

/// The margins of the SISO loop `L` (1 x 1) over [omega_min, omega_max] (rad/s, 0 < min < max).
SisoMargins siso_margins(const StateSpace& L, double omega_min, double omega_max);

/// Where and how the loop is frozen.
struct LoopQuery {
  enum class Weights { kAdaptive, kZero };
  Weights weights = Weights::kAdaptive;     ///< kZero: W_hat = 0 and D_hat = 0 (the nominal controller)
  double at_s = NAN;                        ///< the freeze time, a grid time in (0, run.duration_s]; NaN: the end
  double omega_min = 0.0, omega_max = 0.0;  ///< the frequency range, rad/s; 0: from the loop's eigenvalues
  int points = 200;                         ///< frequency-response points reported (logarithmic)
};

/// The state at the freeze time (from a run, or given).
struct LoopPoint {
  double t_s = 0.0;
  Eigen::VectorXd x;      ///< n
  Eigen::MatrixXd w_hat;  ///< s x m
  Eigen::VectorXd d_hat;  ///< q (zero without the input law)
};

struct SimulationResult;
/// Why the end of run `r` is no point to freeze a loop at ("" where it is): it diverged, or its step
/// check (run.step_check) found it not converged in h.
std::string not_a_freeze_point(const SimulationResult& r);
/// The state at the last recorded sample of a completed run of `p`.
LoopPoint last_point(const Problem& p, const SimulationResult& r);

struct LoopChannel {
  int channel = 0;  ///< 0-based input channel
  StateSpace loop;  ///< L_j: the loop broken at the command of channel j
  SisoMargins margins;
  std::vector<std::complex<double>> response;  ///< L_j(j omega) at LoopAnalysis::omega
};

struct LoopAnalysis {
  bool applicable = false;
  std::string reason;  ///< why not, when not applicable (no number is reported then)
  LoopQuery::Weights weights = LoopQuery::Weights::kAdaptive;
  LoopPoint point;
  StateSpace open_loop;             ///< every channel broken: m inputs (the commands), m outputs (-u)
  Eigen::VectorXcd closed_poles;    ///< the eigenvalues of the closed loop
  double spectral_abscissa = NAN;   ///< max Re of closed_poles
  bool closed_loop_stable = false;  ///< margins are stability margins only then
  double omega_min = 0.0, omega_max = 0.0;
  std::vector<double> omega;  ///< the reported frequencies
  std::vector<LoopChannel> channels;
};

/// Why the loop analysis does not cover `p` ("" where it does): a nonlinear plant of one's own
/// (plant.drift, uncertainty.delta), the sample-and-hold mode, L1 (whose control is a filter state,
/// not a weight), the feedback adversary, an expressions basis, or an actuator delay.
std::string loop_not_covered(const Problem& p);

/// The loop of `p` frozen at `point` (a state of its run). Not applicable (with the reason) where
/// loop_not_covered says so or the closed loop is unstable; InputError for a bad query.
LoopAnalysis loop_analysis(const Problem& p, const LoopPoint& point, const LoopQuery& query = {});

/// The same, at the query's freeze time of a run of `p` (simulated to that time; with
/// run.step_check also at h/2, and not applicable where the run is not converged in h).
LoopAnalysis loop_analysis(const Problem& p, const LoopQuery& query = {});

/// What `dfmrac loop --json` prints (arrays and response true) and summary.json's "loop" (both
/// false): the margins per channel, with `arrays` the state-space arrays, with `response` the
/// frequency response. An infinite margin (no crossover) is null; a loop that is not covered has
/// its reason and no margin.
std::string loop_json(const LoopAnalysis& a, bool arrays, bool response);
/// The table `dfmrac loop` prints.
std::string loop_text(const LoopAnalysis& a, const std::string& scenario);

}  // namespace dfmrac
