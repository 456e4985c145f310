#pragma once
// The guarantees of the other laws beside DF-MRAC (docs/theory.md section 11), each reported only
// where its assumptions hold for the run, and saying which failed otherwise.
#include <string>

#include "dfmrac/problem.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac {

/// Concurrent-learning MRAC: with constant ideal weights, the model error recorded exactly and the
/// plain law (no leakage), once the history stack spans R^s at t_r the Lyapunov function
///   V = e' P e + tr(W~' Gamma^-1 W~)
/// satisfies V(t) <= V(t_r) exp(-rate (t - t_r)) for t >= t_r, with
///   rate = min(lambda_min(Q) / lambda_max(P), 2 w_c gamma_min lambda_min(Omega(t_r))),
/// so e and W~ = W - W_hat converge exponentially without persistent excitation. lambda_min(Omega)
/// never decreases after t_r (history_stack.hpp), so the same holds from the stack's last change
/// t_c on with the final lambda_min(Omega): final_rate, usually much larger.
struct ConvergenceReport {
  static constexpr const char* kGuarantee =
      "concurrent-learning MRAC, exponential convergence once the stack has full rank (docs/theory.md section 11)";
  bool applicable = false;
  std::string reason;                                  ///< why not, when not applicable
  double full_rank_time_s = NAN;                       ///< t_r
  double rate = 0.0;                                   ///< the exponential rate of V from t_r on, 1/s
  double lambda_min_q_over_p = 0.0, stack_rate = 0.0;  ///< the two terms of the min
  double last_change_time_s = NAN;                     ///< t_c
  double final_rate = 0.0;                             ///< the rate of V from t_c on, 1/s
};
/// The report for a concurrent-learning run `r` of `p` (law.kind = "cl_mrac").
ConvergenceReport concurrent_learning_report(const Problem& p, const SimulationResult& r);

/// The L1 norm of the stable system x' = A x + B v, y = C x: max_i sum_j int_0^inf |g_ij(t)| dt with
/// g(t) = C e^{At} B, the gain from L_inf to L_inf. The impulse response is stepped with e^{A dt}
/// (dt a hundredth of the fastest mode's time constant) and integrated by the trapezoid rule, at dt
/// and dt/2 with Richardson's extrapolation, until e^{At} has decayed by e^-32 (docs/theory.md
/// section 12). Throws InputError when A is not Hurwitz
/// or the integration would take more than 10^7 steps (too stiff).
double l1_norm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C);
/// The entries of that norm: int_0^inf |g_ij(t)| dt per output i and input j (l1_norm is the largest row sum).
Eigen::MatrixXd l1_integrals(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C);

/// L1 adaptive control's stability condition (docs/theory.md section 12): for one input and the
/// linear basis sigma = x, ||G||_L1 L < 1 with G(s) = (sI - Am)^-1 B (1 - C(s)), C(s) = omega k / (s +
/// omega k), and L = sqrt(s) sqrt(1 + eps) theta_max, the largest ||theta||_1 the projection allows.
/// The condition must hold for every omega in [omega_min, omega_max]; it is evaluated at 21 equally
/// spaced values, and `norm_g` is the largest ||G||_L1 among them.
struct L1Report {
  static constexpr const char* kGuarantee =
      "L1 adaptive control, the L1-norm condition ||G||_L1 L < 1 (docs/theory.md section 12)";
  bool applicable = false;  ///< the assumptions hold and the condition is met at every omega evaluated
  std::string reason;       ///< why not, when not applicable
  double norm_g = NAN, lipschitz = NAN, condition = NAN;  ///< max ||G||_L1, L, their product (NaN: not computed)
};
L1Report l1_report(const Problem& p);

}  // namespace dfmrac
