// The lane kernel for avx512 (8 lanes; lanes.hpp), compiled with its instruction set and no
// floating-point contraction (CMakeLists.txt). Only lane_data.hpp's plain data crosses this file.
#include "dfmrac/sim/lane_kernel.hpp"

namespace dfmrac::detail {

void run_group_avx512(LaneGroupData& g) {
  LaneKernel<xsimd::avx512f> kernel(g);
  kernel.run();
}

}  // namespace dfmrac::detail
