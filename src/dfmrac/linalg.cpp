#include "dfmrac/linalg.hpp"

#include <cmath>
#include <sstream>

#include "dfmrac/error.hpp"

namespace dfmrac {

double spectral_abscissa(const Eigen::MatrixXd& A) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
  return es.eigenvalues().real().maxCoeff();
}

double lambda_min_sym(const Eigen::MatrixXd& S) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}

double lambda_max_sym(const Eigen::MatrixXd& S) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .maxCoeff();
}

double norm2(const Eigen::MatrixXd& A) {
  if (A.size() == 0) return 0.0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues()(0);
}

bool all_finite(const Eigen::MatrixXd& A) { return A.allFinite(); }

std::string format_matrix(const Eigen::MatrixXd& M) {
  std::ostringstream os;
  os.precision(6);
  os << '[';
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    if (i) os << "; ";
    for (Eigen::Index j = 0; j < M.cols(); ++j) os << (j ? ", " : "") << M(i, j);
  }
  os << ']';
  return os.str();
}

LyapunovSolution solve_lyapunov(const Eigen::MatrixXd& Am, const Eigen::MatrixXd& Q,
                                const std::string& what) {
  const Eigen::Index n = Am.rows();
  if (Am.cols() != n || Q.rows() != n || Q.cols() != n)
    throw InputError("Lyapunov equation: " + what + " and Q must both be square of the same size");
  if (!Am.allFinite() || !Q.allFinite())
    throw InputError("Lyapunov equation: " + what + " or Q has a non-finite entry");
  Eigen::EigenSolver<Eigen::MatrixXd> es(Am, false);
  const double abscissa = es.eigenvalues().real().maxCoeff();
  if (!(abscissa < 0.0)) {
    std::ostringstream os;
    os << what << " = " << format_matrix(Am) << ": not Hurwitz (an eigenvalue has real part "
       << abscissa << "; need all < 0 for eq. 9)";
    throw InputError(os.str());
  }
  if ((Q - Q.transpose()).norm() > 1e-12 * (1.0 + Q.norm()) || !(lambda_min_sym(Q) > 0.0))
    throw InputError("law.Q = " + format_matrix(Q) + ": need Q symmetric positive definite (eq. 9)");

  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd AmT = Am.transpose();
  // vec(Am' P + P Am) = (I (x) Am' + Am' (x) I) vec(P), column-major vec.
  Eigen::MatrixXd K(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      K.block(i * n, j * n, n, n) = I(i, j) * AmT + AmT(i, j) * I;
  const Eigen::VectorXd rhs = -Eigen::Map<const Eigen::VectorXd>(Q.data(), n * n);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(K);
  Eigen::VectorXd v = lu.solve(rhs);
  v += lu.solve(rhs - K * v);  // one step of iterative refinement
  Eigen::MatrixXd P = Eigen::Map<Eigen::MatrixXd>(v.data(), n, n);
  P = 0.5 * (P + P.transpose()).eval();

  LyapunovSolution sol;
  sol.residual = (AmT * P + P * Am + Q).norm() / std::max(1.0, Q.norm());
  if (!(sol.residual < 1e-10)) {
    std::ostringstream os;
    os << "Lyapunov equation for " << what << ": relative residual " << sol.residual
       << " exceeds 1e-10 (ill-conditioned Am)";
    throw InputError(os.str());
  }
  sol.P = std::move(P);
  return sol;
}

}  // namespace dfmrac
