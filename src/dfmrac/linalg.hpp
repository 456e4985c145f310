#pragma once
// Small dense linear algebra with residual checks.
//
// Lyapunov equation (9):  0 = Am' P + P Am + Q,  Q = Q' > 0,  Am Hurwitz  =>  P = P' > 0.
// Solved in Kronecker form (I (x) Am' + Am' (x) I) vec(P) = -vec(Q) by a pivoted LU with one
// step of iterative refinement; sizes here are n <= ~20, so the n^2 x n^2 system is cheap.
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

/// Formats a matrix on one line, rows separated by ';' (for error messages).
std::string format_matrix(const Eigen::MatrixXd& M);

}  // namespace dfmrac
