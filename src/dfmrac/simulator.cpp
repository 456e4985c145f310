#include "dfmrac/simulator.hpp"

#include <cmath>

#include "dfmrac/kernel_sizes.hpp"

namespace dfmrac {

namespace {
SimulationResult dispatch(const Problem& p, bool every_step) {
  SimulationResult res;
  auto fixed = [&](auto d) { res = detail::run_sized<decltype(d)>(p, every_step); };
  const unsigned parts = detail::kernel_terms(p).parts();
  if (detail::with_fixed_size(p.n(), p.m(), p.s(), p.rdim(), p.q(), parts, fixed)) return res;
  return detail::run_sized<detail::DynamicSize>(p, every_step);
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
  if (last < tail) m.max_e_tail = m.max_w_tilde_tail = m.rms_w_tilde_tail = m.rms_w_tail = NAN;
  if (!res.completed()) m.settle_time_s.setConstant(NAN);  // it never settled for good
  // Outside the band at the last grid point: it never settled within the run (not "at t = T").
  for (Eigen::Index i = 0; i < m.settle_time_s.size(); ++i)
    if (m.settle_time_s(i) >= res.t_end - 0.5 * h) m.settle_time_s(i) = NAN;
  return res;
}
}  // namespace

SimulationResult simulate(const Problem& problem) { return finish(problem, dispatch(problem, false)); }
SimulationResult simulate_every_step(const Problem& problem) { return finish(problem, dispatch(problem, true)); }

}  // namespace dfmrac
