#pragma once
// The lane kernel (internal; lanes.hpp, docs/testing.md "Lanes"): the members of a group advanced
// together, one per lane of xsimd::batch<double, Arch>, each with its own numbers, state, delay line
// and metrics. Included only by the lanes_<isa>.cpp files, which compile it for their instruction
// set with floating-point contraction off; it reads and writes only the plain data of lane_data.hpp.
//
// The structure: the scalar row n = m = s = rdim = q = 1 with no optional part but the other law
// kinds (kernel_terms.hpp): law.kind "none", "mrac" without leakage, or "dfmrac" with the Original
// row (VI.A's problems). Every operation of a lane is the scalar kernel's (kernel.hpp's eval and
// step, integrator.hpp's RK4, recorder.hpp's metrics and samples) in the same order, so a lane gives
// the scalar kernel's bytes.
//
// Masking: a lane whose run has ended (it diverged, or reached its own duration) is still computed
// with the others, but nothing of it is recorded after its end.
#include <algorithm>
#include <cmath>
#include <new>
#include <xsimd/xsimd.hpp>

#include "dfmrac/sim/lane_data.hpp"

namespace dfmrac::detail {

template <class Arch>
class LaneKernel {
 public:
  using B = xsimd::batch<double, Arch>;
  using Mask = xsimd::batch_bool<double, Arch>;
  static constexpr int W = static_cast<int>(B::size);
  static_assert(W <= kMaxLanes, "a group holds at most kMaxLanes lanes");

  explicit LaneKernel(LaneGroupData& g) : g_(g) {
    for (int i = g.count; i < W; ++i) g.in[i] = g.in[g.count - 1];  // idle lanes repeat the last
    auto load = [&](double LaneIn::*f) {
      alignas(64) double v[W];
      for (int i = 0; i < W; ++i) v[i] = g.in[i].*f;
      return B::load_aligned(v);
    };
    A_ = load(&LaneIn::A), B_ = load(&LaneIn::B), Am_ = load(&LaneIn::Am), Bm_ = load(&LaneIn::Bm);
    PB_ = load(&LaneIn::PB), K1_ = load(&LaneIn::K1), K2_ = load(&LaneIn::K2), G_ = load(&LaneIn::G);
    W0_ = load(&LaneIn::W0), omega1_ = load(&LaneIn::omega1), gamma2_ = load(&LaneIn::gamma2);
    gamma_ = load(&LaneIn::gamma), bias_ = load(&LaneIn::bias), limit_ = load(&LaneIn::limit);
    half_ = load(&LaneIn::half), tail_ = load(&LaneIn::tail), band_ = load(&LaneIn::band);
    z_.x = load(&LaneIn::x0), z_.xm = load(&LaneIn::xm0), z_.w = load(&LaneIn::w0);
    max_tau_ = 0;
    uniform_tau_ = true;
    alignas(64) double on[W];
    for (int i = 0; i < W; ++i) {
      max_tau_ = g.in[i].tau > max_tau_ ? g.in[i].tau : max_tau_;
      uniform_tau_ = uniform_tau_ && g.in[i].tau == g.in[0].tau;
      on[i] = g.in[i].settle ? 1.0 : 0.0;
      active_[i] = i < g.count;
      last_ = g.in[i].steps > last_ ? g.in[i].steps : last_;
    }
    settle_on_ = B::load_aligned(on) > B(0.0);
    auto signal_batch = [&](LaneSignal LaneIn::*sig) {
      alignas(64) double v[4][W];
      for (int i = 0; i < W; ++i) {
        const LaneSignal& ls = g.in[i].*sig;
        v[0][i] = ls.amplitude, v[1][i] = ls.time_s, v[2][i] = ls.period_s, v[3][i] = ls.width_s;
      }
      return SignalBatch{B::load_aligned(v[0]), B::load_aligned(v[1]), B::load_aligned(v[2]), B::load_aligned(v[3])};
    };
    r_par_ = signal_batch(&LaneIn::rs);
    w_par_ = signal_batch(&LaneIn::ws);
    // One ring of max tau + 1 slots of W doubles, aligned for a batch per slot.
    ring_ = static_cast<double*>(
        ::operator new[](sizeof(double) * W * static_cast<unsigned long>(max_tau_ + 1), std::align_val_t(alignof(B))));
    // Every slot starts as the lane's initial history: a slot read before it was first written (t < tau)
    // gives W_hat(theta), theta in [-tau, 0), as history.hpp's read does.
    for (int j = 0; j <= max_tau_; ++j)
      for (int i = 0; i < W; ++i) ring_[j * W + i] = g.in[i].hist0;
    for (int i = 0; i < W; ++i) slot_[i] = max_tau_ + 1 - g.in[i].tau;  // lag tau_i from head 0
    for (int i = 0; i < W; ++i) {
      next_record_[i] = g.in[i].every;
      any_x_all_ = any_x_all_ || (i < g.count && g.out[i].x_all);
    }
    active_b_ = active_mask();
    next_event_ = next_event();
    tables_ = static_cast<double*>(::operator new[](sizeof(double) * 2 * 4 * kBlock * W, std::align_val_t(alignof(B))));
  }
  ~LaneKernel() {
    ::operator delete[](ring_, std::align_val_t(alignof(B)));
    ::operator delete[](tables_, std::align_val_t(alignof(B)));
  }
  LaneKernel(const LaneKernel&) = delete;
  LaneKernel& operator=(const LaneKernel&) = delete;

