#include "dfmrac/analysis.hpp"

#include <cmath>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {

double weight_bound(const Problem& p) { return p.W0.norm() * p.w_signal.bound(); }

namespace {

bool fail(std::string& why_not, const std::string& why) {
  why_not = why;
  return false;
}

// The assumptions Theorems 1 and 4 share, then the W part of the design.
bool shared_design(const Problem& p, BoundsDesign& d, std::string& why_not) {
  auto no = [&](const std::string& why) { return fail(why_not, why); };
  if (p.run.sample_hold)
    return no("run.sample_hold: the law is sampled and its input held (Theorem 1 is about the continuous law (19))");
  if (p.has_drift())
    return no(
        "plant.drift: the plant's drift f(x, t) is nonlinear or not A x (Theorem 1 assumes the linear plant (1); "
        "docs/theory.md section 10)");
  if (p.has_delta())
    return no(
        "uncertainty.delta: the true Delta(x, t) is a function, not W' sigma(x) in the estimator's basis "
        "(Assumption 3); no theorem here covers an approximation residual (docs/theory.md section 10)");
  if (p.unmatched.cwiseAbs().maxCoeff() > 0.0 || p.bias.cwiseAbs().maxCoeff() > 0.0)
    return no("the plant has a bias or an unmatched term outside W(t)' sigma(x)");
  if (p.d0.size() > 0 && p.d0.cwiseAbs().maxCoeff() > 0.0)
    return no("plant.d0 is not 0: a constant offset outside W(t)' sigma(x) (Assumption 3)");
  if (!p.design_states.empty())
    return no("plant.design_states: the simulated plant has states the design model leaves out (unmodelled dynamics)");
  if (p.damage.on) return no("a damage switch changes (A, B) during the run (Theorem 1 assumes a fixed plant)");
  if (p.G.rows() != p.G.cols() || !p.G.isIdentity(0.0))
    return no("allocation.G is not I (Theorem 1 assumes u = u_n - u_ad reaches the plant through B)");
  for (std::size_t i = 0; i < p.actuators.size(); ++i) {
    const Actuator& a = p.actuators[i];
    if (a.bandwidth_rad_s > 0.0 || a.delay_s > 0.0 || std::isfinite(a.min) || std::isfinite(a.max) ||
        std::isfinite(a.rate_limit))
      return no(element_key("actuators.channels", i) +
                " has dynamics, a delay or a limit (Theorem 1 assumes the plant receives u unchanged)");
  }
  if ((p.law.gamma2.array() != p.law.gamma2(0)).any()) return no("law.dfmrac.gamma2 is not a scalar");
  const Eigen::MatrixXd& O = p.law.omega1;
  if (!(norm2(O) < 1.0)) return no("omega1 = I (Theorem 2 mode): the Theorem 1 bounds need ||omega1|| < 1");
  // The projection adds a term <= 0 to V' only if the ball holds every W(t) (docs/theory.md section 5).
  if (p.law.projection_radius < weight_bound(p))
    return no("law.dfmrac.projection_radius = " + format_number(p.law.projection_radius) +
              " is below w* = " + format_number(weight_bound(p)) + ": the projection's ball must contain W(t)");
  d.omega1 = O;
  d.gamma2 = p.law.gamma2(0);
  d.tau_s = p.law.tau_s;
  d.Q = p.law.Q;
  d.P = p.P;
  d.delta_star = p.w_signal.kind == Signal::Kind::kConstant
                     ? ((Eigen::MatrixXd::Identity(O.rows(), O.cols()) - O) * p.W0 * p.w_signal.amplitude).norm()
                     : BoundsDesign::delta_star_spectral(O, weight_bound(p));
  return true;
}

bool original_dfmrac(const Problem& p, std::string& why_not) {
  if (p.law.kind != LawOptions::Kind::kDfmrac) return fail(why_not, "law.kind is not dfmrac");
  if (p.law.modification != LawOptions::Modification::kNone)
    return fail(why_not, "Theorem 1 bounds are for the original law (no modification)");
  return true;
}

}  // namespace

bool theorem1_design(const Problem& p, BoundsDesign& d, std::string& why_not) {
  if (!original_dfmrac(p, why_not)) return false;
  if (p.law.input_law) return fail(why_not, "the input-uncertainty law is on (Theorem 4, not Theorem 1)");
  if ((p.lambda.array() != 1.0).any())
    return fail(why_not,
                "plant.lambda is not 1 and the input-uncertainty law is off (neither Theorem 1 nor 4 covers it)");
  return shared_design(p, d, why_not);
}

bool theorem4_design(const Problem& p, BoundsDesign& d, InputChannels& in, std::string& why_not) {
  if (!original_dfmrac(p, why_not)) return false;
  if (!p.law.input_law) return fail(why_not, "the input-uncertainty law is off (Theorem 4 is about it)");
  if (p.law.kappa_d > 0.0) return fail(why_not, "law.input.kappa > 0: the leakage of (69) is outside Theorem 4");
  if (!(p.law.phi_d.cwiseAbs().maxCoeff() < 1.0))
    return fail(why_not, "law.input.phi = 1 (Remark 11): Theorem 4's bound needs |phi| < 1");
  if (!shared_design(p, d, why_not)) return false;
  // Theorem 4's V weighs W~ by Lambda; the Frobenius ball's projection keeps its V' inequality only
  // when Lambda is a multiple of I (one input included): docs/theory.md section 5.
  if (std::isfinite(p.law.projection_radius) && (p.lambda.array() != p.lambda(0)).any())
    return fail(why_not,
                "law.dfmrac.projection_radius with plant.lambda not uniform: the projection's term in "
                "Theorem 4's V' (Lambda-weighted) can be positive (docs/theory.md section 5)");
  in = InputChannels::constant_lambda(p.lambda, p.law.phi_d, p.law.gamma_d, p.law.tau_d_s);
  return true;
}

BoundReport bound_report(const Problem& p) {
  BoundReport br;
  BoundsDesign d;
  InputChannels in;  // Theorem 4's; empty for Theorem 1
  const bool t4 = p.law.input_law;
  if (t4) {
    br.theorem = BoundReport::kTheorem4;
    br.law_row = BoundReport::kLawRowInput;
  }
  if (!(t4 ? theorem4_design(p, d, in, br.reason) : theorem1_design(p, d, br.reason))) return br;
  br.applicable = true;
  if (std::isfinite(p.law.projection_radius))
    br.law_row += ", with the projection onto |W_hat|_F <= " + format_number(p.law.projection_radius) + " (Remark 9)";
  br.w_star = weight_bound(p);
  br.delta_star = d.delta_star;
  br.delta_d_star = in.delta_star;
  br.psi1_inf = t4 ? psi1_infimum(d, in) : psi1_infimum(d);
  const RigorousBound rb = t4 ? rigorous_bound(d, in) : rigorous_bound(d);
  br.rigorous_lambda = rb.lambda;
  br.rigorous_e_bound = rb.e_bound;
  return br;
}

}  // namespace dfmrac
