// The kernel against an independent implementation: tests/reference/reference.py, a naive loop in
// plain Python floats for the scalar examples (each Table 1 row, several (Omega1, gamma2, tau),
// MRAC with and without modifications, VI.C with the input law). Every recorded sample of
// r, x, xm, u, W_hat and d_hat agrees to 1e-9, on both the fixed-size kernel (the one the scalar
// examples use) and the dynamic-size kernel (the one most user plants use).
//
// Each CSV's first line holds the scenario and the --set overrides it was computed for, so the
// two sides run the same case by construction. Regenerate with
//   /usr/bin/python3 tests/reference/reference.py
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "dfmrac/scenario.hpp"
#include "dfmrac/sim/kernel_sizes.hpp"
#include "dfmrac/sim/recorder.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

namespace fs = std::filesystem;
const fs::path kDir = fs::path(DFMRAC_SOURCE_DIR) / "tests" / "reference";

struct Reference {
  std::string scenario;
  std::vector<std::string> sets;
  std::vector<std::vector<double>> rows;  // t, r, x, xm, u, w_hat, d_hat
};

Reference read_reference(const fs::path& path) {
  std::ifstream in(path);
  Reference ref;
  std::string line;
  std::getline(in, line);
  std::istringstream head(line);
  std::string hash;
  head >> hash >> ref.scenario;
  for (std::string s; head >> s;) ref.sets.push_back(s);
  std::getline(in, line);  // column names
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) row.push_back(std::stod(c));
    ref.rows.push_back(row);
  }
  return ref;
}

