#include "dfmrac/sim/lanes.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/sim/kernel.hpp"
#include "dfmrac/sim/recorder.hpp"
#include "dfmrac/sim/step_response.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac::detail {

namespace {

// The scalar row whose runs the lanes reproduce: its Model gives each lane's constants.
using LaneRow = Kernel<1, 1, 1, 1, 1, part::kClassic>;

bool abort_requested() { return run_abort_requested(); }

bool same_signal(const Signal& a, const Signal& b) {
  return a.kind == b.kind && a.policy == b.policy && a.amplitude == b.amplitude && a.time_s == b.time_s &&
         a.period_s == b.period_s && a.freq_rad_s == b.freq_rad_s && a.phase_rad == b.phase_rad &&
         a.f0_rad_s == b.f0_rad_s && a.f1_rad_s == b.f1_rad_s && a.sweep_s == b.sweep_s && a.hold_s == b.hold_s &&
         a.width_s == b.width_s && a.seed == b.seed && a.values == b.values && a.switch_s == b.switch_s &&
         a.times_s == b.times_s;
}

// The lane writes its samples straight into the result (trimmed in lane_result), and x at every grid
// point into x_all when the step-response figures are defined.
void attach(LaneOut& o, SimulationResult& res, std::vector<double>& x_all, long rows, long points) {
  for (auto* v : {&res.t, &res.tv_u, &res.udot2}) v->assign(static_cast<std::size_t>(rows), 0.0);
  for (auto* m : {&res.r, &res.x, &res.xm, &res.u, &res.w_hat, &res.w_true}) m->resize(rows, 1);
  x_all.assign(static_cast<std::size_t>(points), 0.0);
  o.t = res.t.data(), o.tv = res.tv_u.data(), o.udot2 = res.udot2.data(), o.r = res.r.data(), o.x = res.x.data();
  o.xm = res.xm.data(), o.u = res.u.data(), o.w_hat = res.w_hat.data(), o.w_true = res.w_true.data();
  o.x_all = points ? x_all.data() : nullptr;
}

LaneSignal lane_signal(const Signal& s) {
  LaneSignal l;
  using K = Signal::Kind;
  l.kind = s.kind == K::kConstant  ? LaneSignal::kConstant
           : s.kind == K::kStep    ? LaneSignal::kStep
           : s.kind == K::kSquare  ? LaneSignal::kSquare
           : s.kind == K::kDoublet ? LaneSignal::kDoublet
                                   : LaneSignal::kTable;
  l.amplitude = s.amplitude, l.time_s = s.time_s, l.period_s = s.period_s, l.width_s = s.width_s;
  return l;
}

LaneIn lane_in(const Problem& p, const LaneRow::Model& m, long every) {
  LaneIn in;
  in.A = m.A(0, 0), in.B = m.B(0, 0), in.Am = m.Am(0, 0), in.Bm = m.Bm(0, 0), in.PB = m.PB(0, 0);
  in.K1 = m.K1(0, 0), in.K2 = m.K2(0, 0), in.G = m.G(0, 0), in.W0 = m.W0(0, 0), in.omega1 = m.omega1(0, 0);
  in.gamma2 = m.gamma2(0), in.gamma = m.gamma(0), in.bias = m.bias(0), in.limit = m.div_limit;
  in.x0 = p.x0(0), in.xm0 = p.xm0(0);
  in.w0 = m.mrac && p.law.w_hat_history.size() ? p.law.w_hat_history(0, 0) : 0.0;
  in.hist0 = m.w_hist0(0, 0);
  const long half = (m.steps + 1) / 2;  // recorder.hpp: the last half is grid points k >= (K + 1) / 2
  in.half = static_cast<double>(half);
  in.tail = static_cast<double>(static_cast<long>(std::ceil(p.run.tail_start_s / m.h - 1e-9)));
  in.settle = p.run.settle_band.size() == 1;
  in.band = in.settle ? p.run.settle_band(0) : 0.0;
  in.steps = m.steps;
  in.every = every > 0 ? every : every < 0 ? m.steps : m.record_every;
  in.tau = m.tau_steps;
  in.r = &m.r[0];
  in.w = &m.w_signal;
  in.rs = lane_signal(m.r[0]);
  in.ws = lane_signal(m.w_signal);
  return in;
}

// The lane's SimulationResult, as record_run builds it (recorder.hpp), around the samples it wrote.
void lane_result(const Problem& p, const LaneOut& o, const std::vector<double>& x_all, double h,
                 SimulationResult& res) {
  const long rows = o.rows;
  for (auto* v : {&res.t, &res.tv_u, &res.udot2}) v->resize(static_cast<std::size_t>(rows));
  for (auto* m : {&res.r, &res.x, &res.xm, &res.u, &res.w_hat, &res.w_true})
    m->conservativeResize(rows, Eigen::NoChange);
  res.limit_s.assign(static_cast<std::size_t>(rows), 0.0);
  res.act.resize(0, 1);
  res.d_hat = Eigen::MatrixXd::Zero(rows, 1);
  res.steps = o.steps;
  res.t_end = o.t_end;
  if (o.diverged) {
    res.status = SimulationResult::Status::kDiverged;
    res.message = divergence_text(o.t_end, std::fabs(o.x_end), p.run.divergence_limit, nullptr);  // no Dynamics here
  }
  Metrics& mt = res.metrics;
  mt.max_e = o.max_e, mt.max_e_last_half = o.max_e_last_half, mt.max_u = o.max_u, mt.tv_u = o.tv_u;
  mt.udot2 = o.udot2_sum, mt.max_e_tail = o.max_e_tail, mt.max_w_tilde_tail = o.max_w_tilde_tail;
  mt.max_residual_tail = o.max_residual_tail;
  mt.max_abs_e = Eigen::VectorXd::Constant(1, o.max_abs_e);
  mt.ise = Eigen::VectorXd::Constant(1, o.ise);
  mt.max_abs_x = Eigen::VectorXd::Constant(1, o.max_abs_x);
  mt.max_abs_xm = Eigen::VectorXd::Constant(1, o.max_abs_xm);
  mt.settle_time_s = p.run.settle_band.size() == 1 ? Eigen::VectorXd::Constant(1, o.settle) : Eigen::VectorXd();
  mt.limit_time_by_channel_s = mt.max_abs_command = mt.max_abs_deflection = Eigen::VectorXd::Zero(0);
  StepResponse step(p, h);
  const long measured = res.completed() ? o.steps : o.steps - 1;  // the failing point is not measured
  if (step.applicable())
    for (long k = 0; k <= measured; ++k)
      step.add(k, static_cast<double>(k) * h, Eigen::Matrix<double, 1, 1>(x_all[static_cast<std::size_t>(k)]));
  step.finish(mt, res.completed());
  mt.rms_e = std::sqrt(o.sum_e2 / o.points);
  mt.rms_w_tilde_tail = std::sqrt(o.sum_wt2 / o.tail_points);
  mt.rms_w_tail = std::sqrt(o.sum_w2 / o.tail_points);
  mt.rms_residual_tail = std::sqrt(o.sum_res2 / o.tail_points);
}

void run_group(LaneGroupData& g, LaneIsa isa) {
#if defined(DFMRAC_HAVE_LANES)
  if (isa == LaneIsa::kAvx512) return run_group_avx512(g);
  if (isa == LaneIsa::kAvx2) return run_group_avx2(g);
#endif
  (void)g;
  throw std::logic_error(std::string("run_lanes: no lane kernel for ") + lane_isa_name(isa));
}

}  // namespace

