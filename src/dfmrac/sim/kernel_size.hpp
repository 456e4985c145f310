#pragma once
// The definition of run_sized (internal), included only by the kernel_size_*.cpp files: each
// instantiates it for one size, so no other file compiles the kernel.
#include "dfmrac/sim/kernel_sizes.hpp"
#include "dfmrac/sim/recorder.hpp"

namespace dfmrac::detail {

static_assert(DynamicSize::n == Eigen::Dynamic, "DynamicSize must spell Eigen::Dynamic");

template <class Dm>
SimulationResult run_sized(const Problem& p, long every) {
  return record_run<Kernel<Dm::n, Dm::m, Dm::s, Dm::rdim, Dm::q, Dm::parts>>(p, every);
}

}  // namespace dfmrac::detail
