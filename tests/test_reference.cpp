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
#include <vector>

#include "dfmrac/kernel_sizes.hpp"
#include "dfmrac/recorder.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "test_util.hpp"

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
    const double got[] = {res.t[i], res.r(k, 0), res.x(k, 0), res.xm(k, 0), res.u(k, 0), res.w_hat(k, 0), res.d_hat(k, 0)};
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
  EXPECT_EQ(cases().size(), 15u);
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
    constexpr int D = Eigen::Dynamic;
    const SimulationResult dyn = detail::record_run<detail::Kernel<D, D, D, D, D>>(p, false);
    EXPECT_LT(worst_difference(dyn, ref, &where), 1e-9) << "dynamic-size kernel, " << where;
  }
}

// The dispatch table (kernel_sizes.hpp): each listed size runs on its fixed-size kernel, which must
// give the dynamic kernel's trajectory to rounding (the two sum products in a different order).
TEST(Reference, EveryFixedSizeOfTheTableMatchesTheDynamicKernel) {
  const std::vector<std::string> paths = {test::scenario_path("vi_a_square.toml"),
                                          test::scenario_path("vi_b.toml"),
                                          std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml"};
  ASSERT_EQ(paths.size(), std::tuple_size_v<detail::FixedSizes>);
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    const Problem p = load_scenario(path, {"run.duration_s=5"});
    int rows_matched = 0;
    EXPECT_TRUE(detail::with_fixed_size(p.n(), p.m(), p.s(), p.rdim(), p.q(), [&](auto) { ++rows_matched; }));
    EXPECT_EQ(rows_matched, 1);
    const SimulationResult fixed = simulate(p);
    constexpr int D = Eigen::Dynamic;
    const SimulationResult dyn = detail::record_run<detail::Kernel<D, D, D, D, D>>(p, false);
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
  EXPECT_FALSE(detail::with_fixed_size(11, 6, 7, 3, 3, [](auto) {}));
  std::apply(
      [](auto... d) {
        for (const auto& [n, m, s, r, q] : {std::array<int, 5>{decltype(d)::n, decltype(d)::m, decltype(d)::s,
                                                               decltype(d)::rdim, decltype(d)::q}...}) {
          EXPECT_TRUE(detail::with_fixed_size(n, m, s, r, q, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n + 1, m, s, r, q, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n, m + 1, s, r, q, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n, m, s + 1, r, q, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n, m, s, r + 1, q, [](auto) {}));
          EXPECT_FALSE(detail::with_fixed_size(n, m, s, r, q + 1, [](auto) {}));
        }
      },
      detail::FixedSizes{});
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