  /// Every lane to its own end (or to the abort flag: g.interrupted_at).
  void run() {
    fill_signals(0);
    grid_eval(0, 0);
    push();
    start_metrics();
    const Values v0(*this);
    for (int i = 0; i < W; ++i) sample(v0, i, 0.0, 0.0, 0.0), record_x(i, 0);
    for (long k = 0; k < last_; ++k) {
      const double t1 = static_cast<double>(k + 1) * g_.h;
      if ((k & 4095) == 4095 && g_.abort()) {
        g_.interrupted_at = k;
        return;
      }
      if (k - block_ == kBlock) fill_signals(k);
      step(k);
      grid_eval(k, 3);
      const B xa = xsimd::abs(z_.x);
      const Mask ok = xsimd::isfinite(xa) && xsimd::isfinite(what_) && xsimd::isfinite(u_) && xa <= limit_;
      if (!xsimd::all(ok)) stop_failed(k, t1, ok);
      push();
      add_metrics(k + 1, t1);
      if (any_x_all_)
        for (int i = 0; i < W; ++i)
          if (active_[i]) record_x(i, k + 1);
      if (k + 1 == next_event_ && !events(k, t1)) break;  // a sample or an end is due; no lane left
    }
    for (int i = 0; i < g_.count; ++i)
      if (!g_.out[i].diverged)
        g_.out[i].steps = g_.in[i].steps, g_.out[i].t_end = static_cast<double>(g_.in[i].steps) * g_.h;
    finish_metrics();
  }

 private:
  struct Z {
    B x, xm, w;
  };
  static void lincomb(Z& out, const Z& a, double s, const Z& b) {
    const B sb(s);
    out.x = a.x + sb * b.x;
    out.xm = a.xm + sb * b.xm;
    out.w = a.w + sb * b.w;
  }
  static double lane(const B& b, int i) {
    alignas(64) double v[W];
    b.store_aligned(v);
    return v[i];
  }

