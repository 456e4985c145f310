#pragma once
// The immutable description of one closed-loop simulation: plant, uncertainty, reference model,
// nominal controller, adaptive law and run options. Built from a scenario file (scenario.hpp) or
// in code, then `validate()`d, which also derives P from (9) and checks the matching conditions.
//
// Plant (1), (55) (or a nonlinear one: `dynamics` below), with an optional known reference feed-through Br (VI.B, eq.
// 63), a constant bias d0, and a damage switch that replaces (A, B, d0) at damage.time_s (Section VII):
//   xdot = A x + B Lambda (u_act + Delta(t, x)) + Br r + d0 + f_u(t),
//   Delta(t, x) = W(t)' sigma(x) + b,   W(t) = W0 * w(t)   (s x m; w a scalar signal),
//   f_u(t) = d_u * g(t)                                   (unmatched disturbance, n)
// Reference model (2): xm_dot = Am xm + Bm r.
// Nominal control (5): u_n = K1 x + K2 r in R^q, allocated by G (m x q, default I; eq. 67), with
// the matching conditions (12)-(13) extended by Br and G:
//   Am = A + B G K1,   Bm = B G K2 + Br.
// Control (4), (6), (56), (67): u = G (I - D_hat) u_n - W_hat' sigma(x), W_hat from the law:
// MRAC (7), DF-MRAC (19), or concurrent-learning MRAC (docs/theory.md section 11).
// Actuators (optional, per channel): the command u, delayed by delay_s, limited to [min, max],
// drives a first-order servo delta' = sat_rate(bandwidth (u_delayed - delta)); the plant sees delta
// (u_act = u when there are no actuators; a channel with bandwidth 0 has no servo).
#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "dfmrac/basis.hpp"
#include "dfmrac/dynamics.hpp"
#include "dfmrac/signals.hpp"

namespace dfmrac {

/// The adaptive law and its gains (sections 1, 2, 7, 8 of the spec).
struct LawOptions {
  enum class Kind { kNone, kMrac, kDfmrac, kClMrac, kL1 };
  /// MRAC (7) modifications: none, sigma (10), e (11). DF-MRAC Table 1 rows: none (Original),
  /// sigma, e, alr, optimal, q, composite, k.
  enum class Modification { kNone, kSigma, kE, kAlr, kOptimal, kQ, kK, kComposite };

  Kind kind = Kind::kNone;
  Eigen::MatrixXd Q;  ///< (9); n x n, symmetric positive definite
  Modification modification = Modification::kNone;
  double kappa = 0.0;         ///< sigma_0 in (10)-(11), kappa_m in Table 1; >= 0
  double window_s = 0.0;      ///< td of the Q and K rows; a whole number of steps
  double filter_rad_s = 0.0;  ///< lambda_f of the composite row's filters lambda_f / (s + lambda_f); > 0

  // MRAC (7)
  Eigen::VectorXd gamma;  ///< Gamma = diag(gamma), s entries > 0

  // Concurrent-learning MRAC (docs/theory.md section 11): MRAC (7) plus the recorded-data term
  // Gamma w_c sum_j sigma_j (Delta_j - W_hat' sigma_j)' over a history stack (history_stack.hpp).
  int cl_points = 20;           ///< the stack's capacity, 1 to kMaxClPoints
  double cl_min_spacing = 0.1;  ///< a point is new when |sigma - sigma_last|^2 / |sigma| >= this; >= 0
  double cl_weight = 1.0;       ///< w_c >= 0 (0: plain MRAC with the stack recorded)
  static constexpr int kMaxClPoints = 1000;
  // L1 adaptive control (docs/theory.md section 12): the state predictor, the projection-based
  // laws of theta (s x m), sigma (m) and omega (m), and u = G K1 x + u_f, u_f = -k D(s) (eta_hat - G K2 r)
  // on the plant's m inputs, with D(s) = 1/s, so that C(s) = omega k / (s + omega k).
  double l1_gamma = 0.0;      ///< the adaptation gain Gamma >= 0 (0: no adaptation, the reference system)
  Eigen::VectorXd l1_k;       ///< the filter gain k, m entries > 0
  double l1_theta_max = 0.0;  ///< Theta: |theta_j|_2 <= theta_max for each input j; > 0
  double l1_sigma_max = 0.0;  ///< |sigma_j| <= sigma_max; >= 0
  double l1_omega_min = 0.0, l1_omega_max = 0.0;  ///< 0 < omega_min <= omega_j <= omega_max
  double l1_epsilon = 0.1;                        ///< the projection's tolerance, > 0
  Eigen::MatrixXd l1_theta0;             ///< initial estimates: s x m (default 0), m (default 0), m (default 1,
  Eigen::VectorXd l1_sigma0, l1_omega0;  ///< clamped into [omega_min, omega_max])