// The stage times of kernel.hpp's step (integrator.hpp: t + 0.5 h, t + h) and the next grid point. A
// time equal to one already evaluated takes its value (as the kernel's signals_at does): t_k is the
// previous step's (k + 1) h, and t_k + h is often (k + 1) h itself.
void lane_signals(const Signal* s, double h, long k0, long n, double* out, int stride) {
  for (long j = 0; j < n; ++j) {
    const double t = static_cast<double>(k0 + j) * h, t_end = t + h, t_next = static_cast<double>(k0 + j + 1) * h;
    double* o = out + 4 * j * stride;
    o[0] = j > 0 ? o[-stride] : (*s)(t);
    const long st = stride;
    o[st] = (*s)(t + 0.5 * h);
    o[2 * st] = (*s)(t_end);
    o[3 * st] = t_next == t_end ? o[2 * st] : (*s)(t_next);
  }
}

LaneIn lane_constants(const Problem& p) {
  const LaneRow::Model m(p);
  LaneIn in = lane_in(p, m, -1);
  in.r = in.w = nullptr;  // the model's own copies end with it
  return in;
}

LaneIsa lane_isa_of_cpu() {
#if defined(DFMRAC_HAVE_LANES)
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) return LaneIsa::kAvx512;
  if (__builtin_cpu_supports("avx2")) return LaneIsa::kAvx2;
#endif
  return LaneIsa::kScalar;
}

LaneIsa lane_isa_from(const char* value, LaneIsa cpu) {
  if (!value || !*value) return cpu;
  const std::string s = value;
  const LaneIsa asked = s == "scalar" ? LaneIsa::kScalar
                        : s == "avx2" ? LaneIsa::kAvx2
                        : s == "avx512"
                            ? LaneIsa::kAvx512
                            : throw InputError("DFMRAC_LANES = '" + s +
                                               "' is not one of scalar, avx2, avx512 (or unset: the widest this CPU "
                                               "has, " +
                                               lane_isa_name(cpu) + ")");
  if (static_cast<int>(asked) > static_cast<int>(cpu))
    throw InputError("DFMRAC_LANES = '" + s + "': this CPU (or this build) has at most " + lane_isa_name(cpu));
  return asked;
}

