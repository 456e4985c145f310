#pragma once
// Scalar time signals for reference inputs r(t) and ideal weights W(t) (docs/theory.md, section 6).
//
//   constant  a
//   step      a * [t >= t0]
//   square    +a on [k P, k P + P/2), -a on [k P + P/2, (k+1) P)   (starts at +a)
//   sine      a sin(w t + phi)
//   chirp     a sin(w0 t + (w1 - w0) t^2 / (2 T)) for t <= T, then continues at w1 (rad/s)
//   noise     a (2 u_k - 1), u_k ~ U[0,1) i.i.d., held on [k h, (k+1) h); u_k is a pure
//             function of (seed, k), so a run is the same on every machine and thread count
//   doublet   +a on [t0, t0 + w), -a on [t0 + w, t0 + 2 w), 0 elsewhere
//   piecewise a v_k on [k h, (k+1) h), k = 0..K-1, and a v_{K-1} after (the worst-case search)
//   bang_bang +a, flipping sign at each of the times t_1 <= t_2 <= ... (the worst-case search)
//   feedback  +-a chosen from the closed loop's state at the grid points, held for hold_s (0: one
//             step): an adversary for W(t) only (docs/theory.md, section 6). It is not a function
//             of t: the kernel decides its value (kernel.hpp, feedback_weight) and operator() is NaN.
//   table     a v(t), v linear between the points (t_k, v_k), v_0 before t_0 and the last v after
//             the last t (a measured or computed signal: python-control's forced_response(T, U))
//
// A Signal is an immutable value; evaluation is const and allocation-free.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dfmrac {

struct Signal {
  enum class Kind {
    kConstant,
    kStep,
    kSquare,
    kSine,
    kChirp,
    kNoise,
    kDoublet,
    kPiecewise,
    kBangBang,
    kFeedback,
    kTable
  };
  /// The feedback adversary's switching function f; W(t) = W0 a sgn(f) (docs/theory.md, section 6):
  /// drive_error f = sigma' W0 Lambda B'P e (raises e'Pe fastest), oppose_estimate f = -<W0, W_hat>
  /// (makes |W~| largest), lyapunov f = sigma' W0 Lambda B'P e - sum_j <W0_j, W_hat_j> / gamma2_j
  /// (raises the functional of Theorem 1 with alpha = 1 fastest; DF-MRAC only).
  enum class Policy { kDriveError, kOpposeEstimate, kLyapunov };
  Kind kind = Kind::kConstant;
  Policy policy = Policy::kDriveError;  ///< feedback
  double amplitude = 1.0;
  double time_s = 0.0;           ///< step time, doublet start
  double period_s = 1.0;         ///< square
  double freq_rad_s = 1.0;       ///< sine
  double phase_rad = 0.0;        ///< sine
  double f0_rad_s = 0.5;         ///< chirp start frequency
  double f1_rad_s = 50.0;        ///< chirp end frequency
  double sweep_s = 20.0;         ///< chirp sweep duration T
  double hold_s = 0.05;          ///< noise, piecewise: sample-and-hold interval; feedback: decision interval
  double width_s = 1.0;          ///< doublet half-width
  std::uint64_t seed = 1;        ///< noise seed
  std::vector<double> values;    ///< piecewise values v_k (hold_s each); table values at times_s
  std::vector<double> times_s;   ///< table: the times t_k, increasing
  std::vector<double> switch_s;  ///< bang_bang switching times, non-decreasing

  double operator()(double t) const;
  /// piecewise: the index k of the value in force at t (0 before 0, the last after the last piece).
  std::size_t piecewise_index(double t) const;
  /// table: v(t) linearly interpolated between (times_s, values), held before the first time and after
  /// the last (the amplitude not applied).
  double table_at(double t) const;
  /// sup_t |s(t)|; used for w* in the bounds.
  double bound() const;
  /// Throws InputError naming `key` (e.g. "uncertainty.signal") if a parameter is out of range.
  void validate(const std::string& key) const;
  void validate_table(const std::string& key) const;

  static Kind kind_from_string(const std::string& name, const std::string& key);
  static const char* kind_name(Kind k);
  static Policy policy_from_string(const std::string& name, const std::string& key);
};

/// Uniform [0,1) from (seed, index): splitmix64 finaliser on a combined key.
double hash_uniform(std::uint64_t seed, std::uint64_t index);

inline double Signal::table_at(double t) const {
  if (t <= times_s.front()) return values.front();
  if (t >= times_s.back()) return values.back();
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(times_s.begin(), times_s.end(), t) - times_s.begin());
  const double t0 = times_s[k - 1], t1 = times_s[k];
  return values[k - 1] + (t - t0) / (t1 - t0) * (values[k] - values[k - 1]);
}

inline std::size_t Signal::piecewise_index(double t) const {
  const double k = std::floor(t / hold_s);
  const std::size_t last = values.size() - 1;
  return k <= 0.0 ? 0 : k >= static_cast<double>(last) ? last : static_cast<std::size_t>(k);
}

// Evaluated at every RK stage: defined here so that it inlines into the kernel.
inline double Signal::operator()(double t) const {
  switch (kind) {
    case Kind::kConstant:
      return amplitude;
    case Kind::kStep:
      return t >= time_s ? amplitude : 0.0;
    case Kind::kSquare: {
      const double phase = t / period_s - std::floor(t / period_s);
      return phase < 0.5 ? amplitude : -amplitude;
    }
    case Kind::kSine:
      return amplitude * std::sin(freq_rad_s * t + phase_rad);
    case Kind::kChirp: {
      if (t <= sweep_s) return amplitude * std::sin(f0_rad_s * t + (f1_rad_s - f0_rad_s) * t * t / (2.0 * sweep_s));
      const double phase_T = f0_rad_s * sweep_s + (f1_rad_s - f0_rad_s) * sweep_s / 2.0;
      return amplitude * std::sin(phase_T + f1_rad_s * (t - sweep_s));
    }
    case Kind::kNoise: {
      // Clamped into int64's range before the cast (validate() keeps t / hold_s far below it).
      const double k = std::fmin(std::fmax(std::floor(t / hold_s), -9.0e18), 9.0e18);
      const auto index = static_cast<std::uint64_t>(static_cast<std::int64_t>(k));
      return amplitude * (2.0 * hash_uniform(seed, index) - 1.0);
    }
    case Kind::kDoublet:
      if (t < time_s || t >= time_s + 2.0 * width_s) return 0.0;
      return t < time_s + width_s ? amplitude : -amplitude;
    case Kind::kPiecewise:
      return amplitude * values[piecewise_index(t)];
    case Kind::kBangBang: {
      const auto flips = std::upper_bound(switch_s.begin(), switch_s.end(), t) - switch_s.begin();
      return flips % 2 ? -amplitude : amplitude;
    }
    case Kind::kFeedback:
      return NAN;  // decided by the kernel from the state
    case Kind::kTable:
      return amplitude * table_at(t);
  }
  return 0.0;
}

}  // namespace dfmrac
