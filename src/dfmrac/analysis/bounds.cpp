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
  return {lambda_min_sym(d.Q), lambda_min_sym(d.P), lambda_max_sym(d.P), lambda_max_oo(d), d.gamma2, d.tau_s,
          d.delta_star};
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
    if (!(gamma1 > d.a && gamma1 < 1.0))
      os << " (gamma1 = " << gamma1 << ")";
    else if (!(alpha > 1.0 && alpha < 1.0 / gamma1))
      os << " (alpha = " << alpha << ", 1/gamma1 = " << 1.0 / gamma1 << ")";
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

namespace {

// lambda_max(Lambda); 1 without channels (Theorem 1).
double lambda_max_of(const InputChannels& in) { return in.lambda.size() ? in.lambda.maxCoeff() : 1.0; }

// The rigorous bound at lambda, unchecked (the callers check the design, the channels and lambda).
RigorousBound rigorous_at(const DesignScalars& s, const InputChannels& in, double lambda) {
  RigorousBound rb;
  rb.lambda = lambda;
  rb.kappa = std::min(s.lambda_min_q / s.lambda_max_p, lambda);
  rb.d = lambda_max_of(in) * s.delta_star * s.delta_star / (s.gamma2 * (1.0 - s.a * std::exp(lambda * s.tau_s)));
  for (Eigen::Index i = 0; i < in.lambda.size(); ++i) {
    const double dd = in.delta_star(i), p2 = in.phi(i) * in.phi(i);
    rb.d += in.lambda(i) * dd * dd / (in.gamma_d(i) * (1.0 - p2 * std::exp(lambda * in.tau_s(i))));
  }
  rb.e_bound = rb.kappa > 0.0 ? std::sqrt(rb.d / (rb.kappa * s.lambda_min_p)) : INFINITY;
  return rb;
}

}  // namespace

RigorousBound rigorous_bound_at(const DesignScalars& d, double lambda) {
  const double a = d.a;
  const double lam_sup = a > 0.0 ? std::log(1.0 / a) / d.tau_s : INFINITY;
  if (!(lambda >= 0.0 && lambda < lam_sup)) {
    std::ostringstream os;
    os << "lambda = " << lambda << ": need 0 <= lambda < ln(1/lambda_max(omega1' omega1))/tau = " << lam_sup;
    throw InputError(os.str());
  }
  return rigorous_at(d, InputChannels{}, lambda);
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

InputChannels InputChannels::constant_lambda(const Eigen::VectorXd& lambda, const Eigen::VectorXd& phi,
                                             const Eigen::VectorXd& gamma_d, double tau_d_s) {
  InputChannels in{lambda, phi, gamma_d, Eigen::VectorXd::Constant(lambda.size(), tau_d_s), {}};
  in.delta_star = ((1.0 - 1.0 / lambda.array()).abs() * (1.0 - phi.array()).abs()).matrix();
  return in;
}

namespace {

void check_channels(const InputChannels& in) {
  const Eigen::Index m = in.lambda.size();
  if (in.phi.size() != m || in.gamma_d.size() != m || in.tau_s.size() != m || in.delta_star.size() != m)
    throw InputError("Theorem 4: lambda, phi, gamma_d, tau_d and delta_d* need one entry per channel");
  for (Eigen::Index i = 0; i < m; ++i) {
    std::ostringstream os;
    if (!(in.lambda(i) > 0.0))
      os << "lambda[" << i << "] = " << in.lambda(i) << ": need > 0 (eq. 55)";
    else if (!(std::fabs(in.phi(i)) < 1.0))
      os << "phi[" << i << "] = " << in.phi(i) << ": need |phi| < 1 (eq. 58)";
    else if (!(in.gamma_d(i) > 0.0))
      os << "gamma_d[" << i << "] = " << in.gamma_d(i) << ": need > 0 (eq. 59)";
    else if (!(in.tau_s(i) > 0.0))
      os << "tau_d[" << i << "] = " << in.tau_s(i) << ": need > 0 (eq. 58)";
    else if (!(in.delta_star(i) >= 0.0))
      os << "delta_d*[" << i << "] = " << in.delta_star(i) << ": need >= 0";
    if (!os.str().empty()) throw InputError("Theorem 4: " + os.str());
  }
}

// sup of the admissible lambda: every exponential weight must keep its window term negative.
double lambda_sup(const DesignScalars& s, const InputChannels& in) {
  double sup = s.a > 0.0 ? std::log(1.0 / s.a) / s.tau_s : INFINITY;
  for (Eigen::Index i = 0; i < in.phi.size(); ++i)
    if (in.phi(i) != 0.0) sup = std::min(sup, std::log(1.0 / (in.phi(i) * in.phi(i))) / in.tau_s(i));
  return sup;
}

}  // namespace

Theorem4Bounds theorem4_bounds(const BoundsDesign& d, const InputChannels& in, double gamma1, double alpha,
                               const Eigen::VectorXd& gamma1_i, const Eigen::VectorXd& alpha_i) {
  check_channels(in);
  const Theorem1Bounds b = theorem1_bounds(d, gamma1, alpha);
  const Eigen::Index m = in.lambda.size();
  if (gamma1_i.size() != m || alpha_i.size() != m)
    throw InputError("Theorem 4: gamma1_i and alpha_i need one entry per channel");
  const double lmin = in.lambda.minCoeff(), lmax = in.lambda.maxCoeff();
  Theorem4Bounds t;
  t.c1 = b.c1;
  // The W part in the Lambda-weighted inner product tr(X Lambda Y').
  t.c2 = b.c2 * lmin;
  t.c3 = b.c3 * lmin;
  t.d_w = b.d * lmax;
  t.c2_i.resize(m);
  t.c3_i.resize(m);
  t.d_i.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double g1 = gamma1_i(i), a = alpha_i(i), p2 = in.phi(i) * in.phi(i);
    std::ostringstream os;
    if (!(g1 > p2 && g1 < 1.0))
      os << "gamma1_i[" << i << "] = " << g1 << ": need phi^2 = " << p2 << " < gamma1_i < 1";
    else if (!(a > 1.0 && a < 1.0 / g1))
      os << "alpha_i[" << i << "] = " << a << ": need 1 < alpha_i < 1/gamma1_i = " << 1.0 / g1;
    if (!os.str().empty()) throw InputError("Theorem 4: " + os.str());
    const double mu = 1.0 / g1 - a, beta = 1.0 / (in.gamma_d(i) * a), lam = in.lambda(i), dd = in.delta_star(i);
    t.c2_i(i) = beta * (a - 1.0) * lam;
    t.c3_i(i) = beta * lam * (1.0 - p2 / g1);
    // beta_di = 1/(gamma_di alpha_i): d_i' = beta_di (alpha_i + alpha_i^2/mu_i) lambda_i delta_di^2
    t.d_i(i) = (a + a * a / mu) / (in.gamma_d(i) * a) * lam * dd * dd;
    t.d_input += t.d_i(i);
  }
  t.psi1 = std::sqrt((t.d_w + t.d_input) / t.c1);
  return t;
}

