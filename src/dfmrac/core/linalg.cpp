#include "dfmrac/linalg.hpp"

#include <Eigen/Eigenvalues>
#include <charconv>
#include <cmath>
#include <complex>
#include <sstream>

#include "dfmrac/error.hpp"

namespace dfmrac {

double spectral_abscissa(const Eigen::MatrixXd& A) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
  return es.eigenvalues().real().maxCoeff();
}

double lambda_min_sym(const Eigen::MatrixXd& S) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
}

double lambda_max_sym(const Eigen::MatrixXd& S) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
}

double norm2(const Eigen::MatrixXd& A) {
  if (A.size() == 0) return 0.0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues()(0);
}

bool all_finite(const Eigen::MatrixXd& A) { return A.allFinite(); }

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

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

namespace {

// A'X + XA = -C for a general real A with no two eigenvalues summing to zero (Bartels-Stewart
// with the complex Schur form A = U T U^H): T^H Y + Y T = -U^H C U is solved column by column,
// (T^H + t_jj I) y_j = f_j - sum_{k<j} t_kj y_k, each a lower-triangular solve; X = Re(U Y U^H).
// O(n^3), against O(n^6) for the n^2 x n^2 Kronecker system. One step of iterative refinement.
Eigen::MatrixXd lyapunov_schur(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  using CMatrix = Eigen::MatrixXcd;
  const Eigen::Index n = A.rows();
  const Eigen::ComplexSchur<Eigen::MatrixXd> schur(A);
  const CMatrix& U = schur.matrixU();
  const CMatrix& T = schur.matrixT();
  const CMatrix TH = T.adjoint();
  auto solve = [&](const Eigen::MatrixXd& rhs) {
    const CMatrix F = -(U.adjoint() * rhs.cast<std::complex<double>>() * U);
    CMatrix Y(n, n);
    CMatrix M = TH;  // T^H + t_jj I: only the diagonal changes from column to column
    for (Eigen::Index j = 0; j < n; ++j) {
      Eigen::VectorXcd f = F.col(j);
      if (j > 0) f.noalias() -= Y.leftCols(j) * T.col(j).head(j);
      M.diagonal() = TH.diagonal().array() + T(j, j);
      Y.col(j) = M.triangularView<Eigen::Lower>().solve(f);
    }
    Eigen::MatrixXd X = (U * Y * U.adjoint()).real();
    return Eigen::MatrixXd(0.5 * (X + X.transpose()));
  };
  Eigen::MatrixXd X = solve(C);
  const Eigen::MatrixXd R = A.transpose() * X + X * A + C;
  X += solve(R);
  return X;
}

}  // namespace

LyapunovSolution solve_lyapunov(const Eigen::MatrixXd& Am, const Eigen::MatrixXd& Q, const std::string& what) {
  const Eigen::Index n = Am.rows();
  if (Am.cols() != n || Q.rows() != n || Q.cols() != n)
    throw InputError("Lyapunov equation: " + what + " and Q must both be square of the same size");
  if (!Am.allFinite() || !Q.allFinite())
    throw InputError("Lyapunov equation: " + what + " or Q has a non-finite entry");
  Eigen::EigenSolver<Eigen::MatrixXd> es(Am, false);
  const double abscissa = es.eigenvalues().real().maxCoeff();
  if (!(abscissa < 0.0)) {
    std::ostringstream os;
    os << what << " = " << format_matrix(Am) << ": not Hurwitz (an eigenvalue has real part " << abscissa
       << "; need all < 0 for eq. 9)";
    throw InputError(os.str());
  }
  if ((Q - Q.transpose()).norm() > 1e-12 * (1.0 + Q.norm()) || !(lambda_min_sym(Q) > 0.0))
    throw InputError("law.Q = " + format_matrix(Q) + ": need Q symmetric positive definite (eq. 9)");

  const Eigen::MatrixXd AmT = Am.transpose();
  Eigen::MatrixXd P = lyapunov_schur(Am, Q);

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
  if (!Z.allFinite())
    throw InputError(what + ": the Hamiltonian has eigenvalues on the imaginary axis (not stabilisable/detectable)");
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
    // solve_lyapunov needs Qn > 0; Qn is only semidefinite here, so call the solver directly.
    Eigen::MatrixXd Xn = lyapunov_schur(Acl, Qn);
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
