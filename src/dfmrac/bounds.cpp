#include "dfmrac/bounds.hpp"

#include <cmath>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {

double BoundsDesign::delta_star_spectral(const Eigen::MatrixXd& omega1, double w_star) {
  return w_star * (1.0 + norm2(omega1));
}

namespace {
double lambda_max_oo(const BoundsDesign& d) { return lambda_max_sym(d.omega1.transpose() * d.omega1); }

void check_design(const BoundsDesign& d) {
  if (!(d.gamma2 > 0.0)) {
    std::ostringstream os;
    os << "gamma2 = " << d.gamma2 << ": need > 0 (eq. 21)";
    throw InputError(os.str());
  }
  if (!(lambda_max_oo(d) < 1.0)) throw InputError("omega1: need lambda_max(omega1' omega1) < 1 (eq. 20)");
  if (!(d.tau_s > 0.0)) throw InputError("tau_s: need > 0 (eq. 19)");
}
}  // namespace

Theorem1Bounds theorem1_bounds(const BoundsDesign& d, double gamma1, double alpha) {
  check_design(d);
  const double a = lambda_max_oo(d);
  std::ostringstream os;
  if (!(gamma1 > a && gamma1 < 1.0)) {
    os << "gamma1 = " << gamma1 << ": need lambda_max(omega1' omega1) = " << a << " < gamma1 < 1";
    throw InputError(os.str());
  }
  if (!(alpha > 1.0 && alpha < 1.0 / gamma1)) {
    os << "alpha = " << alpha << ": need 1 < alpha < 1/gamma1 = " << 1.0 / gamma1;
    throw InputError(os.str());
  }
  const Eigen::Index s = d.omega1.rows();
  Theorem1Bounds b{};
  b.gamma1 = gamma1;
  b.alpha = alpha;
  b.mu = 1.0 / gamma1 - alpha;
  b.rho = alpha - 1.0;
  b.beta = 1.0 / (d.gamma2 * alpha);
  const double lq = lambda_min_sym(d.Q), lpmin = lambda_min_sym(d.P), lpmax = lambda_max_sym(d.P);
  b.c1 = lq;
  b.c2 = b.beta * b.rho;
  b.c3 = lambda_min_sym(gamma1 * Eigen::MatrixXd::Identity(s, s) - d.omega1.transpose() * d.omega1) /
         (gamma1 * d.gamma2 * alpha);
  b.d = d.delta_star * d.delta_star / (gamma1 * d.gamma2 * b.mu);
  b.psi1 = std::sqrt(b.d / b.c1);
  b.psi2 = std::sqrt(b.d / b.c2);
  b.psi3 = std::sqrt(b.d / b.c3);
  const double ptilde_min = std::min(lpmin, b.beta), ptilde_max = std::max(lpmax, b.beta);
  b.r = std::sqrt((lpmax * b.psi1 * b.psi1 + b.beta * d.tau_s * b.psi2 * b.psi2) / ptilde_min);
  b.r_printed = std::sqrt((lpmax * b.psi1 * b.psi1 + b.beta * b.psi2 * b.psi2) / ptilde_min);
  b.eta = b.beta * b.rho / lq;
  b.cr_printed = b.eta / (2.0 * (1.0 + b.eta) * ptilde_max * b.psi1 * b.psi1);
  b.cr_ecr1 = lq * b.eta / (2.0 * (1.0 + b.eta) * ptilde_max);
  b.cr_ecr2 = lq / (2.0 * (1.0 + b.eta) * ptilde_max);
  return b;
}

double psi1_infimum(const BoundsDesign& d) {
  check_design(d);
  return d.delta_star / std::sqrt(d.gamma2 * lambda_min_sym(d.Q) * (1.0 - lambda_max_oo(d)));
}

RigorousBound rigorous_bound_at(const BoundsDesign& d, double lambda) {
  check_design(d);
  const double a = lambda_max_oo(d);
  const double lam_sup = a > 0.0 ? std::log(1.0 / a) / d.tau_s : INFINITY;
  if (!(lambda >= 0.0 && lambda < lam_sup)) {
    std::ostringstream os;
    os << "lambda = " << lambda << ": need 0 <= lambda < ln(1/lambda_max(omega1' omega1))/tau = " << lam_sup;
    throw InputError(os.str());
  }
  RigorousBound rb;
  rb.lambda = lambda;
  rb.kappa = std::min(lambda_min_sym(d.Q) / lambda_max_sym(d.P), lambda);
  rb.d = d.delta_star * d.delta_star / (d.gamma2 * (1.0 - a * std::exp(lambda * d.tau_s)));
  rb.e_bound = rb.kappa > 0.0 ? std::sqrt(rb.d / (rb.kappa * lambda_min_sym(d.P))) : INFINITY;
  return rb;
}

RigorousBound rigorous_bound(const BoundsDesign& d) {
  check_design(d);
  const double a = lambda_max_oo(d);
  const double lqp = lambda_min_sym(d.Q) / lambda_max_sym(d.P);
  // d/kappa is minimised where kappa = lambda <= lqp and g(lambda) = lambda (1 - a e^{lambda tau})
  // is largest: g'(lambda) = 1 - a e^{lambda tau}(1 + lambda tau) decreases, so bisect its root.
  double best = lqp;
  if (a > 0.0) {
    auto gp = [&](double l) { return 1.0 - a * std::exp(l * d.tau_s) * (1.0 + l * d.tau_s); };
    if (gp(lqp) < 0.0) {
      double lo = 0.0, hi = lqp;
      for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
        const double mid = 0.5 * (lo + hi);
        (gp(mid) > 0.0 ? lo : hi) = mid;
      }
      best = 0.5 * (lo + hi);
    }
  }
  return rigorous_bound_at(d, best);
}

}  // namespace dfmrac
