#pragma once
// The recorder: runs a kernel (kernel.hpp) over a Problem and turns its grid points into a
// SimulationResult (simulator.hpp): the sampled trajectory, the per-interval control activity and
// the metrics over every grid point. The data path is one way: Problem -> kernel -> recorder ->
// result; the kernel does not know the result types. Internal to simulator.cpp and the tests.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/sim/kernel.hpp"
#include "dfmrac/sim/step_response.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac::detail {

inline std::string format_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// Why a run ended at t1 with ||x||_inf = xinf: beyond the divergence limit, or a non-finite value
/// (`dynamics`: the plant's functions, or null).
inline std::string divergence_text(double t1, double xinf, double limit, const Dynamics* dynamics) {
  return std::isfinite(xinf) && xinf > limit
             ? "diverged at t = " + format_g(t1) + " s: ||x||_inf = " + format_g(xinf) +
                   " exceeds run.divergence_limit = " + format_g(limit)
             : "diverged at t = " + format_g(t1) + " s: a state, weight or input became non-finite" +
                   (dynamics ? std::string(" (the plant's ") + dynamics->description() + " can give NaN or inf)" : "");
}
template <class Md, class St>
std::string divergence_message(const Md& md, const St& st, double t1) {
  return divergence_text(t1, st.z.x.cwiseAbs().maxCoeff(), md.div_limit, md.dynamics.get());
}

/// The control activity of one step or of a recorded interval: total variation of u, the
/// rectangle rule for int |du/dt|^2 dt, and time with some actuator channel on a limit.
struct Activity {
  double tv = 0.0, udot2 = 0.0, limit = 0.0;
};

/// The recorded samples: t = 0, every `every` steps, and the last grid point.
template <class Kn>
class SampleRecorder {
 public:
  SampleRecorder(const typename Kn::Model& md, typename Kn::State& st, SimulationResult& res, long rows)
      : md_(md), st_(st), res_(res) {
    res.t.reserve(static_cast<std::size_t>(rows));
    res.udot2.reserve(static_cast<std::size_t>(rows));
    res.tv_u.reserve(static_cast<std::size_t>(rows));
    res.limit_s.reserve(static_cast<std::size_t>(rows));
    res.r.resize(rows, md.rd);
    res.x.resize(rows, md.n);
    res.xm.resize(rows, md.n);
    res.u.resize(rows, md.m);
    res.act.resize(md.has_act ? rows : 0, md.m);
    res.w_hat.resize(rows, md.s * md.m);
    res.w_true.resize(rows, md.s * md.m);
    res.d_hat.resize(rows, md.q);
  }

  /// The grid point at time t, with the activity of the interval that ends there.
  void add(double t, const Activity& since) {
    res_.t.push_back(t);
    res_.udot2.push_back(since.udot2);
    res_.tv_u.push_back(since.tv);
    res_.limit_s.push_back(since.limit);
    res_.r.row(row_) = st_.r.transpose();
    res_.x.row(row_) = st_.z.x.transpose();
    res_.xm.row(row_) = st_.z.xm.transpose();
    res_.u.row(row_) = st_.u.transpose();
    if (md_.has_act) res_.act.row(row_) = st_.uact.transpose();
    res_.w_hat.row(row_) = Eigen::Map<const Eigen::RowVectorXd>(st_.what.data(), md_.s * md_.m);
    st_.wtrue = md_.W0 * st_.w_t;                   // W(t)'s signal at the grid point (also a feedback one's)
    if (md_.has_delta) st_.wtrue.setConstant(NAN);  // no W(t): Delta(x, t) is a function
    res_.w_true.row(row_) = Eigen::Map<const Eigen::RowVectorXd>(st_.wtrue.data(), md_.s * md_.m);
    if (md_.input_law)
      res_.d_hat.row(row_) = st_.dhat.transpose();
    else
      res_.d_hat.row(row_).setZero();
    ++row_;
  }

  /// Trims the matrices to the samples written (fewer when the run diverged).
  void finish() {
    res_.r.conservativeResize(row_, Eigen::NoChange);
    res_.x.conservativeResize(row_, Eigen::NoChange);
    res_.xm.conservativeResize(row_, Eigen::NoChange);
    res_.u.conservativeResize(row_, Eigen::NoChange);
    if (md_.has_act) res_.act.conservativeResize(row_, Eigen::NoChange);
    res_.w_hat.conservativeResize(row_, Eigen::NoChange);
    res_.w_true.conservativeResize(row_, Eigen::NoChange);
    res_.d_hat.conservativeResize(row_, Eigen::NoChange);
  }

