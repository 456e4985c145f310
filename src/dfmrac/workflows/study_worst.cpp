// The worst-case weight searches of a simulation study's [worst_case] table (study_detail.hpp;
// docs/theory.md section 6). Each search replaces W(t)'s signal of the point's problem by an
// admissible one (|w(t)| <= w* = the scenario signal's bound, so Theorem 1's w* is unchanged) and
// maximises the tail max |e| with NLopt. A run that diverges has no tail maximum: the search
// treats it as worse than any completed run, and its result is then unknown (NaN).
#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <vector>

#include "dfmrac/sim/tail_gradient.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/workflows/study_detail.hpp"

namespace dfmrac::detail {

namespace {

constexpr double kDiverged = 1e300;  // what the optimiser sees for a run that never reached its tail

// The optimiser's view of a search: a point x is the signal's values (piecewise) or its switching
// times (bang-bang); it keeps the largest objective seen, whatever the optimiser returns.
struct Search {
  const SignalObjective& f;
  Signal signal;
  double best = -1.0;  // the largest objective seen (kDiverged once a run diverged)
  Signal best_signal;  // its signal

  double objective(unsigned n, const double* x) {
    if (signal.kind == Signal::Kind::kBangBang) {
      signal.switch_s.assign(x, x + n);
      std::sort(signal.switch_s.begin(), signal.switch_s.end());  // any vector is a set of times
    } else {
      signal.values.assign(x, x + n);
    }
    const double v = f(signal);
    const double seen = std::isnan(v) ? kDiverged : v;
    if (seen > best) best = seen, best_signal = signal;
    return seen;
  }
  double result(Signal* best_out) const {
    if (best_out) *best_out = best_signal;
    return best >= kDiverged ? NAN : best;
  }
};

double objective(unsigned n, const double* x, double*, void* data) {
  return static_cast<Search*>(data)->objective(n, x);
}

// Maximises from x with `evaluations` calls; NLopt's round-off stop keeps the best point found.
void maximise(nlopt::algorithm algorithm, Search& s, std::vector<double>& x, double lo, double hi, int evaluations) {
  nlopt::opt o(algorithm, static_cast<unsigned>(x.size()));
  o.set_lower_bounds(std::vector<double>(x.size(), lo));
  o.set_upper_bounds(std::vector<double>(x.size(), hi));
  o.set_max_objective(objective, &s);
  o.set_maxeval(evaluations);
  double f = 0.0;
  try {
    o.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
  }
}

// The tail max |e| of p with `signal` as W(t)'s signal; NaN if the run never reached its tail. The
// searches run without the step check: the study checks the best signal of each (worst_case).
SignalObjective tail_error(const Problem& p) {
  Problem unchecked = p;
  unchecked.run.step_check = false;
  return [q = std::move(unchecked)](const Signal& signal) mutable {
    q.w_signal = signal;
    const SimulationResult r = simulate(q);
    return r.completed() ? r.metrics.max_e_tail : NAN;
  };
}

// The greedy drive_error policy (docs/theory.md section 6) as values of f's pieces: decided at each
// piece's start where a piece is whole steps, else every step and averaged over the piece; zeros when
// that run diverges (the search then starts from W = 0).
std::vector<double> greedy_values(const Problem& p, const TailGradient& f) {
  Problem q = p;
  const double h = p.run.step_s, hold = p.run.duration_s / static_cast<double>(f.pieces());
  const double per_piece = hold / h;
  q.w_signal = Signal{};
  q.w_signal.kind = Signal::Kind::kFeedback;
  q.w_signal.policy = Signal::Policy::kDriveError;
  q.w_signal.amplitude = p.w_signal.bound();
  const double whole = std::round(per_piece);  // a whole number of steps, as the kernel counts them
  q.w_signal.hold_s = whole >= 1.0 && std::fabs(per_piece - whole) < 1e-9 ? whole * h : 0.0;
  q.run.record_every_s = h;
  std::vector<double> v(f.pieces(), 0.0), count(f.pieces(), 0.0);
  const SimulationResult r = simulate(q);
  const double scale = p.W0(0, 0) * q.w_signal.amplitude;
  if (!r.completed() || scale == 0.0) return v;
  Signal pieces;
  pieces.kind = Signal::Kind::kPiecewise;
  pieces.hold_s = hold;
  pieces.values = v;
  for (long k = 0; k + 1 < static_cast<long>(r.t.size()); ++k) {  // w on [t_k, t_k+1): the last point opens none
    const std::size_t j = pieces.piecewise_index(r.t[static_cast<std::size_t>(k)]);
    v[j] += r.w_true(k, 0) / scale;
    count[j] += 1.0;
  }
  for (std::size_t j = 0; j < v.size(); ++j) v[j] = count[j] > 0.0 ? std::clamp(v[j] / count[j], -1.0, 1.0) : 0.0;
  return v;
}

struct Ascent {
  TailGradient& f;
  GradientSearch& out;
  std::vector<double> g;
  double objective(const std::vector<double>& x, std::vector<double>& grad) {
    const double v = f(x, grad.empty() ? nullptr : &g);
    if (std::isnan(v)) {  // diverged: worse than any, and its size unknown
      out.value = NAN;
      throw nlopt::forced_stop();
    }
    if (std::isnan(out.start_value)) out.start_value = v;
    if (std::isnan(out.value) || v > out.value) out.value = v, out.values = x;
    if (!grad.empty()) grad = g;
    return v;
  }
};

double ascent_objective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  return static_cast<Ascent*>(data)->objective(x, grad);
}

}  // namespace

