#pragma once
// Ultimate bounds of Theorem 1 and Corollaries 1-2 (docs/theory.md, sections 2-4), closed form.
//
// Design (Omega1, gamma2, tau, Q, Am, B, w*); free analysis parameters gamma1 in
// (lambda_max(Omega1'Omega1), 1) and alpha in (1, 1/gamma1), with mu = 1/gamma1 - alpha,
// rho = alpha - 1, beta = 1/(gamma2 alpha):
//   delta* = w* (1 + ||Omega1||_2)                       (22), spectral form
//   c1 = lambda_min(Q)                                    (31)
//   c2 = (alpha - 1)/(gamma2 alpha)                       (32)
//   c3 = lambda_min(gamma1 I - Omega1'Omega1)/(gamma1 gamma2 alpha)   (33)
//   d  = delta*^2/(gamma1 gamma2 mu)                      (34)
//   Psi_i = sqrt(d/c_i)                                   (35)-(37)
//   r = sqrt((lambda_max(P) Psi1^2 + beta tau Psi2^2)/min(lambda_min(P), beta))   (39), with tau
//   eta = beta (alpha - 1)/lambda_min(Q);  c_r printed (45), E-CR1, E-CR2 (section 4.2)
// Rigorous bound (section 4.4): with a = lambda_max(Omega1'Omega1), lambda in [0, ln(1/a)/tau),
//   d_lambda = delta*^2/(gamma2 (1 - a e^{lambda tau})),  kappa = min(lambda_min(Q)/lambda_max(P), lambda),
//   limsup |e| <= sqrt(d_lambda/(kappa lambda_min(P))).
#include <Eigen/Dense>

namespace dfmrac {

struct BoundsDesign {
  Eigen::MatrixXd omega1;  ///< s x s
  double gamma2 = 0.0;     ///< scalar gamma2 > 0
  double tau_s = 0.0;
  Eigen::MatrixXd Q, P;     ///< P from (9)
  double delta_star = 0.0;  ///< bound on ||W(t) - Omega1 W(t - tau)||