  // r(t) and W(t)'s signal, from tables of kBlock steps that lanes.cpp fills (an indirect call per block,
  // not per stage): one column when every lane has the same signal, else one per lane.
  static constexpr long kBlock = 512;
  void fill_signals(long k0) {
    const long n = std::min(kBlock, last_ + 1 - k0);
    for (int which = 0; which < 2; ++which) {
      if (which == 0 ? g_.vector_r : g_.vector_w) continue;
      double* table = tables_ + static_cast<long>(which) * 4 * kBlock * W;
      const bool shared = which == 0 ? g_.shared_r : g_.shared_w;
      for (int i = 0; i < (shared ? 1 : W); ++i)
        g_.signals(which == 0 ? g_.in[i].r : g_.in[i].w, g_.h, k0, n, table + i, shared ? 1 : W);
    }
    block_ = k0;
  }
  // The signals at stage c (0: t_k, 1: t_k + h/2, 2: t_k + h, 3: t_(k+1)) of step k.
  [[gnu::always_inline]] void signals_at(long k, int c) {
    const long row = 4 * (k - block_) + c;
    if (g_.vector_r || g_.vector_w) {
      const double h = g_.h, tk = static_cast<double>(k) * h;  // lanes.cpp's lane_signals' times
      const double t = c == 0 ? tk : c == 1 ? tk + 0.5 * h : c == 2 ? tk + h : static_cast<double>(k + 1) * h;
      if (g_.vector_r) r_ = signal(r_par_, g_.in[0].rs.kind, t);
      if (g_.vector_w) wt_ = signal(w_par_, g_.in[0].ws.kind, t);
    }
    if (!g_.vector_r) r_ = g_.shared_r ? B(tables_[row]) : B::load_aligned(tables_ + row * W);
    if (!g_.vector_w)
      wt_ = g_.shared_w ? B(tables_[4 * kBlock * W + row]) : B::load_aligned(tables_ + 4 * kBlock * W + row * W);
  }
  // signals.hpp's Signal::operator() for the kinds whose operations are all correctly rounded (a
  // division, floor, comparisons): every lane with its own parameters.
  struct SignalBatch {
    B amplitude, time_s, period_s, width_s;
  };
  static B signal(const SignalBatch& s, LaneSignal::Kind kind, double t) {
    const B tb(t), zero(0.0);
    switch (kind) {
      case LaneSignal::kConstant:
        return s.amplitude;
      case LaneSignal::kStep:
        return xsimd::select(tb >= s.time_s, s.amplitude, zero);
      case LaneSignal::kSquare: {
        const B q = tb / s.period_s, phase = q - xsimd::floor(q);
        return xsimd::select(phase < B(0.5), s.amplitude, -s.amplitude);
      }
      case LaneSignal::kDoublet: {
        const Mask off = tb < s.time_s || tb >= s.time_s + B(2.0) * s.width_s;
        return xsimd::select(off, zero, xsimd::select(tb < s.time_s + s.width_s, s.amplitude, -s.amplitude));
      }
      case LaneSignal::kTable:
        break;
    }
    return zero;
  }

  // history.hpp's read of W_hat(t_k + c h - tau): lag tau_i (a) and tau_i - 1 (b) of each lane, from
  // one ring of max tau + 1 slots that every lane pushes at once.
  [[gnu::always_inline]] B delayed(double c) const {
    const B a = at_lag(0), b = at_lag(1);
    if (c == 0.0) return a;
    if (c == 1.0) return b;
    return B(1.0 - c) * a + B(c) * b;
  }
  // slot_[i]: the slot of lag tau_i (a), the next one lag tau_i - 1 (b).
  [[gnu::always_inline]] B at_lag(int back) const {
    if (uniform_tau_) {
      const int slot = back && slot_[0] == max_tau_ ? 0 : slot_[0] + back;
      return B::load_aligned(ring_ + static_cast<long>(slot) * W);
    }
    alignas(64) double v[W];
    for (int i = 0; i < W; ++i) {
      const int slot = back && slot_[i] == max_tau_ ? 0 : slot_[i] + back;
      v[i] = ring_[static_cast<long>(slot) * W + i];
    }
    return B::load_aligned(v);
  }
  void push() {
    if (g_.law != LaneLaw::kDfmrac) return;
    head_ = head_ == max_tau_ ? 0 : head_ + 1;
    what_.store_aligned(ring_ + static_cast<long>(head_) * W);
    for (int i = 0; i < W; ++i) slot_[i] = slot_[i] == max_tau_ ? 0 : slot_[i] + 1;
  }

