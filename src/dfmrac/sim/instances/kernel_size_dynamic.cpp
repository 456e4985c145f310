// The dynamic-size kernel, for every size outside the fixed-size table (kernel_sizes.hpp).
#include "dfmrac/sim/kernel_size.hpp"

template dfmrac::SimulationResult dfmrac::detail::run_sized<dfmrac::detail::DynamicSize>(const dfmrac::Problem&, long);
