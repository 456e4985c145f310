// The outputs of a tuning run (tune.hpp): report.md and best.toml.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "dfmrac/analysis.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/version.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace fs = std::filesystem;

namespace dfmrac::tune_detail {

namespace {

// Constraint c at an evaluation of point x, as the report shows it: the worst scenario's value, or,
// for a rigorous bound no theorem gives (Theorem 1, or 4 with the input law), "not covered" with the first
// such scenario's reason.
std::string constraint_cell(const TuneSpec& spec, const TuneEvaluation& ev, const std::vector<double>& x,
                            std::size_t c) {
  const TuneConstraint& con = spec.constraints[c];
  const bool at_least = con.at_least();  // the worst is the smallest (a delay margin)
  double worst = at_least ? INFINITY : 0.0;
  std::size_t worst_s = 0;
  for (std::size_t s = 0; s < ev.scenarios.size(); ++s) {
    if (const double v = ev.scenarios[s].constraints[c]; !std::isnan(v)) {
      if (at_least ? v < worst : v > worst) worst_s = s;
      worst = at_least ? std::min(worst, v) : std::max(worst, v);
      continue;
    }
    if (con.kind == TuneConstraint::Kind::kSettlingTime)
      return "never settled (scenario " + std::to_string(s + 1) + ")";
    if (con.step_figure())
      return "undefined (scenario " + std::to_string(s + 1) +
             ": not a step command, a state it does not move, or a figure never reached)";
    std::vector<std::string> o = spec.scenarios[s].overrides;
    const std::vector<std::string> t = tune_overrides(spec, s, x);
    o.insert(o.end(), t.begin(), t.end());
    return "not covered (scenario " + std::to_string(s + 1) + ": " +
           bound_report(build_scenario(spec.scenarios[s], o)).reason + ")";
  }
  if (at_least) {  // a margin at the bisection's upper end is a lower bound on the margin
    std::vector<std::string> o = spec.scenarios[worst_s].overrides;
    const std::vector<std::string> t = tune_overrides(spec, worst_s, x);
    o.insert(o.end(), t.begin(), t.end());
    if (worst >= tune_detail::delay_margin_top(con, build_scenario(spec.scenarios[worst_s], o)) * (1.0 - 1e-12))
      return ">= " + num(worst) + " (no failure up to max_delay_s)";
  }
  return num(worst);
}

// File references {file = "..."} are relative to the scenario's folder: rewrite them relative to
// the folder best.toml is written to.
void rebase_files(toml::node& n, const fs::path& from, const fs::path& to) {
  if (toml::table* t = n.as_table()) {
    if (t->size() == 1 && t->contains("file") && t->get("file")->is_string()) {
      const fs::path abs = fs::absolute(from / t->get("file")->as_string()->get()).lexically_normal();
      t->insert_or_assign("file", fs::relative(abs, fs::absolute(to)).string());
      return;
    }
    for (auto&& [k, v] : *t) rebase_files(v, from, to);
  } else if (toml::array* a = n.as_array()) {
    for (auto& v : *a) rebase_files(v, from, to);
  }
}

// "lower" or "upper" when variable i's best value lies on that bound, to 1e-4 of its range (in log
// space for a log variable): a local search stops within its trust radius of a bound it presses
// against (BOBYQA: 1e-6 of the range), not on it. Else "".
std::string on_bound(const TuneSpec& spec, const TuneResult& r, std::size_t i) {
  const TuneVariable& v = spec.variables[i];
  auto map = [&](double x) { return v.log ? std::log(x) : x; };
  const double lo = map(v.lower), hi = map(v.upper), x = map(r.best_x[i]), tol = 1e-4 * std::fabs(hi - lo);
  if (std::fabs(x - lo) <= tol) return "lower";
  if (std::fabs(x - hi) <= tol) return "upper";
  return "";
}

// One sentence naming the variables whose best value is on a bound ("" if none).
std::string bound_note(const TuneSpec& spec, const TuneResult& r) {
  std::string list;
  for (std::size_t i = 0; i < spec.variables.size(); ++i)
    if (const std::string b = on_bound(spec, r, i); !b.empty())
      list += (list.empty() ? "" : ", ") + spec.variables[i].key + " = " + num(r.best_x[i]) + " (" + b + ")";
  return list.empty() ? "" : "At a bound: " + list + "; the optimum may lie beyond it (widen the bound to know).";
}

// A scenario's cost cell: its cost, or where its run diverged "diverged at t = f T".
std::string cost_cell(const ScenarioCost& c) {
  return c.diverged ? "diverged at t = " + num(c.end_fraction) + " T" : num(c.cost);
}

// The best point against the start in one scenario: the ratio of their costs, flagged where the best
// point made the scenario worse (a higher cost, or a divergence the start did not have).
std::string change_cell(const ScenarioCost& start, const ScenarioCost& best) {
  if (best.diverged) return start.diverged ? "both diverged" : "WORSE: diverges";
  if (start.diverged) return "better: completes";
  if (start.cost == best.cost) return "1";
  if (start.cost == 0.0) return "WORSE: cost from 0";
  const double q = best.cost / start.cost;
  return num(q) + (q > 1.0 ? " (WORSE)" : "");
}

// A cost term's cell: empty where the run diverged (the term is unknown, NaN).
std::string term_cell(const ScenarioCost& c, double v) { return c.diverged ? "" : num(v); }

// The combined cost of an evaluation, or how many scenarios diverged.
std::string combined_cell(const TuneEvaluation& ev) {
  if (!ev.diverged()) return num(ev.cost);
  const auto d =
      std::count_if(ev.scenarios.begin(), ev.scenarios.end(), [](const ScenarioCost& c) { return c.diverged; });
  return "none (" + std::to_string(d) + " of " + std::to_string(ev.scenarios.size()) + " scenarios diverged)";
}

std::string scenario_label(const TuneScenario& sc) {
  std::string sets;
  for (const auto& o : sc.overrides) sets += (sets.empty() ? " " : ", ") + o;
  return fs::path(sc.path).filename().string() + sets;
}

// The scenarios the best point made worse than the start, as a sentence ("" when none).
std::string worse_note(const TuneSpec& spec, const TuneResult& r) {
  std::string list;
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const std::string c = change_cell(r.start.scenarios[s], r.best.scenarios[s]);
    if (c.find("WORSE") == std::string::npos) continue;
    list += (list.empty() ? "" : "; ") + scenario_label(spec.scenarios[s]) + " (" +
            (c.find(" (WORSE)") != std::string::npos ? c.substr(0, c.find(" (WORSE)")) + " x the start's cost" : c) +
            ")";
  }
  return list.empty() ? "" : "The best point is worse than the start in: " + list + ".\n";
}

}  // namespace

