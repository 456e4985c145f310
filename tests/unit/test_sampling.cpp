// Sampling designs and their statistics: the designs' defining properties (a Latin hypercube's
// strata, the Sobol sequence's dyadic points, seeded reproducibility), each quantile function
// against its CDF, the statistics against closed forms, and sampled studies end to end (rows are
// the design's samples, the statistics files agree with the rows, 1 and 2 threads give the same
// bytes, Theorem 1's rigorous bound holds over random designs it covers).
#include <gsl/gsl_cdf.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/sampling.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/statistics.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/workflows/study_detail.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

SamplingDesign design(SamplingDesign::Method m, long count, std::size_t dims, std::uint64_t seed = 7) {
  SamplingDesign d;
  d.method = m;
  d.count = count;
  d.seed = seed;
  for (std::size_t j = 0; j < dims; ++j) d.variables.push_back({"v" + std::to_string(j), Distribution{}});
  return d;
}

TEST(Sampling, LatinHypercubePutsOnePointInEveryStratumOfEveryCoordinate) {
  const long n = 97;
  const std::size_t k = 3;
  const std::vector<double> u = design(SamplingDesign::Method::kLatinHypercube, n, k).unit_points();
  for (std::size_t j = 0; j < k; ++j) {
    std::set<long> strata;
    for (long i = 0; i < n; ++i) {
      const double x = u[static_cast<std::size_t>(i) * k + j];
      ASSERT_GT(x, 0.0);
      ASSERT_LT(x, 1.0);
      strata.insert(static_cast<long>(std::floor(x * n)));
    }
    EXPECT_EQ(static_cast<long>(strata.size()), n) << "coordinate " << j;
  }
  // The coordinates are permuted independently: not the same order in two coordinates.
  EXPECT_NE(std::floor(u[0] * n), std::floor(u[1] * n));
}

// The defining properties hold for every seed, not one example (issue 37): each stratum exactly once
// per coordinate, for many seeds and sizes; the pairing of strata across coordinates uniform over
// all n! permutations (not, say, the cyclic ones only); the offsets within strata uncorrelated with
// the strata the shuffle chose.
TEST(Sampling, LatinHypercubeStrataHoldForEverySeedAndSize) {
  for (long n : {1L, 2L, 7L, 50L})
    for (std::uint64_t seed = 0; seed < 200; ++seed) {
      const std::size_t k = 3;
      const std::vector<double> u = design(SamplingDesign::Method::kLatinHypercube, n, k, seed).unit_points();
      for (std::size_t j = 0; j < k; ++j) {
        std::vector<int> used(static_cast<std::size_t>(n), 0);
        for (long i = 0; i < n; ++i) {
          const double x = u[static_cast<std::size_t>(i) * k + j];
          ASSERT_TRUE(x > 0.0 && x < 1.0) << x;
          ++used[static_cast<std::size_t>(std::floor(x * static_cast<double>(n)))];
        }
        for (int c : used) ASSERT_EQ(c, 1) << "n = " << n << ", seed " << seed << ", coordinate " << j;
      }
    }
}

TEST(Sampling, LatinHypercubePairingIsUniformOverPermutations) {
  // n = 3, k = 2: the stratum of coordinate 1 for the points in strata 0, 1, 2 of coordinate 0 is
  // one of the 3! = 6 permutations. Over 6,000 seeds each should come 1,000 times; chi-square with 5
  // degrees of freedom stays below 20.5 with probability 0.999 (a fixed set of seeds: the verdict is
  // deterministic, and a design that makes only the cyclic permutations scores about 3,000).
  const long n = 3;
  std::map<std::vector<int>, int> seen;
  const int seeds = 6000;
  for (int seed = 0; seed < seeds; ++seed) {
    const std::vector<double> u =
        design(SamplingDesign::Method::kLatinHypercube, n, 2, static_cast<std::uint64_t>(seed)).unit_points();
    std::vector<int> perm(3);
    for (long i = 0; i < n; ++i)
      perm[static_cast<std::size_t>(std::floor(u[static_cast<std::size_t>(i) * 2] * 3.0))] =
          static_cast<int>(std::floor(u[static_cast<std::size_t>(i) * 2 + 1] * 3.0));
    ++seen[perm];
  }
  ASSERT_EQ(seen.size(), 6u);
  double chi2 = 0.0;
  for (const auto& [perm, count] : seen) chi2 += std::pow(count - seeds / 6.0, 2) / (seeds / 6.0);
  EXPECT_LT(chi2, 20.5);
}

