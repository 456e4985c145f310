// The worst-case weight searches of a simulation study's [worst_case] table (study_detail.hpp;
// docs/theory.md section 6). Each search replaces W(t)'s signal of the point's problem by an
// admissible one (|w(t)| <= w* = the scenario signal's bound, so Theorem 1's w* is unchanged) and
// maximises the tail max |e| with NLopt. A run that diverges has no tail maximum: the search
// treats it as worse than any completed run, and its result is then unknown (NaN).
#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <vector>

#include "dfmrac/signals.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/workflows/study_detail.hpp"

namespace dfmrac::detail {

namespace {

constexpr double kDiverged = 1e300;  // the objective of a run that never reached its tail

struct Search {
  Problem p;
  Signal signal;
  bool bang_bang = false;
  double best = -1.0;  // the largest objective seen (kDiverged once a run diverged)
  long evaluations = 0;

  double objective(unsigned n, const double* x) {
    if (bang_bang) {
      signal.switch_s.assign(x, x + n);
      std::sort(signal.switch_s.begin(), signal.switch_s.end());  // any vector is a set of times
    } else {
      signal.values.assign(x, x + n);
    }
    p.w_signal = signal;
    const SimulationResult r = simulate(p);
    ++evaluations;
    const double f = r.completed() && !std::isnan(r.metrics.max_e_tail) ? r.metrics.max_e_tail : kDiverged;
    best = std::max(best, f);
    return f;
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

double result(const Search& s) { return s.best >= kDiverged ? NAN : s.best; }

}  // namespace

double worst_piecewise(const Problem& p, int segments, int evaluations) {
  Search s{p, {}, false};
  s.signal.kind = Signal::Kind::kPiecewise;
  s.signal.amplitude = p.w_signal.bound();
  s.signal.hold_s = p.run.duration_s / segments;
  std::vector<double> x(static_cast<std::size_t>(segments), 0.0);
  maximise(nlopt::GN_DIRECT_L, s, x, -1.0, 1.0, evaluations * 2 / 3);
  maximise(nlopt::LN_BOBYQA, s, x, -1.0, 1.0, evaluations - evaluations * 2 / 3);
  return result(s);
}

double worst_bang_bang(const Problem& p, int switches, int starts, int evaluations_per_start) {
  Search s{p, {}, true};
  s.signal.kind = Signal::Kind::kBangBang;
  s.signal.amplitude = p.w_signal.bound();
  const double T = p.run.duration_s;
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
  return result(s);
}

}  // namespace dfmrac::detail