  // kernel.hpp's eval for this row: inputs, weights, control, plant_rates, law_rates.
  // (The signals are set by the caller: signals_at.)
  [[gnu::always_inline]] void eval(double c, const Z& z, Z& dz) {
    const B e = z.x - z.xm, sigma = z.x;
    const B pbe = PB_ * e;
    B un = K1_ * z.x;
    un = un + K2_ * r_;
    B what(0.0);
    if (g_.law == LaneLaw::kDfmrac) {
      what = omega1_ * delayed(c);
      what = what + sigma * (pbe * gamma2_);
    } else if (g_.law == LaneLaw::kMrac) {
      what = z.w;
    }
    B u = g_.unit_g ? un : G_ * un;
    u = u - what * sigma;
    B zm1 = W0_ * sigma;
    zm1 = u + wt_ * zm1;
    dz.x = A_ * z.x;
    dz.x = dz.x + B_ * zm1;
    dz.xm = Am_ * z.xm;
    dz.xm = dz.xm + Bm_ * r_;
    dz.w = g_.law == LaneLaw::kMrac ? gamma_ * (sigma * pbe) : B(0.0);
    e_ = e, sigma_ = sigma, u_ = u, what_ = what;
  }
  // The grid point k + 1 (c = 3 of step k), or t = 0 (step 0's c = 0).
  void grid_eval(long k, int c) {
    signals_at(k, c);
    eval(1.0, z_, k1_);
  }

  // integrator.hpp's rk4_step_from_k1.
  void step(long k) {
    const double h = g_.h;
    lincomb(tmp_, z_, 0.5 * h, k1_);
    signals_at(k, 1);
    eval(0.5, tmp_, k2_);
    lincomb(tmp_, z_, 0.5 * h, k2_);
    eval(0.5, tmp_, k3_);
    lincomb(tmp_, z_, h, k3_);
    signals_at(k, 2);
    eval(1.0, tmp_, k4_);
    lincomb(tmp_, k1_, 2.0, k2_);
    lincomb(k1_, tmp_, 2.0, k3_);
    lincomb(tmp_, k1_, 1.0, k4_);
    lincomb(z_, z_, h / 6.0, tmp_);
  }

  // recorder.hpp's MetricsAccumulator, lane-wise; `on` masks the lanes still running.
  static B mx(const B& a, const B& b) { return xsimd::select(a < b, b, a); }  // std::max(a, b)
  static void acc(B& v, const Mask& on, const B& nv) { v = xsimd::select(on, nv, v); }

  void start_metrics() {
    const B zero(0.0);
    max_e_last_half_ = max_e_tail_ = max_w_tilde_tail_ = max_residual_tail_ = zero;
    ise_ = tv_u_ = udot2_ = sum_w2_ = sum_wt2_ = sum_res2_ = settle_ = tail_points_ = since_tv_ = since_udot2_ = zero;
    points_ = B(1.0);
    sum_e2_ = e_ * e_;
    max_e_ = xsimd::sqrt(sum_e2_);
    max_u_ = xsimd::abs(u_);
    max_abs_e_ = xsimd::abs(e_);
    max_abs_x_ = xsimd::abs(z_.x);
    max_abs_xm_ = xsimd::abs(z_.xm);
    u_prev_ = u_;
    tail_metrics(tail_ <= B(0.0));
  }

