#include "dfmrac/sim/kernel_terms.hpp"

#include <cmath>

#include "dfmrac/problem.hpp"

namespace dfmrac::detail {

namespace {
template <class T>
bool nonzero(const Eigen::MatrixBase<T>& a) {
  return a.size() && a.cwiseAbs().maxCoeff() > 0.0;
}
}  // namespace

unsigned KernelTerms::parts() const {
  unsigned p = 0;
  if (!dfmrac) p |= part::kOtherLaws;
  if (modified || projected) p |= part::kModification;
  if (input_law) p |= part::kInputLaw;
  if (has_window || has_filter || l1) p |= part::kWindow;
  if (has_act) p |= part::kActuators;
  if (!unit_lambda || has_bias || has_br || has_unmatched || has_d0 || damage || has_drift || has_delta)
    p |= part::kPlantTerms;
  if (feedback_w) p |= part::kFeedback;
  if (concurrent) p |= part::kConcurrent;
  if (l1) p |= part::kL1;
  if (!identity_basis) p |= part::kBasis;
  return p;
}

KernelTerms kernel_terms(const Problem& p) {
  using Kind = LawOptions::Kind;
  using Mod = LawOptions::Modification;
  KernelTerms t;
  const LawOptions& law = p.law;
  t.mrac = law.integrating();
  t.concurrent = law.kind == Kind::kClMrac;
  t.l1 = law.kind == Kind::kL1;
  t.dfmrac = law.kind == Kind::kDfmrac;
  t.modified = law.kind != Kind::kNone && law.modification != Mod::kNone;
  t.input_law = law.input_law;
  t.has_window = law.kind == Kind::kDfmrac && (law.modification == Mod::kQ || law.modification == Mod::kK);
  t.has_filter = law.kind == Kind::kDfmrac && law.modification == Mod::kComposite;
  t.projected = law.kind == Kind::kDfmrac && std::isfinite(law.projection_radius);
  t.has_act = !p.actuators.empty();
  t.unit_lambda = (p.lambda.array() == 1.0).all();
  t.has_bias = nonzero(p.bias);
  t.has_br = nonzero(p.Br);
  t.has_unmatched = nonzero(p.unmatched);
  t.damage = p.damage.on;
  t.has_d0 = nonzero(p.d0) || (t.damage && nonzero(p.damage.d0));
  t.unit_g = p.G.rows() == p.G.cols() && p.G.isIdentity(0.0);
  t.scalar_omega1 = law.kind == Kind::kDfmrac && law.omega1.isDiagonal(0.0) &&
                    (law.omega1.diagonal().array() == law.omega1(0, 0)).all();
  t.has_drift = p.has_drift();
  t.has_delta = p.has_delta();
  t.feedback_w = p.w_signal.kind == Signal::Kind::kFeedback;
  t.identity_basis = p.basis.kind == Basis::Kind::kLinear && static_cast<int>(p.basis.states.size()) == p.n();
  for (std::size_t i = 0; i < p.basis.states.size() && t.identity_basis; ++i)
    t.identity_basis = p.basis.states[i] == static_cast<int>(i);
  return t;
}

}  // namespace dfmrac::detail
