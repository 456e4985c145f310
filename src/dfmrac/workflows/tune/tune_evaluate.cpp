// Evaluating one point of a tuning run (tune.hpp): each scenario simulated with the candidate's
// overrides, its cost terms and constraint values, the combined cost, and the refinement residuals.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "dfmrac/analysis.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace dfmrac {

using tune_detail::build_scenario;
using tune_detail::settle_band_of;

namespace {

double scenario_weight(const TuneSpec& spec, std::size_t s) {
  if (spec.combine != "mean") return spec.scenarios[s].weight;
  double wsum = 0.0;
  for (const auto& sc : spec.scenarios) wsum += sc.weight;
  return spec.scenarios[s].weight / wsum;
}

// The refinement residuals of one run (see tune.hpp); a diverged run's missing samples are filled
// with the divergence limit, so that a step into divergence is a large, not a shorter, residual.
void scenario_residuals(const TuneSpec& spec, std::size_t s, const Problem& p, const SimulationResult& r,
                        std::vector<double>& out) {
  const long every = p.record_every_steps(), rows = p.recorded_samples(every);
  const double dt = static_cast<double>(every) * p.run.step_s, w = scenario_weight(spec, s);
  const double ct = std::sqrt(w * spec.cost.track_weight * dt);
  std::vector<int> states = spec.cost.states;
  if (states.empty())
    for (int i = 0; i < p.n(); ++i) states.push_back(i);
  const auto have = static_cast<long>(r.t.size());
  for (long k = 0; k < rows; ++k)
    for (int i : states) out.push_back(k < have ? ct * (r.x(k, i) - r.xm(k, i)) : ct * p.run.divergence_limit);
  // The control terms: per recorded interval, sqrt(w weight x the interval's TV(u), int |du/dt|^2 dt
  // or time on a limit), so that their squares sum to exactly the cost's terms.
  for (const auto& [weight, per_sample] :
       {std::pair{spec.cost.tv_weight, &r.tv_u}, std::pair{spec.cost.udot_weight, &r.udot2},
        std::pair{spec.cost.limit_weight, &r.limit_s}}) {
    if (!(weight > 0.0)) continue;
    const double c = std::sqrt(w * weight);
    for (long k = 1; k < rows; ++k)
      out.push_back(k < have ? c * std::sqrt((*per_sample)[static_cast<std::size_t>(k)]) : 0.0);
  }
}

}  // namespace

bool native_constraints(const TuneSpec& spec) {
  return !spec.constraints.empty() && (spec.algorithm == "LN_COBYLA" || spec.algorithm == "GN_ISRES");
}

