#pragma once
// The truth model as expressions in the scenario file: plant.drift (n expressions f(x, t)),
// uncertainty.delta (m expressions Delta(x, t)) and the [parameters] table, parsed by muparser
// (Debian's libmuparser-dev). An expression sees the states x1 .. xn, the time t, every
// parameter by name, and muparser's functions (abs, sign, sqrt, exp, sin, min, max, ..., and the
// ternary c ? a : b). docs/scenarios.md "Your own plant" documents the keys.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dfmrac/dynamics.hpp"

namespace dfmrac {

struct ExpressionSpec {
  std::vector<std::string> drift;        ///< plant.drift: n expressions, or empty (A x)
  std::vector<std::string> uncertainty;  ///< uncertainty.delta: m expressions, or empty (W' sigma + b)
  std::vector<std::pair<std::string, double>> parameters;  ///< [parameters], in file order
  bool empty() const { return drift.empty() && uncertainty.empty(); }
};

/// The longest expression (characters) and the most parameters a scenario may hold.
constexpr std::size_t kMaxExpressionLength = 4096;
constexpr std::size_t kMaxParameters = 1024;

/// Parses and checks every expression for a plant of n states and m inputs: InputError naming the
/// key (plant.drift[2]: ...) for a syntax error, an unknown name, a wrong count or a bad
/// parameter name. The result's evaluators each own their parsers (one per run and thread).
std::shared_ptr<const Dynamics> make_expression_dynamics(const ExpressionSpec& spec, int n, int m);

/// The estimator's basis as expressions: uncertainty.basis = "expressions", uncertainty.functions =
/// s expressions of x1 .. xn and the [parameters] (no t: sigma is a function of x). Shared by every
/// run; each run evaluates through its own Evaluator.
class ExpressionBasis {
 public:
  class Evaluator {
   public:
    virtual ~Evaluator() = default;
    virtual void eval(const double* x, double* sigma) = 0;
  };
  /// Parses and checks every function (InputError naming uncertainty.functions[i]).
  ExpressionBasis(std::vector<std::string> functions, std::vector<std::pair<std::string, double>> parameters, int n);
  int size() const { return static_cast<int>(functions_.size()); }
  int states() const { return n_; }
  const std::vector<std::string>& functions() const { return functions_; }
  std::unique_ptr<Evaluator> evaluator() const;

 private:
  std::vector<std::string> functions_;
  std::vector<std::pair<std::string, double>> parameters_;
  int n_;
};

/// A parameter name is an identifier ([A-Za-z_][A-Za-z0-9_]*, at most 64 characters) other than
/// t, x1, x2, ... and muparser's own names; InputError naming parameters.<name> otherwise.
void check_parameter_name(const std::string& name);

}  // namespace dfmrac
