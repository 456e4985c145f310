#pragma once
// The step-response figures of merit (internal; Metrics::step_* in simulator.hpp, docs/scenarios.md
// "Step-response figures of merit"), measured point by point on the grid.
//
// They are defined where every reference signal is a step or a constant: from the last step time
// t0, state i moves from y0 (x_i at the last grid point before t0) towards its target y_f, the reference model's steady
// state -Am^-1 Bm r for the final command. With D = y_f - y0 (a state whose |D| <= 1e-12 (1 + |y_f|), or that is
// outside the design model, is not tracked: NaN):
//   overshoot = 100 max(0, max_{t >= t0} sgn(D) (x_i - y_f)) / |D|   (percent)
//   rise time = t_90 - t_10, t_p the first time sgn(D) (x_i - y0) >= p |D|  (NaN: never reached 90 %)
//   settling  = the last time |x_i - y_f| crosses into band |D|, less t0  (NaN: outside at the end)
//   peak time = the time of the largest sgn(D) x_i, less t0                (NaN: no overshoot, no peak)
// Crossing times are interpolated linearly between grid points; the peak is a grid point's. A step on
// a grid point enters the last RK4 stage of the step that ends there, which moves the response
// about h/6 earlier: the times are within h/4 of the exact ones (tests/unit/test_step_response.cpp).
#include <Eigen/Dense>
#include <cmath>
#include <string>

namespace dfmrac {
struct Problem;
struct Metrics;
}  // namespace dfmrac

namespace dfmrac::detail {

/// Whether the figures of merit are defined for `p`, and their command: t0 and the targets.
struct StepCommand {
  bool applicable = false;
  std::string reason;  ///< why not
  double t0 = 0.0;
  Eigen::VectorXd target;   ///< y_f per state
  Eigen::VectorXi tracked;  ///< 1 for a state in the design model, else 0
};
StepCommand step_command(const Problem& p);

class StepResponse {
 public:
  StepResponse(const Problem& p, double h);

  /// Whether the figures are defined for the problem (add() does nothing otherwise).
  bool applicable() const { return cmd_.applicable; }

  /// Grid point k at time t with state x (every grid point, in order, from k = 0).
  template <class X>
  void add(long k, double t, const X& x) {
    if (!cmd_.applicable || k < k0_) return;
    if (k == k0_) return start(t, x);
    for (Eigen::Index i = 0; i < n_; ++i) {
      if (!(mag_(i) > 0.0)) continue;
      const double v = dir_(i) * (x(i) - y0_(i)), prev = prev_(i);  // progress towards the target
      for (int p = 0; p < 2; ++p)
        if (std::isnan(cross_(i, p)) && v >= level_[p] * mag_(i))
          cross_(i, p) = interpolate(prev, v, level_[p] * mag_(i), t);
      if (v - mag_(i) > peak_(i)) peak_(i) = v - mag_(i), peak_t_(i) = t;
      const double band = band_ * mag_(i), d = std::abs(v - mag_(i)), dprev = std::abs(prev - mag_(i));
      if (dprev > band && d <= band) settle_(i) = interpolate(dprev, d, band, t);
      prev_(i) = v;
    }
    t_prev_ = t;
  }

  /// The figures of merit into `m` (n entries each; NaN where undefined), for a run whose last
  /// grid point was at t_end; `completed` false makes the settling times NaN.
  void finish(Metrics& m, bool completed) const;

 private:
  template <class X>
  void start(double t, const X& x) {
    for (Eigen::Index i = 0; i < n_; ++i) {
      y0_(i) = x(i);
      const double d = cmd_.target(i) - x(i);
      const bool moves = cmd_.tracked(i) && std::abs(d) > 1e-12 * (1.0 + std::abs(cmd_.target(i)));
      mag_(i) = moves ? std::abs(d) : 0.0;
      dir_(i) = d < 0.0 ? -1.0 : 1.0;
      prev_(i) = 0.0;
    }
    t_prev_ = t;
  }
  // The time at which a value going from a (at t_prev_) to b (at t) reaches `level`.
  double interpolate(double a, double b, double level, double t) const {
    return b == a ? t : t_prev_ + (level - a) / (b - a) * (t - t_prev_);
  }

  StepCommand cmd_;
  Eigen::Index n_ = 0;
  long k0_ = 0;
  double band_ = 0.02, t_prev_ = 0.0;
  static constexpr double level_[2] = {0.1, 0.9};
  Eigen::VectorXd y0_, mag_, dir_, prev_, peak_, peak_t_, settle_;
  Eigen::MatrixXd cross_;  ///< n x 2: t_10, t_90
};

}  // namespace dfmrac::detail