namespace tune_detail {

double delay_margin_top(const TuneConstraint& con, const Problem& p) {
  const double h = p.run.step_s;
  return con.max_delay_s > 0.0 ? con.max_delay_s : std::ceil(2.0 * con.max / h - 1e-9) * h;
}

namespace {

// The delay margin of the constraint's channel in the scenario (0 when the run fails with no delay),
// bisected up to delay_margin_top (the top itself when no delay up to it fails).
double scenario_delay_margin(const TuneConstraint& con, const Problem& p) {
  const std::string key = "constraint (delay_margin, channel " + std::to_string(con.channel + 1) + ")";
  if (con.channel >= p.m())
    throw InputError(key + ": the scenario has " + std::to_string(p.m()) + " input channel" + (p.m() == 1 ? "" : "s"));
  for (int i : con.states)
    if (i >= p.n())
      throw InputError(key + ": state " + std::to_string(i + 1) + " outside the plant (" + std::to_string(p.n()) +
                       " states)");
  return delay_margin(p, con.channel, delay_margin_top(con, p), con.tolerance, con.states).margin_s;
}

}  // namespace

ScenarioOutcome evaluate_scenario(const TuneSpec& spec, std::size_t k, const std::vector<double>& x, bool residuals) {
  ScenarioOutcome out;
  try {
    std::vector<std::string> o = spec.scenarios[k].overrides;
    const auto t = tune_overrides(spec, k, x);
    o.insert(o.end(), t.begin(), t.end());
    Problem p = build_scenario(spec.scenarios[k], o);
    // The settling-time constraints need the kernel to watch |e_i| against their bands.
    for (const auto& c : spec.constraints)
      if (c.kind == TuneConstraint::Kind::kSettlingTime) {
        if (p.run.settle_band.size() != p.n()) p.run.settle_band = Eigen::VectorXd::Constant(p.n(), 1e300);
        if (c.states.empty()) p.run.settle_band.setConstant(c.band[0]);
        for (int i : c.states) p.run.settle_band(i) = settle_band_of(c, i);
      }
    const SimulationResult r = simulate(p);
    const Metrics& m = r.metrics;
    ScenarioCost& c = out.cost;
    if (spec.cost.states.empty())
      c.track = m.ise.sum();
    else
      for (int i : spec.cost.states) c.track += m.ise(i);
    c.tv = m.tv_u;
    c.udot = m.udot2;
    c.limit = m.limit_time_s;
    c.diverged = !r.completed();
    c.end_fraction = r.t_end / p.run.duration_s;
    c.duration_s = p.run.duration_s;
    if (r.step_check) {
      const StepCheck& sc = *r.step_check;
      c.step_ratio = sc.max_change / sc.tolerance;
      // Diverged at h / 2 only: the run at h is no evidence that the point completes.
      if (sc.status_half != "completed" && r.completed()) {
        c.diverged = true;
        c.end_fraction = sc.t_end_half / p.run.duration_s;
      }
    }
    c.cost = spec.cost.track_weight * c.track + spec.cost.tv_weight * c.tv + spec.cost.udot_weight * c.udot +
             spec.cost.limit_weight * c.limit;
    // A run that diverged never covered [0, T]: its cost and terms are unknown, not their partial sums.
    if (c.diverged) c.cost = c.track = c.tv = c.udot = c.limit = std::nan("");
    for (const auto& con : spec.constraints) {
      if (con.kind == TuneConstraint::Kind::kRigorousBound) {
        const BoundReport br = bound_report(p);
        c.constraints.push_back(br.applicable ? br.rigorous_e_bound : std::nan(""));
        continue;
      }
      if (con.kind == TuneConstraint::Kind::kDelayMargin) {
        c.constraints.push_back(scenario_delay_margin(con, p));
        continue;
      }
      std::vector<int> st = con.states;
      if (st.empty())
        for (int i = 0; i < p.n(); ++i) st.push_back(i);
      double v = 0.0;
      for (int i : st) {
        if (con.kind == TuneConstraint::Kind::kOvershoot) {
          const double peak = m.max_abs_xm(i);
          v = std::max(v, std::max(0.0, m.max_abs_x(i) - peak) / std::max(peak, 1e-12));
        } else if (con.step_figure()) {  // NaN where the state has no such figure: infeasible
          const Eigen::VectorXd& f = con.kind == TuneConstraint::Kind::kStepOvershoot ? m.step_overshoot_pct
                                     : con.kind == TuneConstraint::Kind::kRiseTime    ? m.step_rise_time_s
                                                                                      : m.step_settling_time_s;
          const double fi = i < f.size() ? f(i) : std::nan("");
          v = std::isnan(fi) || std::isnan(v) ? std::nan("") : std::max(v, fi);
        } else {
          // Never settled (NaN) is no time: the constraint is violated (not covered), never met.
          const double ts = c.diverged ? p.run.duration_s : m.settle_time_s(i);
          v = std::isnan(ts) || std::isnan(v) ? std::nan("") : std::max(v, ts);
        }
      }
      c.constraints.push_back(v);
    }
    if (residuals) scenario_residuals(spec, k, p, r, out.residuals);
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

namespace {

// The lexicographic divergence rank (tune.hpp): a point where a scenario diverged gets
// F (1 + sum (2 - t_end/T) / N) and no cost; a completed point's cost must stay below F.
void rank_divergence(const TuneSpec& spec, TuneEvaluation& ev) {
  const double floor = spec.cost.divergence_floor;
  double late = 0.0;
  for (const auto& c : ev.scenarios)
    if (c.diverged) late += 2.0 - c.end_fraction;
  if (ev.diverged()) {
    ev.cost = std::nan("");
    ev.objective = floor * (1.0 + late / static_cast<double>(ev.scenarios.size()));
  } else if (!(ev.cost < floor)) {
    throw InputError(
        "cost.divergence_floor = " + num(floor) + ": a completed point has cost " + num(ev.cost) +
        ", so divergence would not rank below it; raise divergence_floor above every completed point's objective");
  }
}

}  // namespace

TuneEvaluation combine_scenarios(const TuneSpec& spec, std::vector<ScenarioOutcome>& outcomes,
                                 std::vector<double>* residuals) {
  for (const auto& o : outcomes)
    if (!o.error.empty()) throw InputError(o.error);
  const std::size_t n = outcomes.size(), nc = spec.constraints.size();
  TuneEvaluation ev;
  for (auto& o : outcomes) ev.scenarios.push_back(std::move(o.cost));
  // Combined in scenario order, whatever the thread or process count.
  double wsum = 0.0, acc = 0.0, worst = 0.0;
  for (std::size_t s = 0; s < n; ++s) {
    const double w = spec.scenarios[s].weight, c = ev.scenarios[s].cost;
    wsum += w;
    acc += w * c;
    worst = std::max(worst, c);
  }
  ev.cost = spec.combine == "max" ? worst : spec.combine == "mean" ? acc / wsum : acc;
  ev.objective = ev.cost;
  double penalty = 0.0;
  for (std::size_t c = 0; c < nc; ++c) {
    const TuneConstraint& con = spec.constraints[c];
    double v = con.at_least() ? INFINITY : 0.0;
    bool covered = true;  // a rigorous bound that does not apply is NaN
    for (const auto& sc : ev.scenarios) {
      double x = sc.constraints[c];
      // Never settled within T: ranked as settling at T, the least it can be (max < T, so violated).
      if (std::isnan(x) && con.kind == TuneConstraint::Kind::kSettlingTime) x = sc.duration_s;
      covered = covered && !std::isnan(x);
      if (covered) v = con.at_least() ? std::min(v, x) : std::max(v, x);
    }
    const double viol = !covered ? TuneConstraint::kNotCovered : con.at_least() ? 1.0 - v / con.max : v / con.max - 1.0;
    ev.constraints.push_back(viol);
    if (viol > 0.0) {
      ev.feasible = false;
      penalty += viol * viol;
    }
  }
  // The penalty orders infeasible points; one so infeasible (a constraint not covered: c = 1000) that
  // the sum would reach the divergence floor stays just below it, still ranked above divergence.
  if (!native_constraints(spec) && penalty > 0.0)
    ev.objective = std::min(ev.objective + spec.cost.constraint_penalty * penalty,
                            std::max(ev.objective, std::nextafter(spec.cost.divergence_floor, 0.0)));
  // Not converged in the step: never a plain result, so below every converged point (the search's
  // objective is unchanged; the ranking of best points puts feasible ones first).
  for (const auto& sc : ev.scenarios)
    if (sc.step_ratio > 1.0) ev.feasible = false;
  rank_divergence(spec, ev);
  if (residuals) {
    residuals->clear();
    for (const auto& o : outcomes) residuals->insert(residuals->end(), o.residuals.begin(), o.residuals.end());
  }
  return ev;
}

}  // namespace tune_detail

TuneEvaluation evaluate_tune(const TuneSpec& spec, const std::vector<double>& x, std::vector<double>* residuals) {
  const int n = static_cast<int>(spec.scenarios.size());
  std::vector<tune_detail::ScenarioOutcome> outcomes(static_cast<std::size_t>(n));
  auto one = [&](int s) {
    outcomes[static_cast<std::size_t>(s)] =
        tune_detail::evaluate_scenario(spec, static_cast<std::size_t>(s), x, residuals);
  };
  if (omp_in_parallel()) {
    // Inside a start's task (several starts at once) or a Jacobian column: the scenarios become
    // tasks, which a thread whose own work is done takes over.
#pragma omp taskloop grainsize(1)
    for (int s = 0; s < n; ++s) one(s);
  } else {
    // One scenario runs on this thread: a team for it would only spin beside it, taking the core
    // that other work (a second process, a parallel test) could use.
#pragma omp parallel for schedule(dynamic, 1) if (n > 1)
    for (int s = 0; s < n; ++s) one(s);
  }
  return tune_detail::combine_scenarios(spec, outcomes, residuals);
}

}  // namespace dfmrac
