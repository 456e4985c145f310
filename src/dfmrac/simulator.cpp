#include "dfmrac/simulator.hpp"

#include <cmath>

#include "dfmrac/recorder.hpp"

namespace dfmrac {

namespace {
SimulationResult dispatch(const Problem& p, bool every_step) {
  // The scalar examples of Section VI run on fixed 1 x 1 types; everything else is dynamic.
  // The scalar examples of Section VI and the GTM damage cases (9 states, 6 surfaces, 7 basis
  // functions, 3 rate commands) run on fixed-size types; everything else is dynamic.
  if (p.n() == 1 && p.m() == 1 && p.s() == 1 && p.rdim() == 1 && p.q() == 1)
    return detail::record_run<detail::Kernel<1, 1, 1, 1, 1>>(p, every_step);
  if (p.n() == 9 && p.m() == 6 && p.s() == 7 && p.rdim() == 3 && p.q() == 3)
    return detail::record_run<detail::Kernel<9, 6, 7, 3, 3>>(p, every_step);
  constexpr int D = Eigen::Dynamic;
  return detail::record_run<detail::Kernel<D, D, D, D, D>>(p, every_step);
}

// A window the run never reached has no maximum: NaN (null in JSON, empty in CSV), never 0. A
// diverged run observed grid points 0 .. steps - 1 (the failing step is not measured).
SimulationResult finish(const Problem& p, SimulationResult res) {
  const long last = res.completed() ? res.steps : res.steps - 1;
  const double h = p.run.step_s;
  const long half = (p.steps() + 1) / 2;
  const long tail = static_cast<long>(std::ceil(p.run.tail_start_s / h - 1e-9));
  Metrics& m = res.metrics;
  if (last < half) m.max_e_last_half = NAN;
  if (last < tail) m.max_e_tail = m.max_w_tilde_tail = NAN;
  if (!res.completed()) m.settle_time_s.setConstant(NAN);  // it never settled for good
  return res;
}
}  // namespace

SimulationResult simulate(const Problem& problem) { return finish(problem, dispatch(problem, false)); }
SimulationResult simulate_every_step(const Problem& problem) { return finish(problem, dispatch(problem, true)); }

}  // namespace dfmrac