std::vector<std::string> cases() {
  std::vector<std::string> names;
  for (const auto& f : fs::directory_iterator(kDir))
    if (f.path().extension() == ".csv") names.push_back(f.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Largest difference, relative to max(1, |reference|), over every recorded sample and column.
double worst_difference(const SimulationResult& res, const Reference& ref, std::string* where) {
  EXPECT_EQ(res.t.size(), ref.rows.size());
  double worst = 0.0;
  const char* names[] = {"t", "r", "x", "xm", "u", "w_hat", "d_hat"};
  for (std::size_t i = 0; i < std::min(res.t.size(), ref.rows.size()); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    const double got[] = {res.t[i],    res.r(k, 0),     res.x(k, 0),    res.xm(k, 0),
                          res.u(k, 0), res.w_hat(k, 0), res.d_hat(k, 0)};
    for (int c = 0; c < 7; ++c) {
      const double want = ref.rows[i][static_cast<std::size_t>(c)];
      const double d = std::abs(got[c] - want) / std::max(1.0, std::abs(want));
      if (!(d <= worst)) {
        worst = std::isnan(d) ? INFINITY : d;
        *where = std::string(names[c]) + " at t = " + std::to_string(ref.rows[i][0]);
      }
    }
  }
  return worst;
}

TEST(Reference, AllCasesArePresent) {
  // A deleted reference file must not pass by being skipped.
  EXPECT_EQ(cases().size(), 17u);
}

TEST(Reference, FixedAndDynamicKernelsMatchTheIndependentSimulatorSampleBySample) {
  for (const std::string& name : cases()) {
    SCOPED_TRACE(name);
    const Reference ref = read_reference(kDir / (name + ".csv"));
    ASSERT_GT(ref.rows.size(), 100u);
    const Problem p = test::load(ref.scenario, ref.sets);
    std::string where;
    const SimulationResult fixed = simulate(p);
    ASSERT_TRUE(fixed.completed()) << fixed.message;
    EXPECT_LT(worst_difference(fixed, ref, &where), 1e-9) << "fixed-size kernel, " << where;
    const SimulationResult dyn = detail::run_sized<detail::DynamicSize>(p, 0);
    EXPECT_LT(worst_difference(dyn, ref, &where), 1e-9) << "dynamic-size kernel, " << where;
  }
}

// The row of the fixed-size table that Dm is, or -1.
template <class Dm, std::size_t... I>
int row_of(std::index_sequence<I...>) {
  int row = -1;
  ((row = std::is_same_v<Dm, std::tuple_element_t<I, detail::FixedSizes>> ? static_cast<int>(I) : row), ...);
  return row;
}

// The row a problem is dispatched to, or -1 for the dynamic kernel.
int dispatched_row(const Problem& p) {
  int row = -1, calls = 0;
  detail::with_fixed_size(p.n(), p.m(), p.s(), p.rdim(), p.q(), detail::kernel_terms(p).parts(), [&](auto d) {
    row = row_of<decltype(d)>(std::make_index_sequence<std::tuple_size_v<detail::FixedSizes>>{});
    ++calls;
  });
  EXPECT_LE(calls, 1);
  return row;
}

// The dispatch table (kernel_sizes.hpp): each row runs its problems on its fixed-size kernel, which
// must give the dynamic kernel's trajectory to rounding (the two sum products in a different order).
TEST(Reference, EveryFixedSizeOfTheTableMatchesTheDynamicKernel) {
  // One problem per row, in the table's order: VI.A needs no optional part (the lean row), VI.C
  // the input law (the full scalar row).
  const std::vector<std::string> paths = {test::scenario_path("vi_a_square.toml"), test::scenario_path("vi_c.toml"),
                                          test::scenario_path("vi_b.toml"),
                                          std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml"};
  ASSERT_EQ(paths.size(), std::tuple_size_v<detail::FixedSizes>);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    SCOPED_TRACE(paths[i]);
    const Problem p = load_scenario(paths[i], {"run.duration_s=5"});
    EXPECT_EQ(dispatched_row(p), static_cast<int>(i));
    const SimulationResult fixed = simulate(p);
    const SimulationResult dyn = detail::run_sized<detail::DynamicSize>(p, 0);
    ASSERT_TRUE(fixed.completed() && dyn.completed());
    ASSERT_EQ(fixed.x.rows(), dyn.x.rows());
    auto rel = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
      return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
    };
    EXPECT_LT(rel(fixed.x, dyn.x), 1e-10);
    EXPECT_LT(rel(fixed.u, dyn.u), 1e-10);
    EXPECT_LT(rel(fixed.w_hat, dyn.w_hat), 1e-10);
    EXPECT_LT(rel(fixed.d_hat, dyn.d_hat), 1e-10);
    EXPECT_GT(fixed.w_hat.cwiseAbs().maxCoeff(), 1e-3);  // the law acts
  }
  // A size not in the table runs on the dynamic kernel, even when it differs from a row in one
  // dimension only (VI.B with the linear basis has s = 2).
  EXPECT_FALSE(detail::with_fixed_size(11, 6, 7, 3, 3, detail::part::kAll, [](auto) {}));
  // The comparison laws run on the dynamic kernel at every size: no fixed row compiles them.
  for (unsigned law : {detail::part::kConcurrent, detail::part::kL1})
    EXPECT_FALSE(detail::with_fixed_size(1, 1, 1, 1, 1, detail::part::kOtherLaws | law, [](auto) {}));
  std::apply(
      [](auto... d) {
        for (const auto& [n, m, s, r, q, parts] :
             {std::array<unsigned, 6>{decltype(d)::n, decltype(d)::m, decltype(d)::s, decltype(d)::rdim, decltype(d)::q,
                                      decltype(d)::parts}...}) {
          const int n1 = static_cast<int>(n), m1 = static_cast<int>(m), s1 = static_cast<int>(s),
                    r1 = static_cast<int>(r), q1 = static_cast<int>(q);
          EXPECT_TRUE(detail::with_fixed_size(n1, m1, s1, r1, q1, parts, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n1 + 1, m1, s1, r1, q1, parts, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n1, m1 + 1, s1, r1, q1, parts, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n1, m1, s1 + 1, r1, q1, parts, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n1, m1, s1, r1 + 1, q1, parts, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n1, m1, s1, r1, q1 + 1, parts, [](auto) {}));
        }
      },
      detail::FixedSizes{});
}

// Each optional part sends VI.A from the lean row to the full scalar row, and the problem's terms
// say so: a part whose flag the lean kernel ignored would run with that term dropped.
TEST(Reference, EachOptionalPartLeavesTheLeanRow) {
  namespace part = detail::part;
  EXPECT_EQ(detail::kernel_terms(test::load("vi_a_square.toml")).parts(), 0u);
  const std::vector<std::pair<unsigned, std::vector<std::string>>> cases = {
      {part::kOtherLaws, {"law.kind=mrac"}},
      {part::kOtherLaws, {"law.kind=none"}},
      {part::kModification, {"law.dfmrac.modification=sigma", "law.dfmrac.kappa=0.1"}},
      {part::kInputLaw, {"law.input.phi=0.5", "law.input.gamma=1.0", "law.input.tau_s=0.01"}},
      {part::kModification | part::kWindow,
       {"law.dfmrac.modification=k", "law.dfmrac.kappa=0.1", "law.dfmrac.window_s=0.1"}},
      {part::kModification | part::kWindow,
       {"law.dfmrac.modification=composite", "law.dfmrac.kappa=0.1", "law.dfmrac.filter_rad_s=10.0"}},
      {part::kPlantTerms, {"plant.lambda=[0.5]"}},
      {part::kPlantTerms, {"uncertainty.bias=[0.1]"}},
      {part::kPlantTerms, {"plant.d0=[0.1]"}},
      {part::kPlantTerms, {"plant.Br=[[0.5]]"}},
      {part::kPlantTerms, {"uncertainty.unmatched=[0.1]"}},
      {part::kPlantTerms, {"damage.time_s=1.0", "damage.A=[[-1.5]]", "damage.B=[[1.0]]"}},
      {part::kActuators, {"actuators.channels=[{bandwidth_rad_s=50.0}]"}},
      {part::kFeedback, {"uncertainty.signal={kind=\"feedback\", amplitude=1.0}"}},
  };
  for (const auto& [parts, sets] : cases) {
    SCOPED_TRACE(sets.front());
    const Problem p = test::load("vi_a_square.toml", sets);
    EXPECT_EQ(detail::kernel_terms(p).parts(), parts);
    EXPECT_EQ(dispatched_row(p), 1);
  }
  // A scalar plant has no basis but sigma = x of its size; VI.B's [1, x1, x2] needs the part.
  EXPECT_EQ(detail::kernel_terms(test::load("vi_b.toml")).parts() & part::kBasis, part::kBasis);
  auto basis_part = [](std::vector<std::string> sets) {
    sets.push_back("uncertainty.weights=[[1.0], [0.5]]");
    return detail::kernel_terms(test::load("vi_b.toml", sets)).parts() & part::kBasis;
  };
  EXPECT_EQ(basis_part({"uncertainty.basis=linear"}), 0u);
  EXPECT_EQ(basis_part({"uncertainty.basis=linear", "uncertainty.states=[2, 1]"}), part::kBasis);
}

// The lean row compiles the optional parts out; on a problem that needs none it must do the very
// same arithmetic as the full kernel of its size (identical bytes), and it refuses a problem that
// needs a part it lacks rather than running it without that term.
TEST(Reference, TheLeanKernelIsTheFullKernelWithoutItsDeadParts) {
  // The library's own rows 0 and 1 (the lean and the full scalar kernel), so that this file does
  // not compile the kernel again.
  using Lean = std::tuple_element_t<0, detail::FixedSizes>;
  using Full = std::tuple_element_t<1, detail::FixedSizes>;
  static_assert(Lean::parts == 0 && Full::parts == detail::part::kClassic && Full::n == 1 && Full::s == 1);
  const Problem p = test::load("vi_a_square.toml");
  const SimulationResult a = detail::run_sized<Lean>(p, 0), b = detail::run_sized<Full>(p, 0);
  ASSERT_TRUE(a.completed() && b.completed());
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.w_hat, b.w_hat);
  EXPECT_EQ(a.metrics.max_e_tail, b.metrics.max_e_tail);
  const Problem mrac = test::load("vi_a_square.toml", {"law.kind=mrac"});
  EXPECT_THROW(detail::run_sized<Lean>(mrac, 0), std::logic_error);
}

