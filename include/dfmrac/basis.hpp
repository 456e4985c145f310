#pragma once
// Regressor bases sigma(x) in R^s and their Jacobians sigma_x = d sigma / d x in R^{s x n}.
// x_S are the chosen states (uncertainty.states, default all), in the order given.
//
//   linear       sigma = x_S                      (S: the chosen state indices, default all)
//   bias_linear  sigma = [1; x_S]                 (VI.B: [1, x, x_i])
//   sigmoid      sigma = [1; g(x_S)],  g(v) = (1 - e^{-v}) / (1 + e^{-v}) = tanh(v/2)
//                g'(v) = (1 - g^2) / 2, so sup ||sigma_x||_2^2 = 1/4   (docs/theory.md section 7)
//   rbf          sigma = [1;] phi_1 .. phi_k,  phi_i = exp(-|x_S - c_i|^2 / (2 w^2))  (Gaussian, width w),
//                or, normalized, phi_i / sum_j phi_j (computed with the smallest distance factored out,
//                so that it never divides 0 by 0)
//   polynomial   sigma_k = prod_j x_{S_j}^{e_kj}  (the monomials of exponent rows e_k; all zero: 1)
//   expressions  sigma_k = the k-th of uncertainty.functions (expressions.hpp), of any states; it needs
//                per-run parser state, so the kernel evaluates it through its own evaluator, and
//                eval() and jacobian() here refuse it
//
// s* = sup ||sigma_x||_2^2 enters Theorem 3 (Remark 10): 1 for the linear bases, 1/4 for sigmoid;
// for rbf, polynomial and expressions it is not known here (NaN), and the ALR row, which needs it and a diagonal
// sigma_x sigma_x', is refused with them (Problem::validate).
#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dfmrac/expressions.hpp"

namespace dfmrac {

struct Basis {
  enum class Kind { kLinear, kBiasLinear, kSigmoid, kRbf, kPolynomial, kExpressions };
  Kind kind = Kind::kLinear;
  std::vector<int> states;  ///< indices into x (0-based); filled by `resolve`
  // rbf
  Eigen::MatrixXd centres;  ///< k x |states|, one centre per row
  double width = 1.0;       ///< w > 0
  bool bias = false;        ///< a leading 1 (rbf)
  bool normalized = false;
  // polynomial
  Eigen::MatrixXi exponents;  ///< s x |states|, entries >= 0
  // expressions
  std::shared_ptr<const ExpressionBasis> functions;

  /// Number of basis functions s.
  int size() const {
    switch (kind) {
      case Kind::kLinear:
        return static_cast<int>(states.size());
      case Kind::kRbf:
        return static_cast<int>(centres.rows()) + (bias ? 1 : 0);
      case Kind::kPolynomial:
        return static_cast<int>(exponents.rows());
      case Kind::kExpressions:
        return functions ? functions->size() : 0;
      default:
        return static_cast<int>(states.size()) + 1;
    }
  }
  /// sup_x ||sigma_x(x)||_2^2, or NaN where it is not known here (rbf, polynomial).
  double jacobian_bound() const {
    switch (kind) {
      case Kind::kLinear:
      case Kind::kBiasLinear:
        return 1.0;
      case Kind::kSigmoid:
        return 0.25;
      default:
        return NAN;
    }
  }
  /// sigma_x sigma_x' is diagonal: each function depends on at most one state (the ALR row's solve).
  bool diagonal_gram() const { return kind == Kind::kLinear || kind == Kind::kBiasLinear || kind == Kind::kSigmoid; }

  /// The bipolar sigmoid (1 - e^{-v})/(1 + e^{-v}) = tanh(v/2), written with one exp of -|v|
  /// (cheaper than tanh, and it cannot overflow).
  static double bipolar(double v) {
    const double ex = std::exp(-std::fabs(v));
    return std::copysign((1.0 - ex) / (1.0 + ex), v);
  }

  template <class X, class S>
  void eval(const X& x, S& sigma) const {
    if (kind == Kind::kExpressions)
      throw std::logic_error("Basis::eval: an expressions basis is evaluated by its evaluator");
    if (kind == Kind::kRbf) return eval_rbf(x, sigma);
    if (kind == Kind::kPolynomial) {
      for (Eigen::Index k = 0; k < exponents.rows(); ++k) sigma(k) = monomial(x, k, -1);
      return;
    }
    int k = 0;
    if (kind != Kind::kLinear) sigma(k++) = 1.0;
    for (int i : states) sigma(k++) = kind == Kind::kSigmoid ? bipolar(x(i)) : x(i);
  }

