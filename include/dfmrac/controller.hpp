#pragma once
// The adaptive law as a component: a sampled controller to embed in one's own simulator or
// flight-software loop. Built from a scenario's Problem (its law, nominal gains, reference model,
// P and basis; the plant's own terms, actuators and truth are not used), it is stepped at a fixed
// sample time T:
//
//   dfmrac::Controller c(problem);            // T = problem.run.step_s
//   c.reset();
//   for (k = 0; ...; ++k) u = c.step(k * T, x, r);   // then hold u over [k T, (k + 1) T)
//
// Each step takes the measured state x(t_k) and the reference r(t_k), returns u(t_k) of (4), (56),
// (67) for every law (none, MRAC, DF-MRAC with each Table 1 row, the input law), then advances the
// controller's own states (the reference model, MRAC's weights, the windows and filters of the q,
// k and composite rows) over [t_k, t_k + T] by one RK4 step with x and r held. DF-MRAC's delayed
// weights are the controller's own samples (tau a whole number of T). docs/embedding.md has the
// loop in C++ and Python and how it converges to the continuous law (at first order in T).
//
// A step allocates nothing (tests/unit/test_no_alloc.cpp). A Controller is not shared between threads.
#include <Eigen/Dense>
#include <memory>

#include "dfmrac/problem.hpp"

namespace dfmrac {

class Controller {
 public:
  /// The sample time is problem.run.step_s. InputError if the problem does not validate.
  explicit Controller(const Problem& problem);
  /// The same law at sample time T: tau, the windows and the input law's delay must be whole
  /// numbers of T (InputError naming the key otherwise).
  Controller(const Problem& problem, double sample_time_s);
  ~Controller();
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;

  int states() const;      ///< n, the size of x
  int inputs() const;      ///< m, the size of u
  int references() const;  ///< rdim, the size of r
  double sample_time() const;
  long samples() const;  ///< steps since reset()

  /// Back to t = 0: the reference model at reference.xm0, the weights' history as the scenario's.
  void reset();
  /// u(t_k). t must be the next sample time k T (k = samples()), x n entries, r rdim entries:
  /// InputError otherwise, and for a non-finite x or r. A step whose u or W_hat is non-finite
  /// throws std::runtime_error naming the time; the controller then needs reset().
  const Eigen::VectorXd& step(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::VectorXd>& r);

  /// After the step at t_k: W_hat(t_k) (s x m), D_hat(t_k) of the input law (q entries, zero
  /// without it), and the reference model's state at the next sample, x_m(t_k + T).
  Eigen::MatrixXd weights() const;
  Eigen::VectorXd reference_state() const;
  Eigen::VectorXd input_estimate() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dfmrac
