#pragma once
// Small dense linear algebra with residual checks.
//
// Lyapunov equation (9):  0 = Am' P + P Am + Q,  Q = Q' > 0,  Am Hurwitz  =>  P = P' > 0.
// Solved by Bartels-Stewart on the complex Schur form of Am (O(n^3)) with one step of iterative
// refinement; the residual is checked.
#include <Eigen/Dense>
#include <string>

namespace dfmrac {

/// Largest real part of the eigenvalues of a square matrix.
double spectral_abscissa(const Eigen::MatrixXd& A);
/// Smallest and largest eigenvalues of a symmetric matrix.
double lambda_min_sym(const Eigen::MatrixXd& S);
double lambda_max_sym(const Eigen::MatrixXd& S);
/// Spectral norm ||A||_2.
double norm2(const Eigen::MatrixXd& A);
/// True when every entry is finite.
bool all_finite(const Eigen::MatrixXd& A);

struct LyapunovSolution {
  Eigen::MatrixXd P;
  double residual = 0.0;  ///< ||Am' P + P Am + Q||_F / max(1, ||Q||_F)
};

/// Solves (9). Throws InputError naming `what` if Am is not Hurwitz, Q is not symmetric
/// positive definite, or the relative residual exceeds 1e-10.
LyapunovSolution solve_lyapunov(const Eigen::MatrixXd& Am, const Eigen::MatrixXd& Q,
                                const std::string& what = "reference.Am");

struct RiccatiSolution {
  Eigen::MatrixXd X;      ///< stabilising solution, X = X' >= 0
  Eigen::MatrixXd K;      ///< optimal gain R^{-1} B' X (u = -K x)
  double residual = 0.0;  ///< ||A'X + XA - XBR^{-1}B'X + Q||_F / max(1, ||Q||_F)
  int newton_steps = 0;
};

/// Continuous algebraic Riccati equation 0 = A'X + XA - X B R^{-1} B' X + Q (LQR). The matrix sign
/// function of the Hamiltonian (scaled Newton iteration) gives the stable invariant subspace and a
/// first X; Newton-Kleinman steps (each a Lyapunov solve) then refine it to a relative residual
/// below 1e-10. Throws InputError (naming `what`) if (A, B) is not stabilisable, Q or R is not
/// symmetric (semi)definite as required, or the residual stays above 1e-8.
RiccatiSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                           const Eigen::MatrixXd& R, const std::string& what = "nominal.lqr");

/// Formats a matrix on one line, rows separated by ';' (for error messages).
std::string format_matrix(const Eigen::MatrixXd& M);
/// The shortest decimal text that reads back as v ("nan", "inf", "-inf" for the others).
std::string format_number(double v);

}  // namespace dfmrac
