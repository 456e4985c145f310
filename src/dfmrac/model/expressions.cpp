#include "dfmrac/expressions.hpp"

#include <muParser.h>

#include <cctype>
#include <cmath>
#include <set>

#include "dfmrac/error.hpp"

namespace dfmrac {

namespace {

bool state_variable(const std::string& name) {
  if (name.size() < 2 || name[0] != 'x') return false;
  for (std::size_t i = 1; i < name.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
  return true;
}

double floor_fn(double v) { return std::floor(v); }

using Parameters = std::vector<std::pair<std::string, double>>;

// Parsers of a list of expressions, bound to this object's variables [x1 .. xn, t] (so it is
// neither copied nor moved: its owner, an evaluator, lives on the heap). eval() allocates nothing.
class CompiledList {
 public:
  CompiledList(const std::vector<std::string>& texts, const std::string& key, const Parameters& parameters, int n,
               bool with_t)
      : vars_(static_cast<std::size_t>(n) + 1, 0.0), n_(n), parsers_(texts.size()) {
    const std::string names =
        "x1 .. x" + std::to_string(n) + (with_t ? ", t" : "") + ", the [parameters] and muparser's functions";
    for (std::size_t i = 0; i < texts.size(); ++i) {
      const std::string where = element_key(key, i) + " = \"" + texts[i] + "\"";
      mu::Parser& p = parsers_[i];
      try {
        for (int k = 0; k < n; ++k) p.DefineVar("x" + std::to_string(k + 1), &vars_[static_cast<std::size_t>(k)]);
        if (with_t) p.DefineVar("t", &vars_[static_cast<std::size_t>(n)]);
        p.DefineFun("floor", floor_fn);  // muparser 2.3 has rint but no floor (signals' phases need it)
        for (const auto& [name, value] : parameters) p.DefineConst(name, value);
        p.SetExpr(texts[i]);
        p.Eval();  // compiles to bytecode: later calls do not parse
        if (p.GetNumResults() != 1)
          throw InputError(where + ": one expression per entry (this one has " + std::to_string(p.GetNumResults()) +
                           ", separated by commas)");
      } catch (const mu::Parser::exception_type& e) {
        throw InputError(where + ": " + e.GetMsg() + " (allowed names: " + names + ")");
      }
    }
  }
  CompiledList(const CompiledList&) = delete;
  CompiledList& operator=(const CompiledList&) = delete;

  void eval(double t, const double* x, double* out) {
    for (int i = 0; i < n_; ++i) vars_[static_cast<std::size_t>(i)] = x[i];
    vars_[static_cast<std::size_t>(n_)] = t;
    for (std::size_t i = 0; i < parsers_.size(); ++i) out[i] = parsers_[i].Eval();
  }

 private:
  std::vector<double> vars_;
  int n_;
  std::vector<mu::Parser> parsers_;
};

class ExpressionDynamics final : public Dynamics {
 public:
  ExpressionDynamics(ExpressionSpec spec, int n, int m) : spec_(std::move(spec)), n_(n), m_(m) {}
  int states() const override { return n_; }
  int inputs() const override { return m_; }
  bool has_drift() const override { return !spec_.drift.empty(); }
  bool has_uncertainty() const override { return !spec_.uncertainty.empty(); }
  std::string description() const override { return "expressions"; }
  std::unique_ptr<Evaluator> evaluator() const override;

 private:
  ExpressionSpec spec_;
  int n_, m_;
};

class ExpressionEvaluator final : public Dynamics::Evaluator {
 public:
  ExpressionEvaluator(const ExpressionSpec& spec, int n)
      : drift_(spec.drift, "plant.drift", spec.parameters, n, true),
        delta_(spec.uncertainty, "uncertainty.delta", spec.parameters, n, true) {}
  void drift(double t, const double* x, double* f) override { drift_.eval(t, x, f); }
  void uncertainty(double t, const double* x, double* delta) override { delta_.eval(t, x, delta); }

 private:
  CompiledList drift_, delta_;
};

std::unique_ptr<Dynamics::Evaluator> ExpressionDynamics::evaluator() const {
  return std::make_unique<ExpressionEvaluator>(spec_, n_);
}

class BasisEvaluator final : public ExpressionBasis::Evaluator {
 public:
  BasisEvaluator(const std::vector<std::string>& f, const Parameters& parameters, int n)
      : list_(f, "uncertainty.functions", parameters, n, false) {}
  void eval(const double* x, double* sigma) override { list_.eval(0.0, x, sigma); }

 private:
  CompiledList list_;
};

void check_texts(const std::vector<std::string>& texts, std::size_t count, const std::string& key, const char* per) {
  if (texts.empty()) return;
  if (texts.size() != count)
    throw InputError(key + ": " + std::to_string(texts.size()) + " expressions: need " + std::to_string(count) +
                     " (one per " + per + ")");
  for (std::size_t i = 0; i < texts.size(); ++i) {
    const std::string k = element_key(key, i);
    if (texts[i].size() > kMaxExpressionLength)
      throw InputError(k + ": " + std::to_string(texts[i].size()) + " characters: at most " +
                       std::to_string(kMaxExpressionLength));
    if (texts[i].find_first_not_of(" \t") == std::string::npos) throw InputError(k + ": an empty expression");
  }
}

}  // namespace

void check_parameter_name(const std::string& name) {
  const std::string key = "parameters." + name;
  auto bad = [&](const std::string& why) { throw InputError(key + ": " + why); };
  if (name.empty() || name.size() > 64) bad("a name of 1 to 64 characters");
  if (!(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) bad("a name starts with a letter or '_'");
  for (const char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) bad("a name holds letters, digits and '_' only");
  if (name == "t" || state_variable(name)) bad("t and x1, x2, ... are the time and the states, not parameters");
  static const std::set<std::string> reserved = {"_pi",  "_e",   "sin",  "cos",   "tan",   "asin",  "acos", "atan",
                                                 "sinh", "cosh", "tanh", "asinh", "acosh", "atanh", "log2", "log10",
                                                 "log",  "ln",   "exp",  "sqrt",  "sign",  "rint",  "abs",  "min",
                                                 "max",  "sum",  "avg",  "floor", "atan2"};
  if (reserved.count(name)) bad("a muparser function or constant's name");
}

ExpressionBasis::ExpressionBasis(std::vector<std::string> functions,
                                 std::vector<std::pair<std::string, double>> parameters, int n)
    : functions_(std::move(functions)), parameters_(std::move(parameters)), n_(n) {
  if (functions_.empty())
    throw InputError("uncertainty.functions: need at least one function (uncertainty.basis = \"expressions\")");
  check_texts(functions_, functions_.size(), "uncertainty.functions", "basis function");
  evaluator();  // parses every function once, so that an error is found at load
}

std::unique_ptr<ExpressionBasis::Evaluator> ExpressionBasis::evaluator() const {
  return std::make_unique<BasisEvaluator>(functions_, parameters_, n_);
}

std::shared_ptr<const Dynamics> make_expression_dynamics(const ExpressionSpec& spec, int n, int m) {
  if (spec.parameters.size() > kMaxParameters)
    throw InputError("parameters: " + std::to_string(spec.parameters.size()) + " entries: at most " +
                     std::to_string(kMaxParameters));
  for (const auto& [name, value] : spec.parameters) {
    check_parameter_name(name);
    if (!std::isfinite(value)) throw InputError("parameters." + name + ": need a finite number");
  }
  check_texts(spec.drift, static_cast<std::size_t>(n), "plant.drift", "state");
  check_texts(spec.uncertainty, static_cast<std::size_t>(m), "uncertainty.delta", "input");
  auto d = std::make_shared<ExpressionDynamics>(spec, n, m);
  d->evaluator();  // parses every expression once, so that an error is found at load
  return d;
}

}  // namespace dfmrac
