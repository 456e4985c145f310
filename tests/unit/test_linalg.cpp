// Lyapunov solve (9) against the hand-computed P of docs/theory.md section 6.
#include <gtest/gtest.h>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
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
  EXPECT_LT((sol.P - P).norm(), 1e-13);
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

}  // namespace
}  // namespace dfmrac