template <int M>
void expect_optimal_row_matches_fixed() {
  SCOPED_TRACE(M);
  const Problem p = test::optimal_row_problem(M);
  const SimulationResult dyn = detail::run_sized<detail::DynamicSize>(p, 0);
  // The one part this problem needs (the Optimal row), so that each size compiles little.
  const SimulationResult fix = detail::record_run<detail::Kernel<6, M, 6, 1, M, detail::part::kModification>>(p, 0);
  ASSERT_TRUE(dyn.completed() && fix.completed());
  const double scale = std::max(1.0, fix.w_hat.cwiseAbs().maxCoeff());
  EXPECT_LT((dyn.w_hat - fix.w_hat).cwiseAbs().maxCoeff() / scale, 1e-10);
  EXPECT_LT((dyn.x - fix.x).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_GT(fix.w_hat.cwiseAbs().maxCoeff(), 1e-3);  // the law acts
}

// The dynamic kernel solves the Optimal row's m x m system on Eigen's fixed-size LU for m = 1 to
// 4 and on the dynamic one beyond: every branch gives the fixed-size kernel's weights.
TEST(Reference, TheOptimalRowsSolveAgreesAtEveryInputCount) {
  expect_optimal_row_matches_fixed<1>();
  expect_optimal_row_matches_fixed<2>();
  expect_optimal_row_matches_fixed<3>();
  expect_optimal_row_matches_fixed<4>();
  expect_optimal_row_matches_fixed<5>();
}

TEST(Reference, TheCasesAreNotTrivial) {
  // Each law moves W_hat and the error far from zero, so that 1e-9 agreement means something:
  // the laws differ from each other by much more than the tolerance.
  const Reference a = read_reference(kDir / "dfmrac_original.csv");
  for (const std::string& name : cases()) {
    if (name == "dfmrac_original") continue;
    const Reference b = read_reference(kDir / (name + ".csv"));
    double diff = 0.0;
    for (std::size_t i = 0; i < std::min(a.rows.size(), b.rows.size()); ++i)
      diff = std::max(diff, std::abs(a.rows[i][5] - b.rows[i][5]));
    EXPECT_GT(diff, 1e-3) << name;
  }
}

}  // namespace
}  // namespace dfmrac
