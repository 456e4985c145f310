// DelayLine (and DelayLineOf<W>): exact k-step-old values, the initial history before t = 0, and interpolation at
// RK stage fractions.
#include <gtest/gtest.h>

#include "dfmrac/sim/history.hpp"

namespace dfmrac {
namespace {

// Line: DelayLine (run-time width) or DelayLineOf<2> (the fixed-size kernels' compile-time width).
template <class Line>
void check_exact_lags() {
  const int N = 7;
  const double init[2] = {-3.0, 4.0};
  Line line(N, 2, init);
  double out[2];
  for (int k = 0; k < 40; ++k) {
    // Before pushing v_k, a read at c = 1 is v(t_{k-1} + h - N h) = v_{k-N}.
    line.read(1.0, out);
    if (k - N < 0) {
      EXPECT_EQ(out[0], -3.0);
      EXPECT_EQ(out[1], 4.0);
    } else {
      EXPECT_EQ(out[0], 0.5 * (k - N));
      EXPECT_EQ(out[1], -(k - N) * 1.0);
    }
    const double v[2] = {0.5 * k, -1.0 * k};
    line.push(v);
    // After the push, c = 0 reads the same point v_{k-N}.
    line.read(0.0, out);
    EXPECT_EQ(out[0], k - N < 0 ? -3.0 : 0.5 * (k - N));
    for (int lag = 0; lag <= N; ++lag) {
      const double* p = line.at_lag(lag);
      EXPECT_EQ(p[0], k - lag < 0 ? -3.0 : 0.5 * (k - lag)) << "lag " << lag << " at k " << k;
      EXPECT_EQ(p[1], k - lag < 0 ? 4.0 : -1.0 * (k - lag)) << "lag " << lag << " at k " << k;
    }
  }
}

TEST(DelayLine, ReturnsValueExactlyNStepsOldAndInitialHistoryBefore) {
  check_exact_lags<DelayLine>();
  check_exact_lags<DelayLineOf<2>>();
  // A compile-time width is a promise about every sample: a line built wider or narrower is refused.
  const double init[3] = {0.0, 0.0, 0.0};
  EXPECT_THROW(DelayLineOf<2>(3, 3, init), std::logic_error);
  EXPECT_THROW(DelayLineOf<2>(3, 1, init), std::logic_error);
}

TEST(DelayLine, InterpolatesBetweenNeighbouringGridValues) {
  const double zero = 0.0;
  DelayLine line(3, 1, &zero);
  for (int k = 0; k < 10; ++k) {
    const double v = k * k;
    line.push(&v);
  }
  // latest k = 9; c = 0.5 reads halfway between v_6 = 36 and v_7 = 49.
  double out;
  line.read(0.5, &out);
  EXPECT_DOUBLE_EQ(out, 42.5);
  line.read(0.25, &out);
  EXPECT_DOUBLE_EQ(out, 0.75 * 36 + 0.25 * 49);
}

TEST(DelayLine, OneStepDelayReadsLatestAtEndOfStep) {
  const double zero = 0.0;
  DelayLine line(1, 1, &zero);
  const double a = 2.0, b = 5.0;
  line.push(&a);
  line.push(&b);
  double out;
  line.read(1.0, &out);
  EXPECT_EQ(out, 5.0);
  line.read(0.0, &out);
  EXPECT_EQ(out, 2.0);
}

}  // namespace
}  // namespace dfmrac
