#pragma once
// Study members in SIMD lanes (internal; docs/testing.md "Lanes").
//
// run_lanes() runs problems of one lane structure (lane_structure) W at a time, one per lane of the
// machine's vector registers: W = 8 with AVX-512, 4 with AVX2; on a machine with neither (or with
// DFMRAC_LANES=scalar in the environment) every problem runs on the scalar kernel. Each lane gives
// the bytes the scalar kernel gives for its problem (tests/unit/test_lanes.cpp).
//
// The lane code is compiled for its instruction set (lanes_avx2.cpp, lanes_avx512.cpp) and sees only
// the plain data of this header: it includes no Eigen and no header with inline functions of the
// library, so no function compiled there with wide instructions can stand in, at link time, for the
// same function of a file compiled for any x86-64 (tests/lanes_isolation.sh checks the objects).
#include <string>
#include <vector>

#include "dfmrac/sim/lane_data.hpp"

namespace dfmrac {
struct Problem;
struct Signal;
struct SimulationResult;
}  // namespace dfmrac

namespace dfmrac::detail {

/// The instruction sets the lanes can use, widest first.
enum class LaneIsa { kScalar, kAvx2, kAvx512 };

/// The one this process uses: the widest the CPU has, unless DFMRAC_LANES (scalar, avx2, avx512)
/// asks for a narrower one. An unknown value or one the CPU lacks is refused (InputError).
LaneIsa lane_isa();
/// The widest the CPU (and this build) has; and the one DFMRAC_LANES's value asks for (null or empty:
/// `cpu`), refused (InputError) when unknown or wider than `cpu`.
LaneIsa lane_isa_of_cpu();
LaneIsa lane_isa_from(const char* value, LaneIsa cpu);
/// Lanes per group for `isa` (1 for scalar).
int lane_width(LaneIsa isa);
const char* lane_isa_name(LaneIsa isa);

/// The structure key of a problem the lanes accept ("" and the reason in `why` when they do not).
/// Problems with the same key run together.
std::string lane_structure(const Problem& p, std::string* why = nullptr);

/// The constants of one lane for p (lane_structure(p) non-empty), with no signal pointers (r, w null):
/// those of its kernel model, which the tail gradient (tail_gradient.hpp) uses too.
LaneIn lane_constants(const Problem& p);

/// LaneGroupData::signals: a signal at the stage times of steps k0 .. k0 + n - 1.
void lane_signals(const Signal* s, double h, long k0, long n, double* out, int stride);

/// The problems (each with a non-empty lane_structure, all the same) run in groups of
/// lane_width(isa) (kAvx2 or kAvx512); results in order, as the scalar kernel's record_run gives them,
/// with a sample every `every` steps (0: each problem's run.record_every_s; -1: t = 0 and its last grid
/// point only).
std::vector<SimulationResult> run_lanes(const std::vector<const Problem*>& problems, long every, LaneIsa isa);

}  // namespace dfmrac::detail
