#pragma once
// The plain data of one group of lanes (internal; lanes.hpp): what lanes.cpp fills and reads and a
// lanes_<isa>.cpp advances. Nothing here but data and declarations, so that the files compiled for
// wide instruction sets share no inline function with the rest of the library.

namespace dfmrac {
struct Signal;
}  // namespace dfmrac

namespace dfmrac::detail {

/// The plain data of one group (filled and read by lanes.cpp, advanced by a lanes_<isa>.cpp).
constexpr int kMaxLanes = 8;
/// A signal the lanes evaluate themselves, all lanes at once (kinds whose every operation is correctly
/// rounded, so a lane gives signals.hpp's bytes), or through LaneGroupData::signals' tables (kTable).
struct LaneSignal {
  enum Kind { kTable, kConstant, kStep, kSquare, kDoublet };
  Kind kind = kTable;
  double amplitude = 0, time_s = 0, period_s = 1, width_s = 1;
};
struct LaneIn {
  double A = 0, B = 0, Am = 0, Bm = 0, PB = 0, K1 = 0, K2 = 0, G = 1, W0 = 0, omega1 = 0, gamma2 = 0, gamma = 0;
  double bias = 0, limit = 0, x0 = 0, xm0 = 0, w0 = 0, hist0 = 0;
  double half = 0, tail = 0, band = 0;  ///< grid indices of the last half and the tail; the settle band
  bool settle = false;                  ///< run.settle_band is set
  long steps = 0, every = 1;
  int tau = 1;
  const Signal* r = nullptr;  ///< the reference signal and W(t)'s
  const Signal* w = nullptr;
  LaneSignal rs, ws;  ///< the same, as the lanes evaluate them
};
struct LaneOut {
  // Samples (rows allotted by lanes.cpp: recorded_samples(every)), and x at every grid point when
  // x_all is given (for the step-response figures).
  double *t = nullptr, *r = nullptr, *x = nullptr, *xm = nullptr, *u = nullptr, *w_hat = nullptr, *w_true = nullptr;
  double *tv = nullptr, *udot2 = nullptr, *x_all = nullptr;
  long rows = 0, steps = 0;
  double t_end = 0;
  bool diverged = false;
  double x_end = 0;  ///< x at the point that failed
  double max_e = 0, max_e_last_half = 0, max_u = 0, tv_u = 0, udot2_sum = 0, max_e_tail = 0, max_w_tilde_tail = 0;
  double max_residual_tail = 0, max_abs_e = 0, ise = 0, max_abs_x = 0, max_abs_xm = 0, settle = 0;
  double sum_e2 = 0, points = 0, sum_wt2 = 0, sum_w2 = 0, sum_res2 = 0, tail_points = 0;
};
enum class LaneLaw { kNone, kMrac, kDfmrac };
struct LaneGroupData {
  int count = 0;  ///< lanes in use (the others repeat the last)
  LaneLaw law = LaneLaw::kDfmrac;
  double h = 0;
  bool unit_g = true, shared_r = true, shared_w = true;
  bool vector_r = false, vector_w = false;  ///< every lane's signal has the same LaneSignal kind (not kTable)
  /// Fills out[(4 j + c) * stride] with the signal at the stage times of step k = k0 + j, j < n: c = 0, 1,
  /// 2, 3 for t_k, t_k + h/2, t_k + h and (k + 1) h, computed as the scalar kernel computes them (lanes.cpp).
  void (*signals)(const Signal* s, double h, long k0, long n, double* out, int stride) = nullptr;
  bool (*abort)() = nullptr;  ///< the abort flag (interrupt.hpp)
  long interrupted_at = -1;   ///< the step at which the group stopped on it
  LaneIn in[kMaxLanes];
  LaneOut out[kMaxLanes];
};

/// Advance every lane of the group to its end (lanes_avx2.cpp: 4 lanes; lanes_avx512.cpp: 8).
void run_group_avx2(LaneGroupData& g);
void run_group_avx512(LaneGroupData& g);

}  // namespace dfmrac::detail
