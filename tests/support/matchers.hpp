#pragma once
// Comparisons for the tests that say what differs: a relative tolerance with an absolute floor, and
// matrices entry by entry (the largest difference and where it is).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace dfmrac::test {

/// |got - want| <= max(rel |want|, abs).
inline ::testing::AssertionResult RelNear(double got, double want, double rel, double abs = 0.0) {
  const double tol = std::max(rel * std::fabs(want), abs), diff = std::fabs(got - want);
  if (diff <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os.precision(17);
  os << got << " is not " << want << " to " << tol << " (off by " << diff << ", " << diff / std::fabs(want)
     << " relative)";
  return ::testing::AssertionFailure() << os.str();
}

/// Same shape and every entry within `tol` of the other's.
inline ::testing::AssertionResult MatrixNear(const Eigen::MatrixXd& got, const Eigen::MatrixXd& want, double tol) {
  if (got.rows() != want.rows() || got.cols() != want.cols())
    return ::testing::AssertionFailure() << "shape " << got.rows() << " x " << got.cols() << ", want " << want.rows()
                                         << " x " << want.cols();
  if (got.size() == 0) return ::testing::AssertionSuccess();
  Eigen::Index i = 0, j = 0;
  const double diff = (got - want).cwiseAbs().maxCoeff(&i, &j);
  if (diff <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os.precision(17);
  os << "entry (" << i << ", " << j << ") is " << got(i, j) << ", want " << want(i, j) << ": off by " << diff << " > "
     << tol;
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace dfmrac::test
