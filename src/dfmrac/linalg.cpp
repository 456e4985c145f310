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
  if (M.size() > 16) {  // keep messages on one readable line
    os << "[" << M.rows() << " x " << M.cols() << " matrix]";
    return os.str();
  }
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

RiccatiSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                           const Eigen::MatrixXd& R, const std::string& what) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m || R.cols() != m)
    throw InputError(what + ": Riccati sizes do not agree (A n x n, B n x m, Q n x n, R m x m)");
  if ((R - R.transpose()).norm() > 1e-12 * (1 + R.norm()) || !(lambda_min_sym(R) > 0.0))
    throw InputError(what + ".R = " + format_matrix(R) + ": need R symmetric positive definite");
  if ((Q - Q.transpose()).norm() > 1e-12 * (1 + Q.norm()) || lambda_min_sym(Q) < -1e-12 * (1 + Q.norm()))
    throw InputError(what + ".Q = " + format_matrix(Q) + ": need Q symmetric positive semidefinite");
  const Eigen::MatrixXd Rinv = R.inverse();
  const Eigen::MatrixXd S = B * Rinv * B.transpose();
  // Hamiltonian H = [A, -S; -Q, -A']; sign(H) by the determinant-scaled Newton iteration.
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << A, -S, -Q, -A.transpose();
  for (int it = 0; it < 100; ++it) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    const double logdet = lu.matrixLU().diagonal().cwiseAbs().array().log().sum();
    const double c = std::exp(-logdet / static_cast<double>(2 * n));
    const Eigen::MatrixXd Zn = 0.5 * (c * Z + lu.inverse() / c);
    const double change = (Zn - Z).norm() / std::max(1.0, Zn.norm());
    Z = Zn;
    if (!Z.allFinite()) break;
    if (change < 1e-13) break;
  }
  if (!Z.allFinite()) throw InputError(what + ": the Hamiltonian has eigenvalues on the imaginary axis (not stabilisable/detectable)");
  // X solves [W12; W22 + I] X = -[W11 + I; W21], W = sign(H).
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd M(2 * n, n), N(2 * n, n);
  M << Z.topRightCorner(n, n), Z.bottomRightCorner(n, n) + I;
  N << Z.topLeftCorner(n, n) + I, Z.bottomLeftCorner(n, n);
  Eigen::MatrixXd X = M.colPivHouseholderQr().solve(-N);
  X = 0.5 * (X + X.transpose()).eval();
  RiccatiSolution sol;
  auto residual = [&](const Eigen::MatrixXd& Xc) {
    return (A.transpose() * Xc + Xc * A - Xc * S * Xc + Q).norm() / std::max(1.0, Q.norm());
  };
  // Newton-Kleinman: (A - S X)' X+ + X+ (A - S X) = -(Q + X S X).
  for (int it = 0; it < 20 && X.allFinite() && residual(X) > 1e-12; ++it) {
    const Eigen::MatrixXd Acl = A - S * X;
    if (!(spectral_abscissa(Acl) < 0.0)) break;
    Eigen::MatrixXd Qn = Q + X * S * X;
    Qn = 0.5 * (Qn + Qn.transpose()).eval();
    // solve_lyapunov needs Qn > 0; use the Kronecker solve directly for the semidefinite case.
    const Eigen::Index nn = n * n;
    Eigen::MatrixXd K(nn, nn);
    const Eigen::MatrixXd AT = Acl.transpose();
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j) K.block(i * n, j * n, n, n) = I(i, j) * AT + AT(i, j) * I;
    const Eigen::VectorXd rhs = -Eigen::Map<const Eigen::VectorXd>(Qn.data(), nn);
    Eigen::VectorXd v = K.partialPivLu().solve(rhs);
    Eigen::MatrixXd Xn = Eigen::Map<Eigen::MatrixXd>(v.data(), n, n);
    Xn = 0.5 * (Xn + Xn.transpose()).eval();
    if (!(residual(Xn) < residual(X))) break;
    X = Xn;
    ++sol.newton_steps;
  }
  sol.residual = residual(X);
  if (!(sol.residual < 1e-8) || !(spectral_abscissa(A - S * X) < 0.0)) {
    std::ostringstream os;
    os << what << ": no stabilising Riccati solution found (relative residual " << sol.residual
       << "); check that (A, B) is stabilisable and (A, Q) detectable";
    throw InputError(os.str());
  }
  sol.X = X;
  sol.K = Rinv * B.transpose() * X;
  return sol;
}

}  // namespace dfmrac