TEST(Sampling, LatinHypercubeOffsetsAreUncorrelatedWithTheStrata) {
  // v = n u - floor(n u) against the stratum floor(n u) / (n - 1), over 2,000 seeds of n = 4, k = 2:
  // 16,000 pairs, so a correlation of independent draws is below 0.04 except with probability 1e-6.
  const long n = 4;
  double sv = 0, ss = 0, svv = 0, sss = 0, svs = 0;
  long count = 0;
  for (std::uint64_t seed = 0; seed < 2000; ++seed) {
    const std::vector<double> u = design(SamplingDesign::Method::kLatinHypercube, n, 2, seed).unit_points();
    for (double x : u) {
      const double stratum = std::floor(x * n), v = x * n - stratum, st = stratum / (n - 1);
      sv += v, ss += st, svv += v * v, sss += st * st, svs += v * st, ++count;
    }
  }
  const double c = static_cast<double>(count);
  const double cov = svs / c - (sv / c) * (ss / c);
  const double corr = cov / std::sqrt((svv / c - std::pow(sv / c, 2)) * (sss / c - std::pow(ss / c, 2)));
  EXPECT_LT(std::fabs(corr), 0.04);
  EXPECT_NEAR(sv / c, 0.5, 0.01);  // the offsets are uniform within their strata
}

TEST(Sampling, SobolFirstPointsAreTheDyadicGridWithoutTheOrigin) {
  // Points 1..2^m - 1 of a Sobol sequence put, in each coordinate, exactly the values k / 2^m,
  // k = 1..2^m - 1; GSL starts at point 1 = (1/2, ..., 1/2).
  const long n = 15;
  const std::size_t k = 5;
  const std::vector<double> u = design(SamplingDesign::Method::kSobol, n, k).unit_points();
  EXPECT_EQ(u[0], 0.5);
  EXPECT_EQ(u[k], 0.75);  // the second point: (3/4, 1/4, ...)
  EXPECT_EQ(u[k + 1], 0.25);
  for (std::size_t j = 0; j < k; ++j) {
    std::set<double> seen;
    for (long i = 0; i < n; ++i) seen.insert(u[static_cast<std::size_t>(i) * k + j] * 16.0);
    ASSERT_EQ(static_cast<long>(seen.size()), n);
    EXPECT_EQ(*seen.begin(), 1.0);
    EXPECT_EQ(*seen.rbegin(), 15.0);
    for (double v : seen) EXPECT_EQ(v, std::floor(v));
  }
}

TEST(Sampling, MonteCarloIsSeededUniformAndIndependentOfOrder) {
  const long n = 20000;
  const std::vector<double> a = design(SamplingDesign::Method::kMonteCarlo, n, 2, 11).unit_points();
  const std::vector<double> b = design(SamplingDesign::Method::kMonteCarlo, n, 2, 11).unit_points();
  const std::vector<double> c = design(SamplingDesign::Method::kMonteCarlo, n, 2, 12).unit_points();
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // A shorter design is a prefix of a longer one with the same seed (a counter-based generator).
  const std::vector<double> head = design(SamplingDesign::Method::kMonteCarlo, 10, 2, 11).unit_points();
  EXPECT_TRUE(std::equal(head.begin(), head.end(), a.begin()));
  double mean = 0.0, below = 0.0;
  for (double x : a) {
    mean += x;
    below += x < 0.25;
  }
  mean /= static_cast<double>(a.size());
  below /= static_cast<double>(a.size());
  // Fixed seed, so not flaky; 4 standard errors: sqrt(1/12/40000) = 0.0014, sqrt(3/16/40000) = 0.0022.
  EXPECT_NEAR(mean, 0.5, 4 * 0.0014);
  EXPECT_NEAR(below, 0.25, 4 * 0.0022);
}

