// Sobol indices and Morris effects (sensitivity.hpp) on functions with known indices, from the
// saltelli and morris designs (sampling.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dfmrac/error.hpp"
#include "dfmrac/sampling.hpp"
#include "dfmrac/sensitivity.hpp"

namespace dfmrac {
namespace {

const double kPi = std::acos(-1.0);

SamplingDesign design(SamplingDesign::Method method, long count, int k) {
  SamplingDesign d;
  d.method = method;
  d.count = count;
  for (int j = 0; j < k; ++j) {
    SampledVariable v;
    v.name = "x" + std::to_string(j + 1);
    v.distribution.low = -kPi, v.distribution.high = kPi;
    d.variables.push_back(v);
  }
  d.validate("sampling");
  return d;
}

// The Ishigami function, a = 7, b = 0.1, on [-pi, pi]^3.
double ishigami(double x1, double x2, double x3) {
  return std::sin(x1) + 7.0 * std::sin(x2) * std::sin(x2) + 0.1 * std::pow(x3, 4) * std::sin(x1);
}

// Its analytic indices: S1 = 0.3139, S2 = 0.4424, S3 = 0, ST1 = 0.5576, ST2 = 0.4424, ST3 = 0.2437
// (Saltelli et al., Global Sensitivity Analysis: The Primer, 2008), each inside the 95 % bootstrap
// interval at N = 4096 base points (the documented size), and the flags on x3's zero first order.
TEST(Sensitivity, TheIshigamiFunctionsIndicesAreInsideTheirIntervals) {
  const SamplingDesign d = design(SamplingDesign::Method::kSaltelli, 4096, 3);
  ASSERT_EQ(d.rows(), 4096 * 5);
  const std::vector<std::vector<double>> x = d.values();
  std::vector<double> f(static_cast<std::size_t>(d.rows()));
  for (std::size_t r = 0; r < f.size(); ++r) f[r] = ishigami(x[0][r], x[1][r], x[2][r]);
  const SobolAnalysis a = sobol_indices(f, 3, 500, 7);
  ASSERT_EQ(a.indices.size(), 3u);
  const double s1[] = {0.3139, 0.4424, 0.0}, st[] = {0.5576, 0.4424, 0.2437};
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const SobolIndex& s = a.indices[static_cast<std::size_t>(i)];
    EXPECT_LE(s.first_lo, s1[i]);
    EXPECT_GE(s.first_hi, s1[i]);
    EXPECT_LE(s.total_lo, st[i]);
    EXPECT_GE(s.total_hi, st[i]);
    EXPECT_NEAR(s.first, s1[i], 0.03);  // quasi-Monte Carlo at N = 4096
    EXPECT_NEAR(s.total, st[i], 0.03);
    EXPECT_LT(s.first_hi - s.first_lo, 0.2);  // the intervals say something
  }
  EXPECT_NE(a.indices[2].flag.find("first-order interval holds 0"), std::string::npos) << a.indices[2].flag;
  EXPECT_EQ(a.indices[0].flag, "");
  EXPECT_NEAR(a.variance, 0.5 + 7.0 * 7.0 / 8.0 + 0.1 * std::pow(kPi, 4) / 5.0 + 0.01 * std::pow(kPi, 8) / 18.0, 0.1);
  // The advice follows the 1/sqrt(N) law: a half-width of 0.05 from the widest one measured.
  EXPECT_EQ(a.advised_base_points, static_cast<long>(std::ceil(4096.0 * std::pow(a.widest_half_width / 0.05, 2))));
}

// A run that diverged (a missing value) leaves its base point out, and only it.
TEST(Sensitivity, ABasePointWithAMissingValueIsLeftOut) {
  const SamplingDesign d = design(SamplingDesign::Method::kSaltelli, 1024, 2);
  const std::vector<std::vector<double>> x = d.values();
  std::vector<double> f(static_cast<std::size_t>(d.rows()));
  for (std::size_t r = 0; r < f.size(); ++r) f[r] = x[0][r] + 2.0 * x[1][r];
  f[4 * 3 + 2] = NAN;  // base point 3's AB_1
  const SobolAnalysis a = sobol_indices(f, 2, 100, 1);
  EXPECT_EQ(a.base_points, 1023);
  EXPECT_EQ(a.left_out, 1);
  // Additive: S_i = ST_i = c_i^2 / sum c^2, i.e. 1/5 and 4/5 (to the design's error at N = 1023).
  for (int i = 0; i < 2; ++i) {
    const SobolIndex& s = a.indices[static_cast<std::size_t>(i)];
    const double want = i == 0 ? 0.2 : 0.8;
    EXPECT_NEAR(s.first, want, 0.02);
    EXPECT_NEAR(s.total, want, 0.02);
    EXPECT_TRUE(s.first_lo <= want && want <= s.first_hi);
  }
  EXPECT_THROW(sobol_indices(std::vector<double>(7, 1.0), 2), InputError);  // 7 is not a multiple of 4
}

// f = sum c_i x_i: every elementary effect of x_i is c_i (2 pi) in unit-cube coordinates (the
// range is 2 pi), so mu* = |c_i| 2 pi, mu = c_i 2 pi, sigma = 0; the trajectories step by 1/2 from
// the levels (l + 1/2)/4, once per coordinate.
TEST(Sensitivity, MorrisEffectsOfALinearFunctionAreItsSlopes) {
  const SamplingDesign d = design(SamplingDesign::Method::kMorris, 20, 3);
  ASSERT_EQ(d.rows(), 20 * 4);
  const std::vector<double> u = d.unit_points();
  const std::vector<std::vector<double>> x = d.values();
  const double c[] = {1.0, -3.0, 0.0};
  std::vector<double> f(static_cast<std::size_t>(d.rows()));
  for (std::size_t r = 0; r < f.size(); ++r) f[r] = c[0] * x[0][r] + c[1] * x[1][r] + c[2] * x[2][r];
  for (double v : u) EXPECT_TRUE(v == 0.125 || v == 0.375 || v == 0.625 || v == 0.875) << v;
  const std::vector<MorrisEffect> m = morris_effects(u, f, 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m[static_cast<std::size_t>(i)].effects, 20);
    EXPECT_NEAR(m[static_cast<std::size_t>(i)].mu_star, std::abs(c[i]) * 2.0 * kPi, 1e-12);
    EXPECT_NEAR(m[static_cast<std::size_t>(i)].mu, c[i] * 2.0 * kPi, 1e-12);
    EXPECT_NEAR(m[static_cast<std::size_t>(i)].sigma, 0.0, 1e-12);
  }
  // x1 x2 interacts: its effects vary along the trajectories (sigma > 0), x3's are zero.
  for (std::size_t r = 0; r < f.size(); ++r) f[r] = x[0][r] * x[1][r];
  const std::vector<MorrisEffect> n = morris_effects(u, f, 3);
  EXPECT_GT(n[0].sigma, 0.1);
  EXPECT_EQ(n[2].mu_star, 0.0);
}

TEST(Sensitivity, TheDesignsRefuseWhatTheyCannotMake) {
  SamplingDesign d = design(SamplingDesign::Method::kSaltelli, 4, 3);
  d.variables.resize(21, d.variables[0]);
  try {
    d.validate("sampling");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at most 20"), std::string::npos) << e.what();
  }
  SamplingDesign big = design(SamplingDesign::Method::kMorris, 1, 3);
  big.count = SamplingDesign::kMaxCount;  // 4 rows per trajectory: 4e7 rows
  EXPECT_THROW(big.validate("sampling"), InputError);
}

}  // namespace
}  // namespace dfmrac
