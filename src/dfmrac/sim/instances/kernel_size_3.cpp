// Row 3 of the fixed-size table (kernel_sizes.hpp), compiled on its own.
#include "dfmrac/sim/kernel_size.hpp"

template dfmrac::SimulationResult dfmrac::detail::run_sized<std::tuple_element_t<3, dfmrac::detail::FixedSizes>>(
    const dfmrac::Problem&, long);