  void add_metrics(long k1, double t1) {
    const Mask on = active_b_;
    const B e = e_, e2 = e * e, en = xsimd::sqrt(e2), k(static_cast<double>(k1));
    acc(sum_e2_, on, sum_e2_ + e2);
    acc(points_, on, points_ + B(1.0));
    acc(max_e_, on, mx(max_e_, en));
    acc(max_abs_e_, on, mx(max_abs_e_, xsimd::abs(e)));
    acc(ise_, on, ise_ + B(g_.h) * (e * e));
    acc(max_e_last_half_, on && k >= half_, mx(max_e_last_half_, en));
    tail_metrics(on && k >= tail_);
    acc(max_u_, on, mx(max_u_, xsimd::abs(u_)));
    const B du = u_ - u_prev_, tv = xsimd::abs(du), ud2 = (du * du) * B(1.0 / g_.h);
    acc(tv_u_, on, tv_u_ + tv);
    acc(udot2_, on, udot2_ + ud2);
    acc(since_tv_, on, since_tv_ + tv);
    acc(since_udot2_, on, since_udot2_ + ud2);
    acc(max_abs_x_, on, mx(max_abs_x_, xsimd::abs(z_.x)));
    acc(max_abs_xm_, on, mx(max_abs_xm_, xsimd::abs(z_.xm)));
    acc(settle_, on && settle_on_ && xsimd::abs(e) > band_, B(t1));
    acc(u_prev_, on, u_);
  }

  // recorder.hpp's tail(): |e|, W~ = W0 w(t) - W_hat and the residual at a grid point of the tail.
  void tail_metrics(const Mask& in) {
    const B en = xsimd::sqrt(e_ * e_);
    acc(max_e_tail_, in, mx(max_e_tail_, en));
    const B wtrue = W0_ * wt_;
    acc(sum_w2_, in, sum_w2_ + wtrue * wtrue);
    const B wt = wtrue - what_, wt2 = wt * wt;
    acc(sum_wt2_, in, sum_wt2_ + wt2);
    acc(tail_points_, in, tail_points_ + B(1.0));
    acc(max_w_tilde_tail_, in, mx(max_w_tilde_tail_, xsimd::sqrt(wt2)));
    B res = W0_ * sigma_;
    res = wt_ * res + bias_;
    res = res - what_ * sigma_;
    const B r2 = res * res;
    acc(sum_res2_, in, sum_res2_ + r2);
    acc(max_residual_tail_, in, mx(max_residual_tail_, xsimd::sqrt(r2)));
  }

  void finish_metrics() {
    for (int i = 0; i < g_.count; ++i) {
      LaneOut& o = g_.out[i];
      o.max_e = lane(max_e_, i), o.max_e_last_half = lane(max_e_last_half_, i), o.max_u = lane(max_u_, i);
      o.tv_u = lane(tv_u_, i), o.udot2_sum = lane(udot2_, i), o.max_e_tail = lane(max_e_tail_, i);
      o.max_w_tilde_tail = lane(max_w_tilde_tail_, i), o.max_residual_tail = lane(max_residual_tail_, i);
      o.max_abs_e = lane(max_abs_e_, i), o.ise = lane(ise_, i), o.max_abs_x = lane(max_abs_x_, i);
      o.max_abs_xm = lane(max_abs_xm_, i), o.settle = lane(settle_, i);
      o.sum_e2 = lane(sum_e2_, i), o.points = lane(points_, i), o.sum_wt2 = lane(sum_wt2_, i);
      o.sum_w2 = lane(sum_w2_, i), o.sum_res2 = lane(sum_res2_, i), o.tail_points = lane(tail_points_, i);
    }
  }