RigorousBound rigorous_bound_at(const BoundsDesign& d, const InputChannels& in, double lambda) {
  check_design(d);
  check_channels(in);
  const DesignScalars s = DesignScalars::of(d);
  const double sup = lambda_sup(s, in);
  if (!(lambda >= 0.0 && lambda < sup)) {
    std::ostringstream os;
    os << "lambda = " << lambda << ": need 0 <= lambda < " << sup
       << " (ln(1/a)/tau and ln(1/phi_i^2)/tau_d,i, the smallest)";
    throw InputError(os.str());
  }
  return rigorous_at(s, in, lambda);
}

RigorousBound rigorous_bound(const BoundsDesign& d, const InputChannels& in) {
  check_design(d);
  check_channels(in);
  const DesignScalars s = DesignScalars::of(d);
  // d_lambda/kappa: for lambda >= lambda_min(Q)/lambda_max(P) kappa stops growing and d_lambda still
  // grows, so the best lambda is at most that; below it the objective is d_lambda/lambda, a sum of
  // c_j/(lambda (1 - a_j e^{lambda tau_j})), each convex (1/g for g concave and positive): a
  // golden-section search on the open interval finds its minimum.
  const double hi = std::min(s.lambda_min_q / s.lambda_max_p, lambda_sup(s, in) * (1.0 - 1e-12));
  auto f = [&](double l) { return rigorous_at(s, in, l).e_bound; };
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double lo = 0.0, up = hi, x1 = up - g * (up - lo), x2 = lo + g * (up - lo), f1 = f(x1), f2 = f(x2);
  for (int k = 0; k < 200 && up - lo > 1e-13 * up; ++k) {
    if (f1 <= f2) {
      up = x2, x2 = x1, f2 = f1, x1 = up - g * (up - lo), f1 = f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (up - lo), f2 = f(x2);
    }
  }
  const double best = f(hi) <= std::min(f1, f2) ? hi : (f1 <= f2 ? x1 : x2);
  return rigorous_at(s, in, best);
}

double psi1_infimum(const BoundsDesign& d, const InputChannels& in) {
  check_design(d);
  check_channels(in);
  const DesignScalars s = DesignScalars::of(d);
  double sum = lambda_max_of(in) * s.delta_star * s.delta_star / (s.gamma2 * (1.0 - s.a));
  for (Eigen::Index i = 0; i < in.lambda.size(); ++i)
    sum += in.lambda(i) * in.delta_star(i) * in.delta_star(i) / (in.gamma_d(i) * (1.0 - in.phi(i) * in.phi(i)));
  return std::sqrt(sum / s.lambda_min_q);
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
