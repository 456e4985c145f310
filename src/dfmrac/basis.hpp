#pragma once
// Regressor bases sigma(x) in R^s and their Jacobians sigma_x = d sigma / d x in R^{s x n}.
//
//   linear       sigma = x_S                      (S: the chosen state indices, default all)
//   bias_linear  sigma = [1; x_S]                 (VI.B: [1, x, x_i])
//   sigmoid      sigma = [1; g(x_S)],  g(v) = (1 - e^{-v}) / (1 + e^{-v}) = tanh(v/2)
//                g'(v) = (1 - g^2) / 2, so sup ||sigma_x||_2^2 = 1/4   (docs/theory.md section 7)
//
// s* = sup ||sigma_x||_2^2 enters Theorem 3 (Remark 10): 1 for the linear bases, 1/4 for sigmoid.
#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

namespace dfmrac {

struct Basis {
  enum class Kind { kLinear, kBiasLinear, kSigmoid };
  Kind kind = Kind::kLinear;
  std::vector<int> states;  ///< indices into x (0-based); filled by `resolve`

  /// Number of basis functions s.
  int size() const { return static_cast<int>(states.size()) + (kind == Kind::kLinear ? 0 : 1); }
  /// sup_x ||sigma_x(x)||_2^2.
  double jacobian_bound() const { return kind == Kind::kSigmoid ? 0.25 : 1.0; }

  /// The bipolar sigmoid (1 - e^{-v})/(1 + e^{-v}) = tanh(v/2), written with one exp of -|v|
  /// (cheaper than tanh, and it cannot overflow).
  static double bipolar(double v) {
    const double ex = std::exp(-std::fabs(v));
    return std::copysign((1.0 - ex) / (1.0 + ex), v);
  }

  template <class X, class S>
  void eval(const X& x, S& sigma) const {
    int k = 0;
    if (kind != Kind::kLinear) sigma(k++) = 1.0;
    for (int i : states) sigma(k++) = kind == Kind::kSigmoid ? bipolar(x(i)) : x(i);
  }

  /// Jacobian, s x n; every entry is written.
  template <class X, class J>
  void jacobian(const X& x, J& jac) const {
    jac.setZero();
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
  /// Problem::validate).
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
};

}  // namespace dfmrac