TEST(Sampling, QuantileFunctionsInvertTheirCdfs) {
  Distribution n;
  n.kind = Distribution::Kind::kNormal;
  n.mean = 2.0;
  n.sd = 0.5;
  EXPECT_NEAR(n.quantile(0.975), 2.0 + 0.5 * 1.959963984540054, 1e-12);
  EXPECT_NEAR(n.quantile(0.5), 2.0, 1e-15);

  Distribution ln;
  ln.kind = Distribution::Kind::kLognormal;
  ln.log_mean = std::log(3.0);
  ln.log_sd = 0.2;
  EXPECT_NEAR(ln.quantile(0.5), 3.0, 1e-12);  // the median is exp(log_mean)
  EXPECT_NEAR(std::log(ln.quantile(0.8413447460685429)), std::log(3.0) + 0.2, 1e-9);

  Distribution u;
  u.low = -1.0;
  u.high = 3.0;
  EXPECT_EQ(u.quantile(0.25), 0.0);

  // Truncated normal in the body and far in the upper tail: F(q(u)) = u, with q(u) in [low, high].
  Distribution t;
  t.kind = Distribution::Kind::kTruncatedNormal;
  t.mean = 1.0;
  t.sd = 2.0;
  for (auto [lo, hi] : {std::pair{0.0, 2.0}, std::pair{11.0, 13.0}}) {
    t.low = lo;
    t.high = hi;
    const double a = (lo - t.mean) / t.sd, b = (hi - t.mean) / t.sd;
    for (double p : {0.01, 0.3, 0.5, 0.9, 0.999}) {
      const double q = t.quantile(p);
      ASSERT_GE(q, lo);
      ASSERT_LE(q, hi);
      const double z = (q - t.mean) / t.sd;
      const double F =
          (gsl_cdf_ugaussian_Q(a) - gsl_cdf_ugaussian_Q(z)) / (gsl_cdf_ugaussian_Q(a) - gsl_cdf_ugaussian_Q(b));
      EXPECT_NEAR(F, p, 1e-9) << "[" << lo << ", " << hi << "] at " << p;
    }
  }
  // Symmetric truncation about the mean: the median is the mean.
  t.low = -3.0;
  t.high = 5.0;
  EXPECT_NEAR(t.quantile(0.5), 1.0, 1e-12);

  Distribution d;
  d.kind = Distribution::Kind::kDiscrete;
  d.values = {1.0, 2.0, 3.0};
  d.weights = {1.0, 0.0, 3.0};
  EXPECT_EQ(d.quantile(0.2499), 1.0);
  EXPECT_EQ(d.quantile(0.2501), 3.0);
  EXPECT_EQ(d.quantile(0.9999), 3.0);
}

TEST(Sampling, BadParametersAreRefusedByName) {
  auto refused = [](const Distribution& d, const std::string& needle) {
    try {
      d.validate("variable[3]");
    } catch (const InputError& e) {
      return std::string(e.what()).find(needle) != std::string::npos;
    }
    return false;
  };
  Distribution u;
  u.low = 1.0;
  u.high = 1.0;
  EXPECT_TRUE(refused(u, "variable[3]: uniform needs low < high"));
  Distribution n;
  n.kind = Distribution::Kind::kNormal;
  n.sd = 0.0;
  EXPECT_TRUE(refused(n, "variable[3].sd = 0"));
  Distribution t;
  t.kind = Distribution::Kind::kTruncatedNormal;
  t.low = 40.0;
  t.high = 41.0;
  EXPECT_TRUE(refused(t, "holds probability"));
  Distribution d;
  d.kind = Distribution::Kind::kDiscrete;
  d.values = {1.0, 2.0};
  d.weights = {1.0};
  EXPECT_TRUE(refused(d, "variable[3].weights: 1 weights for 2 values"));
  d.weights = {0.0, 0.0};
  EXPECT_TRUE(refused(d, "positive sum"));
  SamplingDesign big = design(SamplingDesign::Method::kSobol, 10, 41);
  EXPECT_THROW(big.validate("sampling"), InputError);
}