std::string scenarios_csv(const TuneSpec& spec, const TuneResult& r) {
  std::string csv = "scenario,label,weight,cost_start,cost_best,diverged_start,diverged_best\n";
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const ScenarioCost &a = r.start.scenarios[s], &b = r.best.scenarios[s];
    csv += std::to_string(s + 1) + "," + csv_field(scenario_label(spec.scenarios[s])) + "," +
           num(spec.scenarios[s].weight) + "," + (a.diverged ? "" : num(a.cost)) + "," +
           (b.diverged ? "" : num(b.cost)) + "," + (a.diverged ? "1" : "0") + "," + (b.diverged ? "1" : "0") + "\n";
  }
  return csv;
}

std::string report(const TuneSpec& spec, const TuneResult& r) {
  std::ostringstream os;
  os << "# Tuning report: " << spec.name << "\n\n"
     << "Algorithm " << spec.algorithm << (spec.algorithm == "GN_MLSL_LDS" ? " with " + spec.local_algorithm : "")
     << ", " << r.evaluations << " evaluations (" << r.cached << " answered from the history or repeated), "
     << spec.starts << " start(s), seed " << spec.seed << "; stopped: " << stop_name(r.stop)
     << ". \"start\" is the point the file declares (evaluated first).\n\n| variable | start | best | bounds | best on "
        "a bound |\n|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < spec.variables.size(); ++i)
    os << "| " << spec.variables[i].key << (spec.variables[i].scale_mode ? " (scale)" : "") << " | "
       << num(r.start_x[i]) << " | " << num(r.best_x[i]) << " | [" << num(spec.variables[i].lower) << ", "
       << num(spec.variables[i].upper) << "]" << (spec.variables[i].log ? " log" : "")
       << (spec.variables[i].round_steps ? ", whole steps" : "") << " | " << on_bound(spec, r, i) << " |\n";
  if (const std::string note = bound_note(spec, r); !note.empty()) os << "\n" << note << "\n";
  os << "\nCombined cost (" << spec.combine << "): start " << combined_cell(r.start) << ", best "
     << combined_cell(r.best) << ".\n";
  if (!spec.constraints.empty()) {
    os << "\nConstraints (worst scenario; "
       << (native_constraints(spec) ? "NLopt inequality constraints"
                                    : "penalty " + num(spec.cost.constraint_penalty) + " x sum max(0, c)^2")
       << "):\n\n| constraint | states | max | start | best | satisfied at best |\n|---|---|---|---|---|---|\n";
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
      const TuneConstraint& k = spec.constraints[c];
      std::string st;
      for (int i : k.states) st += (st.empty() ? "" : ", ") + std::to_string(i + 1);
      if (k.at_least()) {
        std::string channel = "channel " + std::to_string(k.channel + 1);
        if (!st.empty()) channel.append("; states ").append(st);
        st = channel;
      }
      os << "| " << k.name() << " | " << (st.empty() ? "all" : st) << " | " << (k.at_least() ? "at least " : "")
         << num(k.max) << " | " << constraint_cell(spec, r.start, r.start_x, c) << " | "
         << constraint_cell(spec, r.best, r.best_x, c) << " | " << (r.best.constraints[c] <= 0.0 ? "yes" : "no")
         << " |\n";
    }
  }
  if (spec.refine.enabled) os << "\nRefinement (Ceres Levenberg-Marquardt): " << r.refine_report << "\n";
  os << "\n| scenario | weight | cost start | cost best | best / start | track start | track best | TV(u) start | "
        "TV(u) best | int udot^2 start | int udot^2 best | limit s start | limit s best |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const ScenarioCost &a = r.start.scenarios[s], &b = r.best.scenarios[s];
    os << "| " << scenario_label(spec.scenarios[s]) << " | " << num(spec.scenarios[s].weight) << " | " << cost_cell(a)
       << " | " << cost_cell(b) << " | " << change_cell(a, b) << " | " << term_cell(a, a.track) << " | "
       << term_cell(b, b.track) << " | " << term_cell(a, a.tv) << " | " << term_cell(b, b.tv) << " | "
       << term_cell(a, a.udot) << " | " << term_cell(b, b.udot) << " | " << term_cell(a, a.limit) << " | "
       << term_cell(b, b.limit) << " |\n";
  }
  if (const std::string worse = worse_note(spec, r); !worse.empty()) os << "\n" << worse;
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    if (!spec.scenarios[s].step_check) continue;
    auto cell = [](const ScenarioCost& c) {
      if (std::isnan(c.step_ratio)) return std::string("no check");
      return (c.step_ratio > 1.0 ? "NOT CONVERGED in h, " : "converged, ") + num(c.step_ratio) + " x the tolerance";
    };
    os << (s == 0 || !spec.scenarios[s - 1].step_check
               ? "\nStep check (run.step_check: each run again at h/2; a point with a "
                 "scenario not converged in h is infeasible):\n\n"
               : "")
       << "- " << scenario_label(spec.scenarios[s]) << ": start " << cell(r.start.scenarios[s]) << "; best "
       << cell(r.best.scenarios[s]) << "\n";
  }
  os << "\nCost per scenario: " << num(spec.cost.track_weight) << " x sum int e_i^2 dt"
     << (spec.cost.states.empty() ? " (all states)" : " (listed states)") << " + " << num(spec.cost.tv_weight)
     << " x TV(u) + " << num(spec.cost.udot_weight) << " x int |du/dt|^2 dt + " << num(spec.cost.limit_weight)
     << " x time on a limit"
     << " (a run that diverged has no cost and empty term cells: it never covered [0, T]).\n"
     << "Divergence ranks first: a point where any scenario diverges ranks below every point where all complete, "
     << "with objective " << num(spec.cost.divergence_floor)
     << " x (1 + sum over its diverged scenarios of (2 - t_end/T) / " << spec.scenarios.size()
     << "), above every completed point's objective (checked at each evaluation).\n";
  return os.str();
}

std::string best_toml(const TuneSpec& spec, const TuneResult& r, const fs::path& out) {
  const TuneScenario& s0 = spec.scenarios[0];
  toml::table best = detail::parse_toml(s0.text, s0.path);
  for (const auto& o : s0.overrides) detail::apply_override(best, o);
  for (const auto& o : tune_overrides(spec, 0, r.best_x)) detail::apply_override(best, o);
  rebase_files(best, fs::path(s0.path).parent_path(), out);
  std::ostringstream bt;
  bt << "# Best gains from dfmrac tune " << spec.path << " (" << spec.algorithm << ", " << r.evaluations
     << " evaluations, seed " << spec.seed << "), dfmrac " << kVersion << ".\n"
     << "# Combined cost " << combined_cell(r.best) << "; this scenario's cost " << cost_cell(r.best.scenarios[0])
     << ".\n";
  if (const std::string note = bound_note(spec, r); !note.empty()) bt << "# " << note << "\n";
  bt << "\n" << detail::toml_text(best) << "\n";
  return bt.str();
}

}  // namespace dfmrac::tune_detail
