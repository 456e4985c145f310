// Signals of the Section VI examples (docs/theory.md section 6): phases, sweep law, seeded noise.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/error.hpp"
#include "dfmrac/signals.hpp"

namespace dfmrac {
namespace {

TEST(Signals, SquareStartsPositiveAndSwitchesEveryHalfPeriod) {
  Signal s;
  s.kind = Signal::Kind::kSquare;
  s.period_s = 5.0;
  EXPECT_EQ(s(0.0), 1.0);
  EXPECT_EQ(s(2.49), 1.0);
  EXPECT_EQ(s(2.5), -1.0);
  EXPECT_EQ(s(4.99), -1.0);
  EXPECT_EQ(s(5.0), 1.0);
  EXPECT_EQ(s(7.6), -1.0);
}

TEST(Signals, ChirpFollowsLinearSweepAndItsInstantaneousFrequency) {
  Signal s;
  s.kind = Signal::Kind::kChirp;
  s.f0_rad_s = 0.5;
  s.f1_rad_s = 50.0;
  s.sweep_s = 20.0;
  const double t = 13.0;
  EXPECT_DOUBLE_EQ(s(t), std::sin(0.5 * t + 49.5 * t * t / 40.0));
  // Past the sweep it continues at 50 rad/s with a continuous phase.
  EXPECT_NEAR(s(20.0 + 1e-9), s(20.0), 1e-6);
}

TEST(Signals, NoiseIsHeldBoundedAndSeeded) {
  Signal s;
  s.kind = Signal::Kind::kNoise;
  s.hold_s = 0.05;
  s.seed = 42;
  double mean = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const double v = s(k * 0.05 + 0.01);
    EXPECT_EQ(v, s(k * 0.05 + 0.04));  // held over the interval
    EXPECT_LE(std::fabs(v), 1.0);
    mean += v / 4000;
  }
  EXPECT_NEAR(mean, 0.0, 0.05);  // U[-1,1]: standard error 0.009
  Signal other = s;
  other.seed = 43;
  EXPECT_NE(s(0.01), other(0.01));
}

TEST(Signals, InvalidParametersNameTheField) {
  Signal s;
  s.kind = Signal::Kind::kSquare;
  s.period_s = 0.0;
  try {
    s.validate("uncertainty.signal");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("uncertainty.signal.period_s"), std::string::npos) << e.what();
  }
}

// table: the points themselves, the straight line between two of them, the first value before the
// first time and the last after the last; a one-point table is a constant; the bound is the largest
// point (the line between points never exceeds its ends).
TEST(Signals, TableInterpolatesLinearlyAndHoldsItsEnds) {
  Signal s;
  s.kind = Signal::Kind::kTable;
  s.amplitude = 2.0;
  s.times_s = {1.0, 2.0, 4.0};
  s.values = {0.5, -1.5, 3.0};
  s.validate("reference.signals");
  EXPECT_EQ(s(1.0), 1.0);
  EXPECT_EQ(s(2.0), -3.0);
  EXPECT_EQ(s(4.0), 6.0);
  EXPECT_DOUBLE_EQ(s(1.25), 2.0 * (0.5 + 0.25 * (-2.0)));
  EXPECT_DOUBLE_EQ(s(3.0), 2.0 * (-1.5 + 0.5 * 4.5));
  EXPECT_EQ(s(-7.0), 1.0);
  EXPECT_EQ(s(0.999), 1.0);
  EXPECT_EQ(s(4.001), 6.0);
  EXPECT_EQ(s(1e9), 6.0);
  EXPECT_EQ(s.bound(), 6.0);
  s.times_s = {3.0};
  s.values = {0.25};
  EXPECT_EQ(s(0.0), 0.5);
  EXPECT_EQ(s(10.0), 0.5);
}

TEST(Signals, ABadTableIsNamedWithItsEntry) {
  auto error_of = [](std::vector<double> t, std::vector<double> v) {
    Signal s;
    s.kind = Signal::Kind::kTable;
    s.times_s = std::move(t);
    s.values = std::move(v);
    try {
      s.validate("reference.signals");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of({}, {}).find("reference.signals.times_s: need at least one time"), std::string::npos);
  EXPECT_NE(error_of({0.0, 1.0}, {1.0}).find("reference.signals.values has 1 entries: need one per time (2"),
            std::string::npos);
  EXPECT_NE(error_of({0.0, 1.0, 1.0}, {1.0, 2.0, 3.0}).find("reference.signals.times_s[3] = 1: need finite times"),
            std::string::npos);
  EXPECT_NE(error_of({0.0, NAN}, {1.0, 2.0}).find("times_s[2] = nan"), std::string::npos);
  EXPECT_NE(error_of({0.0, 1.0}, {1.0, INFINITY}).find("reference.signals.values[2] = inf: need a finite number"),
            std::string::npos);
  EXPECT_EQ(error_of({0.0, 1.0}, {1.0, 2.0}), "");
}

}  // namespace
}  // namespace dfmrac