  /// Jacobian, s x n; every entry is written.
  template <class X, class J>
  void jacobian(const X& x, J& jac) const {
    if (kind == Kind::kExpressions) throw std::logic_error("Basis::jacobian: not known for an expressions basis");
    jac.setZero();
    if (kind == Kind::kRbf) return jacobian_rbf(x, jac);
    if (kind == Kind::kPolynomial) {
      for (Eigen::Index k = 0; k < exponents.rows(); ++k)
        for (std::size_t j = 0; j < states.size(); ++j) {
          const int e = exponents(k, static_cast<Eigen::Index>(j));
          if (e > 0) jac(k, states[j]) = e * monomial(x, k, static_cast<int>(j));
        }
      return;
    }
    int k = kind == Kind::kLinear ? 0 : 1;
    for (int i : states) {
      if (kind == Kind::kSigmoid) {
        const double g = bipolar(x(i));
        jac(k, i) = 0.5 * (1.0 - g * g);
      } else {
        jac(k, i) = 1.0;
      }
      ++k;
    }
  }

  /// diag(sigma_x sigma_x') from sigma itself: (d sigma_i / d x)^2, i.e. 0 for the bias, 1 for a
  /// linear term and ((1 - sigma_i^2)/2)^2 for a sigmoid (no second tanh). sigma_x sigma_x' is
  /// diagonal because each sigma_i depends on one state and the states are distinct (checked by
  /// Problem::validate, which refuses the ALR row for the bases where it is not: diagonal_gram).
  template <class Sg, class S>
  void jacobian_gram_diagonal(const Sg& sigma, S& d) const {
    int k = 0;
    if (kind != Kind::kLinear) d(k++) = 0.0;
    for (std::size_t i = 0; i < states.size(); ++i, ++k) {
      if (kind == Kind::kSigmoid) {
        const double dg = 0.5 * (1.0 - sigma(k) * sigma(k));
        d(k) = dg * dg;
      } else {
        d(k) = 1.0;
      }
    }
  }

  static Kind kind_from_string(const std::string& name, const std::string& key);
  static const char* kind_name(Kind k);

 private:
  /// |x_S - c_i|^2 / (2 w^2)
  template <class X>
  double rbf_exponent(const X& x, Eigen::Index i) const {
    double d2 = 0.0;
    for (std::size_t j = 0; j < states.size(); ++j) {
      const double dx = x(states[j]) - centres(i, static_cast<Eigen::Index>(j));
      d2 += dx * dx;
    }
    return d2 / (2.0 * width * width);
  }

  template <class X, class S>
  void eval_rbf(const X& x, S& sigma) const {
    const int off = bias ? 1 : 0;
    if (bias) sigma(0) = 1.0;
    double lo = INFINITY;
    for (Eigen::Index i = 0; i < centres.rows(); ++i) {
      sigma(off + i) = rbf_exponent(x, i);
      lo = std::min(lo, sigma(off + i));
    }
    if (!normalized) lo = 0.0;
    double sum = 0.0;
    for (Eigen::Index i = 0; i < centres.rows(); ++i) sum += (sigma(off + i) = std::exp(lo - sigma(off + i)));
    if (normalized)
      for (Eigen::Index i = 0; i < centres.rows(); ++i) sigma(off + i) /= sum;
  }

  // d phi_i / d x_j = -phi_i (x_j - c_ij) / w^2; normalized psi_i = phi_i / sum:
  // d psi_i = psi_i (g_i - sum_k psi_k g_k), g_i = -(x - c_i) / w^2.
  template <class X, class J>
  void jacobian_rbf(const X& x, J& jac) const {
    const int off = bias ? 1 : 0;
    Eigen::VectorXd sigma(size());
    eval_rbf(x, sigma);
    const double w2 = width * width;
    for (std::size_t j = 0; j < states.size(); ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      double mean = 0.0;
      for (Eigen::Index i = 0; i < centres.rows(); ++i) mean += sigma(off + i) * -(x(states[j]) - centres(i, jj)) / w2;
      for (Eigen::Index i = 0; i < centres.rows(); ++i) {
        const double g = -(x(states[j]) - centres(i, jj)) / w2;
        jac(off + i, states[j]) = sigma(off + i) * (normalized ? g - mean : g);
      }
    }
  }

  /// prod_j x_{S_j}^{e_kj}, with the power of factor `skip` lowered by one (skip < 0: none).
  template <class X>
  double monomial(const X& x, Eigen::Index k, int skip) const {
    double v = 1.0;
    for (std::size_t j = 0; j < states.size(); ++j) {
      int e = exponents(k, static_cast<Eigen::Index>(j)) - (static_cast<int>(j) == skip ? 1 : 0);
      for (; e > 0; --e) v *= x(states[j]);
    }
    return v;
  }
};

}  // namespace dfmrac
