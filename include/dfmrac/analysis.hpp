#pragma once
// The bridge from a scenario's Problem to the bounds of bounds.hpp: which theorem applies to it,
// with which design constants.
#include <string>

#include "dfmrac/bounds.hpp"
#include "dfmrac/problem.hpp"

namespace dfmrac {

/// w* = ||W0||_F sup|w(t)|, the bound of Assumption 3 for W(t) = W0 w(t).
double weight_bound(const Problem& p);

/// The Theorem 1 design of a DF-MRAC problem. Returns false, with the reason, when one of the
/// theorem's assumptions is not met (docs/theory.md, "When a bound is reported"): another law, a
/// modification row, the input law, Lambda != I, a bias, a d0 offset or an unmatched term, a
/// damage switch, an allocation G != I, actuator dynamics, delays or limits, a non-scalar gamma2,
/// or Omega1 = I. For a constant W, delta* is the exact
/// ||(I - Omega1) W||; otherwise the spectral bound (22).
bool theorem1_design(const Problem& p, BoundsDesign& design, std::string& why_not);

/// The Theorem 4 design (docs/theory.md, section 5): the W part as for Theorem 1 and the input
/// channels of a constant Lambda = diag(plant.lambda). False, with the reason, unless the law is the
/// original DF-MRAC row with the input law on, without the leakage of (69) and with |phi| < 1, and
/// the other assumptions of Theorem 1 (all but Lambda = I) hold.
bool theorem4_design(const Problem& p, BoundsDesign& design, InputChannels& channels, std::string& why_not);

/// What summary.json reports: Theorem 1's rigorous bound, or with the input law Theorem 4's.
struct BoundReport {
  static constexpr const char* kTheorem1 = "Theorem 1, rigorous form (docs/theory.md, section 3)";
  static constexpr const char* kTheorem4 = "Theorem 4, rigorous form (docs/theory.md, section 5)";
  static constexpr const char* kLawRow = "DF-MRAC original law (19)-(21), Table 1 row Original";
  static constexpr const char* kLawRowInput =
      "DF-MRAC original law (19)-(21), Table 1 row Original, with the input law (58)-(59)";
  std::string theorem = kTheorem1, law_row = kLawRow;
  bool applicable = false;
  std::string reason;  ///< why not, when not applicable
  double w_star = 0.0, delta_star = 0.0, psi1_inf = 0.0;
  double rigorous_lambda = 0.0, rigorous_e_bound = 0.0;
  Eigen::VectorXd delta_d_star;  ///< Theorem 4: delta_d,i* per input channel (empty for Theorem 1)
};
BoundReport bound_report(const Problem& p);

/// Where `dfmrac bounds` evaluates: the analysis point (gamma1, alpha), else the one that
/// minimises r; and the radius r* of Remark 5's conditions, if given.
struct BoundsQuery {
  bool given_point = false;
  double gamma1 = 0.0, alpha = 0.0;
  bool given_r_star = false;
  double r_star = 0.0;
};

/// Every constant of the theorem that covers `p` at the query's point: Theorem 1 and Corollaries
/// 1-2 (with Theorem 3's d_S for the sigma and ALR rows), or Theorem 4 with the input law; the
/// tightest Psi1, Psi2 and r; the rigorous bound; Remark 5 when r* is given. `json` is the object
/// `dfmrac bounds --json` prints, `text` the table it prints otherwise; `scenario` names the file in
/// both. Throws InputError where no theorem covers `p` (naming the first assumption that fails) or
/// the query is out of range.
struct BoundsAnalysis {
  std::string json, text;
};
BoundsAnalysis bounds_analysis(const Problem& p, const std::string& scenario, const BoundsQuery& query);

}  // namespace dfmrac