 private:
  const typename Kn::Model& md_;
  typename Kn::State& st_;
  SimulationResult& res_;
  long row_ = 0;
};

/// The metrics (simulator.hpp) over every grid point, updated point by point.
template <class Kn>
class MetricsAccumulator {
 public:
  /// Starts from grid point 0 (after Kn::start).
  MetricsAccumulator(const Problem& p, const typename Kn::Model& md, typename Kn::State& st, Metrics& mt)
      : md_(md), st_(st), mt_(mt), band_(p.run.settle_band), u_prev_(st.u), du_(st.u), step_(p, md.h) {
    settle_ = band_.size() == md.n;
    half_ = (md.steps + 1) / 2;  // grid points k >= K/2 form the last half
    tail_ = static_cast<long>(std::ceil(p.run.tail_start_s / md.h - 1e-9));
    inv_h_ = 1.0 / md.h;
    sum_e2_ = st.e.squaredNorm();
    mt.max_e = std::sqrt(sum_e2_);
    mt.max_u = st.u.cwiseAbs().maxCoeff();
    mt.max_abs_e = st.e.cwiseAbs();
    mt.ise = Eigen::VectorXd::Zero(md.n);
    mt.max_abs_x = st.z.x.cwiseAbs();
    mt.max_abs_xm = st.z.xm.cwiseAbs();
    mt.settle_time_s = Eigen::VectorXd::Zero(settle_ ? md.n : 0);
    mt.limit_time_by_channel_s = Eigen::VectorXd::Zero(md.has_act ? md.m : 0);
    mt.max_abs_command = Eigen::VectorXd::Zero(md.has_act ? md.m : 0);
    mt.max_abs_deflection = mt.max_abs_command;
    if (md.has_act) actuators();
    if (tail_ <= 0) tail();
    step_.add(0, 0.0, st.z.x);
  }

  /// Grid point k1 at time t1; returns the control activity of the step that ended there.
  Activity add(long k1, double t1) {
    const auto& e = st_.e;
    const double e2 = e.squaredNorm(), en = std::sqrt(e2);
    sum_e2_ += e2;
    ++points_;
    mt_.max_e = std::max(mt_.max_e, en);
    mt_.max_abs_e = mt_.max_abs_e.cwiseMax(e.cwiseAbs());
    mt_.ise += md_.h * e.cwiseAbs2();
    if (k1 >= half_) mt_.max_e_last_half = std::max(mt_.max_e_last_half, en);
    if (k1 >= tail_) tail();
    mt_.max_u = std::max(mt_.max_u, st_.u.cwiseAbs().maxCoeff());
    Activity a;
    du_ = st_.u - u_prev_;
    a.tv = du_.cwiseAbs().sum();
    a.udot2 = du_.squaredNorm() * inv_h_;
    mt_.tv_u += a.tv;
    mt_.udot2 += a.udot2;
    mt_.max_abs_x = mt_.max_abs_x.cwiseMax(st_.z.x.cwiseAbs());
    mt_.max_abs_xm = mt_.max_abs_xm.cwiseMax(st_.z.xm.cwiseAbs());
    if (settle_)
      for (Eigen::Index i = 0; i < md_.n; ++i)
        if (std::abs(e(i)) > band_(i)) mt_.settle_time_s(i) = t1;
    step_.add(k1, t1, st_.z.x);
    if (md_.has_act) {
      bool any = false;  // some channel on a limit: the union, for limit_time_s
      for (Eigen::Index i = 0; i < md_.m; ++i)
        if (st_.saturated(i) > 0.0) {
          mt_.limit_time_by_channel_s(i) += md_.h;
          any = true;
        }
      if (any) {
        mt_.limit_time_s += md_.h;
        a.limit = md_.h;
      }
      actuators();
    }
    u_prev_ = st_.u;
    return a;
  }

  void finish(bool completed) {
    step_.finish(mt_, completed);
    mt_.rms_e = std::sqrt(sum_e2_ / static_cast<double>(points_));
    const double n = static_cast<double>(tail_points_);  // 0 leaves NaN: the run never reached the tail
    mt_.rms_w_tilde_tail = std::sqrt(sum_wt2_ / n);
    mt_.rms_w_tail = std::sqrt(sum_w2_ / n);
    mt_.rms_residual_tail = std::sqrt(sum_res2_ / n);
    if (md_.has_delta)  // Delta(x, t) is a function, not W(t)' sigma: there is no W(t) to compare with
      mt_.max_w_tilde_tail = mt_.rms_w_tilde_tail = mt_.rms_w_tail = NAN;
  }