  /// delta* = w* (1 + ||Omega1||_2).
  static double delta_star_spectral(const Eigen::MatrixXd& omega1, double w_star);
};

/// The scalars every closed form needs: lambda_min(Q), lambda_min/max(P), a = lambda_max(Omega1'
/// Omega1) (so lambda_min(gamma1 I - Omega1'Omega1) = gamma1 - a), gamma2, tau, delta*. A sweep
/// computes them once per design, then each point is plain arithmetic.
struct DesignScalars {
  double lambda_min_q, lambda_min_p, lambda_max_p, a, gamma2, tau_s, delta_star;
  static DesignScalars of(const BoundsDesign& d);
};

struct Theorem1Bounds {
  double gamma1, alpha, mu, rho, beta;
  double c1, c2, c3, d;
  double psi1, psi2, psi3;
  double r, r_printed;
  double eta, cr_printed, cr_ecr1, cr_ecr2;
};

/// Throws InputError naming the violated condition when (gamma1, alpha) is outside the domain.
Theorem1Bounds theorem1_bounds(const BoundsDesign& d, double gamma1, double alpha);
Theorem1Bounds theorem1_bounds(const DesignScalars& d, double gamma1, double alpha);
/// The same without exceptions: returns the failed condition, or nullptr when in the domain.
const char* theorem1_domain_error(const DesignScalars& d, double gamma1, double alpha);

/// inf over (gamma1, alpha) of Psi1: delta*/sqrt(gamma2 lambda_min(Q) (1 - lambda_max(Omega1'Omega1))).
double psi1_infimum(const BoundsDesign& d);
double psi1_infimum(const DesignScalars& d);

struct RigorousBound {
  double lambda = 0.0, kappa = 0.0, d = 0.0, e_bound = 0.0;
};
/// Section 4.4 with the best lambda (maximises kappa (1 - a e^{lambda tau})).
RigorousBound rigorous_bound(const BoundsDesign& d);
RigorousBound rigorous_bound(const DesignScalars& d);
/// Section 4.4 at a given lambda (InputError outside [0, ln(1/a)/tau)).
RigorousBound rigorous_bound_at(const BoundsDesign& d, double lambda);
RigorousBound rigorous_bound_at(const DesignScalars& d, double lambda);

/// Remark 5 (docs/theory.md, section 2): how large the ball B_{r*} inside D_q must be.
struct Remark5 {
  double r_star_min_printed = 0.0;         ///< "D_q sufficiently large": sqrt(gamma2 lmax(P) Psi1^2 + tau Psi2^2)
  double r_star_min_sufficient = 0.0;      ///< corrected [E]: sqrt(alpha gamma2 lmax(P) Psi1^2 + tau Psi2^2)
  double beta_lower_printed = 0.0;         ///< (42) at r* = r_star: lmax(P) Psi1^2 / (r*^2 - tau Psi2^2)
  double gamma2_upper_printed = 0.0;       ///< (43) at r* = r_star: (r*^2 - tau Psi2^2) / (lmax(P) Psi1^2)
  bool beta_at_most_lambda_min_p = false;  ///< "lambda_min(P~) = beta" requires beta <= lambda_min(P)
  double r = 0.0;                          ///< the radius (39) at (gamma1, alpha)
  bool satisfied = false;  ///< r* > r: the condition Remark 5 reduces to ([E] (i)); r_star_min_sufficient
                           ///< equals r only when beta <= lambda_min(P)
};
/// Remark 5 for a design at (gamma1, alpha) and a given r* (the largest ball in D_q; > 0).
Remark5 remark5(const BoundsDesign& d, const Theorem1Bounds& b, double r_star);

/// Theorem 3 (re-derived: docs/theory.md, section 5): for S symmetric, 0 <= S, ||S||_2 <= s*, (30) holds with
/// c1, c2, c3 unchanged and d_S = d + kappa s* w*^2. s* = 1 for sigma-mod, sup ||sigma_x||^2 for
/// ALR, and the projection bound on |e| for e-mod (Remark 9: e-mod needs a projection).
double theorem3_d(double d, double kappa, double s_star, double w_star);

/// The input channels of Theorem 4 (docs/theory.md, section 5), one entry per channel i:
/// lambda_i > 0, |phi_i| < 1, gamma_d,i > 0, tau_d,i > 0 and delta_d,i*, the bound on
/// |d_i - phi_i d_i(t - tau_d,i)|: |d_i| |1 - phi_i| for a constant Lambda, with d_i = 1 - 1/lambda_i.
struct InputChannels {
  Eigen::VectorXd lambda, phi, gamma_d, tau_s, delta_star;
  /// The channels of a constant Lambda (delta_d,i* = |1 - 1/lambda_i| |1 - phi_i|).
  static InputChannels constant_lambda(const Eigen::VectorXd& lambda, const Eigen::VectorXd& phi,
                                       const Eigen::VectorXd& gamma_d, double tau_d_s);
};

/// Theorem 4's printed constants at (gamma1, alpha) for W and (gamma1_i, alpha_i) per channel, in
/// the Lambda-weighted inner product: c1 = lambda_min(Q); c2 = beta rho lambda_min(Lambda),
/// c3 = beta lambda_min(Lambda) lambda_min(I - Omega1'Omega1/gamma1), d_W = lambda_max(Lambda) d of
/// Theorem 1; per channel c2_i = beta_i rho_i lambda_i, c3_i = beta_i lambda_i (1 - phi_i^2/gamma1_i),
/// d_i = beta_i (alpha_i + alpha_i^2/mu_i) lambda_i delta_d,i*^2 with beta_i = 1/(gamma_d,i alpha_i),
/// rho_i = alpha_i - 1, mu_i = 1/gamma1_i - alpha_i; Psi1 = sqrt((d_W + sum d_i)/lambda_min(Q)).
/// Like Theorem 1's Psi1 these bound V-dot, not limsup |e| (section 3): the rigorous form is
/// rigorous_bound(d, channels). InputError outside gamma1_i in (phi_i^2, 1), alpha_i in (1, 1/gamma1_i).
struct Theorem4Bounds {
  double c1 = 0.0, c2 = 0.0, c3 = 0.0, d_w = 0.0, d_input = 0.0, psi1 = 0.0;
  Eigen::VectorXd c2_i, c3_i, d_i;
};
Theorem4Bounds theorem4_bounds(const BoundsDesign& d, const InputChannels& in, double gamma1, double alpha,
                               const Eigen::VectorXd& gamma1_i, const Eigen::VectorXd& alpha_i);

/// The rigorous bound with input uncertainty (docs/theory.md, section 5): for lambda in [0, l_sup),
/// l_sup = min(ln(1/a)/tau, min_i ln(1/phi_i^2)/tau_d,i),
///   d_lambda = lambda_max(Lambda) delta*^2/(gamma2 (1 - a e^{lambda tau}))
///              + sum_i lambda_i delta_d,i*^2/(gamma_d,i (1 - phi_i^2 e^{lambda tau_d,i})),
///   kappa = min(lambda_min(Q)/lambda_max(P), lambda),  limsup |e| <= sqrt(d_lambda/(kappa lambda_min(P))).
/// Without channels this is rigorous_bound(d). The best lambda minimises d_lambda/kappa (convex).
RigorousBound rigorous_bound(const BoundsDesign& d, const InputChannels& in);
RigorousBound rigorous_bound_at(const BoundsDesign& d, const InputChannels& in, double lambda);
/// inf over the analysis parameters of Theorem 4's Psi1: sqrt((lambda_max(Lambda) delta*^2/(gamma2 (1 - a))
/// + sum_i lambda_i delta_d,i*^2/(gamma_d,i (1 - phi_i^2)))/lambda_min(Q)).
double psi1_infimum(const BoundsDesign& d, const InputChannels& in);

/// What the tightest-bound search minimises over (gamma1, alpha).
struct BoundObjective {
  double w_psi1 = 1.0, w_psi2 = 0.0, w_psi3 = 0.0, w_r = 0.0;  ///< weights of a mix; >= 0, not all 0
  double operator()(const Theorem1Bounds& b) const {
    return w_psi1 * b.psi1 + w_psi2 * b.psi2 + w_psi3 * b.psi3 + w_r * b.r;
  }
};

struct TightestBound {
  Theorem1Bounds at;   ///< the bounds at the minimiser
  double value = 0.0;  ///< objective there
  int evaluations = 0;
};
/// Minimises the objective over gamma1 in (lambda_max(Omega1'Omega1), 1), alpha in (1, 1/gamma1)
/// with NLopt (DIRECT-L globally, then BOBYQA from its best point), on the unit square
/// gamma1 = a + (1 - a) u, alpha = 1 + (1/gamma1 - 1) v, u, v in [1e-12, 1 - 1e-12].
TightestBound tightest_bound(const BoundsDesign& d, const BoundObjective& objective, int max_evaluations = 4000);
TightestBound tightest_bound(const DesignScalars& d, const BoundObjective& objective, int max_evaluations = 4000);

}  // namespace dfmrac
