#include "dfmrac/sim/step_response.hpp"

#include <algorithm>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac::detail {

StepCommand step_command(const Problem& p) {
  StepCommand c;
  Eigen::VectorXd r_final(p.rdim());
  for (int j = 0; j < p.rdim(); ++j) {
    const Signal& s = p.r[static_cast<std::size_t>(j)];
    if (s.kind != Signal::Kind::kStep && s.kind != Signal::Kind::kConstant) {
      c.reason = element_key("reference.signals", j) +
                 " is not a step or a constant: the step-response figures of merit need a step command";
      return c;
    }
    if (s.kind == Signal::Kind::kStep) c.t0 = std::max(c.t0, s.time_s);
    r_final(j) = s.amplitude;
  }
  if (!(c.t0 < p.run.duration_s)) {
    c.reason = "the command's last step, at t = " + format_number(c.t0) + " s, is not before the run's end";
    return c;
  }
  c.target = -p.Am.partialPivLu().solve(p.Bm * r_final);
  c.tracked = Eigen::VectorXi::Zero(p.n());
  for (int i : p.design_index()) c.tracked(i) = 1;
  c.applicable = true;
  return c;
}

StepResponse::StepResponse(const Problem& p, double h) : cmd_(step_command(p)), n_(p.n()), band_(p.run.step_band) {
  // y0 is the state at the last grid point before the step: an RK4 step that ends at t0 already
  // evaluates its last stage with the new command.
  k0_ = std::max(0L, static_cast<long>(std::ceil(cmd_.t0 / h - 1e-9)) - 1);
  const Eigen::VectorXd nan = Eigen::VectorXd::Constant(n_, NAN);
  y0_ = mag_ = dir_ = prev_ = settle_ = peak_t_ = nan;
  peak_ = Eigen::VectorXd::Zero(n_);
  cross_ = Eigen::MatrixXd::Constant(n_, 2, NAN);
}

void StepResponse::finish(Metrics& m, bool completed) const {
  m.step_response_reason = cmd_.reason;
  if (!cmd_.applicable) return;
  const Eigen::VectorXd nan = Eigen::VectorXd::Constant(n_, NAN);
  m.step_overshoot_pct = m.step_rise_time_s = m.step_settling_time_s = m.step_peak_time_s = nan;
  if (!completed) return;  // a run that diverged: its figures are the blow-up's, not the response's
  for (Eigen::Index i = 0; i < n_; ++i) {
    if (!(mag_(i) > 0.0)) continue;  // not tracked, or not reached (a run that ended before t0)
    m.step_overshoot_pct(i) = 100.0 * peak_(i) / mag_(i);
    m.step_rise_time_s(i) = cross_(i, 1) - cross_(i, 0);
    if (peak_(i) > 0.0) m.step_peak_time_s(i) = peak_t_(i) - cmd_.t0;
    // Outside the band at the last grid point: it never settled within the run.
    const double d = std::abs(prev_(i) - mag_(i));
    if (d <= band_ * mag_(i)) m.step_settling_time_s(i) = settle_(i) - cmd_.t0;
  }
}

}  // namespace dfmrac::detail
