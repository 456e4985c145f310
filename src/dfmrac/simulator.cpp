#include "dfmrac/simulator.hpp"

#include "dfmrac/kernel.hpp"

namespace dfmrac {

namespace {
SimulationResult dispatch(const Problem& p, bool every_step) {
  // The scalar examples of Section VI run on fixed 1 x 1 types; everything else is dynamic.
  // The scalar examples of Section VI and the GTM damage cases (9 states, 6 surfaces, 7 basis
  // functions, 3 rate commands) run on fixed-size types; everything else is dynamic.
  if (p.n() == 1 && p.m() == 1 && p.s() == 1 && p.rdim() == 1 && p.q() == 1)
    return detail::Kernel<1, 1, 1, 1, 1>::run(p, every_step);
  if (p.n() == 9 && p.m() == 6 && p.s() == 7 && p.rdim() == 3 && p.q() == 3)
    return detail::Kernel<9, 6, 7, 3, 3>::run(p, every_step);
  constexpr int D = Eigen::Dynamic;
  return detail::Kernel<D, D, D, D, D>::run(p, every_step);
}
}  // namespace

SimulationResult simulate(const Problem& problem) { return dispatch(problem, false); }
SimulationResult simulate_every_step(const Problem& problem) { return dispatch(problem, true); }

}  // namespace dfmrac
