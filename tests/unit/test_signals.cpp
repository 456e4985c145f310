// Signals of the Section VI examples (docs/theory.md section 6): phases, sweep law, seeded noise.
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace dfmrac
