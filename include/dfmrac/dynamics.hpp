#pragma once
// A plant of one's own: the truth model's drift f(x, t) and matched uncertainty Delta(x, t), given
// as code (this interface, or make_dynamics with two callables) or as expressions in the scenario
// file (expressions.hpp). With them the simulated plant is
//   xdot = f(x, t) + B Lambda (u_act + Delta(x, t)) + Br r + d0 + f_u(t)
// where f replaces A x (when has_drift) and Delta replaces W(t)' sigma(x) + b (when
// has_uncertainty). A, B still give the design model: the nominal controller, the reference model
// and P. docs/scenarios.md "Your own plant" documents the keys; docs/theory.md section 10 says which
// bounds such a run has (none: no theorem here covers a nonlinear drift or a residual outside the
// estimator's basis).
//
// Threads: the Problem holds one Dynamics, shared by every run; each run asks it for its own
// Evaluator (which may keep scratch state), so evaluate() is never called on one Evaluator from two
// threads. The kernel calls drift() and uncertainty() at every RK4 stage; they must not allocate
// if the step is to stay allocation-free (tests/unit/test_no_alloc.cpp checks the expression plant).
#include <functional>
#include <memory>
#include <string>
#include <utility>

namespace dfmrac {

class Dynamics {
 public:
  /// Per-run evaluation. x has states() entries; f has states(), delta inputs().
  class Evaluator {
   public:
    virtual ~Evaluator() = default;
    virtual void drift(double t, const double* x, double* f) = 0;
    virtual void uncertainty(double t, const double* x, double* delta) = 0;
  };

  virtual ~Dynamics() = default;
  virtual int states() const = 0;
  virtual int inputs() const = 0;
  virtual bool has_drift() const = 0;        ///< f(x, t) replaces A x
  virtual bool has_uncertainty() const = 0;  ///< Delta(x, t) replaces W(t)' sigma(x) + b
  virtual std::unique_ptr<Evaluator> evaluator() const = 0;
  /// One line for summaries ("expressions", "C++ functions", "Python callables").
  virtual std::string description() const = 0;
};

/// A Dynamics from two callables, void(double t, const double* x, double* out); an empty
/// std::function leaves that part to the matrices (A x, or W(t)' sigma(x) + b). The callables are
/// shared by every run, so they must be safe to call from several threads at once.
class FunctionDynamics final : public Dynamics {
 public:
  using Fn = std::function<void(double, const double*, double*)>;
  FunctionDynamics(int n, int m, Fn drift, Fn uncertainty, std::string description = "C++ functions")
      : n_(n), m_(m), drift_(std::move(drift)), delta_(std::move(uncertainty)), description_(std::move(description)) {}
  int states() const override { return n_; }
  int inputs() const override { return m_; }
  bool has_drift() const override { return static_cast<bool>(drift_); }
  bool has_uncertainty() const override { return static_cast<bool>(delta_); }
  std::string description() const override { return description_; }
  std::unique_ptr<Evaluator> evaluator() const override { return std::make_unique<Eval>(*this); }

 private:
  struct Eval final : Evaluator {
    explicit Eval(const FunctionDynamics& d) : d_(d) {}
    void drift(double t, const double* x, double* f) override { d_.drift_(t, x, f); }
    void uncertainty(double t, const double* x, double* delta) override { d_.delta_(t, x, delta); }
    const FunctionDynamics& d_;
  };
  int n_, m_;
  Fn drift_, delta_;
  std::string description_;
};

inline std::shared_ptr<const Dynamics> make_dynamics(int n, int m, FunctionDynamics::Fn drift,
                                                     FunctionDynamics::Fn uncertainty) {
  return std::make_shared<FunctionDynamics>(n, m, std::move(drift), std::move(uncertainty));
}

}  // namespace dfmrac
