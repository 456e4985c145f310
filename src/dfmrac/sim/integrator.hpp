#pragma once
// Classical fixed-step Runge-Kutta 4:
//   k1 = f(t, y),            k2 = f(t + h/2, y + h/2 k1),
//   k3 = f(t + h/2, y + h/2 k2),  k4 = f(t + h, y + h k3),
//   y <- y + h/6 (k1 + 2 k2 + 2 k3 + k4).
// f is called as f(t, c, y, dy) with c in {0, 1/2, 1} the stage's fraction of the step, which the
// simulator uses to read delayed values from a DelayLine. The state type needs
// lincomb(out, a, s, b): out = a + s b, also when out is a; scratch is passed in so that a step
// allocates nothing.
#include <Eigen/Dense>

namespace dfmrac {

template <class V>
void lincomb(Eigen::MatrixBase<V>& out, const Eigen::MatrixBase<V>& a, double s, const Eigen::MatrixBase<V>& b) {
  out.derived().noalias() = a + s * b;
}
inline void lincomb(double& out, double a, double s, double b) { out = a + s * b; }

template <class State>
struct Rk4Scratch {
  State k1, k2, k3, k4, tmp;
  explicit Rk4Scratch(const State& like) : k1(like), k2(like), k3(like), k4(like), tmp(like) {}
};

/// One step when w.k1 = f(t, 0, y) is already known (the simulator evaluates the grid point
/// once for its outputs and reuses it as the first stage).
template <class State, class F>
void rk4_step_from_k1(F&& f, double t, double h, State& y, Rk4Scratch<State>& w) {
  lincomb(w.tmp, y, 0.5 * h, w.k1);
  f(t + 0.5 * h, 0.5, w.tmp, w.k2);
  lincomb(w.tmp, y, 0.5 * h, w.k2);
  f(t + 0.5 * h, 0.5, w.tmp, w.k3);
  lincomb(w.tmp, y, h, w.k3);
  f(t + h, 1.0, w.tmp, w.k4);
  // y += h/6 (k1 + 2 k2 + 2 k3 + k4), as three lincombs into scratch then one into y in place.
  lincomb(w.tmp, w.k1, 2.0, w.k2);
  lincomb(w.k1, w.tmp, 2.0, w.k3);
  lincomb(w.tmp, w.k1, 1.0, w.k4);
  lincomb(y, y, h / 6.0, w.tmp);
}

template <class State, class F>
void rk4_step(F&& f, double t, double h, State& y, Rk4Scratch<State>& w) {
  f(t, 0.0, y, w.k1);
  rk4_step_from_k1(f, t, h, y, w);
}

}  // namespace dfmrac
