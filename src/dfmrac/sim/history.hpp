#pragma once
// Delay line for delayed quantities, e.g. W_hat(t - tau) in (19) and d_hat_i(t - tau_di) in (58).
//
// Values are stored at the grid points t_j = j h. With tau = N h (N >= 1 whole), an RK stage at
// t_k + c h (0 <= c <= 1) reads
//     v(t_k + c h - tau) = (1 - c) v_{k-N} + c v_{k-N+1}       (docs/theory.md, section 1)
// which is exact at grid points (c = 0 or 1). Indices before the first stored value return the
// initial history v(theta), theta in [-tau, 0). The ring holds N + 1 slots, so a read costs the
// same for any N and nothing is allocated after construction. The width (doubles per sample) is
// a run-time value (DelayLine) or, for the fixed-size kernels, a compile-time one (DelayLineOf<W>),
// whose copy loops unroll (docs/testing.md, "Benchmarks", gives what that saves).
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace dfmrac {

/// Width: doubles per sample, or kRuntimeWidth to take it from the constructor.
constexpr int kRuntimeWidth = -1;

template <int Width = kRuntimeWidth>
class DelayLineOf {
 public:
  DelayLineOf() = default;
  /// `width` doubles per sample (equal to Width unless that is kRuntimeWidth); `initial` (size
  /// width) is the history before t = 0.
  DelayLineOf(int delay_steps, int width, const double* initial)
      : n_(delay_steps),
        w_(width),
        head_(delay_steps),
        ring_(static_cast<std::size_t>(delay_steps + 1) * width),
        init_(initial, initial + width) {
    if (Width != kRuntimeWidth && width != Width) throw std::logic_error("DelayLineOf: width differs from Width");
  }

  int delay_steps() const { return n_; }
  int width() const { return Width == kRuntimeWidth ? w_ : Width; }
  /// Number of values pushed so far.
  long count() const { return count_; }

  /// Stores the value at the next grid point.
  void push(const double* v) {
    head_ = head_ == n_ ? 0 : head_ + 1;
    const int w = width();
    double* slot = &ring_[static_cast<std::size_t>(head_) * w];
    for (int i = 0; i < w; ++i) slot[i] = v[i];
    ++count_;
  }

  /// The value `lag` grid steps before the latest pushed one (lag 0 = latest, lag <= N), or
  /// the initial history if that point lies before the first push.
  const double* at_lag(int lag) const {
    if (count_ - 1 - lag < 0) return init_.data();
    const int slot = head_ >= lag ? head_ - lag : head_ - lag + n_ + 1;
    return &ring_[static_cast<std::size_t>(slot) * width()];
  }

  /// v(t_k + c h - N h), with t_k the latest pushed grid point; c in [0, 1].
  void read(double c, double* out) const {
    const int w = width();
    const double* a = at_lag(n_);
    if (c == 0.0) {
      for (int i = 0; i < w; ++i) out[i] = a[i];
      return;
    }
    const double* b = at_lag(n_ - 1);
    if (c == 1.0) {
      for (int i = 0; i < w; ++i) out[i] = b[i];
      return;
    }
    for (int i = 0; i < w; ++i) out[i] = (1.0 - c) * a[i] + c * b[i];
  }

 private:
  int n_ = 1;
  int w_ = 0;
  long count_ = 0;
  int head_ = 0;  // slot of the latest value (the ring holds N + 1 slots)
  std::vector<double> ring_;
  std::vector<double> init_;
};

using DelayLine = DelayLineOf<>;

}  // namespace dfmrac
