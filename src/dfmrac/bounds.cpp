#include "dfmrac/bounds.hpp"

#include <cmath>
#include <nlopt.hpp>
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

DesignScalars DesignScalars::of(const BoundsDesign& d) {
  return {lambda_min_sym(d.Q), lambda_min_sym(d.P), lambda_max_sym(d.P), lambda_max_oo(d),
          d.gamma2, d.tau_s, d.delta_star};
}

const char* theorem1_domain_error(const DesignScalars& d, double gamma1, double alpha) {
  if (!(d.gamma2 > 0.0)) return "need gamma2 > 0 (eq. 21)";
  if (!(d.a < 1.0)) return "need lambda_max(omega1' omega1) < 1 (eq. 20)";
  if (!(d.tau_s > 0.0)) return "need tau > 0 (eq. 19)";
  if (!(gamma1 > d.a && gamma1 < 1.0)) return "need lambda_max(omega1' omega1) < gamma1 < 1";
  if (!(alpha > 1.0 && alpha < 1.0 / gamma1)) return "need 1 < alpha < 1/gamma1";
  return nullptr;
}

Theorem1Bounds theorem1_bounds(const DesignScalars& d, double gamma1, double alpha) {
  if (const char* err = theorem1_domain_error(d, gamma1, alpha)) {
    std::ostringstream os;
    os << "(gamma1, alpha) = (" << gamma1 << ", " << alpha << ") with gamma2 = " << d.gamma2
       << ", lambda_max(omega1' omega1) = " << d.a << ": " << err;
    if (!(gamma1 > d.a && gamma1 < 1.0)) os << " (gamma1 = " << gamma1 << ")";
    else if (!(alpha > 1.0 && alpha < 1.0 / gamma1)) os << " (alpha = " << alpha << ", 1/gamma1 = " << 1.0 / gamma1 << ")";
    throw InputError(os.str());
  }
  Theorem1Bounds b{};
  b.gamma1 = gamma1;
  b.alpha = alpha;
  b.mu = 1.0 / gamma1 - alpha;
  b.rho = alpha - 1.0;
  b.beta = 1.0 / (d.gamma2 * alpha);
  const double lq = d.lambda_min_q;
  b.c1 = lq;
  b.c2 = b.beta * b.rho;
  b.c3 = (gamma1 - d.a) / (gamma1 * d.gamma2 * alpha);
  b.d = d.delta_star * d.delta_star / (gamma1 * d.gamma2 * b.mu);
  b.psi1 = std::sqrt(b.d / b.c1);
  b.psi2 = std::sqrt(b.d / b.c2);
  b.psi3 = std::sqrt(b.d / b.c3);
  const double ptilde_min = std::min(d.lambda_min_p, b.beta), ptilde_max = std::max(d.lambda_max_p, b.beta);
  b.r = std::sqrt((d.lambda_max_p * b.psi1 * b.psi1 + b.beta * d.tau_s * b.psi2 * b.psi2) / ptilde_min);
  b.r_printed = std::sqrt((d.lambda_max_p * b.psi1 * b.psi1 + b.beta * b.psi2 * b.psi2) / ptilde_min);
  b.eta = b.beta * b.rho / lq;
  b.cr_printed = b.eta / (2.0 * (1.0 + b.eta) * ptilde_max * b.psi1 * b.psi1);
  b.cr_ecr1 = lq * b.eta / (2.0 * (1.0 + b.eta) * ptilde_max);
  b.cr_ecr2 = lq / (2.0 * (1.0 + b.eta) * ptilde_max);
  return b;
}

Theorem1Bounds theorem1_bounds(const BoundsDesign& d, double gamma1, double alpha) {
  check_design(d);
  return theorem1_bounds(DesignScalars::of(d), gamma1, alpha);
}

double psi1_infimum(const DesignScalars& d) {
  return d.delta_star / std::sqrt(d.gamma2 * d.lambda_min_q * (1.0 - d.a));
}
double psi1_infimum(const BoundsDesign& d) {
  check_design(d);
  return psi1_infimum(DesignScalars::of(d));
}

