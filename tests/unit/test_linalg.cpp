// Lyapunov solve (9) against the hand-computed P of docs/theory.md section 6.
#include <gtest/gtest.h>

#include <string>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "support/matchers.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

TEST(Lyapunov, ScalarVIA) {
  const auto sol = solve_lyapunov(Eigen::MatrixXd::Constant(1, 1, -2.0), Eigen::MatrixXd::Constant(1, 1, 2.0));
  EXPECT_DOUBLE_EQ(sol.P(0, 0), 0.5);
  EXPECT_LT(sol.residual, 1e-12);
}

TEST(Lyapunov, CorrectedVIB) {
  Eigen::MatrixXd Am(2, 2);
  Am << -2.5, 3.0, -1.0, 0.0;
  const auto sol = solve_lyapunov(Am, 2.0 * Eigen::MatrixXd::Identity(2, 2));
  Eigen::MatrixXd P(2, 2);
  P << 8.0 / 15.0, -1.0 / 3.0, -1.0 / 3.0, 73.0 / 30.0;
  EXPECT_TRUE(test::MatrixNear(sol.P, P, 1e-13));
  EXPECT_LT((Am.transpose() * sol.P + sol.P * Am + 2.0 * Eigen::MatrixXd::Identity(2, 2)).norm(), 1e-12);
  EXPECT_NEAR(lambda_min_sym(sol.P), 0.4766, 1e-4);
  EXPECT_NEAR(lambda_max_sym(sol.P), 2.4901, 1e-4);
}

TEST(Lyapunov, PrintedVIBIsRejectedAsNotHurwitz) {
  Eigen::MatrixXd Am(2, 2);
  Am << -2.5, -3.0, -1.0, 0.0;
  EXPECT_NEAR(spectral_abscissa(Am), 0.886, 1e-3);
  try {
    solve_lyapunov(Am, 2.0 * Eigen::MatrixXd::Identity(2, 2));
    FAIL() << "a non-Hurwitz Am was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not Hurwitz"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0.886"), std::string::npos) << e.what();
  }
}

TEST(Lyapunov, RandomStableMatricesHaveSmallResidual) {
  std::mt19937 g(7);
  for (int n = 1; n <= 11; ++n) {
    Eigen::MatrixXd A = test::uniform_matrix(n, n, g);
    A -= (spectral_abscissa(A) + 1.0) * Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd L = test::uniform_matrix(n, n, g);
    const Eigen::MatrixXd Q = L * L.transpose() + Eigen::MatrixXd::Identity(n, n);
    const auto sol = solve_lyapunov(A, Q);
    EXPECT_LT(sol.residual, 1e-12) << "n = " << n;
    EXPECT_GT(lambda_min_sym(sol.P), 0.0);
  }
}

TEST(Lyapunov, RejectsIndefiniteQ) {
  EXPECT_THROW(solve_lyapunov(Eigen::MatrixXd::Constant(1, 1, -2.0), Eigen::MatrixXd::Constant(1, 1, -1.0)),
               InputError);
}

// The tests' own comparisons (tests/support/matchers.hpp) fail where they should, and say where.
TEST(Matchers, SayWhatDiffers) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, 3), b = a;
  b(1, 2) = 1e-9;
  EXPECT_TRUE(test::MatrixNear(a, b, 1e-9));
  const ::testing::AssertionResult off = test::MatrixNear(a, b, 1e-10);
  EXPECT_FALSE(off);
  EXPECT_NE(std::string(off.message()).find("entry (1, 2)"), std::string::npos) << off.message();
  EXPECT_FALSE(test::MatrixNear(a, Eigen::MatrixXd::Zero(3, 2), 1.0));
  EXPECT_TRUE(test::RelNear(1.0005, 1.0, 1e-3));
  EXPECT_FALSE(test::RelNear(1.002, 1.0, 1e-3));
  EXPECT_TRUE(test::RelNear(1e-20, 0.0, 1e-3, 1e-15));  // the absolute floor near 0
  EXPECT_FALSE(test::RelNear(NAN, 1.0, 1e-3));
}

}  // namespace
}  // namespace dfmrac
