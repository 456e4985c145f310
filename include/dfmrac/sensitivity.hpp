#pragma once
// Variance-based and screening sensitivity of a sampled study's outputs (docs/sampling.md,
// "Sensitivity"), from the rows of the saltelli and morris designs (sampling.hpp).
//
// Sobol indices, per variable i, from f(A), f(B), f(AB_i) over N base points (V the variance of
// f(A) and f(B) together):
//   first order  S_i  = mean(f(B) (f(AB_i) - f(A))) / V        (Saltelli et al. 2010, estimator (b))
//   total        ST_i = mean((f(A) - f(AB_i))^2) / (2 V)       (Jansen 1999)
// with percentile intervals from resampling the base points with replacement (seeded). An index
// whose interval holds 0, or whose estimate is negative, is flagged: it is not distinguishable from
// no effect at this N. The advice is the N at which the widest interval would have half-width
// 0.05, from the 1/sqrt(N) law.
//
// Morris elementary effects, per variable: EE = (f(x') - f(x)) / (x'_i - x_i) along each step of a
// trajectory that moves variable i, in unit-cube coordinates (for a uniform variable, a unit is its
// whole range); mu* = mean |EE|, mu = mean EE, sigma = the sample standard deviation of EE.
//
// A base point (Sobol) or a step (Morris) with a missing value (a run that diverged) is left out,
// and counted.
#include <cstdint>
#include <string>
#include <vector>

namespace dfmrac {

struct SobolIndex {
  double first = 0.0, first_lo = 0.0, first_hi = 0.0;
  double total = 0.0, total_lo = 0.0, total_hi = 0.0;
  /// "" or the reasons it is not distinguishable from no effect ("first-order interval holds 0", ...).
  std::string flag;
};

struct SobolAnalysis {
  long base_points = 0, left_out = 0;  ///< base points used; left out for a missing value
  double variance = 0.0;
  std::vector<SobolIndex> indices;  ///< one per variable
  double level = 0.95;              ///< the intervals' level
  double widest_half_width = 0.0;
  long advised_base_points = 0;  ///< for a widest half-width of 0.05
};

/// `f` holds the saltelli design's rows in order (N (k + 2) values). Throws InputError if the size
/// does not fit k, or fewer than 2 base points are complete; a zero variance has no indices (NaN).
SobolAnalysis sobol_indices(const std::vector<double>& f, int k, int resamples = 1000, std::uint64_t seed = 1);

struct MorrisEffect {
  double mu_star = 0.0, mu = 0.0, sigma = 0.0;
  long effects = 0;  ///< elementary effects used
};

/// `u` the morris design's unit points (point-major, k per row) and `f` its rows' values.
std::vector<MorrisEffect> morris_effects(const std::vector<double>& u, const std::vector<double>& f, int k);

}  // namespace dfmrac