RigorousBound rigorous_bound_at(const DesignScalars& d, double lambda) {
  const double a = d.a;
  const double lam_sup = a > 0.0 ? std::log(1.0 / a) / d.tau_s : INFINITY;
  if (!(lambda >= 0.0 && lambda < lam_sup)) {
    std::ostringstream os;
    os << "lambda = " << lambda << ": need 0 <= lambda < ln(1/lambda_max(omega1' omega1))/tau = " << lam_sup;
    throw InputError(os.str());
  }
  RigorousBound rb;
  rb.lambda = lambda;
  rb.kappa = std::min(d.lambda_min_q / d.lambda_max_p, lambda);
  rb.d = d.delta_star * d.delta_star / (d.gamma2 * (1.0 - a * std::exp(lambda * d.tau_s)));
  rb.e_bound = rb.kappa > 0.0 ? std::sqrt(rb.d / (rb.kappa * d.lambda_min_p)) : INFINITY;
  return rb;
}
RigorousBound rigorous_bound_at(const BoundsDesign& d, double lambda) {
  check_design(d);
  return rigorous_bound_at(DesignScalars::of(d), lambda);
}

RigorousBound rigorous_bound(const DesignScalars& d) {
  const double a = d.a;
  const double lqp = d.lambda_min_q / d.lambda_max_p;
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
RigorousBound rigorous_bound(const BoundsDesign& d) {
  check_design(d);
  return rigorous_bound(DesignScalars::of(d));
}

Remark5 remark5(const BoundsDesign& d, const Theorem1Bounds& b, double r_star) {
  const double lpmax = lambda_max_sym(d.P), lpmin = lambda_min_sym(d.P);
  const double tp2 = d.tau_s * b.psi2 * b.psi2, p1 = lpmax * b.psi1 * b.psi1;
  Remark5 r;
  r.r_star_min_printed = std::sqrt(d.gamma2 * p1 + tp2);
  r.r_star_min_sufficient = std::sqrt(b.alpha * d.gamma2 * p1 + tp2);
  const double room = r_star * r_star - tp2;
  r.beta_lower_printed = room > 0.0 ? p1 / room : INFINITY;
  r.gamma2_upper_printed = room > 0.0 ? room / p1 : 0.0;
  r.beta_at_most_lambda_min_p = b.beta <= lpmin;
  r.r = b.r;
  r.satisfied = r_star > b.r;
  return r;
}

double theorem3_d(double d, double kappa, double s_star, double w_star) { return d + kappa * s_star * w_star * w_star; }

Theorem4Bounds theorem4_bounds(const BoundsDesign& d, const Eigen::VectorXd& lambda, double gamma1, double alpha,
                               const Eigen::VectorXd& phi, const Eigen::VectorXd& gamma_d,
                               const Eigen::VectorXd& delta_d, const Eigen::VectorXd& gamma1_i,
                               const Eigen::VectorXd& alpha_i) {
  const Theorem1Bounds b = theorem1_bounds(d, gamma1, alpha);
  const Eigen::Index m = lambda.size();
  if (phi.size() != m || gamma_d.size() != m || delta_d.size() != m || gamma1_i.size() != m || alpha_i.size() != m)
    throw InputError("Theorem 4: lambda, phi, gamma_d, delta_d, gamma1_i and alpha_i need one entry per channel");
  Theorem4Bounds t;
  // W part in the Lambda-weighted inner product: d_W = beta (alpha + alpha^2/mu) lambda_max(Lambda) delta*^2.
  t.d_w = b.d * lambda.maxCoeff();
  for (Eigen::Index i = 0; i < m; ++i) {
    const double g1 = gamma1_i(i), a = alpha_i(i), p2 = phi(i) * phi(i);
    std::ostringstream os;
    if (!(lambda(i) > 0.0)) os << "lambda[" << i << "] = " << lambda(i) << ": need > 0 (eq. 55)";
    else if (!(gamma_d(i) > 0.0)) os << "gamma_d[" << i << "] = " << gamma_d(i) << ": need > 0 (eq. 59)";
    else if (!(g1 > p2 && g1 < 1.0)) os << "gamma1_i[" << i << "] = " << g1 << ": need phi^2 = " << p2 << " < gamma1_i < 1";
    else if (!(a > 1.0 && a < 1.0 / g1)) os << "alpha_i[" << i << "] = " << a << ": need 1 < alpha_i < 1/gamma1_i = " << 1.0 / g1;
    if (!os.str().empty()) throw InputError("Theorem 4: " + os.str());
    const double mu = 1.0 / g1 - a;
    // beta_di = 1/(gamma_di alpha_i): d_i' = beta_di (alpha_i + alpha_i^2/mu_i) lambda_i delta_di^2
    t.d_input += (a + a * a / mu) / (gamma_d(i) * a) * lambda(i) * delta_d(i) * delta_d(i);
  }
  t.psi1 = std::sqrt((t.d_w + t.d_input) / lambda_min_sym(d.Q));
  return t;
}

TightestBound tightest_bound(const BoundsDesign& d, const BoundObjective& objective, int max_evaluations) {
  check_design(d);
  return tightest_bound(DesignScalars::of(d), objective, max_evaluations);
}

TightestBound tightest_bound(const DesignScalars& ds, const BoundObjective& objective, int max_evaluations) {
  if (const char* err = theorem1_domain_error(ds, 0.5 * (ds.a + 1.0), 1.0 + 0.5 * (2.0 / (ds.a + 1.0) - 1.0)))
    throw InputError(std::string("tightest bound: ") + err);
  if (objective.w_psi1 < 0 || objective.w_psi2 < 0 || objective.w_psi3 < 0 || objective.w_r < 0 ||
      objective.w_psi1 + objective.w_psi2 + objective.w_psi3 + objective.w_r <= 0)
    throw InputError("bound objective: need weights >= 0, not all zero");
  const double a = ds.a;
  struct Ctx {
    const DesignScalars* d;
    const BoundObjective* obj;
    double a;
    int evals;
  } ctx{&ds, &objective, a, 0};
  auto to_params = [](const double* uv, double a0, double& g1, double& al) {
    g1 = a0 + (1.0 - a0) * uv[0];
    al = 1.0 + (1.0 / g1 - 1.0) * uv[1];
  };
  auto f = [](unsigned, const double* uv, double*, void* data) -> double {
    auto* c = static_cast<Ctx*>(data);
    ++c->evals;
    const double g1 = c->a + (1.0 - c->a) * uv[0];
    const double al = 1.0 + (1.0 / g1 - 1.0) * uv[1];
    return (*c->obj)(theorem1_bounds(*c->d, g1, al));
  };
  const double eps = 1e-12;  // the infima lie on the boundary gamma1 -> a, alpha -> 1
  const std::vector<double> lo = {eps, eps}, hi = {1.0 - eps, 1.0 - eps};
  std::vector<double> x = {0.5, 0.5};
  double best = 0.0;
  nlopt::opt global(nlopt::GN_DIRECT_L, 2);
  global.set_lower_bounds(lo);
  global.set_upper_bounds(hi);
  global.set_min_objective(f, &ctx);
  global.set_maxeval(max_evaluations / 2);
  try {
    global.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {  // x holds the best point found
  }
  nlopt::opt local(nlopt::LN_BOBYQA, 2);
  local.set_lower_bounds(lo);
  local.set_upper_bounds(hi);
  local.set_min_objective(f, &ctx);
  local.set_maxeval(max_evaluations / 2);
  local.set_xtol_rel(1e-12);
  try {
    local.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {
  }
  TightestBound tb;
  double g1, al;
  to_params(x.data(), a, g1, al);
  tb.at = theorem1_bounds(ds, g1, al);
  tb.value = objective(tb.at);
  tb.evaluations = ctx.evals;
  return tb;
}

}  // namespace dfmrac
