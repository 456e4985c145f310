#pragma once
// Ultimate bounds of Theorem 1 and Corollaries 1-2 (spec sections 2-4), closed form.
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
  Eigen::MatrixXd Q, P;    ///< P from (9)
  double delta_star = 0.0; ///< bound on ||W(t) - Omega1 W(t - tau)||

  /// delta* = w* (1 + ||Omega1||_2).
  static double delta_star_spectral(const Eigen::MatrixXd& omega1, double w_star);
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

/// inf over (gamma1, alpha) of Psi1: delta*/sqrt(gamma2 lambda_min(Q) (1 - lambda_max(Omega1'Omega1))).
double psi1_infimum(const BoundsDesign& d);

struct RigorousBound {
  double lambda = 0.0, kappa = 0.0, d = 0.0, e_bound = 0.0;
};
/// Section 4.4 with the best lambda (maximises kappa (1 - a e^{lambda tau})).
RigorousBound rigorous_bound(const BoundsDesign& d);
/// Section 4.4 at a given lambda (InputError outside [0, ln(1/a)/tau)).
RigorousBound rigorous_bound_at(const BoundsDesign& d, double lambda);

}  // namespace dfmrac
