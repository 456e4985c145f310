#pragma once
// Which terms of the closed loop a problem uses (internal). The kernel skips the others in its hot
// path, at run time from these flags, and at compile time for the parts an instantiation leaves
// out (its `Parts` mask): kernel_sizes.hpp runs a problem on the first instantiation of its size
// whose mask covers the problem's parts(), so a lean row (VI.A's DF-MRAC runs, with none of them) precedes the
// full row of its size. One function decides both, so the flags and the mask cannot disagree.

namespace dfmrac {
struct Problem;
}  // namespace dfmrac

namespace dfmrac::detail {

/// The kernel's optional parts, one bit each.
namespace part {
constexpr unsigned kOtherLaws = 1u << 0;     ///< law.kind "none", "mrac" or "cl_mrac" (the weights z.w, rate (7))
constexpr unsigned kModification = 1u << 1;  ///< a Table 1 row other than the original; MRAC's leakage; the projection
constexpr unsigned kInputLaw = 1u << 2;      ///< the input-uncertainty law (58) and its delay line
constexpr unsigned kWindow = 1u << 3;  ///< the q and k rows' window integrals, the composite row's filters, L1's states
constexpr unsigned kActuators = 1u << 4;   ///< servos, limits and command delays
constexpr unsigned kPlantTerms = 1u << 5;  ///< Lambda != I, bias, Br r, d0, d_u g(t), damage, a Dynamics
constexpr unsigned kFeedback = 1u << 6;    ///< W(t)'s signal is the feedback adversary
constexpr unsigned kBasis = 1u << 7;       ///< a basis other than sigma(x) = x (linear, all states in order)
constexpr unsigned kConcurrent = 1u << 8;  ///< law.kind "cl_mrac": the history stack and its term in the rate
constexpr unsigned kL1 = 1u << 9;          ///< law.kind "l1": the predictor, the projected laws, the filter
constexpr unsigned kAll = (1u << 10) - 1;  ///< every part: the dynamic kernel
/// Every part but the two comparison laws: the fixed-size rows (they run on the dynamic kernel, so
/// that each fixed row, compiled in every build, does not compile their code too).
constexpr unsigned kClassic = kAll & ~(kConcurrent | kL1);
}  // namespace part

struct KernelTerms {
  bool mrac = false;        ///< law.kind = "mrac" or "cl_mrac" (the weights integrate (7))
  bool concurrent = false;  ///< law.kind = "cl_mrac": (7) plus the history stack's term
  bool l1 = false;          ///< law.kind = "l1": the predictor and filter states live in z.win
  bool dfmrac = false;      ///< law.kind = "dfmrac"
  bool modified = false;    ///< law.modification is not "none"
  bool projected = false;   ///< DF-MRAC with a finite law.dfmrac.projection_radius (Remark 9)
  bool input_law = false;
  bool has_window = false;  ///< DF-MRAC with the q or k row
  bool has_filter = false;  ///< DF-MRAC with the composite row
  bool has_act = false;
  bool unit_lambda = true;  ///< Lambda = I
  bool has_bias = false;
  bool has_br = false;
  bool has_unmatched = false;
  bool has_d0 = false;  ///< d0 non-zero before or after the damage
  bool damage = false;
  bool unit_g = true;           ///< the allocation G is the identity
  bool scalar_omega1 = false;   ///< DF-MRAC's Omega1 = omega I: skip the s x s product
  bool feedback_w = false;      ///< W(t)'s signal is the feedback adversary (signals.hpp)
  bool identity_basis = false;  ///< sigma(x) = x: the linear basis over every state, in order
  bool has_drift = false;       ///< Problem::dynamics gives f(x, t) in place of A x
  bool has_delta = false;       ///< Problem::dynamics gives Delta(x, t) in place of W(t)' sigma(x) + b

  /// The part::k* bits these terms need.
  unsigned parts() const;
};

/// The terms of a validated problem; terms that are identically zero (or one) are off.
KernelTerms kernel_terms(const Problem& p);

}  // namespace dfmrac::detail
