// The `bounds` command's analysis (issue 32: in the library, so that C++ and Python reach the same
// logic): which theorem covers a problem, and every constant it gives at an analysis point.
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {
namespace {

// printf into a string.
void appendf(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& out, const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  if (n > 0) {
    std::string piece(static_cast<std::size_t>(n) + 1, '\0');
    std::vsnprintf(piece.data(), piece.size(), format, again);
    piece.pop_back();
    out += piece;
  }
  va_end(again);
}

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// A number given on the command line must be finite; `rule` says what is allowed.
void need_finite(const char* option, double v, const char* rule) {
  if (!std::isfinite(v)) throw InputError(std::string(option) + " = " + g(v) + ": need a finite number " + rule);
}

// Theorem 4 (input law on): the printed constants at (gamma1, alpha) for W and, per channel, at
// gamma1_i = (1 + phi_i^2)/2 (the middle of its interval) and alpha_i = gamma1_i^(-1/2) (the alpha that
// minimises Theorem 1's Psi2); the bound on limsup |e| is the rigorous one (docs/theory.md, section 5).
BoundsAnalysis theorem4_analysis(const Problem& p, const std::string& scenario, const BoundsQuery& a) {
  BoundsDesign d;
  InputChannels in;
  std::string why;
  if (!theorem4_design(p, d, in, why)) throw InputError(scenario + ": the bounds do not apply: " + why);
  if (a.given_r_star)
    throw InputError("--r-star: Remark 5 is stated for Theorem 1, not for a scenario with the input law");
  BoundObjective by_r;
  by_r.w_psi1 = 0.0;
  by_r.w_r = 1.0;
  double gamma1 = 0.0, alpha = 0.0;
  if (a.given_point) {
    need_finite("--gamma1", a.gamma1, "in (lambda_max(omega1' omega1), 1)");
    need_finite("--alpha", a.alpha, "in (1, 1/gamma1)");
    gamma1 = a.gamma1, alpha = a.alpha;
  } else {
    const TightestBound tr = tightest_bound(d, by_r);
    gamma1 = tr.at.gamma1, alpha = tr.at.alpha;
  }
  const Eigen::VectorXd g1i = (1.0 + in.phi.array().square()) / 2.0, ali = g1i.array().rsqrt();
  Theorem4Bounds t;
  try {
    t = theorem4_bounds(d, in, gamma1, alpha, g1i, ali);
  } catch (const InputError& e) {
    throw InputError(std::string("--gamma1, --alpha: ") + e.what());
  }
  const RigorousBound rb = rigorous_bound(d, in);
  const double inf1 = psi1_infimum(d, in);
  auto v = [](const Eigen::VectorXd& x) { return std::vector<double>(x.data(), x.data() + x.size()); };
  nlohmann::ordered_json j;
  j["scenario"] = scenario;
  j["theorem"] = BoundReport::kTheorem4;
  j["law_row"] = BoundReport::kLawRowInput;
  j["analysis_point"] = a.given_point ? "given" : "argmin r of the W part";
  j["gamma1"] = gamma1;
  j["alpha"] = alpha;
  j["gamma2"] = d.gamma2;
  j["tau_s"] = d.tau_s;
  j["w_star"] = weight_bound(p);
  j["delta_star"] = d.delta_star;
  j["channels"] = {
      {"lambda", v(in.lambda)},           {"phi", v(in.phi)},   {"gamma_d", v(in.gamma_d)}, {"tau_d_s", v(in.tau_s)},
      {"delta_d_star", v(in.delta_star)}, {"gamma1_i", v(g1i)}, {"alpha_i", v(ali)}};
  j["c1"] = t.c1;
  j["c2"] = t.c2;
  j["c3"] = t.c3;
  j["d_w"] = t.d_w;
  j["c2_i"] = v(t.c2_i);
  j["c3_i"] = v(t.c3_i);
  j["d_i"] = v(t.d_i);
  j["psi1"] = t.psi1;
  j["psi1_inf"] = inf1;
  j["rigorous_e_bound"] = rb.e_bound;
  j["rigorous_lambda"] = rb.lambda;
  j["rigorous_kappa"] = rb.kappa;
  BoundsAnalysis out;
  out.json = j.dump(2) + "\n";
  appendf(out.text, "Theorem 4 bounds for %s at (gamma1, alpha) = (%.6g, %.6g) [%s]\n", scenario.c_str(), gamma1, alpha,
          a.given_point ? "given" : "argmin r of the W part");
  appendf(out.text, "  delta* = %.6g (w* = %.6g), gamma2 = %.6g, tau = %.6g s\n", d.delta_star,
          j["w_star"].get<double>(), d.gamma2, d.tau_s);
  for (Eigen::Index i = 0; i < in.lambda.size(); ++i)
    appendf(
        out.text,
        "  channel %ld: lambda = %.6g, phi = %.6g, gamma_d = %.6g, tau_d = %.6g s, delta_d* = %.6g; at (%.4g, %.4g): "
        "c2_i = %.6g, c3_i = %.6g, d_i = %.6g\n",
        static_cast<long>(i + 1), in.lambda(i), in.phi(i), in.gamma_d(i), in.tau_s(i), in.delta_star(i), g1i(i), ali(i),
        t.c2_i(i), t.c3_i(i), t.d_i(i));
  appendf(out.text, "  c1 = %.6g, c2 = %.6g, c3 = %.6g, d_W = %.6g; Psi1 = %.6g (inf %.6g)\n", t.c1, t.c2, t.c3, t.d_w,
          t.psi1, inf1);
  appendf(out.text, "  rigorous limsup|e| <= %.6g (lambda = %.6g, kappa = %.6g)\n", rb.e_bound, rb.lambda, rb.kappa);
  return out;
}

BoundsAnalysis theorem1_analysis(Problem p, const std::string& scenario, const BoundsQuery& a) {
  // Theorem 3 covers the sigma and ALR rows with the Theorem 1 constants and d_S = d + kappa s* w*^2.
  const auto mod = p.law.modification;
  const bool theorem3 = p.law.kind == LawOptions::Kind::kDfmrac &&
                        (mod == LawOptions::Modification::kSigma || mod == LawOptions::Modification::kAlr);
  if (theorem3) p.law.modification = LawOptions::Modification::kNone;
  BoundsDesign d;
  std::string why;
  if (!theorem1_design(p, d, why)) throw InputError(scenario + ": the bounds do not apply: " + why);
  if (a.given_point) {
    need_finite("--gamma1", a.gamma1, "in (lambda_max(omega1' omega1), 1)");
    need_finite("--alpha", a.alpha, "in (1, 1/gamma1)");
  }
  if (a.given_r_star) {
    need_finite("--r-star", a.r_star, "> 0");
    if (!(a.r_star > 0.0)) throw InputError("--r-star = " + g(a.r_star) + ": need a radius > 0");
  }

  BoundObjective by_r;
  by_r.w_psi1 = 0.0;
  by_r.w_r = 1.0;
  BoundObjective by_psi2 = by_r;
  by_psi2.w_r = 0.0;
  by_psi2.w_psi2 = 1.0;
  const TightestBound t1 = tightest_bound(d, BoundObjective{});
  const TightestBound t2 = tightest_bound(d, by_psi2);
  const TightestBound tr = tightest_bound(d, by_r);
  Theorem1Bounds b = tr.at;
  if (a.given_point) {
    try {
      b = theorem1_bounds(d, a.gamma1, a.alpha);
    } catch (const InputError& e) {
      throw InputError(std::string("--gamma1, --alpha: ") + e.what());
    }
  }
  const RigorousBound rb = rigorous_bound(d);
  const double w_star = weight_bound(p);

  nlohmann::ordered_json j;
  j["scenario"] = scenario;
  j["theorem"] = "Theorem 1 and Corollaries 1-2 (docs/theory.md, sections 2-4)";
  // For the sigma and ALR rows the Theorem 1 constants are those of the original row; only the
  // theorem3 block below (d_S) speaks for the scenario's own row.
  j["law_row"] = theorem3 ? std::string(BoundReport::kLawRow) + "; the scenario's " +
                                LawOptions::modification_name(mod) + " row: see theorem3"
                          : std::string(BoundReport::kLawRow);
  j["analysis_point"] = a.given_point ? "given" : "argmin r";
  j["gamma1"] = b.gamma1;
  j["alpha"] = b.alpha;
  j["mu"] = b.mu;
  j["beta"] = b.beta;
  j["gamma2"] = d.gamma2;
  j["tau_s"] = d.tau_s;
  j["lambda_max_omega1"] = lambda_max_sym(d.omega1.transpose() * d.omega1);
  j["lambda_min_q"] = lambda_min_sym(d.Q);
  j["lambda_min_p"] = lambda_min_sym(d.P);
  j["lambda_max_p"] = lambda_max_sym(d.P);
  j["w_star"] = w_star;
  j["delta_star"] = d.delta_star;
  j["c1"] = b.c1;
  j["c2"] = b.c2;
  j["c3"] = b.c3;
  j["d"] = b.d;
  j["psi1"] = b.psi1;
  j["psi2"] = b.psi2;
  j["psi3"] = b.psi3;
  j["r"] = b.r;
  j["r_printed"] = b.r_printed;
  j["eta"] = b.eta;
  j["cr_printed"] = b.cr_printed;
  j["cr_ecr1"] = b.cr_ecr1;
  j["cr_ecr2"] = b.cr_ecr2;
  j["psi1_inf"] = psi1_infimum(d);
  j["rigorous_e_bound"] = rb.e_bound;
  j["rigorous_lambda"] = rb.lambda;
  j["rigorous_kappa"] = rb.kappa;
  auto tight = [](const TightestBound& t) {
    return nlohmann::ordered_json{
        {"value", t.value}, {"gamma1", t.at.gamma1}, {"alpha", t.at.alpha}, {"evaluations", t.evaluations}};
  };
  j["tightest"] = {{"psi1", tight(t1)}, {"psi2", tight(t2)}, {"r", tight(tr)}};
  if (a.given_r_star) {
    const Remark5 r5 = remark5(d, b, a.r_star);
    j["remark5"] = {{"r_star", a.r_star},
                    {"r_star_min_printed", r5.r_star_min_printed},
                    {"r_star_min_sufficient", r5.r_star_min_sufficient},
                    {"beta_lower_printed", r5.beta_lower_printed},
                    {"gamma2_upper_printed", r5.gamma2_upper_printed},
                    {"beta_at_most_lambda_min_p", r5.beta_at_most_lambda_min_p},
                    {"r", r5.r},
                    {"satisfied", r5.satisfied},
                    {"condition", "r_star > r"}};
  }
  if (theorem3) {
    const double s_star = mod == LawOptions::Modification::kSigma ? 1.0 : p.basis.jacobian_bound();
    const double dS = theorem3_d(b.d, p.law.kappa, s_star, w_star);
    j["theorem3"] = {{"theorem", "Theorem 3, re-derived (docs/theory.md, section 5)"},
                     {"modification", LawOptions::modification_name(mod)},
                     {"s_star", s_star},
                     {"kappa", p.law.kappa},
                     {"d_s", dS},
                     {"psi1_s", std::sqrt(dS / b.c1)}};
  }
  BoundsAnalysis out;
  out.json = j.dump(2) + "\n";
  appendf(out.text, "bounds for %s at (gamma1, alpha) = (%.6g, %.6g) [%s]\n", scenario.c_str(), b.gamma1, b.alpha,
          a.given_point ? "given" : "argmin r");
  appendf(out.text, "  delta* = %.6g (w* = %.6g), gamma2 = %.6g, tau = %.6g s\n", d.delta_star, w_star, d.gamma2,
          d.tau_s);
  appendf(out.text, "  Psi1 = %.6g   Psi2 = %.6g   Psi3 = %.6g   r = %.6g (without tau: %.6g)\n", b.psi1, b.psi2,
          b.psi3, b.r, b.r_printed);
  appendf(out.text, "  eta = %.6g   c_r: printed %.6g, E-CR1 %.6g, E-CR2 %.6g\n", b.eta, b.cr_printed, b.cr_ecr1,
          b.cr_ecr2);
  appendf(out.text, "  inf Psi1 = %.6g; rigorous limsup|e| <= %.6g (lambda = %.6g)\n", psi1_infimum(d), rb.e_bound,
          rb.lambda);
  appendf(out.text, "  tightest: Psi1 %.6g at (%.4g, %.4g); Psi2 %.6g at (%.4g, %.4g); r %.6g at (%.4g, %.4g)\n",
          t1.value, t1.at.gamma1, t1.at.alpha, t2.value, t2.at.gamma1, t2.at.alpha, tr.value, tr.at.gamma1,
          tr.at.alpha);
  if (theorem3)
    appendf(out.text, "  Theorem 3 (%s): d_S = %.6g, Psi1_S = %.6g\n", LawOptions::modification_name(mod),
            j["theorem3"]["d_s"].get<double>(), j["theorem3"]["psi1_s"].get<double>());
  return out;
}

}  // namespace

BoundsAnalysis bounds_analysis(const Problem& p, const std::string& scenario, const BoundsQuery& query) {
  return p.law.input_law ? theorem4_analysis(p, scenario, query) : theorem1_analysis(p, scenario, query);
}

}  // namespace dfmrac
