// When a bound is reported (docs/theory.md section 8): for every assumption of Theorems 1 and 4
// that is checked per input channel, the bound is withdrawn when that channel alone breaks it, for
// each channel of plants with m = 2 and 3 inputs (a check that looked at channel 0 only, or at
// "every channel broken", would pass single-input tests).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"

namespace dfmrac {
namespace {

// n = m decoupled first-order loops, sigma = x, a square-wave W = 0.5 I, the VI.A law; the reference
// has one signal per input.
std::string plant_text(int m) {
  auto diag = [&](double v) {
    std::string s = "[";
    for (int i = 0; i < m; ++i) {
      s += i ? ", [" : "[";
      for (int j = 0; j < m; ++j) s += (j ? ", " : "") + std::to_string(i == j ? v : 0.0);
      s += "]";
    }
    return s + "]";
  };
  std::string signals = "[";
  for (int i = 0; i < m; ++i)
    signals += std::string(i ? ", " : "") + "{kind = \"square\", amplitude = 1.0, period_s = 10.0}";
  signals += "]";
  return "[plant]\nA = " + diag(-1.0) + "\nB = " + diag(1.0) +
         "\n[uncertainty]\nbasis = \"linear\"\nweights = " + diag(0.5) +
         "\nsignal = {kind = \"square\", amplitude = 1.0, period_s = 5.0}\n[reference]\nAm = " + diag(-2.0) +
         "\nBm = " + diag(2.0) + "\nsignals = " + signals + "\n[law]\nkind = \"dfmrac\"\nQ = " + diag(2.0) +
         "\n[law.dfmrac]\nomega1 = 0.5\ngamma2 = 200.0\ntau_s = 0.01\n[run]\nduration_s = 2.0\nstep_s = 1e-3\n";
}

// A vector of m entries, `base` everywhere but `value` at channel k.
std::string one_channel(int m, int k, const std::string& base, const std::string& value) {
  std::string s = "[";
  for (int i = 0; i < m; ++i) s += std::string(i ? ", " : "") + (i == k ? value : base);
  return s + "]";
}

// The actuator table with channel k given `fields` and the others plain.
std::string actuators(int m, int k, const std::string& fields) {
  std::string s = "actuators.channels=[";
  for (int i = 0; i < m; ++i) s += std::string(i ? ", " : "") + (i == k ? "{" + fields + "}" : "{}");
  return s + "]";
}

BoundReport report(int m, const std::vector<std::string>& sets) {
  return bound_report(parse_scenario(plant_text(m), "<plant m=" + std::to_string(m) + ">", sets));
}

void expect_withdrawn(int m, int k, const std::vector<std::string>& sets, const std::string& words) {
  const BoundReport b = report(m, sets);
  EXPECT_FALSE(b.applicable) << "m = " << m << ", channel " << k + 1 << ": " << sets.back();
  EXPECT_NE(b.reason.find(words), std::string::npos) << b.reason;
}

TEST(Applicability, EachChannelAloneBreakingTheorem1WithdrawsTheBound) {
  for (int m : {2, 3}) {
    ASSERT_TRUE(report(m, {}).applicable) << "the base plant with m = " << m << " is covered";
    for (int k = 0; k < m; ++k) {
      expect_withdrawn(m, k, {"plant.lambda=" + one_channel(m, k, "1.0", "0.5")}, "plant.lambda is not 1");
      expect_withdrawn(m, k, {"law.dfmrac.gamma2=" + one_channel(m, k, "200.0", "300.0")}, "gamma2 is not a scalar");
      expect_withdrawn(m, k, {"plant.d0=" + one_channel(m, k, "0.0", "0.1")}, "plant.d0");
      const std::string key = element_key("actuators.channels", static_cast<std::size_t>(k));
      expect_withdrawn(m, k, {actuators(m, k, "delay_s = 0.002")}, key);
      expect_withdrawn(m, k, {actuators(m, k, "bandwidth_rad_s = 50.0")}, key);
      expect_withdrawn(m, k, {actuators(m, k, "max = 10.0")}, key);
      expect_withdrawn(m, k, {actuators(m, k, "min = -10.0")}, key);
      expect_withdrawn(m, k, {actuators(m, k, "bandwidth_rad_s = 1e6, rate_limit = 100.0")}, key);
      std::string g = "allocation.G=[";  // I but for channel k's gain
      for (int i = 0; i < m; ++i) {
        g += i ? ", [" : "[";
        for (int j = 0; j < m; ++j) g += std::string(j ? ", " : "") + (i == j ? (i == k ? "0.5" : "1.0") : "0.0");
        g += "]";
      }
      expect_withdrawn(m, k, {g + "]"}, "allocation.G is not I");
    }
  }
}

TEST(Applicability, EachChannelAloneBreakingTheorem4WithdrawsTheBound) {
  for (int m : {2, 3}) {
    const std::vector<std::string> input = {"law.input.enabled=true", "law.input.phi=0.5", "law.input.gamma=10.0",
                                            "law.input.tau_s=0.01"};
    auto with = [&](const std::string& s) {
      std::vector<std::string> v = input;
      v.push_back(s);
      return v;
    };
    ASSERT_TRUE(report(m, with("plant.lambda=" + one_channel(m, 0, "0.8", "0.8"))).applicable);
    // A uniform Lambda keeps the projection's bound; one channel apart withdraws it.
    ASSERT_TRUE(report(m, {input[0], input[1], input[2], input[3], "plant.lambda=" + one_channel(m, 0, "0.8", "0.8"),
                           "law.dfmrac.projection_radius=10.0"})
                    .applicable);
    for (int k = 0; k < m; ++k) {
      expect_withdrawn(m, k, with("law.input.phi=" + one_channel(m, k, "0.5", "1.0")), "|phi| < 1");
      expect_withdrawn(m, k,
                       {input[0], input[1], input[2], input[3], "plant.lambda=" + one_channel(m, k, "0.8", "0.4"),
                        "law.dfmrac.projection_radius=10.0"},
                       "plant.lambda not uniform");
      expect_withdrawn(m, k, with(actuators(m, k, "delay_s = 0.002")),
                       element_key("actuators.channels", static_cast<std::size_t>(k)));
    }
  }
}

// Remark 11 admits phi = 1 exactly (with Omega1 = I); eq. (58) needs |phi| < 1 otherwise: -1 and
// values beyond 1 in magnitude are refused on every channel.
TEST(Applicability, InputLawPhiOutsideRemark11IsRefusedOnEveryChannel) {
  for (int m : {2, 3})
    for (int k = 0; k < m; ++k)
      for (const char* bad : {"-1.0", "1.0000001", "-1.5"}) {
        const std::vector<std::string> sets = {"law.input.enabled=true", "law.input.gamma=10.0", "law.input.tau_s=0.01",
                                               "law.input.phi=" + one_channel(m, k, "0.5", bad)};
        try {
          parse_scenario(plant_text(m), "<plant>", sets);
          ADD_FAILURE() << "phi = " << bad << " on channel " << k + 1 << " of " << m << " was accepted";
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find(element_key("law.input.phi", static_cast<std::size_t>(k))),
                    std::string::npos)
              << e.what();
        }
      }
}

}  // namespace
}  // namespace dfmrac