  /// The L1 settings' own ranges (gamma, k, the sets, epsilon), whatever law.kind is; InputError
  /// naming the key. Problem::validate() adds the sizes and the initial estimates.
  void check_l1_settings() const;

  /// MRAC or concurrent-learning MRAC: the laws whose weights are the ODE state of (7).
  bool integrating() const { return kind == Kind::kMrac || kind == Kind::kClMrac; }

  // DF-MRAC (19)-(21), (68)
  Eigen::MatrixXd omega1;         ///< s x s, ||omega1||_2 < 1, or exactly I (Theorem 2)
  Eigen::VectorXd gamma2;         ///< right factor diag(gamma2), m entries > 0
  double tau_s = 0.0;             ///< > 0, a whole number of steps
  Eigen::MatrixXd w_hat_history;  ///< W_hat(theta), theta in [-tau, 0); s x m (default 0)
  /// Remark 9: after the row's solve W_hat is projected onto the ball |W_hat|_F <= radius
  /// (scaled back radially); infinity (the default) turns the projection off.
  double projection_radius = INFINITY;

  // Input-uncertainty law (58)-(59), with the sigma-type leakage of (69) when kappa_d > 0.
  bool input_law = false;
  Eigen::VectorXd phi_d;    ///< q entries, |phi| < 1 or exactly 1 (Remark 11)
  Eigen::VectorXd gamma_d;  ///< q entries > 0 (B_i is the i-th column of B G)
  double tau_d_s = 0.0;     ///< > 0, a whole number of steps
  double kappa_d = 0.0;     ///< >= 0

  static const char* kind_name(Kind k);
  static const char* modification_name(Modification m);
};

struct Actuator {
  double bandwidth_rad_s = 0.0;            ///< first-order servo bandwidth; 0: no servo (u_act = limited command)
  double rate_limit = INFINITY;            ///< |delta'| limit (units of u per second); needs a servo
  double min = -INFINITY, max = INFINITY;  ///< position limits
  double delay_s = 0.0;                    ///< pure delay of the command, a whole number of steps
};

struct Damage {
  bool on = false;
  double time_s = 0.0;  ///< from this grid time on, (A, B, d0) are the damaged ones
  Eigen::MatrixXd A, B;
  Eigen::VectorXd d0;
};

struct RunOptions {
  double duration_s = 20.0;
  double step_s = 1e-3;
  double divergence_limit = 1e6;  ///< a run ends as diverged when ||x||_inf exceeds this
  double record_every_s = 0.0;    ///< trajectory sampling; 0 records every step
  double tail_start_s = -1.0;     ///< start of the "tail" for max_e_tail, max_w_tilde_tail; < 0: duration / 2
  Eigen::VectorXd settle_band;    ///< n entries > 0: report settle_time_s (last time |e_i| > band_i); empty: off
  double step_band = 0.02;        ///< the settling band of the step-response figures, a fraction of the move
  bool step_check = false;        ///< also run at step_s / 2 and report each metric's relative change
  double step_tolerance = 0.01;   ///< the largest relative change of a converged run
  /// The step check also judges max_residual_tail and rms_residual_tail (always with uncertainty.delta);
  /// set by a batch with residual = true and a study whose outputs list them (not a scenario key).
  bool check_residual = false;
  /// The sample-and-hold mode: the law runs as the sampled controller of controller.hpp at the
  /// sample time step_s, and the plant holds its input over each step (docs/embedding.md).
  bool sample_hold = false;
};

struct Problem {
  std::string name;
  /// plant.state_names / plant.state_units / plant.input_names: labels for summaries and figures
  /// (n, n and m entries, after plant.keep_states and plant.integrators; the integrators' names are
  /// "int <name>"); empty: unnamed (x_1, ..., u_1, ...). The CSV columns keep x_i, u_i.
  std::vector<std::string> state_names, state_units, input_names;
  // Plant
  Eigen::MatrixXd A, B, Br;  ///< n x n, n x m, n x rdim (Br may be all zero)
  Eigen::VectorXd lambda;    ///< diag(Lambda), m entries > 0
  Basis basis;
  Eigen::MatrixXd W0;         ///< s x m
  Signal w_signal;            ///< W(t) = W0 * w_signal(t)
  Eigen::VectorXd bias;       ///< b, m entries (matched constant)
  Eigen::VectorXd unmatched;  ///< d_u, n entries
  Signal unmatched_signal;
  Eigen::VectorXd x0;
  Eigen::VectorXd d0;  ///< constant bias, n entries (default 0)
  Damage damage;
  Eigen::MatrixXd G;  ///< allocation, m x q (default I_m)
  /// A truth model of one's own (dynamics.hpp): its drift f(x, t) replaces A x and its Delta(x, t)
  /// replaces W(t)' sigma(x) + b, each when it has one; A and B stay the design model. Null: none.
  std::shared_ptr<const Dynamics> dynamics;
  bool has_drift() const { return dynamics && dynamics->has_drift(); }
  /// Delta is given as a function, not as W' sigma(x) in the estimator's basis: no W(t) to compare
  /// W_hat with (the W~ metrics are null).
  bool has_delta() const { return dynamics && dynamics->has_uncertainty(); }
  /// plant.design_states and the integrators, 0-based: the states the design model (LQR, reference
  /// model, law.Q and P) is built on, the others simulated but left out of it (x_m = 0 and no weight
  /// in P on them). Empty: the design model is the plant.
  std::vector<int> design_states;
  std::vector<Actuator> actuators;  ///< empty: ideal actuators; else one per channel
  // Reference model
  Eigen::MatrixXd Am, Bm;  ///< n x n, n x rdim
  std::vector<Signal> r;   ///< rdim signals
  Eigen::VectorXd xm0;
  // Nominal controller
  Eigen::MatrixXd K1, K2;  ///< q x n, q x rdim
  // Law and run
  LawOptions law;
  RunOptions run;

