#pragma once
// The tail max|e| of a run as a function of a piecewise-constant W(t), with its gradient
// (internal; docs/theory.md section 6, "The gradient search").
//
// The run is the scalar kernel's on the lanes' row (n = m = s = rdim = q = 1, law none, mrac or
// dfmrac's Original row; lanes.hpp's lane_structure), recomputed here in the same operations and
// order, so that the value is the one simulate() gives (tests/unit/test_tail_gradient.cpp). The
// gradient is that of this discrete map (RK4 and the delay line), not of the ODE: a forward sweep
// stores each grid point, and a backward sweep recomputes one step at a time on a small tape and
// carries the adjoints back (reverse-mode differentiation), so one gradient costs a few runs
// whatever the number of pieces.
#include <cstddef>
#include <string>
#include <vector>

#include "dfmrac/signals.hpp"
#include "dfmrac/sim/lane_data.hpp"

namespace dfmrac {
struct Problem;
}  // namespace dfmrac

namespace dfmrac::detail {

class TailGradient {
 public:
  /// The most grid points a run may have: the forward sweep stores 8 numbers of each.
  static constexpr long kMaxSteps = 5'000'000;

  /// W(t) = W0 w* v_j on piece j of `pieces` equal pieces of [0, run.duration_s] (w*: the bound of
  /// p's W(t) signal, so Theorem 1's w* is unchanged), the last value held after the end. Throws
  /// InputError, naming `key`, when p is outside the row or has more than kMaxSteps steps.
  TailGradient(const Problem& p, int pieces, const std::string& key);

  std::size_t pieces() const { return signal_.values.size(); }
  /// The piecewise W(t) signal with values v (what simulate() would be given).
  const Signal& signal(const std::vector<double>& v);

  /// The tail max |e| with the values v, as simulate() gives it; NaN when the run diverges. With
  /// `gradient`, also its gradient in v there (that of the tail's first largest |e|: the maximum is
  /// not differentiable where two grid points tie).
  double operator()(const std::vector<double>& v, std::vector<double>* gradient);

 private:
  double forward();
  void backward(std::vector<double>& gradient) const;

  LaneIn c_;
  LaneLaw law_ = LaneLaw::kDfmrac;
  double h_ = 0.0, amplitude_ = 0.0;
  long steps_ = 0, tail_ = 0;
  Signal r_, signal_;
  // The forward sweep: grid point k's state (x, xm, w) and rates (k1), W_hat and e, and the grid
  // point of the first largest tail |e|.
  std::vector<double> z_, k1_, what_, e_;
  long argmax_ = -1;
};

}  // namespace dfmrac::detail
