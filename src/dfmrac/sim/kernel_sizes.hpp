#pragma once
// The table of problem sizes that run on fixed-size kernels (internal). A problem whose
// (n, m, s, rdim, q) is listed, and whose optional parts (kernel_terms.hpp) the row's mask covers,
// runs on Kernel<n, m, s, rdim, q, parts>; rows are tried in order, so a lean row comes before the
// full row of its size. Every other problem runs on the dynamic kernel, which bench_kernel's
// step-cost table measures within 2x of the fixed one for n = 2 to 12. Each row is compiled in
// its own file, kernel_size_<row>.cpp (the dynamic kernel in kernel_size_dynamic.cpp), so the
// rows build in parallel: adding a row costs one such file of three lines (a missing one is a
// link error naming run_sized<Dims<...>>), nothing at run time.
#include <tuple>

#include "dfmrac/sim/kernel_terms.hpp"

namespace dfmrac {
struct Problem;
struct SimulationResult;
}  // namespace dfmrac

namespace dfmrac::detail {

template <int N, int M, int S, int R, int Q, unsigned P = part::kClassic>
struct Dims {
  static constexpr int n = N, m = M, s = S, rdim = R, q = Q;
  static constexpr unsigned parts = P;
};

using FixedSizes = std::tuple<Dims<1, 1, 1, 1, 1, 0>,  // VI.A's DF-MRAC runs: the original row, no optional part
                              Dims<1, 1, 1, 1, 1>,     // the scalar examples of Section VI (A, C)
                              Dims<2, 1, 3, 1, 1>,     // VI.B: two states, basis [1, x1, x2]
                              Dims<9, 6, 7, 3, 3>>;    // the GTM damage cases
/// Every size and part at run time (Eigen::Dynamic is -1).
using DynamicSize = Dims<-1, -1, -1, -1, -1, part::kAll>;

/// The run of a problem on the kernel of size Dm (record_run<Kernel<Dm...>>), a sample every `every`
/// steps (0: every run.record_every_s; p.steps(): t = 0 and the last point only); instantiated once
/// per row of the table, and for DynamicSize, in the kernel_size_*.cpp files.
template <class Dm>
SimulationResult run_sized(const Problem& p, long every);

/// run.sample_hold: the sampled controller around the plant (sampled.cpp, dynamic size).
SimulationResult record_sampled(const Problem& p, long every);

/// Calls f(Dims<...>{}) for the first row matching the sizes whose mask covers `parts` and returns
/// true, or returns false.
template <class F>
bool with_fixed_size(int n, int m, int s, int rdim, int q, unsigned parts, F&& f) {
  auto match = [&](auto d) {
    using Dm = decltype(d);
    if (n != Dm::n || m != Dm::m || s != Dm::s || rdim != Dm::rdim || q != Dm::q) return false;
    if ((parts & ~Dm::parts) != 0) return false;
    f(d);
    return true;
  };
  return std::apply([&](auto... d) { return (match(d) || ...); }, FixedSizes{});
}

}  // namespace dfmrac::detail