GradientSearch worst_gradient(const Problem& p, int segments, int evaluations) {
  TailGradient f(p, segments, "worst_case.gradient_segments");
  GradientSearch out;
  std::vector<double> x = greedy_values(p, f);
  Ascent a{f, out, {}};
  nlopt::opt o(nlopt::LD_MMA, static_cast<unsigned>(x.size()));
  o.set_lower_bounds(std::vector<double>(x.size(), -1.0));
  o.set_upper_bounds(std::vector<double>(x.size(), 1.0));
  o.set_max_objective(ascent_objective, &a);
  o.set_maxeval(evaluations);
  double best = 0.0;
  try {
    o.optimize(x, best);
  } catch (const nlopt::forced_stop&) {
    return out;  // a run diverged: value NaN
  } catch (const nlopt::roundoff_limited&) {
  }
  out.signal = f.signal(out.values);
  return out;
}

double search_piecewise(const SignalObjective& f, double amplitude, double duration_s, int segments, int evaluations,
                        Signal* best) {
  Search s{f, {}, -1.0, {}};
  s.signal.kind = Signal::Kind::kPiecewise;
  s.signal.amplitude = amplitude;
  s.signal.hold_s = duration_s / segments;
  std::vector<double> x(static_cast<std::size_t>(segments), 0.0);
  maximise(nlopt::GN_DIRECT_L, s, x, -1.0, 1.0, evaluations * 2 / 3);
  maximise(nlopt::LN_BOBYQA, s, x, -1.0, 1.0, evaluations - evaluations * 2 / 3);
  return s.result(best);
}

double search_bang_bang(const SignalObjective& f, double amplitude, double duration_s, int switches, int starts,
                        int evaluations_per_start, Signal* best) {
  Search s{f, {}, -1.0, {}};
  s.signal.kind = Signal::Kind::kBangBang;
  s.signal.amplitude = amplitude;
  const double T = duration_s;
  const std::size_t K = static_cast<std::size_t>(switches);
  for (int j = 0; j < starts; ++j) {
    // Start 0: equally spaced switches (a square wave of period 2T/(K+1)); the others: sorted
    // uniform times from a fixed stream, so a study's bytes do not depend on the machine.
    std::vector<double> x(K);
    for (std::size_t i = 0; i < K; ++i)
      x[i] = j == 0 ? T * static_cast<double>(i + 1) / static_cast<double>(K + 1)
                    : T * hash_uniform(static_cast<std::uint64_t>(j), i);
    std::sort(x.begin(), x.end());
    maximise(nlopt::LN_BOBYQA, s, x, 0.0, T, evaluations_per_start);
  }
  return s.result(best);
}

double worst_piecewise(const Problem& p, int segments, int evaluations, Signal* best) {
  return search_piecewise(tail_error(p), p.w_signal.bound(), p.run.duration_s, segments, evaluations, best);
}

double worst_bang_bang(const Problem& p, int switches, int starts, int evaluations_per_start, Signal* best) {
  return search_bang_bang(tail_error(p), p.w_signal.bound(), p.run.duration_s, switches, starts, evaluations_per_start,
                          best);
}

}  // namespace dfmrac::detail
