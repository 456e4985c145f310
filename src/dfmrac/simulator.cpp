#include "dfmrac/simulator.hpp"

#include "dfmrac/kernel.hpp"

namespace dfmrac {

namespace {
SimulationResult dispatch(const Problem& p, bool every_step) {
  // The scalar examples of Section VI run on fixed 1 x 1 types; everything else is dynamic.
  if (p.n() == 1 && p.m() == 1 && p.s() == 1 && p.rdim() == 1)
    return detail::Kernel<1, 1, 1, 1>::run(p, every_step);
  return detail::Kernel<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>::run(p, every_step);
}
}  // namespace

SimulationResult simulate(const Problem& problem) { return dispatch(problem, false); }
SimulationResult simulate_every_step(const Problem& problem) { return dispatch(problem, true); }

}  // namespace dfmrac
