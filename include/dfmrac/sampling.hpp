#pragma once
// Sampling designs for studies (docs/sampling.md): instead of a grid, `count` points drawn from a
// distribution per variable, by plain Monte Carlo, a Latin hypercube, or the Sobol sequence.
//
// A design first makes points u in the open unit cube (0, 1)^k, then maps each coordinate through
// its variable's quantile function (inverse CDF; GSL's for the normal family). Every point is a
// pure function of (method, count, seed, k), made once before any simulation, so the rows are the
// same on every thread count.
//
//   monte_carlo      u_ij = hash(seed, i k + j), i.i.d. uniform (53-bit, never 0 or 1)
//   latin_hypercube  u_ij = (pi_j(i) + v_ij) / count: one point in each of the count strata of
//                    every coordinate; pi_j a seeded Fisher-Yates permutation, v_ij i.i.d. uniform
//   sobol            GSL's Sobol generator (gsl_qrng_sobol, k <= 40), unscrambled, starting at
//                    (1/2, ..., 1/2) (it skips the origin); takes no seed
//   saltelli         for Sobol indices (sensitivity.hpp): count base points of the 2k-dimensional
//                    Sobol sequence, A its first k coordinates and B its last (k <= 20); each base
//                    point gives k + 2 rows: A, B, then A with coordinate j from B, j = 1..k; no seed
//   morris           for elementary effects: count trajectories of k + 1 rows on the 4 levels
//                    (l + 1/2)/4 of each coordinate, each step moving one coordinate (in a seeded
//                    order) by 1/2, up from the lower two levels and down from the upper two
//
// A design's rows() are count for the first three, count (k + 2) and count (k + 1) for the last two.
#include <cstdint>
#include <string>
#include <vector>

namespace dfmrac {

struct Distribution {
  enum class Kind { kUniform, kNormal, kLognormal, kTruncatedNormal, kDiscrete };
  Kind kind = Kind::kUniform;
  double low = 0.0, high = 1.0;         ///< uniform; bounds of the truncated normal
  double mean = 0.0, sd = 1.0;          ///< normal, truncated normal (before truncation)
  double log_mean = 0.0, log_sd = 1.0;  ///< lognormal: ln X ~ N(log_mean, log_sd^2)
  std::vector<double> values, weights;  ///< discrete: the values, and their weights (default equal)

  /// The quantile function at u in (0, 1).
  double quantile(double u) const;
  /// Throws InputError naming `key` (e.g. "variable[0]") if a parameter is out of range.
  void validate(const std::string& key) const;

  static Kind kind_from_string(const std::string& name, const std::string& key);
  static const char* kind_name(Kind k);
};

/// The GSL release the designs and quantiles come from (part of a sampled study's fingerprint).
std::string sampling_library_version();

struct SampledVariable {
  std::string name;  ///< a scenario key or a bounds axis, as an axis of a grid study
  Distribution distribution;
};

struct SamplingDesign {
  enum class Method { kMonteCarlo, kLatinHypercube, kSobol, kSaltelli, kMorris };
  static constexpr long kMaxCount = 10000000;   ///< at most 1e7 samples
  static constexpr long kMaxValues = 20000000;  ///< count * variables at most 2e7 (160 MB)
  Method method = Method::kMonteCarlo;
  long count = 0;
  std::uint64_t seed = 1;
  std::vector<SampledVariable> variables;

  /// The rows of the design (above).
  long rows() const;
  /// Points in (0, 1)^k, point-major: u[i * k + j] is coordinate j of row i.
  std::vector<double> unit_points() const;
  /// The variables' values: column j is variable j over the samples (the quantiles of unit_points).
  std::vector<std::vector<double>> values() const;
  void validate(const std::string& key) const;

  static Method method_from_string(const std::string& name, const std::string& key);
  static const char* method_name(Method m);
};

}  // namespace dfmrac
