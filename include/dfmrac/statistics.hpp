#pragma once
// Summary statistics of a sampled study's columns (docs/sampling.md): mean, sample standard
// deviation, quantiles, and proportions with Wilson score intervals.
#include <vector>

namespace dfmrac {

struct SummaryStatistics {
  long n = 0;  ///< the number of values (cells left empty by a run do not count)
  double mean = 0, sd = 0, min = 0, max = 0, q05 = 0, q50 = 0, q95 = 0;  ///< NaN where n is too small
};

/// Quantile p in [0, 1] of sorted values by linear interpolation between order statistics
/// (Hyndman & Fan type 7, numpy's default): x[h] with h = (n - 1) p. NaN if empty.
double quantile_of_sorted(const std::vector<double>& sorted, double p);

/// Mean, sample standard deviation (n - 1; NaN for n < 2), min, max and the 5, 50, 95 % quantiles.
SummaryStatistics summarize(std::vector<double> values);

struct Proportion {
  long successes = 0, trials = 0;
  double p = 0, lo = 0, hi = 0;  ///< estimate and Wilson interval; NaN when trials = 0
};

/// The Wilson score interval for successes out of trials at z (default: 95 %, z = 1.959964).
Proportion wilson_interval(long successes, long trials, double z = 1.959963984540054);

}  // namespace dfmrac
