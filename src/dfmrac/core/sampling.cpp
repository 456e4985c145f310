#include "dfmrac/sampling.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_qrng.h>
#include <gsl/gsl_version.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {

namespace {

// splitmix64's finaliser on (seed, stream, index): a counter-based generator, so every draw is a
// pure function of its position (no state shared between threads).
std::uint64_t mix(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + stream * 0xD1B54A32D192ED03ULL + index + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Uniform in the open interval (0, 1): the midpoints of 2^53 equal cells.
double open_uniform(std::uint64_t bits) { return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53; }

constexpr std::uint64_t kStreamMonteCarlo = 1, kStreamPermutation = 2, kStreamJitter = 3, kStreamMorris = 4;

std::vector<double> monte_carlo(long n, std::size_t k, std::uint64_t seed) {
  std::vector<double> u(static_cast<std::size_t>(n) * k);
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = open_uniform(mix(seed, kStreamMonteCarlo, i));
  return u;
}

std::vector<double> latin_hypercube(long n, std::size_t k, std::uint64_t seed) {
  const auto count = static_cast<std::size_t>(n);
  std::vector<double> u(count * k);
  std::vector<std::size_t> perm(count);
  for (std::size_t j = 0; j < k; ++j) {
    std::iota(perm.begin(), perm.end(), std::size_t{0});
    // Fisher-Yates with our own draws (std::shuffle's order is not specified by the standard).
    for (std::size_t i = count; i-- > 1;) {
      const std::uint64_t draw = mix(seed, kStreamPermutation, j * count + i);
      std::swap(perm[i], perm[static_cast<std::size_t>(draw % (i + 1))]);  // bias < 1e-12 for n <= 1e7
    }
    for (std::size_t i = 0; i < count; ++i) {
      const double jitter = open_uniform(mix(seed, kStreamJitter, i * k + j));
      u[i * k + j] = (static_cast<double>(perm[i]) + jitter) / static_cast<double>(count);
    }
  }
  return u;
}

std::vector<double> sobol(long n, std::size_t k) {
  std::unique_ptr<gsl_qrng, void (*)(gsl_qrng*)> q(gsl_qrng_alloc(gsl_qrng_sobol, static_cast<unsigned>(k)),
                                                   gsl_qrng_free);
  if (!q) throw std::bad_alloc();
  std::vector<double> u(static_cast<std::size_t>(n) * k);
  for (long i = 0; i < n; ++i) gsl_qrng_get(q.get(), u.data() + static_cast<std::size_t>(i) * k);
  return u;
}

// Saltelli's design: per base point of the 2k-dimensional Sobol sequence, A, B and A with
// coordinate j from B (j = 0..k-1), k + 2 rows.
std::vector<double> saltelli(long n, std::size_t k) {
  const std::vector<double> q = sobol(n, 2 * k);
  std::vector<double> u;
  u.reserve(static_cast<std::size_t>(n) * (k + 2) * k);
  for (long i = 0; i < n; ++i) {
    const double* a = q.data() + static_cast<std::size_t>(i) * 2 * k;
    const double* b = a + k;
    u.insert(u.end(), a, a + k);
    u.insert(u.end(), b, b + k);
    for (std::size_t j = 0; j < k; ++j) {
      u.insert(u.end(), a, a + k);
      u[u.size() - k + j] = b[j];
    }
  }
  return u;
}

// Morris trajectories on the levels (l + 1/2)/4: a seeded start level per coordinate and a seeded
// order of the coordinates; each step moves one coordinate by 1/2 (up from the lower two levels).
std::vector<double> morris(long n, std::size_t k, std::uint64_t seed) {
  constexpr int kLevels = 4;
  std::vector<double> u;
  u.reserve(static_cast<std::size_t>(n) * (k + 1) * k);
  std::vector<std::size_t> order(k);
  for (long t = 0; t < n; ++t) {
    const std::uint64_t base = static_cast<std::uint64_t>(t) * (2 * k + 1);
    std::vector<double> x(k);
    for (std::size_t j = 0; j < k; ++j)
      x[j] = (static_cast<double>(mix(seed, kStreamMorris, base + j) % kLevels) + 0.5) / kLevels;
    std::iota(order.begin(), order.end(), std::size_t{0});
    for (std::size_t i = k; i-- > 1;)
      std::swap(order[i], order[static_cast<std::size_t>(mix(seed, kStreamMorris, base + k + i) % (i + 1))]);
    u.insert(u.end(), x.begin(), x.end());
    for (std::size_t j : order) {
      x[j] += x[j] < 0.5 ? 0.5 : -0.5;
      u.insert(u.end(), x.begin(), x.end());
    }
  }
  return u;
}

// The quantile of N(0, 1) truncated to [a, b], computed in the tail where it is accurate.
double truncated_standard_normal(double u, double a, double b) {
  double z;
  if (a > 0.0) {  // both bounds in the upper tail: work with Q = 1 - Phi
    const double qa = gsl_cdf_ugaussian_Q(a), qb = gsl_cdf_ugaussian_Q(b);
    z = gsl_cdf_ugaussian_Qinv(qa - u * (qa - qb));
  } else {
    const double pa = gsl_cdf_ugaussian_P(a), pb = gsl_cdf_ugaussian_P(b);
    z = gsl_cdf_ugaussian_Pinv(pa + u * (pb - pa));
  }
  return std::clamp(z, a, b);  // rounding may step a hair outside
}

// The probability N(0, 1) gives [a, b] (in the tail where it does not cancel).
double standard_normal_mass(double a, double b) {
  return a > 0.0 ? gsl_cdf_ugaussian_Q(a) - gsl_cdf_ugaussian_Q(b) : gsl_cdf_ugaussian_P(b) - gsl_cdf_ugaussian_P(a);
}

}  // namespace

std::string sampling_library_version() { return std::string("GSL ") + gsl_version; }

double Distribution::quantile(double u) const {
  switch (kind) {
    case Kind::kUniform:
      return low + u * (high - low);
    case Kind::kNormal:
      return mean + sd * gsl_cdf_ugaussian_Pinv(u);
    case Kind::kLognormal:
      return gsl_cdf_lognormal_Pinv(u, log_mean, log_sd);
    case Kind::kTruncatedNormal:
      return std::clamp(mean + sd * truncated_standard_normal(u, (low - mean) / sd, (high - mean) / sd), low, high);
    case Kind::kDiscrete: {
      // The first value whose cumulative weight exceeds u times the total.
      const double total = std::accumulate(weights.begin(), weights.end(), 0.0);
      double cumulative = 0.0;
      for (std::size_t i = 0; i < values.size(); ++i) {
        cumulative += weights[i];
        if (u * total < cumulative) return values[i];
      }
      return values.back();
    }
  }
  return NAN;
}

void Distribution::validate(const std::string& key) const {
  auto finite = [&](double v, const char* name) {
    if (!std::isfinite(v)) throw InputError(key + "." + name + " = " + format_number(v) + ": need a finite number");
  };
  switch (kind) {
    case Kind::kUniform:
      finite(low, "low");
      finite(high, "high");
      if (!(low < high))
        throw InputError(key + ": uniform needs low < high (low = " + format_number(low) +
                         ", high = " + format_number(high) + ")");
      break;
    case Kind::kNormal:
      finite(mean, "mean");
      finite(sd, "sd");
      if (!(sd > 0.0)) throw InputError(key + ".sd = " + format_number(sd) + ": need sd > 0");
      break;
    case Kind::kLognormal:
      finite(log_mean, "log_mean");
      finite(log_sd, "log_sd");
      if (!(log_sd > 0.0)) throw InputError(key + ".log_sd = " + format_number(log_sd) + ": need log_sd > 0");
      break;
    case Kind::kTruncatedNormal: {
      finite(mean, "mean");
      finite(sd, "sd");
      finite(low, "low");
      finite(high, "high");
      if (!(sd > 0.0)) throw InputError(key + ".sd = " + format_number(sd) + ": need sd > 0");
      if (!(low < high))
        throw InputError(key + ": truncated_normal needs low < high (low = " + format_number(low) +
                         ", high = " + format_number(high) + ")");
      const double mass = standard_normal_mass((low - mean) / sd, (high - mean) / sd);
      if (!(mass > 1e-12))
        throw InputError(key + ": [low, high] = [" + format_number(low) + ", " + format_number(high) +
                         "] holds probability " + format_number(mass) +
                         " of N(mean, sd^2); need > 1e-12 (move the bounds towards the mean)");
      break;
    }
    case Kind::kDiscrete: {
      if (values.empty()) throw InputError(key + ".values: need at least one value");
      for (double v : values) finite(v, "values");
      if (weights.size() != values.size())
        throw InputError(key + ".weights: " + std::to_string(weights.size()) + " weights for " +
                         std::to_string(values.size()) + " values; need one per value");
      double total = 0.0;
      for (double w : weights) {
        if (!(w >= 0.0) || !std::isfinite(w))
          throw InputError(key + ".weights contains " + format_number(w) + ": need finite weights >= 0");
        total += w;
      }
      if (!(total > 0.0) || !std::isfinite(total)) throw InputError(key + ".weights: need a finite, positive sum");
      break;
    }
  }
}

Distribution::Kind Distribution::kind_from_string(const std::string& name, const std::string& key) {
  if (name == "uniform") return Kind::kUniform;
  if (name == "normal") return Kind::kNormal;
  if (name == "lognormal") return Kind::kLognormal;
  if (name == "truncated_normal") return Kind::kTruncatedNormal;
  if (name == "discrete") return Kind::kDiscrete;
  throw InputError(key + " = \"" + name +
                   "\": unknown distribution (allowed: uniform, normal, lognormal, truncated_normal, discrete)");
}

const char* Distribution::kind_name(Kind k) {
  switch (k) {
    case Kind::kUniform:
      return "uniform";
    case Kind::kNormal:
      return "normal";
    case Kind::kLognormal:
      return "lognormal";
    case Kind::kTruncatedNormal:
      return "truncated_normal";
    case Kind::kDiscrete:
      return "discrete";
  }
  return "?";
}

std::vector<double> SamplingDesign::unit_points() const {
  const std::size_t k = variables.size();
  switch (method) {
    case Method::kMonteCarlo:
      return monte_carlo(count, k, seed);
    case Method::kLatinHypercube:
      return latin_hypercube(count, k, seed);
    case Method::kSobol:
      return sobol(count, k);
    case Method::kSaltelli:
      return saltelli(count, k);
    case Method::kMorris:
      return morris(count, k, seed);
  }
  return {};
}

long SamplingDesign::rows() const {
  const long k = static_cast<long>(variables.size());
  return method == Method::kSaltelli ? count * (k + 2) : method == Method::kMorris ? count * (k + 1) : count;
}

std::vector<std::vector<double>> SamplingDesign::values() const {
  const std::vector<double> u = unit_points();
  const std::size_t k = variables.size();
  std::vector<std::vector<double>> out(k, std::vector<double>(static_cast<std::size_t>(rows())));
  for (std::size_t i = 0; i < static_cast<std::size_t>(rows()); ++i)
    for (std::size_t j = 0; j < k; ++j) out[j][i] = variables[j].distribution.quantile(u[i * k + j]);
  return out;
}

void SamplingDesign::validate(const std::string& key) const {
  if (count < 1 || count > kMaxCount)
    throw InputError(key + ".count = " + std::to_string(count) + ": need 1 <= count <= " + std::to_string(kMaxCount));
  if (variables.empty()) throw InputError(key + ": a sampling study needs at least one [[variable]]");
  if (method == Method::kSobol && variables.size() > gsl_qrng_sobol->max_dimension)
    throw InputError(key + ".method = \"sobol\": " + std::to_string(variables.size()) +
                     " variables; GSL's Sobol generator takes at most " +
                     std::to_string(gsl_qrng_sobol->max_dimension));
  if (method == Method::kSaltelli && 2 * variables.size() > gsl_qrng_sobol->max_dimension)
    throw InputError(key + ".method = \"saltelli\": " + std::to_string(variables.size()) +
                     " variables; its 2k-dimensional Sobol sequence takes at most " +
                     std::to_string(gsl_qrng_sobol->max_dimension / 2));
  const long per = rows() / count;  // rows per count: 1, k + 2 or k + 1
  if (count > kMaxCount / per)
    throw InputError(key + ".count = " + std::to_string(count) + ": " + method_name(method) + " makes " +
                     std::to_string(per) + " rows per count, more than " + std::to_string(kMaxCount) + " rows");
  if (count * per > kMaxValues / static_cast<long>(variables.size()))
    throw InputError(key + ".count = " + std::to_string(count) + ": " + std::to_string(count * per) +
                     " rows times the " + std::to_string(variables.size()) + " variables exceeds " +
                     std::to_string(kMaxValues));
  for (std::size_t j = 0; j < variables.size(); ++j) variables[j].distribution.validate(element_key("variable", j));
}

SamplingDesign::Method SamplingDesign::method_from_string(const std::string& name, const std::string& key) {
  if (name == "monte_carlo") return Method::kMonteCarlo;
  if (name == "latin_hypercube") return Method::kLatinHypercube;
  if (name == "sobol") return Method::kSobol;
  if (name == "saltelli") return Method::kSaltelli;
  if (name == "morris") return Method::kMorris;
  throw InputError(key + " = \"" + name +
                   "\": unknown method (allowed: monte_carlo, latin_hypercube, sobol, saltelli, morris)");
}

const char* SamplingDesign::method_name(Method m) {
  switch (m) {
    case Method::kMonteCarlo:
      return "monte_carlo";
    case Method::kLatinHypercube:
      return "latin_hypercube";
    case Method::kSobol:
      return "sobol";
    case Method::kSaltelli:
      return "saltelli";
    case Method::kMorris:
      return "morris";
  }
  return "?";
}

}  // namespace dfmrac