LaneIsa lane_isa() {
  static const LaneIsa isa = lane_isa_from(std::getenv("DFMRAC_LANES"), lane_isa_of_cpu());
  return isa;
}

int lane_width(LaneIsa isa) { return isa == LaneIsa::kAvx512 ? 8 : isa == LaneIsa::kAvx2 ? 4 : 1; }

const char* lane_isa_name(LaneIsa isa) {
  return isa == LaneIsa::kAvx512 ? "avx512" : isa == LaneIsa::kAvx2 ? "avx2" : "scalar";
}

std::string lane_structure(const Problem& p, std::string* why) {
  auto no = [why](const char* reason) {
    if (why) *why = reason;
    return std::string();
  };
  if (p.run.sample_hold) return no("run.sample_hold runs the sampled controller");
  if (p.n() != 1 || p.m() != 1 || p.s() != 1 || p.rdim() != 1 || p.q() != 1)
    return no("the lanes run the scalar row n = m = s = rdim = q = 1 only");
  if ((kernel_terms(p).parts() & ~part::kOtherLaws) != 0)
    return no(
        "a part outside the lanes (a modification, the input law, a window, actuators, plant terms, the "
        "feedback adversary or a basis other than sigma = x)");
  const auto kind = p.law.kind;
  if (kind != LawOptions::Kind::kNone && kind != LawOptions::Kind::kMrac && kind != LawOptions::Kind::kDfmrac)
    return no("law.kind is not none, mrac or dfmrac");
  char key[96];
  std::snprintf(key, sizeof key, "scalar-row:%d:h=%.17g", static_cast<int>(kind), p.run.step_s);
  return key;
}

std::vector<SimulationResult> run_lanes(const std::vector<const Problem*>& problems, long every, LaneIsa isa) {
  const int width = lane_width(isa);
  std::vector<SimulationResult> out(problems.size());
  // Members with the same tau side by side: a group whose lanes share tau reads its delay line in one load.
  std::vector<std::size_t> order(problems.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return problems[a]->tau_steps() < problems[b]->tau_steps(); });
  for (std::size_t first = 0; first < order.size(); first += static_cast<std::size_t>(width)) {
    const int count = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(width), order.size() - first));
    std::vector<LaneRow::Model> models;
    models.reserve(static_cast<std::size_t>(count));
    std::vector<std::vector<double>> x_all(static_cast<std::size_t>(count));
    LaneGroupData g;
    g.count = count;
    g.signals = lane_signals;
    g.abort = abort_requested;
    auto member = [&](int i) -> std::size_t { return order[first + static_cast<std::size_t>(i)]; };
    for (int i = 0; i < count; ++i) {
      const Problem& p = *problems[member(i)];
      models.emplace_back(p);
      const LaneRow::Model& m = models.back();
      g.in[i] = lane_in(p, m, every);
      const bool step_figures = step_command(p).applicable;
      attach(g.out[i], out[member(i)], x_all[static_cast<std::size_t>(i)], p.recorded_samples(g.in[i].every),
             step_figures ? m.steps + 1 : 0);
      g.shared_r = g.shared_r && same_signal(m.r[0], models[0].r[0]);
      g.shared_w = g.shared_w && same_signal(m.w_signal, models[0].w_signal);
      g.unit_g = g.unit_g && m.unit_g;
    }
    g.vector_r = g.vector_w = true;
    for (int i = 0; i < count; ++i) {
      g.vector_r = g.vector_r && g.in[i].rs.kind != LaneSignal::kTable && g.in[i].rs.kind == g.in[0].rs.kind;
      g.vector_w = g.vector_w && g.in[i].ws.kind != LaneSignal::kTable && g.in[i].ws.kind == g.in[0].ws.kind;
    }
    g.law = models[0].kind == LawOptions::Kind::kMrac   ? LaneLaw::kMrac
            : models[0].kind == LawOptions::Kind::kNone ? LaneLaw::kNone
                                                        : LaneLaw::kDfmrac;
    g.h = models[0].h;
    run_group(g, isa);
    if (g.interrupted_at >= 0)
      throw Interrupted("interrupted at t = " + std::to_string(static_cast<double>(g.interrupted_at) * g.h) + " s");
    for (int i = 0; i < count; ++i)
      lane_result(*problems[member(i)], g.out[i], x_all[static_cast<std::size_t>(i)], g.h, out[member(i)]);
  }
  return out;
}

}  // namespace dfmrac::detail