TEST(Statistics, QuantilesMomentsAndWilsonIntervalsMatchClosedForms) {
  const SummaryStatistics s = summarize({5.0, 1.0, 4.0, 2.0, 3.0});
  EXPECT_EQ(s.n, 5);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(2.5));
  EXPECT_DOUBLE_EQ(s.q05, 1.2);  // h = 4 * 0.05 = 0.2
  EXPECT_DOUBLE_EQ(s.q50, 3.0);
  EXPECT_DOUBLE_EQ(s.q95, 4.8);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 5.0);
  const SummaryStatistics one = summarize({7.0});
  EXPECT_TRUE(std::isnan(one.sd));
  EXPECT_EQ(one.q95, 7.0);
  EXPECT_TRUE(std::isnan(summarize({}).mean));

  // 0 of n: [0, z^2 / (n + z^2)]; 5 of 10: symmetric about 1/2 (published: 0.2366, 0.7634).
  const double z2 = 1.959963984540054 * 1.959963984540054;
  const Proportion none = wilson_interval(0, 10);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, z2 / (10.0 + z2), 1e-15);
  const Proportion half = wilson_interval(5, 10);
  EXPECT_NEAR(half.lo, 0.236593, 1e-6);
  EXPECT_NEAR(half.hi, 0.763407, 1e-6);
  const Proportion all = wilson_interval(10, 10);
  EXPECT_EQ(all.hi, 1.0);
  EXPECT_NEAR(all.lo, 1.0 - z2 / (10.0 + z2), 1e-15);
  EXPECT_TRUE(std::isnan(wilson_interval(0, 0).p));
}

// ---- Sampled studies end to end ----

const test::TempDir g_folder("sampling_tests");
using test::slurp;

std::string write(const std::string& name, const std::string& text) {
  const std::string p = (g_folder.path() / name).string();
  std::ofstream(p) << text;
  return p;
}

const std::string kScenario = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";

std::string sim_study(const std::string& method, long count, const std::string& extra = "") {
  return "[study]\nkind = \"simulation\"\nscenario = \"" + kScenario +
         "\"\nset = [\"run.duration_s=3.0\", \"run.tail_start_s=1.5\"]\n"
         "outputs = [\"max_e_tail\", \"rigorous_e_bound\", \"max_e\", \"max_abs_e_1\"]\n"
         "[sampling]\nmethod = \"" +
         method + "\"\ncount = " + std::to_string(count) + "\n" + extra +
         "[[variable]]\nname = \"gamma2\"\ndistribution = \"lognormal\"\nlog_mean = 5.3\nlog_sd = 0.5\n"
         "[[variable]]\nname = \"tau_s\"\ndistribution = \"discrete\"\nvalues = [0.002, 0.005, 0.01]\n"
         "[[variable]]\nname = \"uncertainty.signal.amplitude\"\ndistribution = \"uniform\"\nlow = 0.5\nhigh = 1.5\n";
}

