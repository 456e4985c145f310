// No heap allocation per step: after start(), the step loop runs with Eigen's runtime
// allocation guard armed (EIGEN_RUNTIME_NO_MALLOC, set for this target only), for the fixed
// 1 x 1 kernels (the lean row and the full one) and the dynamic one, with every Table 1 row and
// the input law.
// Every operator new of the process is counted while the step loop runs too: that covers what
// Eigen's guard cannot see (the expression plant's muparser, a std::function).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "dfmrac/controller.hpp"
#include "dfmrac/sim/kernel.hpp"
#include "support/test_util.hpp"

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_news{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // operator new above is malloc
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace dfmrac {
namespace {

// The parts the library compiles at these sizes (kernel_sizes.hpp): all of them at dynamic size.
template <int N, int M, int S, int R, int Q = R,
          unsigned Parts = N == Eigen::Dynamic ? detail::part::kAll : detail::part::kClassic>
void steps_without_allocation(const Problem& p) {
  using K = detail::Kernel<N, M, S, R, Q, Parts>;
  const typename K::Model md(p);
  typename K::State st(md, p);
  K::start(md, st);
  Eigen::internal::set_is_malloc_allowed(false);
  g_news = 0;
  g_armed = true;
  bool ok = true;
  for (int k = 0; k < 2000 && ok; ++k) ok = K::step(md, st);
  g_armed = false;
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(ok);
  EXPECT_EQ(g_news.load(), 0) << "operator new calls in 2000 steps";
}

// VI.B with its drift and Delta as expressions.
Problem vi_b_expressions() {
  return test::load("vi_b.toml", {"plant.drift=[\"-x1\", \"-x1\"]", "uncertainty.weights=[[0.0], [0.0], [0.0]]",
                                  "uncertainty.delta=[\"1 + 5 * x1\"]"});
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

// The comparison laws run on the dynamic kernel only (kernel_terms.hpp). Concurrent learning's
// stack fills (10 points, 10 ms apart) and then replaces points within these 0.2 s; L1's projected
// laws and filter step with the predictor.
TEST(NoAlloc, ComparisonLawsOnTheDynamicKernel) {
  for (const char* law : {"cl_mrac", "l1"}) {
    SCOPED_TRACE(law);
    steps_without_allocation<D, D, D, D>(
        test::load("cl_step.toml", {std::string("law.kind=") + law, "law.cl.min_spacing=0.001"}));
  }
}

TEST(NoAlloc, ExpressionPlant) {
  const Problem p = vi_b_expressions();
  ASSERT_TRUE(p.has_drift() && p.has_delta());
  steps_without_allocation<D, D, D, D>(p);
  steps_without_allocation<2, 1, 3, 1>(p);
}

TEST(NoAlloc, ControllerStep) {  // the embeddable law (controller.hpp), every law kind
  for (const Problem& p : {test::load("vi_b.toml"), test::load("vi_b.toml", {"law.kind=mrac"}), test::load("vi_c.toml"),
                           test::load("vi_b.toml", {"law.dfmrac.modification=composite", "law.dfmrac.kappa=0.05",
                                                    "law.dfmrac.filter_rad_s=10.0"})}) {
    Controller c(p);
    c.reset();
    Eigen::VectorXd x = Eigen::VectorXd::Constant(p.n(), 0.1), r = Eigen::VectorXd::Ones(p.rdim());
    c.step(0.0, x, r);
    Eigen::internal::set_is_malloc_allowed(false);
    g_news = 0;
    g_armed = true;
    for (long k = 1; k < 2000; ++k) c.step(static_cast<double>(k) * c.sample_time(), x, r);
    g_armed = false;
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(g_news.load(), 0) << "operator new calls in 2000 controller steps";
  }
}

TEST(NoAlloc, TheCounterSeesAnAllocation) {  // the counter itself works: a step that allocates is caught
  g_news = 0;
  g_armed = true;
  auto* v = new std::vector<double>(3);
  g_armed = false;
  delete v;
  EXPECT_GE(g_news.load(), 1);
}

}  // namespace
}  // namespace dfmrac
