#include "dfmrac/statistics.hpp"

#include <algorithm>
#include <cmath>

namespace dfmrac {

double quantile_of_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return NAN;
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

SummaryStatistics summarize(std::vector<double> values) {
  SummaryStatistics s;
  s.n = static_cast<long>(values.size());
  if (values.empty()) {
    s.mean = s.sd = s.min = s.max = s.q05 = s.q50 = s.q95 = NAN;
    return s;
  }
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(s.n);
  double ss = 0.0;  // two passes: no cancellation for values far from 0
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / static_cast<double>(s.n - 1)) : NAN;
  s.min = values.front();
  s.max = values.back();
  s.q05 = quantile_of_sorted(values, 0.05);
  s.q50 = quantile_of_sorted(values, 0.50);
  s.q95 = quantile_of_sorted(values, 0.95);
  return s;
}

Proportion wilson_interval(long successes, long trials, double z) {
  Proportion r;
  r.successes = successes;
  r.trials = trials;
  if (trials <= 0) {
    r.p = r.lo = r.hi = NAN;
    return r;
  }
  const double n = static_cast<double>(trials), p = static_cast<double>(successes) / n, z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z / (1.0 + z2 / n) * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  r.p = p;
  // The ends are exactly 0 at no successes and 1 at all; rounding would leave them a hair inside.
  r.lo = successes == 0 ? 0.0 : std::max(0.0, centre - half);
  r.hi = successes == trials ? 1.0 : std::min(1.0, centre + half);
  return r;
}

}  // namespace dfmrac
