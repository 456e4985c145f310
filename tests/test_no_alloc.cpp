// No heap allocation per step: after start(), the step loop runs with Eigen's runtime
// allocation guard armed (EIGEN_RUNTIME_NO_MALLOC, set for this target only), for the fixed
// 1 x 1 kernels (the lean row and the full one) and the dynamic one, with every Table 1 row and
// the input law.
#include <gtest/gtest.h>

#include "dfmrac/kernel.hpp"
#include "test_util.hpp"

namespace dfmrac {
namespace {

template <int N, int M, int S, int R, int Q = R, unsigned Parts = detail::part::kAll>
void steps_without_allocation(const Problem& p) {
  using K = detail::Kernel<N, M, S, R, Q, Parts>;
  const typename K::Model md(p);
  typename K::State st(md, p);
  K::start(md, st);
  Eigen::internal::set_is_malloc_allowed(false);
  bool ok = true;
  for (int k = 0; k < 2000 && ok; ++k) ok = K::step(md, st);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(ok);
}

constexpr int D = Eigen::Dynamic;

TEST(NoAlloc, FixedSizeScalarKernel) {
  steps_without_allocation<1, 1, 1, 1, 1, 0>(test::load("vi_a_square.toml"));  // the lean row
  steps_without_allocation<1, 1, 1, 1>(test::load("vi_a_square.toml"));
  steps_without_allocation<1, 1, 1, 1>(test::load("vi_c.toml"));
  steps_without_allocation<1, 1, 1, 1>(test::load("vi_a_square.toml", {"law.kind=mrac"}));
}

TEST(NoAlloc, DynamicAndFixedVIBKernelsEveryRow) {
  for (const char* mod : {"none", "sigma", "e", "alr", "optimal", "q", "composite", "k"}) {
    const Problem p = test::load("vi_b.toml", {std::string("law.dfmrac.modification=") + mod, "law.dfmrac.kappa=0.05",
                                               "law.dfmrac.window_s=0.1", "law.dfmrac.filter_rad_s=10.0"});
    steps_without_allocation<D, D, D, D>(p);
    steps_without_allocation<2, 1, 3, 1>(p);  // VI.B's row of the fixed-size table
  }
  steps_without_allocation<D, D, D, D>(test::load("vi_c.toml"));
  // The Optimal row's solve at dynamic size: Eigen's fixed-size LU for m = 2, the dynamic LU for m = 5.
  steps_without_allocation<D, D, D, D>(test::optimal_row_problem(2));
  steps_without_allocation<D, D, D, D>(test::optimal_row_problem(5));
}

}  // namespace
}  // namespace dfmrac
