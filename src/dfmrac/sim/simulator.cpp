#include "dfmrac/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "dfmrac/sim/kernel_sizes.hpp"
#include "dfmrac/sim/lanes.hpp"

namespace dfmrac {

namespace {
// A sample every `every` steps (0: the problem's run.record_every_s).
SimulationResult dispatch(const Problem& p, long every) {
  if (p.run.sample_hold) return detail::record_sampled(p, every);
  SimulationResult res;
  auto fixed = [&](auto d) { res = detail::run_sized<decltype(d)>(p, every); };
  const unsigned parts = detail::kernel_terms(p).parts();
  if (detail::with_fixed_size(p.n(), p.m(), p.s(), p.rdim(), p.q(), parts, fixed)) return res;
  return detail::run_sized<detail::DynamicSize>(p, every);
}

// A window the run never reached has no maximum: NaN (null in JSON, empty in CSV), never 0. A
// diverged run observed grid points 0 .. steps - 1 (the failing step is not measured).
SimulationResult finish(const Problem& p, SimulationResult res) {
  const long last = res.completed() ? res.steps : res.steps - 1;
  const double h = p.run.step_s;
  const long half = (p.steps() + 1) / 2;
  const long tail = static_cast<long>(std::ceil(p.run.tail_start_s / h - 1e-9));
  Metrics& m = res.metrics;
  if (last < half) m.max_e_last_half = NAN;
  if (last < tail)
    m.max_e_tail = m.max_w_tilde_tail = m.rms_w_tilde_tail = m.rms_w_tail = m.max_residual_tail = m.rms_residual_tail =
        NAN;
  if (!res.completed()) m.settle_time_s.setConstant(NAN);  // it never settled for good
  // Outside the band at the last grid point: it never settled within the run (not "at t = T").
  for (Eigen::Index i = 0; i < m.settle_time_s.size(); ++i)
    if (m.settle_time_s(i) >= res.t_end - 0.5 * h) m.settle_time_s(i) = NAN;
  return res;
}

// The metrics the step check compares, by name; `grid_time` marks a time measured on the grid;
// `floor` is the size below which a value is rounding: kRoundingFloor times the scale of its family
// (the reference model's peak for e, the weights' RMS for W~ and the residual), so that a metric that
// converged to 0 (W~ of concurrent learning, 1e-14) is not judged by the ratio of two rounding errors.
struct Compared {
  std::string name;
  double value;
  bool grid_time;
  double floor = 0.0;
};
constexpr double kRoundingFloor = 1e-10;

// The residual |Delta - W_hat' sigma| enters the verdict where it is the estimation measure (Delta
// outside the basis: no W~) or where the output tabulates it (RunOptions::check_residual). Elsewhere
// it is not compared: at a jump of W(t) it has a one-grid-point spike whose share of the tail's RMS
// halves with h (VI.A at 1 ms: 2.3 %), which would fail runs whose outputs do not show it.
std::vector<Compared> compared_metrics(const SimulationResult& r, bool residual) {
  const Metrics& m = r.metrics;
  const double e_floor = kRoundingFloor * (m.max_abs_xm.size() ? m.max_abs_xm.maxCoeff() : 0.0);
  const double w_floor = std::isnan(m.rms_w_tail) ? 0.0 : kRoundingFloor * m.rms_w_tail;
  std::vector<Compared> out = {{"t_end_s", r.t_end, true},  // when a diverged run ended
                               {"max_e", m.max_e, false, e_floor},
                               {"rms_e", m.rms_e, false, e_floor},
                               {"max_e_last_half", m.max_e_last_half, false, e_floor},
                               {"max_e_tail", m.max_e_tail, false, e_floor},
                               {"max_u", m.max_u, false},
                               {"tv_u", m.tv_u, false},
                               {"max_w_tilde_tail", m.max_w_tilde_tail, false, w_floor},
                               {"rms_w_tilde_tail", m.rms_w_tilde_tail, false, w_floor},
                               {"limit_time_s", m.limit_time_s, true}};
  if (residual) {
    out.push_back({"max_residual_tail", m.max_residual_tail, false, w_floor});
    out.push_back({"rms_residual_tail", m.rms_residual_tail, false, w_floor});
  }
  for (Eigen::Index i = 0; i < m.max_abs_e.size(); ++i)
    out.push_back({"max_abs_e_" + std::to_string(i + 1), m.max_abs_e(i), false, e_floor});
  for (Eigen::Index i = 0; i < m.settle_time_s.size(); ++i)
    out.push_back({"settle_time_s_" + std::to_string(i + 1), m.settle_time_s(i), true});
  // The step-response figures: times on the grid (the peak is a grid point's); an overshoot below
  // 1e-6 % of the move is rounding.
  for (Eigen::Index i = 0; i < m.step_overshoot_pct.size(); ++i) {
    const std::string k = std::to_string(i + 1);
    out.push_back({"step_overshoot_pct_" + k, m.step_overshoot_pct(i), false, 1e-6});
    out.push_back({"step_rise_time_s_" + k, m.step_rise_time_s(i), true});
    out.push_back({"step_settling_time_s_" + k, m.step_settling_time_s(i), true});
    out.push_back({"step_peak_time_s_" + k, m.step_peak_time_s(i), true});
  }
  return out;
}

// The problem at h / 2 that the step check runs.
Problem half_step(const Problem& problem) {
  Problem half = problem;
  half.run.step_check = false;
  half.run.step_s = problem.run.step_s / 2.0;  // tau, windows, delays, records: twice the steps, still whole
  return half;
}

// The step check from the runs at h and h / 2.
StepCheck compare_steps(const Problem& problem, const SimulationResult& at_h, const SimulationResult& r2) {
  StepCheck c;
  c.step_s = problem.run.step_s;
  c.tolerance = problem.run.step_tolerance;
  c.status_half = SimulationResult::status_name(r2.status);
  c.t_end_half = r2.t_end;
  const bool residual = problem.has_delta() || problem.run.check_residual;
  std::vector<Compared> a = compared_metrics(at_h, residual), b = compared_metrics(r2, residual);
  // Two runs that diverged have one number, the time they ended; their maxima are the blow-up's.
  if (!at_h.completed() && !r2.completed()) a.resize(1), b.resize(1);
  for (std::size_t i = 0; i < a.size(); ++i) {
    double change = 0.0;
    if (std::isnan(a[i].value) != std::isnan(b[i].value))
      change = INFINITY;  // a number at one step only
    else if (!std::isnan(a[i].value)) {
      const double scale = std::max({std::fabs(a[i].value), std::fabs(b[i].value), a[i].floor, b[i].floor});
      const double diff = std::max(0.0, std::fabs(b[i].value - a[i].value) - (a[i].grid_time ? c.step_s : 0.0));
      change = scale > 0.0 ? diff / scale : 0.0;
    }
    c.changes.emplace_back(a[i].name, change);
    if (c.worst.empty() || change > c.max_change) {
      c.max_change = change;
      c.worst = a[i].name;
    }
  }
  c.converged = at_h.status == r2.status && c.max_change <= c.tolerance;
  return c;
}

}  // namespace

StepCheck check_step(const Problem& problem, const SimulationResult& at_h) {
  const Problem half = half_step(problem);
  return compare_steps(problem, at_h, finish(half, dispatch(half, half.steps())));  // its metrics only
}

std::string StepCheck::summary() const {
  char buf[160];
  if (converged) {
    std::snprintf(buf, sizeof buf, "converged in h = %g: max change %.3g %% (%s) at h/2", step_s, 100.0 * max_change,
                  worst.c_str());
    return buf;
  }
  if (status_half != "completed" && max_change <= tolerance)
    std::snprintf(buf, sizeof buf, "not converged in h = %g: at h/2 the run %s", step_s, status_half.c_str());
  else
    std::snprintf(buf, sizeof buf, "not converged in h = %g: %s moves by %.3g %% at h/2 (tolerance %g %%)", step_s,
                  worst.c_str(), 100.0 * max_change, 100.0 * tolerance);
  return buf;
}

// Steps between samples for `recording`.
long every_of(const Problem& p, Recording recording) { return recording == Recording::kEnds ? p.steps() : 0; }

SimulationResult simulate(const Problem& problem, Recording recording) {
  SimulationResult r = finish(problem, dispatch(problem, every_of(problem, recording)));
  if (problem.run.step_check) r.step_check = check_step(problem, r);
  return r;
}
SimulationResult simulate_every_step(const Problem& problem) { return finish(problem, dispatch(problem, 1)); }

std::vector<SimulationResult> simulate_all(const std::vector<Problem>& problems, Recording recording) {
  std::vector<SimulationResult> out(problems.size());
  const detail::LaneIsa isa = detail::lane_isa();
  std::map<std::string, std::vector<std::size_t>> groups;  // by lane structure
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const std::string key = isa == detail::LaneIsa::kScalar ? "" : detail::lane_structure(problems[i]);
    if (!key.empty()) groups[key].push_back(i);
  }
  for (auto& [key, members] : groups)
    if (members.size() == 1) members.clear();  // one member alone: the scalar kernel is faster
  std::vector<bool> in_lanes(problems.size(), false);
  for (const auto& [key, members] : groups) {
    std::vector<const Problem*> ps;
    for (std::size_t i : members) ps.push_back(&problems[i]), in_lanes[i] = true;
    if (ps.empty()) continue;
    std::vector<SimulationResult> rs = detail::run_lanes(ps, recording == Recording::kEnds ? -1 : 0, isa);
    // The step checks of the members that ask for one, at h / 2, in lanes too.
    std::vector<Problem> halves;
    std::vector<std::size_t> checked;
    for (std::size_t j = 0; j < members.size(); ++j) {
      out[members[j]] = finish(problems[members[j]], std::move(rs[j]));
      if (problems[members[j]].run.step_check) halves.push_back(half_step(problems[members[j]])), checked.push_back(j);
    }
    std::vector<const Problem*> hs;
    hs.reserve(halves.size());
    for (const Problem& h : halves) hs.push_back(&h);
    std::vector<SimulationResult> r2;  // metrics only, as check_step runs them
    if (!hs.empty()) r2 = detail::run_lanes(hs, -1, isa);
    for (std::size_t k = 0; k < checked.size(); ++k) {
      const std::size_t i = members[checked[k]];
      out[i].step_check = compare_steps(problems[i], out[i], finish(halves[k], std::move(r2[k])));
    }
  }
  for (std::size_t i = 0; i < problems.size(); ++i)
    if (!in_lanes[i]) out[i] = simulate(problems[i], recording);
  return out;
}

}  // namespace dfmrac