 private:
  void actuators() {
    mt_.max_abs_command = mt_.max_abs_command.cwiseMax(st_.u.cwiseAbs());
    mt_.max_abs_deflection = mt_.max_abs_deflection.cwiseMax(st_.uact.cwiseAbs());
  }

  void tail() {
    mt_.max_e_tail = std::max(mt_.max_e_tail, st_.e.norm());
    st_.wtrue = md_.W0 * st_.w_t;
    sum_w2_ += st_.wtrue.squaredNorm();
    st_.wtrue -= st_.what;
    const double wt2 = st_.wtrue.squaredNorm();
    sum_wt2_ += wt2;
    ++tail_points_;
    mt_.max_w_tilde_tail = std::max(mt_.max_w_tilde_tail, std::sqrt(wt2));
    // Delta(x, t) at the grid point (its last stage), less W_hat' sigma(x).
    if (md_.has_delta) {
      st_.residual = st_.delta;
    } else {
      st_.residual.noalias() = md_.W0.transpose() * st_.sigma;
      st_.residual = st_.w_t * st_.residual + md_.bias;
    }
    st_.residual.noalias() -= st_.what.transpose() * st_.sigma;
    const double r2 = st_.residual.squaredNorm();
    sum_res2_ += r2;
    mt_.max_residual_tail = std::max(mt_.max_residual_tail, std::sqrt(r2));
  }

  const typename Kn::Model& md_;
  typename Kn::State& st_;
  Metrics& mt_;
  const Eigen::VectorXd& band_;
  typename Kn::VecM u_prev_, du_;  // du: the step's change of u (sized once: no allocation per step)
  StepResponse step_;
  bool settle_ = false;
  long half_ = 0, tail_ = 0, points_ = 1, tail_points_ = 0;
  double inv_h_ = 0.0, sum_e2_ = 0.0, sum_wt2_ = 0.0, sum_w2_ = 0.0, sum_res2_ = 0.0;
};

/// The recording loop over a model and state: start(), the grid point 0 recorded, then `step()`
/// (true: the new grid point is valid) for every step, recording every run.record_every_s (every
/// grid point with every = 1; see run_sized for `every`). Polls the abort flag every 4096 steps.
template <class Kn, class Start, class Step>
SimulationResult record_steps(const Problem& p, const typename Kn::Model& md, typename Kn::State& st, long every_steps,
                              Start&& start, Step&& step) {
  const long K = md.steps, every = every_steps > 0 ? every_steps : md.record_every;
  SimulationResult res;
  SampleRecorder<Kn> samples(md, st, res, p.recorded_samples(every));
  start();
  samples.add(0.0, Activity{});
  MetricsAccumulator<Kn> metrics(p, md, st, res.metrics);
  Activity since;  // over the interval being recorded
  for (long k = 0; k < K; ++k) {
    const double t1 = static_cast<double>(k + 1) * md.h;
    if ((k & 4095) == 4095 && run_abort_requested())
      throw Interrupted("interrupted at t = " + std::to_string(static_cast<double>(k) * md.h) + " s");
    if (!step(t1)) {
      res.status = SimulationResult::Status::kDiverged;
      res.message = divergence_message(md, st, t1);
      res.t_end = t1;
      res.steps = k + 1;
      break;
    }
    const Activity a = metrics.add(k + 1, t1);
    since.tv += a.tv;
    since.udot2 += a.udot2;
    since.limit += a.limit;
    if ((k + 1) % every == 0 || k + 1 == K) {
      samples.add(t1, since);
      since = Activity{};
    }
    res.steps = k + 1;
    res.t_end = t1;
  }
  metrics.finish(res.completed());
  samples.finish();
  return res;
}

/// Runs kernel Kn (a Kernel<N, M, S, R, Q>) over the problem, recording every run.record_every_s
/// (a sample every `every` steps instead, when > 0).
template <class Kn>
SimulationResult record_run(const Problem& p, long every) {
  const typename Kn::Model md(p);
  typename Kn::State st(md, p);
  SimulationResult res = record_steps<Kn>(
      p, md, st, every, [&] { Kn::start(md, st); }, [&](double) { return Kn::step(md, st); });
  if (md.concurrent) {
    HistoryStackReport h;
    h.capacity = st.cl.capacity();
    h.size = st.cl.size();
    h.replacements = st.cl.replacements();
    h.full_rank_time_s = st.cl.full_rank_time_s();
    h.last_change_time_s = st.cl.last_change_time_s();
    h.lambda_min = st.cl.lambda_min();
    h.lambda_min_at_full_rank = st.cl.lambda_min_at_full_rank();
    res.history_stack = h;
  }
  return res;
}

}  // namespace dfmrac::detail
