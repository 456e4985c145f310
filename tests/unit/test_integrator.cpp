// RK4 (integrator.hpp) against closed forms: exact on a cubic right-hand side, one step on
// y' = lambda y equals the degree-4 Taylor polynomial, and the measured order is 4.
#include <gtest/gtest.h>

#include <cmath>

#include "dfmrac/sim/integrator.hpp"

namespace dfmrac {
namespace {

TEST(Rk4, ExactOnCubicRightHandSide) {
  // y' = 4 t^3 - 3 t^2 + 2 t - 1  =>  y = t^4 - t^3 + t^2 - t: Simpson's rule is exact for cubics.
  auto f = [](double t, double, const double&, double& dy) { dy = 4 * t * t * t - 3 * t * t + 2 * t - 1; };
  Rk4Scratch<double> w(0.0);
  double y = 0.0, t = 0.0;
  const double h = 0.37;
  for (int k = 0; k < 10; ++k, t += h) rk4_step(f, t, h, y, w);
  const double exact = std::pow(t, 4) - std::pow(t, 3) + t * t - t;
  EXPECT_NEAR(y, exact, 1e-12 * std::fabs(exact));
}

TEST(Rk4, OneStepIsDegreeFourTaylorPolynomial) {
  const double lambda = -1.7, h = 0.3;
  Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 2.0);
  Rk4Scratch<Eigen::VectorXd> w(y);
  auto f = [&](double, double, const Eigen::VectorXd& x, Eigen::VectorXd& dx) { dx = lambda * x; };
  rk4_step(f, 0.0, h, y, w);
  const double z = lambda * h;
  EXPECT_NEAR(y(0), 2.0 * (1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24), 1e-15);
}

TEST(Rk4, MeasuredOrderIsFour) {
  // y' = y cos(t), y(0) = 1  =>  y = exp(sin t); the error ratio on halving h tends to 16.
  auto solve = [](int steps) {
    auto f = [](double t, double, const double& y, double& dy) { dy = y * std::cos(t); };
    Rk4Scratch<double> w(0.0);
    double y = 1.0;
    const double T = 2.0, h = T / steps;
    for (int k = 0; k < steps; ++k) rk4_step(f, k * h, h, y, w);
    return y;
  };
  const double exact = std::exp(std::sin(2.0));
  const double e1 = std::fabs(solve(20) - exact), e2 = std::fabs(solve(40) - exact);
  const double order = std::log2(e1 / e2);
  EXPECT_NEAR(order, 4.0, 0.1);
}

}  // namespace
}  // namespace dfmrac
