#pragma once
// Shared by the kernel benchmarks: a random problem of a given size, and a kernel stepped over a
// problem without recording (the cost of the kernel alone).
#include <cstdlib>

#include "dfmrac/linalg.hpp"
#include "dfmrac/sim/kernel.hpp"

namespace dfmrac::bench {

/// n states (A random, shifted to be Hurwitz with margin 1), m inputs, rd sine references, the
/// sigmoid basis over the first `basis_states` states, W(t) = W0 times a 5 s square wave, K1 = 0
/// (Am = A), Q = I, DF-MRAC with the original row; the caller sets the law's gains and validates.
inline Problem random_problem(int n, int m, int rd, int basis_states, unsigned seed) {
  std::srand(seed);
  Problem p;
  p.A = Eigen::MatrixXd::Random(n, n);
  p.A -= (spectral_abscissa(p.A) + 1.0) * Eigen::MatrixXd::Identity(n, n);
  p.B = Eigen::MatrixXd::Random(n, m);
  p.Am = p.A;  // K1 = 0 matches exactly
  p.Bm = p.B * Eigen::MatrixXd::Random(m, rd);
  p.basis.kind = Basis::Kind::kSigmoid;
  for (int i = 0; i < basis_states; ++i) p.basis.states.push_back(i);
  p.W0 = 0.1 * Eigen::MatrixXd::Random(basis_states + 1, m);
  p.w_signal.kind = Signal::Kind::kSquare;
  p.w_signal.period_s = 5.0;
  for (int i = 0; i < rd; ++i) {
    Signal r;
    r.kind = Signal::Kind::kSine;
    r.freq_rad_s = 1.0 + i;
    p.r.push_back(r);
  }
  p.law.kind = LawOptions::Kind::kDfmrac;
  p.law.Q = Eigen::MatrixXd::Identity(n, n);
  return p;
}

// The parts the library compiles at these sizes (kernel_sizes.hpp): all of them at dynamic size.
template <int N, int M, int S, int R, int Q = R,
          unsigned Parts = N == Eigen::Dynamic ? detail::part::kAll : detail::part::kClassic>
inline double run_steps(const Problem& p, long steps) {
  using K = detail::Kernel<N, M, S, R, Q, Parts>;
  const typename K::Model md(p);
  typename K::State st(md, p);
  K::start(md, st);
  for (long k = 0; k < steps; ++k) K::step(md, st);
  return st.z.x(0);
}

}  // namespace dfmrac::bench
