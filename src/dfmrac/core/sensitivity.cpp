#include "dfmrac/sensitivity.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

#include "dfmrac/error.hpp"

namespace dfmrac {

namespace {

// The estimates over the base points `use` (indices into the complete ones): V, S_i, ST_i.
struct Estimate {
  double variance = 0.0;
  std::vector<double> first, total;
};

Estimate estimate(const std::vector<const double*>& groups, const std::vector<std::size_t>& use, int k) {
  Estimate e;
  const double n = static_cast<double>(use.size());
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t g : use)
    for (int c = 0; c < 2; ++c) sum += groups[g][c], sum2 += groups[g][c] * groups[g][c];
  const double mean = sum / (2.0 * n);
  e.variance = sum2 / (2.0 * n) - mean * mean;
  e.first.assign(static_cast<std::size_t>(k), NAN);
  e.total.assign(static_cast<std::size_t>(k), NAN);
  if (!(e.variance > 0.0)) return e;
  for (int i = 0; i < k; ++i) {
    double s = 0.0, t = 0.0;
    for (std::size_t g : use) {
      const double fa = groups[g][0], fb = groups[g][1], fab = groups[g][2 + i];
      s += fb * (fab - fa);
      t += (fa - fab) * (fa - fab);
    }
    e.first[static_cast<std::size_t>(i)] = s / n / e.variance;
    e.total[static_cast<std::size_t>(i)] = t / n / (2.0 * e.variance);
  }
  return e;
}

// The (1 - level) / 2 and (1 + level) / 2 quantiles of v (type 7).
std::pair<double, double> percentile_interval(std::vector<double> v, double level) {
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double h = p * static_cast<double>(v.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  return {q(0.5 * (1.0 - level)), q(0.5 * (1.0 + level))};
}

}  // namespace

SobolAnalysis sobol_indices(const std::vector<double>& f, int k, int resamples, std::uint64_t seed) {
  const std::size_t per = static_cast<std::size_t>(k) + 2;
  if (k < 1 || f.size() % per != 0)
    throw InputError("Sobol indices: " + std::to_string(f.size()) +
                     " values do not make base points of k + 2 = " + std::to_string(per) + " rows");
  if (resamples < 10) throw InputError("Sobol indices: need at least 10 resamples for the intervals");
  SobolAnalysis a;
  std::vector<const double*> groups;
  for (std::size_t g = 0; g * per < f.size(); ++g) {
    const double* v = f.data() + g * per;
    if (std::all_of(v, v + per, [](double x) { return std::isfinite(x); }))
      groups.push_back(v);
    else
      ++a.left_out;
  }
  a.base_points = static_cast<long>(groups.size());
  if (a.base_points < 2)
    throw InputError("Sobol indices: " + std::to_string(a.base_points) + " complete base points; need at least 2");
  std::vector<std::size_t> all(groups.size());
  for (std::size_t g = 0; g < all.size(); ++g) all[g] = g;
  const Estimate point = estimate(groups, all, k);
  a.variance = point.variance;
  // Resampled estimates: base points drawn with replacement (mt19937_64, seeded: the same bytes).
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> draw(0, groups.size() - 1);
  std::vector<std::vector<double>> first(static_cast<std::size_t>(k)), total(static_cast<std::size_t>(k));
  std::vector<std::size_t> use(groups.size());
  for (int b = 0; b < resamples; ++b) {
    for (auto& u : use) u = draw(rng);
    const Estimate e = estimate(groups, use, k);
    for (std::size_t i = 0; i < static_cast<std::size_t>(k); ++i)
      if (std::isfinite(e.first[i])) first[i].push_back(e.first[i]), total[i].push_back(e.total[i]);
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(k); ++i) {
    SobolIndex s;
    s.first = point.first[i], s.total = point.total[i];
    s.first_lo = s.first_hi = s.total_lo = s.total_hi = NAN;
    if (first[i].size() >= 2) {
      std::tie(s.first_lo, s.first_hi) = percentile_interval(first[i], a.level);
      std::tie(s.total_lo, s.total_hi) = percentile_interval(total[i], a.level);
      a.widest_half_width =
          std::max({a.widest_half_width, 0.5 * (s.first_hi - s.first_lo), 0.5 * (s.total_hi - s.total_lo)});
    }
    std::vector<std::string> why;
    if (s.first < 0.0) why.push_back("first order negative");
    if (s.first_lo <= 0.0 && s.first_hi >= 0.0) why.push_back("first-order interval holds 0");
    if (s.total < 0.0) why.push_back("total negative");
    if (s.total_lo <= 0.0 && s.total_hi >= 0.0) why.push_back("total interval holds 0");
    for (const auto& w : why) s.flag += (s.flag.empty() ? "" : "; ") + w;
    a.indices.push_back(s);
  }
  const double ratio = a.widest_half_width / 0.05;
  a.advised_base_points = static_cast<long>(std::ceil(static_cast<double>(a.base_points) * ratio * ratio));
  return a;
}

std::vector<MorrisEffect> morris_effects(const std::vector<double>& u, const std::vector<double>& f, int k) {
  const std::size_t kk = static_cast<std::size_t>(k), rows = f.size();
  if (k < 1 || u.size() != rows * kk || rows % (kk + 1) != 0)
    throw InputError("Morris effects: " + std::to_string(rows) + " rows do not make trajectories of k + 1 = " +
                     std::to_string(kk + 1) + " points of k coordinates");
  std::vector<std::vector<double>> ee(kk);
  for (std::size_t r = 0; r + 1 < rows; ++r) {
    if ((r + 1) % (kk + 1) == 0) continue;  // the last point of a trajectory: no step after it
    const double* x = u.data() + r * kk;
    const double* y = x + kk;
    for (std::size_t j = 0; j < kk; ++j)
      if (y[j] != x[j]) {
        if (std::isfinite(f[r]) && std::isfinite(f[r + 1])) ee[j].push_back((f[r + 1] - f[r]) / (y[j] - x[j]));
        break;
      }
  }
  std::vector<MorrisEffect> out(kk);
  for (std::size_t j = 0; j < kk; ++j) {
    MorrisEffect& m = out[j];
    m.effects = static_cast<long>(ee[j].size());
    if (ee[j].empty()) {
      m.mu_star = m.mu = m.sigma = NAN;
      continue;
    }
    double s = 0.0, a = 0.0;
    for (double e : ee[j]) s += e, a += std::abs(e);
    m.mu = s / static_cast<double>(m.effects);
    m.mu_star = a / static_cast<double>(m.effects);
    double v = 0.0;
    for (double e : ee[j]) v += (e - m.mu) * (e - m.mu);
    m.sigma = m.effects > 1 ? std::sqrt(v / static_cast<double>(m.effects - 1)) : NAN;
  }
  return out;
}

}  // namespace dfmrac