std::vector<std::vector<std::string>> rows_of(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream is(csv);
  std::string line;
  while (std::getline(is, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

// A sample that was never simulated (its scenario refused: gamma2 <= 0) is not a trial of an event
// about the runs (issue 37): their trials are the simulated samples, and only "evaluated" counts it.
TEST(SampledStudy, ASampleNeverSimulatedIsNotAFailedTrial) {
  const std::string body = "[study]\nkind = \"simulation\"\nscenario = \"" + kScenario +
                           "\"\nset = [\"run.duration_s=2.0\"]\noutputs = [\"max_e_tail\"]\n[sampling]\nmethod = "
                           "\"latin_hypercube\"\ncount = 20\n"
                           "seed = 3\nat_most = { max_e_tail = 1.0 }\n[[variable]]\nname = \"gamma2\"\ndistribution = "
                           "\"uniform\"\nlow = -100.0\nhigh = 300.0\n";
  const StudySpec spec = load_study(write("never.toml", body));
  const std::string out = (g_folder.path() / "never.csv").string();
  StudyRunOptions o;
  o.progress = false;
  run_study(spec, out, o);
  long runs = 0, refused = 0;
  const auto rows = rows_of(slurp(out));
  for (std::size_t i = 1; i < rows.size(); ++i)
    (rows[i].back() == "completed" || rows[i].back() == "diverged" ? runs : refused) += 1;
  ASSERT_GT(refused, 0);  // a quarter of the strata have gamma2 <= 0
  ASSERT_GT(runs, 0);
  std::map<std::string, std::vector<std::string>> events;
  for (const auto& r : rows_of(slurp((g_folder.path() / "never.probabilities.csv").string()))) events[r[0]] = r;
  EXPECT_EQ(events.at("evaluated")[1], "20");
  EXPECT_EQ(events.at("evaluated")[2], std::to_string(runs));
  EXPECT_EQ(events.at("completed")[1], std::to_string(runs));
  EXPECT_EQ(events.at("max_e_tail<=1")[1], std::to_string(runs));
  EXPECT_EQ(events.at("max_e_tail<=1")[2], std::to_string(runs));  // every run tracks within 1
}

TEST(SampledStudy, RowsAreTheSamplesAndTheRigorousBoundHoldsWhereTheoremOneCovers) {
  const std::string path =
      write("lhs.toml", sim_study("latin_hypercube", 24, "seed = 5\nat_most = { max_e_tail = 0.05, max_e = 2.0 }\n"));
  const StudySpec spec = load_study(path);
  ASSERT_EQ(spec.points(), 24);
  const std::vector<std::vector<double>> values = spec.sampling->values();
  const std::string out = (g_folder.path() / "lhs.csv").string(), out2 = (g_folder.path() / "lhs2.csv").string();
  StudyRunOptions o;
  o.progress = false;
  o.threads = 1;
  run_study(spec, out, o);
  o.threads = 2;
  run_study(spec, out2, o);
  EXPECT_EQ(slurp(out), slurp(out2));
  EXPECT_EQ(slurp((g_folder.path() / "lhs.stats.csv").string()), slurp((g_folder.path() / "lhs2.stats.csv").string()));

  const auto rows = rows_of(slurp(out));
  ASSERT_EQ(rows.size(), 25u);
  EXPECT_EQ(rows[0][0], "index");
  EXPECT_EQ(rows[0][3], "uncertainty.signal.amplitude");
  double sum_tail = 0.0;
  long within = 0;
  for (long i = 0; i < 24; ++i) {
    const auto& r = rows[static_cast<std::size_t>(i) + 1];
    EXPECT_EQ(r[0], std::to_string(i));
    for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(std::stod(r[j + 1]), values[j][static_cast<std::size_t>(i)]);
    ASSERT_EQ(r[8], "completed");
    EXPECT_EQ(r[6], r[7]);  // one state: max |e_1| is max |e|
    sum_tail += std::stod(r[4]);
    within += std::stod(r[4]) <= std::stod(r[5]);
  }
  EXPECT_EQ(within, 24);  // Theorem 1 covers every sample (lambda = 1, no limits): the bound holds

  // The statistics file agrees with the rows; the probabilities count what the rows show.
  const auto stats = rows_of(slurp((g_folder.path() / "lhs.stats.csv").string()));
  ASSERT_EQ(stats[4][0], "max_e_tail");
  EXPECT_EQ(stats[4][1], "24");
  EXPECT_NEAR(std::stod(stats[4][3]), sum_tail / 24.0, 1e-12 * sum_tail);
  const std::string prob = slurp((g_folder.path() / "lhs.probabilities.csv").string());
  EXPECT_NE(prob.find("\ncompleted,24,24,1,"), std::string::npos) << prob;
  EXPECT_NE(prob.find("\nwithin_rigorous_bound,24,24,1,"), std::string::npos) << prob;
  EXPECT_NE(prob.find("\nmax_e_tail<=0.05,24,"), std::string::npos) << prob;
  EXPECT_NE(prob.find("\nmax_e<=2,24,24,"), std::string::npos) << prob;
  EXPECT_NE(prob.find("\nall_at_most,24,"), std::string::npos) << prob;
}

// A run Theorem 1 covers that diverges (here: stopped by a divergence limit below its own
// transient) fails within_rigorous_bound: it is a violation, not a sample to drop.
TEST(SampledStudy, ADivergedRunTheTheoremCoversFailsTheBoundEvent) {
  const std::string path = write("div.toml", sim_study("monte_carlo", 6, "seed = 2\n"));
  std::string text = slurp(path);
  text.replace(text.find("run.duration_s=3.0"), 18, "run.divergence_limit=0.05");
  const StudySpec spec = load_study(write("div.toml", text));
  const std::string out = (g_folder.path() / "div.csv").string();
  StudyRunOptions o;
  o.progress = false;
  run_study(spec, out, o);
  const std::string csv = slurp(out), prob = slurp((g_folder.path() / "div.probabilities.csv").string());
  EXPECT_EQ(rows_of(csv)[1].back(), "diverged");
  EXPECT_NE(prob.find("\ncompleted,6,0,0,"), std::string::npos) << prob;
  EXPECT_NE(prob.find("\nwithin_rigorous_bound,6,0,0,"), std::string::npos) << prob;
}

// max_abs_e_<i> is state i's own peak error: on the two states of VI.B, each equals the
// simulator's per-state metric, and they differ.
TEST(SampledStudy, PerStateErrorsAreEachStatesOwn) {
  const std::string vib = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_b.toml";
  const std::string path =
      write("vib.toml", "[study]\nkind = \"simulation\"\nscenario = \"" + vib +
                            "\"\nset = [\"run.duration_s=4.0\"]\noutputs = [\"max_abs_e_1\", \"max_abs_e_2\"]\n"
                            "[sampling]\nmethod = \"sobol\"\ncount = 2\n"
                            "[[variable]]\nname = \"gamma2\"\ndistribution = \"uniform\"\nlow = 50.0\nhigh = 150.0\n");
  const StudySpec spec = load_study(path);
  const std::vector<std::string> row = evaluate_point(spec, spec.point(0));
  const SimulationResult r = simulate(load_scenario(vib, {"run.duration_s=4.0", "law.dfmrac.gamma2=100"}));
  ASSERT_EQ(spec.point(0)[0], 100.0);  // the first Sobol point is the middle of the range
  ASSERT_EQ(r.metrics.max_abs_e.size(), 2);
  EXPECT_EQ(std::stod(row[0]), r.metrics.max_abs_e(0));
  EXPECT_EQ(std::stod(row[1]), r.metrics.max_abs_e(1));
  EXPECT_NE(row[0], row[1]);
}

// The step-response outputs are the simulator's figures of merit, state by state; a state the
// command does not move (x2 of the second-order plant) has an empty cell.
TEST(SampledStudy, StepResponseOutputsAreTheSimulatorsFigures) {
  const std::string so = std::string(DFMRAC_SOURCE_DIR) + "/tests/data/step/second_order.toml";
  const std::string path = write(
      "so.toml", "[study]\nkind = \"simulation\"\nscenario = \"" + so +
                     "\"\noutputs = [\"step_overshoot_pct_1\", \"step_rise_time_s_1\", \"step_settling_time_s_1\", "
                     "\"step_peak_time_s_1\", \"step_overshoot_pct_2\"]\n"
                     "[sampling]\nmethod = \"sobol\"\ncount = 2\n"
                     "[[variable]]\nname = \"run.step_band\"\ndistribution = \"uniform\"\nlow = 0.01\nhigh = 0.05\n");
  const StudySpec spec = load_study(path);
  const std::vector<std::string> row = evaluate_point(spec, spec.point(0));
  const Metrics m = simulate(load_scenario(so, {"run.step_band=0.03"})).metrics;
  ASSERT_EQ(spec.point(0)[0], 0.03);
  EXPECT_EQ(std::stod(row[0]), m.step_overshoot_pct(0));
  EXPECT_EQ(std::stod(row[1]), m.step_rise_time_s(0));
  EXPECT_EQ(std::stod(row[2]), m.step_settling_time_s(0));
  EXPECT_EQ(std::stod(row[3]), m.step_peak_time_s(0));
  EXPECT_EQ(row[4], "");
}

TEST(SampledStudy, ADifferentSeedRefusesToResumeAndBadTablesAreRefusedByName) {
  const std::string out = (g_folder.path() / "mc.csv").string();
  const StudySpec a = load_study(write("mc.toml", sim_study("monte_carlo", 3, "seed = 1\n")));
  std::string header;
  for (const auto& h : a.header()) header += (header.empty() ? "" : ",") + h;
  const std::string started = stream_head(study_fingerprint(a)) + header + "\n";  // a stream with no rows yet
  StudyRunOptions o;
  o.progress = false;
  o.resume = true;
  std::ofstream(out + ".partial") << started;
  EXPECT_EQ(run_study(a, out, o), 3);  // the same study continues
  std::ofstream(out + ".partial") << started;
  const StudySpec b = load_study(write("mc.toml", sim_study("monte_carlo", 3, "seed = 2\n")));
  try {
    run_study(b, out, o);
    ADD_FAILURE() << "a resume with another seed was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("changed"), std::string::npos) << e.what();
  }
  fs::remove(out + ".partial");

  auto refused = [&](const std::string& text, const std::string& needle) {
    try {
      (void)load_study(write("bad.toml", text));
    } catch (const InputError& e) {
      if (std::string(e.what()).find(needle) != std::string::npos) return true;
      ADD_FAILURE() << e.what();
      return false;
    }
    return false;
  };
  EXPECT_TRUE(refused(sim_study("sobol", 4, "seed = 3\n"), "sampling.seed: the Sobol sequence"));
  EXPECT_TRUE(refused(sim_study("grid", 4), "sampling.method = \"grid\": unknown method"));
  EXPECT_TRUE(refused(sim_study("sobol", 4, "at_most = { rms_e = 1.0 }\n"),
                      "sampling.at_most.rms_e: 'rms_e' is not an output"));
  EXPECT_TRUE(refused(sim_study("sobol", 4, "at_most = { max_e = \"low\" }\n"),
                      "sampling.at_most.max_e: need a finite number"));
  std::string two_states = sim_study("sobol", 4);
  two_states.replace(two_states.find("max_abs_e_1"), 11, "max_abs_e_2");
  EXPECT_TRUE(refused(two_states, "'max_abs_e_2': the scenario has 1 states"));
  EXPECT_TRUE(refused(sim_study("sobol", 0), "sampling.count = 0"));
  EXPECT_TRUE(refused(sim_study("sobol", 4) + "[[axis]]\nname = \"gamma2\"\nvalues = [1.0]\n", "not both"));
  EXPECT_TRUE(refused(
      sim_study("sobol", 4) + "[[variable]]\nname = \"gamma2\"\ndistribution = \"normal\"\nmean = 1.0\nsd = 1.0\n",
      "variable given twice"));
  EXPECT_TRUE(refused(
      sim_study("sobol", 4) +
          "[[variable]]\nname = \"law.dfmrac.omega1\"\ndistribution = \"normal\"\nmean = 0.5\nsd = 0.1\nlow = 0.0\n",
      "variable[4]"));
  EXPECT_TRUE(
      refused(sim_study("sobol", 4) + "[[variable]]\nname = \"Lp\"\ndistribution = \"uniform\"\nlow = 0\nhigh = 1\n",
              "variable[4].name = \"Lp\""));
}

}  // namespace
}  // namespace dfmrac
