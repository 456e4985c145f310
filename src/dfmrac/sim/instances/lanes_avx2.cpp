// The lane kernel for avx2 (4 lanes; lanes.hpp), compiled with its instruction set and no
// floating-point contraction (CMakeLists.txt). Only lane_data.hpp's plain data crosses this file.
#include "dfmrac/sim/lane_kernel.hpp"

namespace dfmrac::detail {

void run_group_avx2(LaneGroupData& g) {
  LaneKernel<xsimd::avx2> kernel(g);
  kernel.run();
}

}  // namespace dfmrac::detail
