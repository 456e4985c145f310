#pragma once
// The recorder: runs a kernel (kernel.hpp) over a Problem and turns its grid points into a
// SimulationResult (simulator.hpp): the sampled trajectory, the per-interval control activity and
// the metrics over every grid point. The data path is one way: Problem -> kernel -> recorder ->
// result; the kernel does not know the result types. Internal to simulator.cpp and the tests.
#include <cmath>
#include <cstdio>
#include <string>

#include "dfmrac/kernel.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac::detail {

inline std::string format_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// Runs kernel Kn (a Kernel<N, M, S, R, Q>) over the problem, recording every run.record_every_s
/// (every grid point when every_step).
template <class Kn>
SimulationResult record_run(const Problem& p, bool every_step) {
  const typename Kn::Model md(p);
  typename Kn::State st(md, p);
  const long K = md.steps;
  const long every = every_step ? 1 : md.record_every;
  const long rows = p.recorded_samples(every);
  SimulationResult res;
  res.t.reserve(static_cast<std::size_t>(rows));
  res.r.resize(rows, md.rd);
  res.x.resize(rows, md.n);
  res.xm.resize(rows, md.n);
  res.u.resize(rows, md.m);
  res.act.resize(md.has_act ? rows : 0, md.m);
  res.w_hat.resize(rows, md.s * md.m);
  res.w_true.resize(rows, md.s * md.m);
  res.d_hat.resize(rows, md.q);
  long row = 0;
  double udot2_since = 0.0, tv_since = 0.0, limit_since = 0.0;  // over the interval being recorded
  res.udot2.reserve(static_cast<std::size_t>(rows));
  res.tv_u.reserve(static_cast<std::size_t>(rows));
  res.limit_s.reserve(static_cast<std::size_t>(rows));
  auto record = [&](double t) {
    res.t.push_back(t);
    res.udot2.push_back(udot2_since);
    res.tv_u.push_back(tv_since);
    res.limit_s.push_back(limit_since);
    udot2_since = tv_since = limit_since = 0.0;
    res.r.row(row) = st.r.transpose();
    res.x.row(row) = st.z.x.transpose();
    res.xm.row(row) = st.z.xm.transpose();
    res.u.row(row) = st.u.transpose();
    if (md.has_act) res.act.row(row) = st.uact.transpose();
    res.w_hat.row(row) = Eigen::Map<const Eigen::RowVectorXd>(st.what.data(), md.s * md.m);
    st.wtrue = md.W0 * md.w_signal(t);
    res.w_true.row(row) = Eigen::Map<const Eigen::RowVectorXd>(st.wtrue.data(), md.s * md.m);
    if (md.input_law)
      res.d_hat.row(row) = st.dhat.transpose();
    else
      res.d_hat.row(row).setZero();
    ++row;
  };

  Kn::start(md, st);
  record(0.0);

  Metrics& mt = res.metrics;
  double sum_e2 = st.e.squaredNorm();
  long points = 1;
  mt.max_e = std::sqrt(sum_e2);
  mt.max_u = st.u.cwiseAbs().maxCoeff();
  mt.max_abs_e = st.e.cwiseAbs();
  mt.ise = Eigen::VectorXd::Zero(md.n);
  mt.max_abs_x = st.z.x.cwiseAbs();
  mt.max_abs_xm = st.z.xm.cwiseAbs();
  const bool settle = p.run.settle_band.size() == md.n;
  const Eigen::VectorXd& band = p.run.settle_band;
  mt.settle_time_s = Eigen::VectorXd::Zero(settle ? md.n : 0);
  const double inv_h = 1.0 / md.h;
  typename Kn::VecM u_prev = st.u, du = st.u;  // du: the step's change of u (sized once: no allocation per step)
  const long half = (K + 1) / 2;  // grid points k >= K/2 form the last half
  const long tail = static_cast<long>(std::ceil(p.run.tail_start_s / md.h - 1e-9));
  auto tail_metrics = [&](double t) {
    mt.max_e_tail = std::max(mt.max_e_tail, st.e.norm());
    st.wtrue = md.W0 * md.w_signal(t) - st.what;
    mt.max_w_tilde_tail = std::max(mt.max_w_tilde_tail, st.wtrue.norm());
  };
  if (tail <= 0) tail_metrics(0.0);

  for (long k = 0; k < K; ++k) {
    const double t1 = static_cast<double>(k + 1) * md.h;
    if (!Kn::step(md, st)) {
      const double xinf = st.z.x.cwiseAbs().maxCoeff();
      res.status = SimulationResult::Status::kDiverged;
      res.message = std::isfinite(xinf) && xinf > md.div_limit
                        ? "diverged at t = " + format_g(t1) + " s: ||x||_inf = " + format_g(xinf) +
                              " exceeds run.divergence_limit = " + format_g(md.div_limit)
                        : "diverged at t = " + format_g(t1) + " s: a state, weight or input became non-finite";
      res.t_end = t1;
      res.steps = k + 1;
      break;
    }
    const double e2 = st.e.squaredNorm(), en = std::sqrt(e2);
    sum_e2 += e2;
    ++points;
    mt.max_e = std::max(mt.max_e, en);
    mt.max_abs_e = mt.max_abs_e.cwiseMax(st.e.cwiseAbs());
    mt.ise += md.h * st.e.cwiseAbs2();
    if (k + 1 >= half) mt.max_e_last_half = std::max(mt.max_e_last_half, en);
    if (k + 1 >= tail) tail_metrics(t1);
    mt.max_u = std::max(mt.max_u, st.u.cwiseAbs().maxCoeff());
    du = st.u - u_prev;
    const double tv = du.cwiseAbs().sum(), du2 = du.squaredNorm() * inv_h;
    mt.tv_u += tv;
    tv_since += tv;
    mt.udot2 += du2;
    udot2_since += du2;
    mt.max_abs_x = mt.max_abs_x.cwiseMax(st.z.x.cwiseAbs());
    mt.max_abs_xm = mt.max_abs_xm.cwiseMax(st.z.xm.cwiseAbs());
    if (settle)
      for (Eigen::Index i = 0; i < md.n; ++i)
        if (std::abs(st.e(i)) > band(i)) mt.settle_time_s(i) = t1;
    if (md.has_act && st.saturated.maxCoeff() > 0.0) {
      mt.limit_time_s += md.h;
      limit_since += md.h;
    }
    u_prev = st.u;
    if ((k + 1) % every == 0 || k + 1 == K) record(t1);
    res.steps = k + 1;
    res.t_end = t1;
  }
  mt.rms_e = std::sqrt(sum_e2 / static_cast<double>(points));
  res.r.conservativeResize(row, Eigen::NoChange);
  res.x.conservativeResize(row, Eigen::NoChange);
  res.xm.conservativeResize(row, Eigen::NoChange);
  res.u.conservativeResize(row, Eigen::NoChange);
  if (md.has_act) res.act.conservativeResize(row, Eigen::NoChange);
  res.w_hat.conservativeResize(row, Eigen::NoChange);
  res.w_true.conservativeResize(row, Eigen::NoChange);
  res.d_hat.conservativeResize(row, Eigen::NoChange);
  return res;
}

}  // namespace dfmrac::detail