  // recorder.hpp's SampleRecorder: t = 0, every `every` steps and the last grid point, from the values
  // of the grid point stored once for all lanes.
  struct Values {
    alignas(64) double v[6][W];
    explicit Values(const LaneKernel& g) {
      g.r_.store_aligned(v[0]), g.z_.x.store_aligned(v[1]), g.z_.xm.store_aligned(v[2]), g.u_.store_aligned(v[3]);
      g.what_.store_aligned(v[4]), (g.W0_ * g.wt_).store_aligned(v[5]);
    }
  };
  void sample(const Values& v, int i, double t, double tv, double udot2) {
    if (i >= g_.count) return;
    LaneOut& o = g_.out[i];
    const long row = o.rows++;
    o.t[row] = t, o.tv[row] = tv, o.udot2[row] = udot2;
    o.r[row] = v.v[0][i], o.x[row] = v.v[1][i], o.xm[row] = v.v[2][i], o.u[row] = v.v[3][i];
    o.w_hat[row] = v.v[4][i], o.w_true[row] = v.v[5][i];
  }
  void record_x(int i, long k) {
    if (i < g_.count && g_.out[i].x_all) g_.out[i].x_all[k] = lane(z_.x, i);
  }
  // The next grid point at which some running lane records a sample or ends.
  long next_event() const {
    long next = last_ + 1;
    for (int i = 0; i < W; ++i)
      if (active_[i]) next = std::min(next, std::min(next_record_[i], g_.in[i].steps));
    return next;
  }
  // After grid point k + 1 was measured: the samples and ends due there. False when no lane is left.
  bool events(long k, double t1) {
    bool any = false;
    alignas(64) double tv[W], ud[W], reset[W];
    since_tv_.store_aligned(tv), since_udot2_.store_aligned(ud);
    const Values v(*this);
    for (int i = 0; i < W; ++i) {
      reset[i] = 0.0;
      if (!active_[i]) continue;
      const long steps = g_.in[i].steps;
      if (k + 1 == next_record_[i] || k + 1 == steps) {
        sample(v, i, t1, tv[i], ud[i]);
        reset[i] = 1.0;
        if (k + 1 == next_record_[i]) next_record_[i] += g_.in[i].every;
      }
      if (k + 1 == steps) active_[i] = false;
      any = any || active_[i];
    }
    const Mask zero = B::load_aligned(reset) > B(0.0);
    since_tv_ = xsimd::select(zero, B(0.0), since_tv_);
    since_udot2_ = xsimd::select(zero, B(0.0), since_udot2_);
    active_b_ = active_mask();
    next_event_ = next_event();
    return any;
  }

  // Lanes whose new grid point is non-finite or beyond the divergence limit end there, unmeasured.
  void stop_failed(long k, double t1, const Mask& ok) {
    alignas(64) double okv[W];
    xsimd::select(ok, B(1.0), B(0.0)).store_aligned(okv);
    for (int i = 0; i < W; ++i) {
      if (!active_[i] || okv[i] > 0.0) continue;
      active_[i] = false;
      LaneOut& o = g_.out[i];
      o.diverged = true;
      o.x_end = lane(z_.x, i);
      o.t_end = t1;
      o.steps = k + 1;
    }
    active_b_ = active_mask();
    next_event_ = next_event();
  }
  Mask active_mask() const {
    alignas(64) double v[W];
    for (int i = 0; i < W; ++i) v[i] = active_[i] ? 1.0 : 0.0;
    return B::load_aligned(v) > B(0.0);
  }

  LaneGroupData& g_;
  B A_, B_, Am_, Bm_, PB_, K1_, K2_, G_, W0_, omega1_, gamma2_, gamma_, bias_, limit_, half_, tail_, band_;
  Mask settle_on_;
  Z z_, k1_, k2_, k3_, k4_, tmp_;
  B r_, wt_, e_, sigma_, u_, what_;
  SignalBatch r_par_, w_par_;
  double* tables_ = nullptr;  // [r | W(t)] x 4 kBlock rows x W lanes
  long block_ = 0;
  double* ring_ = nullptr;
  int max_tau_ = 0, head_ = 0;
  bool uniform_tau_ = true;
  int slot_[W] = {};
  long last_ = 0;
  bool active_[W] = {};
  Mask active_b_;
  long next_record_[W] = {}, next_event_ = 0;
  bool any_x_all_ = false;
  B sum_e2_, max_e_, max_e_last_half_, max_u_, max_abs_e_, ise_, max_abs_x_, max_abs_xm_, tv_u_, udot2_, max_e_tail_,
      sum_w2_, sum_wt2_, max_w_tilde_tail_, sum_res2_, max_residual_tail_, settle_, points_, tail_points_, u_prev_,
      since_tv_, since_udot2_;
};

}  // namespace dfmrac::detail