  // Derived by validate()
  Eigen::MatrixXd P;  ///< from (9)
  double lyapunov_residual = 0.0;

  int n() const { return static_cast<int>(A.rows()); }
  int m() const { return static_cast<int>(B.cols()); }
  int s() const { return basis.size(); }
  int rdim() const { return static_cast<int>(r.size()); }
  int q() const { return static_cast<int>(G.cols()); }  ///< nominal (virtual) control dimension
  long steps() const;                                   ///< duration / step, rounded (validated to be whole)
  std::vector<int> design_index() const;                ///< design_states, or every state when it is empty
  long record_every_steps() const;                      ///< steps between recorded samples (1: every step)
  /// Samples a completed run records with `every` steps between them: t = 0, every multiple of
  /// `every`, and the last grid point.
  long recorded_samples(long every) const { return steps() / every + 1 + (steps() % every ? 1 : 0); }
  int tau_steps() const;  ///< tau / step
  int tau_d_steps() const;
  int window_steps() const;

  /// Checks sizes, ranges and the theory's conditions; derives P. Throws InputError with a
  /// one-line message naming the scenario key, the value and what is allowed.
  void validate();
  /// The part of validate() that the nominal design needs first: A n x n, B n x m, Br n x rdim,
  /// G m x q (defaults filled in).
  void validate_plant_shapes();
  /// The basis's own sizes and ranges (rbf centres and width, polynomial exponents, at most kMaxBasis
  /// functions), after uncertainty.states is resolved.
  void validate_basis();
  static constexpr int kMaxBasis = 1024;
  static constexpr int kMaxDegree = 16;
  /// K1 = (B G)^+ (Am - A), K2 = (B G)^+ (Bm - Br); throws if (12)-(13) cannot hold.
  void set_matching_gains();

 private:
  /// The steps of validate(), one per table, in the order validate() calls them (each assumes the
  /// earlier ones have run: they fill in the defaults the later ones read).
  void validate_uncertainty();
  void validate_initial_state_and_damage();
  void validate_actuators();
  void validate_reference();
  void validate_run();
  void validate_run_outputs();
  void validate_nominal();
  void validate_mrac();
  void validate_concurrent();
  void validate_l1();
  void validate_dfmrac();
  void validate_input_law();
};

/// Whole number of steps in `seconds`, or InputError naming `key`.
long whole_steps(double seconds, double step_s, const std::string& key);

}  // namespace dfmrac
