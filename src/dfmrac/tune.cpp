#include "dfmrac/tune.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <ceres/ceres.h>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/fingerprint.hpp"
#include "dfmrac/interrupt.hpp"
#include "dfmrac/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/signals.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/toml_reader.hpp"
#include "dfmrac/version.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

namespace {

const std::map<std::string, nlopt::algorithm> kAlgorithms = {
    {"GN_DIRECT_L", nlopt::GN_DIRECT_L}, {"GN_CRS2_LM", nlopt::GN_CRS2_LM},   {"GN_ISRES", nlopt::GN_ISRES},
    {"GN_MLSL_LDS", nlopt::GN_MLSL_LDS}, {"LN_BOBYQA", nlopt::LN_BOBYQA},     {"LN_SBPLX", nlopt::LN_SBPLX},
    {"LN_COBYLA", nlopt::LN_COBYLA},     {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}};

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string algorithm_names() {
  std::string s;
  for (const auto& [k, v] : kAlgorithms) s += (s.empty() ? "" : ", ") + k;
  return s;
}

// Set when the history cannot be written (a full disk): every search stops as on Ctrl-C.
std::atomic<bool> g_write_failed{false};
bool stop_now() { return interrupted() || g_write_failed; }

// The value at a dotted key of a scenario (after its overrides), as numbers.
std::vector<double> base_value(const TuneScenario& sc, const std::string& key) {
  toml::table root = detail::parse_toml(sc.text, sc.path);
  for (const auto& o : sc.overrides) detail::apply_override(root, o);
  const toml::node* n = root.at_path(key).node();
  if (!n) throw InputError("variable " + key + " (mode = \"scale\"): the scenario " + sc.path + " has no such key");
  std::vector<double> out;
  auto take = [&](const toml::node& v) {
    if (auto f = v.as_floating_point()) out.push_back(f->get());
    else if (auto i = v.as_integer()) out.push_back(static_cast<double>(i->get()));
    else throw InputError("variable " + key + " (mode = \"scale\"): the scenario's value is not a number or an array of numbers");
  };
  if (const toml::array* a = n->as_array())
    for (const auto& e : *a) take(e);
  else
    take(*n);
  return out;
}

// The scenario's Problem with these overrides, from its table parsed once (or from its text, for a
// TuneScenario made by hand).
Problem build_scenario(const TuneScenario& sc, const std::vector<std::string>& overrides) {
  return sc.parsed ? sc.parsed->build(overrides) : parse_scenario(sc.text, sc.path, overrides);
}

// 1-based state indices -> 0-based; empty if absent.
std::vector<int> state_list(const detail::TableReader& r, const std::string& k) {
  return r.indices(k, 1L << 20, "state index");
}

// The band a settling_time constraint sets for a state (its only band if it lists no states, i.e.
// all of them), or 0 if it does not cover the state.
double settle_band_of(const TuneConstraint& c, int state) {
  if (c.states.empty()) return c.band[0];
  for (std::size_t k = 0; k < c.states.size(); ++k)
    if (c.states[k] == state) return c.band[c.band.size() == 1 ? 0 : k];
  return 0.0;
}

// One past the largest state two constraints list (at least 1, for "all states").
int max_state(const TuneConstraint& a, const TuneConstraint& b) {
  int m = 1;
  for (const auto* c : {&a, &b})
    for (int i : c->states) m = std::max(m, i + 1);
  return m;
}

}  // namespace

TuneSpec load_tune(const std::string& path) { return parse_tune(read_text_file(path), path); }

TuneSpec parse_tune(const std::string& text, const std::string& path) {
  const toml::table root = detail::parse_toml(text, path);
  const fs::path base = fs::path(path).parent_path();
  TuneSpec spec;
  spec.path = path;
  spec.text = text;
  try {
    detail::TableReader top(root, "", {"tune", "variable", "scenario", "cost", "constraint", "refine"});
    const toml::table* t = top.table("tune");
    if (!t) throw InputError("missing table [tune]");
    detail::TableReader r(*t, "tune", {"name", "algorithm", "local_algorithm", "evaluations", "time_limit_s", "seed",
                                       "starts", "combine", "plot"});
    spec.name = r.string("name", fs::path(path).stem().string());
    spec.algorithm = r.string("algorithm", spec.algorithm);
    spec.local_algorithm = r.string("local_algorithm", spec.local_algorithm);
    for (const std::string* a : {&spec.algorithm, &spec.local_algorithm})
      if (!kAlgorithms.count(*a))
        throw InputError("tune." + std::string(a == &spec.algorithm ? "algorithm" : "local_algorithm") + " = \"" + *a +
                         "\": unknown algorithm (allowed: " + algorithm_names() + ")");
    if (spec.local_algorithm.rfind("LN_", 0) != 0)
      throw InputError("tune.local_algorithm = \"" + spec.local_algorithm + "\": need a local (LN_) algorithm");
    const long ev = r.integer("evaluations", spec.evaluations);
    if (ev < 1 || ev > 10000000) throw InputError("tune.evaluations = " + std::to_string(ev) + ": need 1 to 1e7");
    spec.evaluations = static_cast<int>(ev);
    spec.time_limit_s = r.number("time_limit_s", spec.time_limit_s);
    if (!(spec.time_limit_s > 0.0)) throw InputError("tune.time_limit_s = " + num(spec.time_limit_s) + ": need > 0");
    const long seed = r.integer("seed", 1);
    if (seed < 0) throw InputError("tune.seed = " + std::to_string(seed) + ": need >= 0");
    spec.seed = static_cast<unsigned long>(seed);
    const long starts = r.integer("starts", 1);
    if (starts < 1 || starts > ev) throw InputError("tune.starts = " + std::to_string(starts) + ": need 1 <= starts <= evaluations");
    spec.starts = static_cast<int>(starts);
    spec.combine = r.string("combine", spec.combine);
    if (spec.combine != "mean" && spec.combine != "max" && spec.combine != "weighted")
      throw InputError("tune.combine = \"" + spec.combine + "\": need mean, max or weighted");
    const std::string plot = r.string("plot", "");
    if (!plot.empty()) spec.plot_script = (base / plot).string();

    const toml::node* vars = root.get("variable");
    if (!vars || !vars->is_array() || vars->as_array()->empty()) throw InputError("missing [[variable]]: need at least one");
    for (std::size_t i = 0; i < vars->as_array()->size(); ++i) {
      const std::string key = "variable[" + std::to_string(i) + "]";
      const toml::node& vn = (*vars->as_array())[i];
      if (!vn.is_table()) throw InputError(key + ": need a table");
      detail::TableReader v(*vn.as_table(), key, {"key", "lower", "upper", "scale", "start", "mode", "round"});
      v.require("key", "the scenario key to tune, e.g. law.dfmrac.gamma2");
      v.require("lower", "the lower bound");
      v.require("upper", "the upper bound");
      TuneVariable tv;
      tv.key = v.string("key", "");
      tv.lower = v.number("lower", 0);
      tv.upper = v.number("upper", 0);
      const std::string scale = v.string("scale", "linear"), mode = v.string("mode", "set"), round = v.string("round", "none");
      if (!std::isfinite(tv.lower) || !std::isfinite(tv.upper) || !(tv.lower < tv.upper))
        throw InputError(key + ": lower = " + num(tv.lower) + ", upper = " + num(tv.upper) + ": need finite lower < upper");
      if (scale != "linear" && scale != "log") throw InputError(v.key("scale") + " = \"" + scale + "\": need linear or log");
      tv.log = scale == "log";
      if (tv.log && !(tv.lower > 0.0))
        throw InputError(key + ": a log scale needs lower > 0 (lower = " + num(tv.lower) + ")");
      if (mode != "set" && mode != "scale") throw InputError(v.key("mode") + " = \"" + mode + "\": need set or scale");
      tv.scale_mode = mode == "scale";
      if (round != "none" && round != "steps") throw InputError(v.key("round") + " = \"" + round + "\": need none or steps");
      tv.round_steps = round == "steps";
      if (tv.round_steps && tv.scale_mode)
        throw InputError(v.key("round") + " = \"steps\": needs mode = \"set\" (a scale factor is not a time)");
      tv.start = v.number("start", tv.log ? std::sqrt(tv.lower * tv.upper) : 0.5 * (tv.lower + tv.upper));
      if (!(tv.start >= tv.lower && tv.start <= tv.upper))
        throw InputError(v.key("start") + " = " + num(tv.start) + ": need lower <= start <= upper");
      for (const auto& o : spec.variables)
        if (o.key == tv.key) throw InputError(v.key("key") + " = \"" + tv.key + "\": tuned twice");
      spec.variables.push_back(tv);
    }
    const toml::node* scs = root.get("scenario");
    if (!scs || !scs->is_array() || scs->as_array()->empty()) throw InputError("missing [[scenario]]: need at least one");
    for (std::size_t i = 0; i < scs->as_array()->size(); ++i) {
      const std::string key = "scenario[" + std::to_string(i) + "]";
      const toml::node& sn = (*scs->as_array())[i];
      if (!sn.is_table()) throw InputError(key + ": need a table");
      detail::TableReader s(*sn.as_table(), key, {"file", "set", "weight"});
      s.require("file", "a scenario file, relative to the tuning file");
      TuneScenario sc;
      sc.path = (base / s.string("file", "")).string();
      sc.text = read_text_file(sc.path);
      sc.weight = s.number("weight", 1.0);
      if (!(sc.weight > 0.0) || !std::isfinite(sc.weight))
        throw InputError(s.key("weight") + " = " + num(sc.weight) + ": need a finite weight > 0");
      sc.overrides = s.strings("set");
      sc.parsed = std::make_shared<const ParsedScenario>(sc.text, sc.path);
      spec.scenarios.push_back(std::move(sc));
    }
    if (const toml::table* c = top.table("cost")) {
      detail::TableReader cr(*c, "cost", {"track_weight", "tv_weight", "udot_weight", "limit_weight", "divergence_penalty",
                                          "constraint_penalty", "states"});
      TuneCost& tc = spec.cost;
      for (auto [name, w] : {std::pair{"track_weight", &tc.track_weight}, std::pair{"tv_weight", &tc.tv_weight},
                             std::pair{"udot_weight", &tc.udot_weight}, std::pair{"limit_weight", &tc.limit_weight},
                             std::pair{"divergence_penalty", &tc.divergence_penalty},
                             std::pair{"constraint_penalty", &tc.constraint_penalty}}) {
        *w = cr.number(name, *w);
        if (!(*w >= 0.0) || !std::isfinite(*w))
          throw InputError(std::string("cost.") + name + " = " + num(*w) + ": need a finite value >= 0");
      }
      tc.states = state_list(cr, "states");
    }
    if (const toml::node* cs = root.get("constraint")) {
      if (!cs->is_array_of_tables()) throw InputError("constraint: need [[constraint]] tables");
      for (std::size_t i = 0; i < cs->as_array()->size(); ++i) {
        const std::string key = "constraint[" + std::to_string(i) + "]";
        detail::TableReader c(*(*cs->as_array())[i].as_table(), key, {"kind", "states", "max", "band"});
        c.require("kind", "\"overshoot\" or \"settling_time\"");
        c.require("max", "the largest value allowed");
        TuneConstraint tc;
        const std::string kind = c.string("kind", "");
        if (kind != "overshoot" && kind != "settling_time")
          throw InputError(c.key("kind") + " = \"" + kind + "\": unknown constraint (allowed: overshoot, settling_time)");
        tc.kind = kind == "overshoot" ? TuneConstraint::Kind::kOvershoot : TuneConstraint::Kind::kSettlingTime;
        tc.max = c.number("max", 0.0);
        if (!(tc.max > 0.0) || !std::isfinite(tc.max)) throw InputError(c.key("max") + " = " + num(tc.max) + ": need a finite value > 0");
        tc.states = state_list(c, "states");
        if (tc.states.empty()) tc.states = spec.cost.states;
        const Eigen::VectorXd band = c.vector("band");
        if (tc.kind == TuneConstraint::Kind::kOvershoot) {
          if (band.size()) throw InputError(c.key("band") + ": only a settling_time constraint takes a band");
        } else {
          if (band.size() == 0) throw InputError(c.key("band") + ": a settling_time constraint needs the band |x_i - x_m,i| <= band");
          if (tc.states.empty() && band.size() != 1)
            throw InputError(c.key("band") + ": with no states listed (all states) the band must be one number");
          if (band.size() != 1 && band.size() != static_cast<Eigen::Index>(tc.states.size()))
            throw InputError(c.key("band") + ": need one number or one per listed state (" + std::to_string(tc.states.size()) + ")");
          for (Eigen::Index k = 0; k < band.size(); ++k) {
            if (!(band(k) > 0.0) || !std::isfinite(band(k))) throw InputError(c.key("band") + " = " + num(band(k)) + ": need finite values > 0");
            tc.band.push_back(band(k));
          }
          // The kernel watches one band per state: another settling constraint on a state must agree.
          for (std::size_t j = 0; j < spec.constraints.size(); ++j)
            if (spec.constraints[j].kind == TuneConstraint::Kind::kSettlingTime)
              for (int state = 0; state < max_state(tc, spec.constraints[j]); ++state) {
                const double a = settle_band_of(tc, state), b = settle_band_of(spec.constraints[j], state);
                if (a > 0.0 && b > 0.0 && a != b)
                  throw InputError(c.key("band") + ": state " + std::to_string(state + 1) + " already has band " + num(b) +
                                   " from constraint[" + std::to_string(j) + "]");
              }
        }
        spec.constraints.push_back(tc);
      }
    }
    if (const toml::table* rf = top.table("refine")) {
      detail::TableReader rr(*rf, "refine", {"iterations", "fd_step"});
      spec.refine.enabled = true;
      const long it = rr.integer("iterations", spec.refine.iterations);
      if (it < 1 || it > 1000) throw InputError("refine.iterations = " + std::to_string(it) + ": need 1 to 1000");
      spec.refine.iterations = static_cast<int>(it);
      spec.refine.fd_step = rr.number("fd_step", spec.refine.fd_step);
      if (!(spec.refine.fd_step > 0.0 && spec.refine.fd_step <= 0.1))
        throw InputError("refine.fd_step = " + num(spec.refine.fd_step) + ": need 0 < fd_step <= 0.1 (a step on the unit cube)");
      if (spec.combine == "max")
        throw InputError("refine: Levenberg-Marquardt needs a sum of squares: combine = \"mean\" or \"weighted\", not \"max\"");
      if (std::all_of(spec.variables.begin(), spec.variables.end(), [](const TuneVariable& v) { return v.round_steps; }))
        throw InputError("refine: every variable has round = \"steps\"; there is nothing continuous to refine");
    }
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  // What every evaluation needs from the scenarios, read once: the scale-mode bases and the step.
  for (TuneScenario& sc : spec.scenarios)
    for (const TuneVariable& v : spec.variables) sc.scale_base.push_back(v.scale_mode ? base_value(sc, v.key) : std::vector<double>{});
  for (const TuneVariable& v : spec.variables)
    if (v.round_steps) spec.round_step_s = build_scenario(spec.scenarios[0], spec.scenarios[0].overrides).run.step_s;
  // Every scenario must accept the start point, as it is evaluated (rounded where round = "steps").
  const std::vector<double> x0 = to_physical(spec, start_on_cube(spec));
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    std::vector<std::string> o = spec.scenarios[s].overrides;
    const auto t = tune_overrides(spec, s, x0);
    o.insert(o.end(), t.begin(), t.end());
    const Problem p = build_scenario(spec.scenarios[s], o);
    for (int i : spec.cost.states)
      if (i >= p.n()) throw InputError(path + ": cost.states lists state " + std::to_string(i + 1) + ", beyond " + spec.scenarios[s].path);
    for (std::size_t c = 0; c < spec.constraints.size(); ++c)
      for (int i : spec.constraints[c].states)
        if (i >= p.n())
          throw InputError(path + ": constraint[" + std::to_string(c) + "].states lists state " + std::to_string(i + 1) + ", beyond " +
                           spec.scenarios[s].path);
  }
  return spec;
}

std::vector<std::string> tune_overrides(const TuneSpec& spec, std::size_t s, const std::vector<double>& x) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < spec.variables.size(); ++i) {
    const TuneVariable& v = spec.variables[i];
    if (!v.scale_mode) {
      out.push_back(v.key + "=" + num(x[i]));
      continue;
    }
    const TuneScenario& sc = spec.scenarios[s];
    const std::vector<double> b = i < sc.scale_base.size() ? sc.scale_base[i] : base_value(sc, v.key);
    std::string val = b.size() == 1 ? "" : "[";
    for (std::size_t k = 0; k < b.size(); ++k) val += (k ? ", " : "") + num(b[k] * x[i]);
    if (b.size() != 1) val += "]";
    out.push_back(v.key + "=" + val);
  }
  return out;
}

std::vector<double> start_on_cube(const TuneSpec& spec) {
  std::vector<double> u;
  for (const TuneVariable& v : spec.variables)
    u.push_back(v.log ? (std::log(v.start) - std::log(v.lower)) / (std::log(v.upper) - std::log(v.lower))
                      : (v.start - v.lower) / (v.upper - v.lower));
  return u;
}

std::vector<double> to_physical(const TuneSpec& spec, const std::vector<double>& u) {
  std::vector<double> x(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    const TuneVariable& v = spec.variables[i];
    x[i] = v.log ? std::exp(std::log(v.lower) + u[i] * (std::log(v.upper) - std::log(v.lower)))
                 : v.lower + u[i] * (v.upper - v.lower);
  }
  // round = "steps": to a whole number of run.step_s (read from the first scenario), at least one.
  for (std::size_t i = 0; i < u.size(); ++i)
    if (spec.variables[i].round_steps) {
      const double h = spec.round_step_s > 0.0 ? spec.round_step_s
                                                : build_scenario(spec.scenarios[0], spec.scenarios[0].overrides).run.step_s;
      x[i] = std::max(1.0, std::round(x[i] / h)) * h;
    }
  return x;
}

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
  for (const auto& [weight, per_sample] : {std::pair{spec.cost.tv_weight, &r.tv_u}, std::pair{spec.cost.udot_weight, &r.udot2},
                                           std::pair{spec.cost.limit_weight, &r.limit_s}}) {
    if (!(weight > 0.0)) continue;
    const double c = std::sqrt(w * weight);
    for (long k = 1; k < rows; ++k) out.push_back(k < have ? c * std::sqrt((*per_sample)[static_cast<std::size_t>(k)]) : 0.0);
  }
}

}  // namespace

bool native_constraints(const TuneSpec& spec) {
  return !spec.constraints.empty() && (spec.algorithm == "LN_COBYLA" || spec.algorithm == "GN_ISRES");
}

TuneEvaluation evaluate_tune(const TuneSpec& spec, const std::vector<double>& x, std::vector<double>* residuals) {
  const int n = static_cast<int>(spec.scenarios.size());
  const std::size_t nc = spec.constraints.size();
  TuneEvaluation ev;
  ev.scenarios.resize(static_cast<std::size_t>(n));
  std::vector<std::string> errors(static_cast<std::size_t>(n));
  std::vector<std::vector<double>> res(residuals ? static_cast<std::size_t>(n) : 0);
  auto one = [&](int s) {
    const auto k = static_cast<std::size_t>(s);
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
      ScenarioCost& c = ev.scenarios[k];
      if (spec.cost.states.empty()) c.track = m.ise.sum();
      else
        for (int i : spec.cost.states) c.track += m.ise(i);
      c.tv = m.tv_u;
      c.udot = m.udot2;
      c.limit = m.limit_time_s;
      c.diverged = !r.completed();
      c.cost = spec.cost.track_weight * c.track + spec.cost.tv_weight * c.tv + spec.cost.udot_weight * c.udot +
               spec.cost.limit_weight * c.limit;
      if (c.diverged) c.cost += spec.cost.divergence_penalty * (2.0 - r.t_end / p.run.duration_s);
      for (const auto& con : spec.constraints) {
        std::vector<int> st = con.states;
        if (st.empty())
          for (int i = 0; i < p.n(); ++i) st.push_back(i);
        double v = 0.0;
        for (int i : st) {
          if (con.kind == TuneConstraint::Kind::kOvershoot) {
            const double peak = m.max_abs_xm(i);
            v = std::max(v, std::max(0.0, m.max_abs_x(i) - peak) / std::max(peak, 1e-12));
          } else {
            v = std::max(v, c.diverged ? p.run.duration_s : m.settle_time_s(i));
          }
        }
        c.constraints.push_back(v);
      }
      if (residuals) scenario_residuals(spec, k, p, r, res[k]);
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
  };
  if (omp_in_parallel()) {
    // Inside a start's task (several starts at once) or a Jacobian column: the scenarios become
    // tasks, which a thread whose own work is done takes over.
#pragma omp taskloop grainsize(1)
    for (int s = 0; s < n; ++s) one(s);
  } else {
#pragma omp parallel for schedule(dynamic, 1)
    for (int s = 0; s < n; ++s) one(s);
  }
  for (const auto& e : errors)
    if (!e.empty()) throw InputError(e);
  // Combined in scenario order, whatever the thread count.
  double wsum = 0.0, acc = 0.0, worst = 0.0;
  for (int s = 0; s < n; ++s) {
    const double w = spec.scenarios[static_cast<std::size_t>(s)].weight, c = ev.scenarios[static_cast<std::size_t>(s)].cost;
    wsum += w;
    acc += w * c;
    worst = std::max(worst, c);
  }
  ev.cost = spec.combine == "max" ? worst : spec.combine == "mean" ? acc / wsum : acc;
  ev.objective = ev.cost;
  double penalty = 0.0;
  for (std::size_t c = 0; c < nc; ++c) {
    double v = 0.0;
    for (const auto& sc : ev.scenarios) v = std::max(v, sc.constraints[c]);
    const double viol = v / spec.constraints[c].max - 1.0;
    ev.constraints.push_back(viol);
    if (viol > 0.0) {
      ev.feasible = false;
      penalty += viol * viol;
    }
  }
  if (!native_constraints(spec)) ev.objective += spec.cost.constraint_penalty * penalty;
  if (residuals) {
    residuals->clear();
    for (const auto& r : res) residuals->insert(residuals->end(), r.begin(), r.end());
  }
  return ev;
}

namespace {

// History rows: evaluation, start, u_1..u_d, the variables, cost, objective, feasible, c_1..c_K, then
// per scenario cost, track, tv, udot, limit, diverged and its K constraint values. Numbers are
// written in their shortest exact form, so that --resume reads back the very values.
std::string history_header(const TuneSpec& spec) {
  std::string h = "evaluation,start";
  for (std::size_t i = 0; i < spec.variables.size(); ++i) h += ",u_" + std::to_string(i + 1);
  for (const auto& v : spec.variables) h += "," + v.key;
  h += ",cost,objective,feasible";
  for (std::size_t c = 0; c < spec.constraints.size(); ++c) h += ",c_" + std::to_string(c + 1) + "_" + spec.constraints[c].name();
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const std::string k = std::to_string(s + 1);
    h += ",cost_" + k + ",track_" + k + ",tv_" + k + ",udot_" + k + ",limit_" + k + ",diverged_" + k;
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) h += "," + spec.constraints[c].name() + "_" + k;
  }
  return h + "\n";
}

std::string history_row(int eval, int start, const std::vector<double>& u, const std::vector<double>& x,
                        const TuneEvaluation& ev) {
  std::string row = std::to_string(eval) + "," + std::to_string(start);
  for (double v : u) row += "," + num(v);
  for (double v : x) row += "," + num(v);
  row += "," + num(ev.cost) + "," + num(ev.objective) + "," + (ev.feasible ? "1" : "0");
  for (double c : ev.constraints) row += "," + num(c);
  for (const auto& c : ev.scenarios) {
    row += "," + num(c.cost) + "," + num(c.track) + "," + num(c.tv) + "," + num(c.udot) + "," + num(c.limit) + "," +
           (c.diverged ? "1" : "0");
    for (double v : c.constraints) row += "," + num(v);
  }
  return row + "\n";
}

// One number that fills its whole field ("1.5x", "" and "1.5 " are not numbers).
bool parse_number(const std::string& field, double& v) {
  if (field.empty()) return false;
  char* end = nullptr;
  v = std::strtod(field.c_str(), &end);
  return end == field.c_str() + field.size();
}

// Reads a history row back: every field must be complete, or the row is refused (false).
bool parse_history_row(const TuneSpec& spec, const std::string& line, std::vector<double>& u, TuneEvaluation& ev) {
  std::vector<std::string> f;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = line.find(',', pos);
    f.push_back(line.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  const std::size_t d = spec.variables.size(), K = spec.constraints.size();
  if (f.size() != 2 + 2 * d + 3 + K + spec.scenarios.size() * (6 + K)) return false;
  double v = 0.0;
  bool ok = true;
  auto take = [&](std::size_t i) {
    ok = ok && parse_number(f[i], v);
    return v;
  };
  auto flag = [&](std::size_t i) {
    ok = ok && (f[i] == "0" || f[i] == "1");
    return f[i] == "1";
  };
  take(0);  // evaluation and start: checked, not kept
  take(1);
  for (std::size_t k = 2 + d; k < 2 + 2 * d; ++k) take(k);  // the variables (recomputed from u on replay)
  std::size_t i = 2;
  u.assign(d, 0.0);
  for (auto& x : u) x = take(i++);
  i += d;
  ev = TuneEvaluation{};
  ev.cost = take(i++);
  ev.objective = take(i++);
  ev.feasible = flag(i++);
  for (std::size_t c = 0; c < K; ++c) ev.constraints.push_back(take(i++));
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    ScenarioCost c;
    c.cost = take(i++);
    c.track = take(i++);
    c.tv = take(i++);
    c.udot = take(i++);
    c.limit = take(i++);
    c.diverged = flag(i++);
    for (std::size_t k = 0; k < K; ++k) c.constraints.push_back(take(i++));
    ev.scenarios.push_back(c);
  }
  return ok;
}

}  // namespace

// The inputs a tuning history belongs to. tune.evaluations and tune.time_limit_s only say how far
// to go, so a resume may raise them; everything else must be as it was.
Fingerprint tune_fingerprint(const TuneSpec& spec) {
  Fingerprint f;
  toml::table t = detail::parse_toml(spec.text, spec.path);
  if (toml::table* tt = t["tune"].as_table()) {
    tt->erase("evaluations");
    tt->erase("time_limit_s");
  }
  std::ostringstream os;
  os << toml::toml_formatter{t};
  f.add("the tuning file (besides tune.evaluations and tune.time_limit_s)", os.str());
  for (std::size_t i = 0; i < spec.scenarios.size(); ++i) {
    const TuneScenario& sc = spec.scenarios[i];
    f.add_toml("the scenario of scenario[" + std::to_string(i) + "]", sc.text, sc.path, sc.overrides, true);
  }
  f.add_program();
  return f;
}

namespace {

// The evaluations of an earlier run of the same inputs, from OUT/history.csv.partial (checked row
// by row) or from a finished OUT/history.csv (checked whole against metadata.json). Refuses
// (InputError) a history of other inputs or a damaged one; a last row cut short is dropped.
std::map<std::vector<double>, TuneEvaluation> replay_cache(const TuneSpec& spec, const std::string& partial_text,
                                                           const std::string& partial, const fs::path& out,
                                                           const Fingerprint& now, const std::string& header) {
  std::map<std::vector<double>, TuneEvaluation> cache;
  std::vector<double> u;
  TuneEvaluation ev;
  std::string text = partial_text, src = partial;
  bool streamed = !text.empty();
  if (!streamed) {
    const std::string fin = (out / "history.csv").string();
    if (!fs::exists(fin)) return cache;
    src = fin;
    text = detail::read_input_file(fin, "'" + fin + "'");
    const std::string meta_path = (out / "metadata.json").string();
    nlohmann::json meta = nlohmann::json::parse(fs::exists(meta_path) ? detail::read_input_file(meta_path, meta_path) : "",
                                                nullptr, false);
    Fingerprint before;
    if (!meta.is_object() || !meta.contains("fingerprint") || !meta.contains("history_fnv1a") ||
        !Fingerprint::parse(meta["fingerprint"].dump(), before))
      throw InputError("cannot resume from '" + src + "': " + meta_path + " has no fingerprint of its inputs");
    require_same_inputs(now, before, "cannot resume from '" + src + "'");
    if (meta["history_fnv1a"] != hex64(fnv1a64(text)))
      throw InputError("cannot resume from '" + src + "': it differs from the history " + meta_path + " describes (edited or damaged)");
  }
  const std::string cannot = "cannot resume from '" + src + "': ";
  std::size_t pos = 0;
  if (streamed) pos = check_stream_head(text, now, "cannot resume from '" + src + "'");
  if (text.compare(pos, header.size(), header) != 0) throw InputError(cannot + "its header is not this tuning file's");
  pos += header.size();
  for (long row = 1;; ++row) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a cut last row: evaluated again
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (streamed && !unchecked_row(std::string(line), line))
      throw InputError(cannot + "row " + std::to_string(row) + " is damaged; rerun without --resume");
    if (!parse_history_row(spec, line, u, ev))
      throw InputError(cannot + "row " + std::to_string(row) + " does not parse; rerun without --resume");
    cache[u] = ev;
  }
  return cache;
}

// a is better than b: feasible before infeasible, then the lower objective (for feasible points the
// objective is the cost).
bool better(const TuneEvaluation& a, const TuneEvaluation& b) {
  if (a.feasible != b.feasible) return a.feasible;
  return a.objective < b.objective;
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

std::string report(const TuneSpec& spec, const TuneResult& r) {
  std::ostringstream os;
  os << "# Tuning report: " << spec.name << "\n\n"
     << "Algorithm " << spec.algorithm << (spec.algorithm == "GN_MLSL_LDS" ? " with " + spec.local_algorithm : "")
     << ", " << r.evaluations << " evaluations (" << r.cached << " answered from the history or repeated), " << spec.starts
     << " start(s), seed " << spec.seed << "; stopped: " << r.stop_reason
     << ". \"start\" is the point the file declares (evaluated first).\n\n| variable | start | best | bounds |\n|---|---|---|---|\n";
  for (std::size_t i = 0; i < spec.variables.size(); ++i)
    os << "| " << spec.variables[i].key << (spec.variables[i].scale_mode ? " (scale)" : "") << " | " << num(r.start_x[i])
       << " | " << num(r.best_x[i]) << " | [" << num(spec.variables[i].lower) << ", " << num(spec.variables[i].upper)
       << "]" << (spec.variables[i].log ? " log" : "") << (spec.variables[i].round_steps ? ", whole steps" : "") << " |\n";
  os << "\nCombined cost (" << spec.combine << "): start " << num(r.start.cost) << ", best " << num(r.best.cost) << ".\n";
  if (!spec.constraints.empty()) {
    os << "\nConstraints (worst scenario; " << (native_constraints(spec) ? "NLopt inequality constraints" :
                                                 "penalty " + num(spec.cost.constraint_penalty) + " x sum max(0, c)^2")
       << "):\n\n| constraint | states | max | start | best | satisfied at best |\n|---|---|---|---|---|---|\n";
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
      const TuneConstraint& k = spec.constraints[c];
      std::string st;
      for (int i : k.states) st += (st.empty() ? "" : ", ") + std::to_string(i + 1);
      os << "| " << k.name() << " | " << (st.empty() ? "all" : st) << " | " << num(k.max) << " | "
         << num((r.start.constraints[c] + 1.0) * k.max) << " | " << num((r.best.constraints[c] + 1.0) * k.max) << " | "
         << (r.best.constraints[c] <= 0.0 ? "yes" : "no") << " |\n";
    }
  }
  if (spec.refine.enabled) os << "\nRefinement (Ceres Levenberg-Marquardt): " << r.refine_report << "\n";
  os << "\n| scenario | weight | cost start | cost best | track start | track best | TV(u) start | TV(u) best | int udot^2 start | int udot^2 best | limit s start | limit s best | diverged start / best |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const ScenarioCost &a = r.start.scenarios[s], &b = r.best.scenarios[s];
    std::string sets;
    for (const auto& o : spec.scenarios[s].overrides) sets += (sets.empty() ? " " : ", ") + o;
    os << "| " << fs::path(spec.scenarios[s].path).filename().string() << sets << " | " << num(spec.scenarios[s].weight)
       << " | " << num(a.cost) << " | " << num(b.cost) << " | " << num(a.track) << " | " << num(b.track) << " | "
       << num(a.tv) << " | " << num(b.tv) << " | " << num(a.udot) << " | " << num(b.udot) << " | " << num(a.limit) << " | "
       << num(b.limit) << " | " << (a.diverged ? "yes" : "no") << " / " << (b.diverged ? "yes" : "no") << " |\n";
  }
  os << "\nCost per scenario: " << num(spec.cost.track_weight) << " x sum int e_i^2 dt"
     << (spec.cost.states.empty() ? " (all states)" : " (listed states)") << " + " << num(spec.cost.tv_weight) << " x TV(u) + "
     << num(spec.cost.udot_weight) << " x int |du/dt|^2 dt + " << num(spec.cost.limit_weight) << " x time on a limit + "
     << num(spec.cost.divergence_penalty) << " x (2 - t_end/T) if diverged.\n";
  return os.str();
}

// One evaluated point, in the order it is written to history.csv.
struct Record {
  int start = 0;  ///< the start it belongs to (the declared start point is start 0's); -1: the refinement
  std::vector<double> u, x;
  TuneEvaluation ev;
};

// What the searches share: the spec, the replay cache (read-only once the starts run), the
// .partial stream (rows in the order they are made; history.csv is rewritten in start order).
struct Shared {
  const TuneSpec* spec = nullptr;
  const std::map<std::vector<double>, TuneEvaluation>* cache = nullptr;
  PartialStream* hist = nullptr;
  std::string write_error;
  std::chrono::steady_clock::time_point t0;
  bool progress = true;
  std::atomic<int> made{0};
  double best_cost = INFINITY, last_report = -1e9;

  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  void log(const Record& r) {
#pragma omp critical(dfmrac_tune_history)
    {
      const int k = ++made;
      if (write_error.empty()) {
        try {
          hist->write(checked_row(history_row(k, r.start, r.u, r.x, r.ev)));
        } catch (const IoError& e) {  // never across the OpenMP region: every search stops instead
          write_error = e.what();
          g_write_failed = true;
        }
      }
      best_cost = std::min(best_cost, r.ev.objective);
      const double el = elapsed();
      if (progress && el - last_report >= 2.0) {
        std::fprintf(stderr, "tune %s: %d evaluations, best objective %.6g, %.1f s\n", spec->name.c_str(), k, best_cost, el);
        last_report = el;
      }
    }
  }
};

// One NLopt start: its own optimiser, seed and budget; its records in the order it made them.
struct StartRun {
  Shared* shared = nullptr;
  int index = 0, budget = 0, cached = 0;
  std::vector<Record> records;
  std::string stop = "evaluation budget", error;

  Record evaluate(const std::vector<double>& u) {
    const TuneSpec& spec = *shared->spec;
    Record r{index, u, to_physical(spec, u), {}};
    const auto hit = shared->cache->find(u);
    if (hit != shared->cache->end()) {
      r.ev = hit->second;
      ++cached;
    } else {
      r.ev = evaluate_tune(spec, r.x);
    }
    shared->log(r);
    records.push_back(r);
    return r;
  }

  static double objective(unsigned n, const double* up, double*, void* data) {
    auto* self = static_cast<StartRun*>(data);
    if (stop_now()) throw nlopt::forced_stop();
    try {
      return self->evaluate(std::vector<double>(up, up + n)).ev.objective;
    } catch (const std::exception& e) {
      self->error = e.what();
      throw nlopt::forced_stop();
    }
  }

  // NLopt calls the constraints right after the objective at the same point: the last record.
  struct ConstraintRef {
    StartRun* run;
    std::size_t k;
  };
  static double constraint(unsigned n, const double* up, double*, void* data) {
    auto* c = static_cast<ConstraintRef*>(data);
    std::vector<double> u(up, up + n);
    if (c->run->records.empty() || c->run->records.back().u != u) objective(n, up, nullptr, c->run);
    return c->run->records.back().ev.constraints[c->k];
  }

  void run(const std::vector<double>& u_first) {
    const TuneSpec& spec = *shared->spec;
    const std::size_t d = spec.variables.size();
    std::vector<double> u = u_first;
    nlopt::srand(spec.seed + static_cast<unsigned long>(index));  // thread-local in NLopt
    nlopt::opt opt(kAlgorithms.at(spec.algorithm), static_cast<unsigned>(d));
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_min_objective(&StartRun::objective, this);
    std::vector<ConstraintRef> refs;
    if (native_constraints(spec)) {
      refs.reserve(spec.constraints.size());
      for (std::size_t k = 0; k < spec.constraints.size(); ++k) refs.push_back({this, k});
      for (auto& ref : refs) opt.add_inequality_constraint(&StartRun::constraint, &ref, 1e-9);
    }
    opt.set_maxeval(budget);
    const double elapsed = shared->elapsed();
    if (elapsed >= spec.time_limit_s) {
      stop = "time limit";
      return;
    }
    opt.set_maxtime(spec.time_limit_s - elapsed);
    opt.set_xtol_rel(1e-10);
    if (spec.algorithm == "GN_MLSL_LDS") {
      nlopt::opt local(kAlgorithms.at(spec.local_algorithm), static_cast<unsigned>(d));
      local.set_xtol_rel(1e-6);
      opt.set_local_optimizer(local);
    }
    double f = 0.0;
    try {
      const nlopt::result rc = opt.optimize(u, f);
      if (rc == nlopt::MAXTIME_REACHED) stop = "time limit";
      else if (rc != nlopt::MAXEVAL_REACHED) stop = "converged";
    } catch (const nlopt::forced_stop&) {
      stop = error.empty() ? "interrupted" : "error";
    } catch (const nlopt::roundoff_limited&) {
      stop = "round-off limited";
    } catch (const std::exception& e) {
      error = e.what();
      stop = "error";
    }
  }
};

// Ceres Levenberg-Marquardt on the residuals (tune.hpp), the free variables on [0, 1]; the
// Jacobian by central differences, its columns evaluated in parallel.
class RefineCost : public ceres::CostFunction {
 public:
  RefineCost(const TuneSpec& spec, Shared& shared, std::vector<double> u0, std::vector<std::size_t> free, int residuals)
      : spec_(spec), shared_(shared), u0_(std::move(u0)), free_(std::move(free)) {
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(free_.size()));
  }

  mutable std::vector<Record> records;  ///< every point evaluated, in order
  mutable std::string error;

  /// The unit-cube point of parameters p: u = (1 + sin p) / 2 keeps every step inside the bounds
  /// without Ceres' bound handling (whose projected line search costs a Jacobian per trial).
  std::vector<double> full(const double* p) const {
    std::vector<double> u = u0_;
    for (std::size_t j = 0; j < free_.size(); ++j) u[free_[j]] = 0.5 * (1.0 + std::sin(p[j]));
    return u;
  }
  /// Parameters of a unit-cube point; a variable on a bound starts fd_step inside it, where
  /// du/dp is not zero.
  std::vector<double> parameters(const std::vector<double>& u) const {
    std::vector<double> p(free_.size());
    const double lo = spec_.refine.fd_step, hi = 1.0 - spec_.refine.fd_step;
    for (std::size_t j = 0; j < free_.size(); ++j) p[j] = std::asin(2.0 * std::clamp(u[free_[j]], lo, hi) - 1.0);
    return p;
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (stop_now() || !error.empty() || shared_.elapsed() >= spec_.time_limit_s) return false;
    const std::vector<double> u = full(parameters[0]);
    std::vector<double> r;
    if (u == last_u_) {  // Ceres asks for an accepted point again, with the Jacobian
      r = last_r_;
    } else {
      Record rec;
      error = simulate_point(u, rec, r);
      if (!error.empty()) return false;
      shared_.log(rec);
      records.push_back(rec);
      last_u_ = u;
      last_r_ = r;
    }
    std::copy(r.begin(), r.end(), residuals);
    if (!jacobians || !jacobians[0]) return true;
    // Central differences in p (both sides always inside the cube), the 2 nf points in parallel.
    const std::size_t nf = free_.size(), R = r.size();
    const double h = spec_.refine.fd_step;
    std::vector<std::vector<double>> rs(2 * nf);
    std::vector<Record> recs(2 * nf);
    std::vector<std::string> errs(2 * nf);
    const int npts = static_cast<int>(2 * nf);
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < npts; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      std::vector<double> pk(parameters[0], parameters[0] + nf);
      pk[kk / 2] += kk % 2 == 0 ? h : -h;
      errs[kk] = simulate_point(full(pk.data()), recs[kk], rs[kk]);
    }
    for (std::size_t k = 0; k < 2 * nf; ++k) {
      if (!errs[k].empty()) {
        error = errs[k];
        return false;
      }
      shared_.log(recs[k]);
      records.push_back(recs[k]);
    }
    for (std::size_t j = 0; j < nf; ++j)
      for (std::size_t q = 0; q < R; ++q) jacobians[0][q * nf + j] = (rs[2 * j][q] - rs[2 * j + 1][q]) / (2.0 * h);
    return true;
  }

  // Simulates the point u into a history record and its residuals; returns an error message, empty
  // if none (it runs inside the parallel loop, so it must not throw).
  std::string simulate_point(const std::vector<double>& u, Record& rec, std::vector<double>& r) const {
    try {
      rec = Record{-1, u, to_physical(spec_, u), {}};
      rec.ev = evaluate_tune(spec_, rec.x, &r);
    } catch (const std::exception& e) {
      return e.what();
    }
    if (r.size() != static_cast<std::size_t>(num_residuals()))
      return "refine: the number of residuals changed from " + std::to_string(num_residuals()) + " to " + std::to_string(r.size()) +
             " (does a variable change run.step_s, run.duration_s or run.record_every_s?)";
    return "";
  }

 private:
  const TuneSpec& spec_;
  Shared& shared_;
  std::vector<double> u0_;
  std::vector<std::size_t> free_;
  mutable std::vector<double> last_u_, last_r_;
};

}  // namespace

TuneResult run_tune(const TuneSpec& spec, const std::string& out_dir, const TuneRunOptions& options) {
  const std::size_t d = spec.variables.size();
  const fs::path out(out_dir);
  const std::string hist_final = (out / "history.csv").string(), hist_partial = hist_final + ".partial";
  const std::string header = history_header(spec);
  if (!spec.plot_script.empty()) check_plot_step(spec.plot_script);
  const Fingerprint fp = tune_fingerprint(spec);
  ensure_writable_dir(out_dir);
  const OutputLock lock(out_dir);
  for (const char* f : {"best.toml", "report.md", "history.csv", "metadata.json"}) check_output_file((out / f).string());

  // Resume: every evaluation already in the history is answered from it, so the deterministic
  // searches retrace their paths without simulating and then continue.
  const bool existed = fs::exists(fs::symlink_status(hist_partial));
  PartialStream hist(hist_partial, options.resume);
  std::map<std::vector<double>, TuneEvaluation> cache;
  try {
    if (options.resume) cache = replay_cache(spec, hist.previous(), hist_partial, out, fp, header);
  } catch (...) {
    if (!existed) hist.remove();  // a refused resume leaves nothing new behind
    throw;
  }
  hist.truncate(0);
  hist.write(stream_head(fp) + header);

  if (options.threads > 0) omp_set_num_threads(options.threads);
  g_write_failed = false;
  const CooperativeStop cooperative;
  Shared shared;
  shared.spec = &spec;
  shared.cache = &cache;
  shared.hist = &hist;
  shared.t0 = std::chrono::steady_clock::now();
  shared.progress = options.progress;
  TuneResult res;

  // The declared start (e.g. the paper's gains) is evaluated first: the report compares with it.
  const std::vector<double> u_start = start_on_cube(spec);
  std::vector<Record> first;
  int cached = 0;
  {
    StartRun s0;
    s0.shared = &shared;
    s0.index = 0;
    try {
      s0.evaluate(u_start);
    } catch (const std::exception& e) {
      throw InputError(e.what());
    }
    first = s0.records;
    cached += s0.cached;
    cache[u_start] = first[0].ev;  // a search that starts there does not simulate it again
  }

  // The starts: fixed budgets (the remainder to the last), so that what each does does not depend
  // on the others; in parallel when there are several.
  const int budget_all = spec.evaluations - 1;
  std::vector<StartRun> runs(static_cast<std::size_t>(spec.starts));
  for (int k = 0; k < spec.starts; ++k) {
    StartRun& r = runs[static_cast<std::size_t>(k)];
    r.shared = &shared;
    r.index = k;
    r.budget = budget_all / spec.starts + (k + 1 == spec.starts ? budget_all % spec.starts : 0);
  }
  auto run_start = [&](int k) {
    StartRun& r = runs[static_cast<std::size_t>(k)];
    if (r.budget < 1 || stop_now()) return;
    std::vector<double> u(d);
    // Start 0 at the declared start; further starts at seeded points of the cube.
    for (std::size_t i = 0; i < d; ++i)
      u[i] = k == 0 ? u_start[i] : hash_uniform(spec.seed, static_cast<std::uint64_t>(k * 1000 + static_cast<int>(i)));
    r.run(u);
  };
  const int nstarts = spec.starts;
  if (nstarts == 1) {
    run_start(0);
  } else {
    // One (tied) task per start; each evaluation's scenarios are tasks too, so a thread whose start
    // has ended helps with the scenarios of another start instead of idling.
#pragma omp parallel
#pragma omp single
    for (int k = 0; k < nstarts; ++k) {
#pragma omp task firstprivate(k)
      run_start(k);
    }
  }
  std::vector<Record> all = first;
  std::string error;
  res.stop_reason = "evaluation budget";
  bool all_converged = true;
  for (const StartRun& r : runs) {
    all.insert(all.end(), r.records.begin(), r.records.end());
    cached += r.cached;
    if (error.empty() && !r.error.empty()) error = r.error;
    if (r.stop == "interrupted" || r.stop == "error") res.stop_reason = r.stop;
    else if (r.stop == "time limit" && res.stop_reason != "interrupted") res.stop_reason = "time limit";
    all_converged = all_converged && (r.stop == "converged" || r.stop == "round-off limited");
  }
  if (all_converged && res.stop_reason == "evaluation budget") res.stop_reason = "converged";
  if (!error.empty()) {
    throw InputError(error);
  }
  auto pick_best = [&] {
    std::size_t b = 0;
    for (std::size_t i = 1; i < all.size(); ++i)
      if (better(all[i].ev, all[b].ev)) b = i;
    return b;
  };

  // Levenberg-Marquardt from the best point.
  if (spec.refine.enabled && !stop_now() && res.stop_reason != "time limit") {
    const std::size_t b = pick_best();
    std::vector<std::size_t> free;
    for (std::size_t i = 0; i < d; ++i)
      if (!spec.variables[i].round_steps) free.push_back(i);
    std::vector<double> r0;
    try {
      (void)evaluate_tune(spec, all[b].x, &r0);  // the residual count (a diverged run is padded to it)
    } catch (const std::exception& e) {
      throw InputError(e.what());
    }
    auto* cost = new RefineCost(spec, shared, all[b].u, free, static_cast<int>(r0.size()));
    std::vector<double> p = cost->parameters(all[b].u);
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, p.data());
    ceres::Solver::Options so;
    so.minimizer_type = ceres::TRUST_REGION;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = spec.refine.iterations;
    so.function_tolerance = 1e-10;
    so.parameter_tolerance = 1e-10;
    so.num_threads = 1;  // the Jacobian's columns run in parallel in RefineCost
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!cost->error.empty()) {
      throw InputError(cost->error);
    }
    res.refine_from = all[b].ev.objective;
    res.refine_evaluations = static_cast<int>(cost->records.size());
    all.insert(all.end(), cost->records.begin(), cost->records.end());
    std::ostringstream os;
    os << (summary.iterations.empty() ? 0 : summary.iterations.size() - 1) << " iterations, " << res.refine_evaluations << " evaluations; least-squares part "
       << num(2.0 * summary.initial_cost) << " -> " << num(2.0 * summary.final_cost) << " ("
       << ceres::TerminationTypeToString(summary.termination_type) << "); objective at the search's best " << num(res.refine_from)
       << ", best after refinement " << num(all[pick_best()].ev.objective) << ".";
    res.refine_report = os.str();
    if (stop_now()) res.stop_reason = "interrupted";
    else if (shared.elapsed() >= spec.time_limit_s) res.stop_reason = "time limit";
  }
  if (!shared.write_error.empty()) throw IoError(shared.write_error);

  res.evaluations = static_cast<int>(all.size());
  res.cached = cached;
  const std::size_t b = pick_best();
  res.best = all[b].ev;
  res.best_x = all[b].x;
  res.start = all[0].ev;
  res.start_x = all[0].x;
  std::string history = header;
  for (std::size_t i = 0; i < all.size(); ++i)
    history += history_row(static_cast<int>(i + 1), all[i].start, all[i].u, all[i].x, all[i].ev);

  // The best gains as a scenario file of the first scenario.
  const TuneScenario& s0 = spec.scenarios[0];
  toml::table best = detail::parse_toml(s0.text, s0.path);
  for (const auto& o : s0.overrides) detail::apply_override(best, o);
  for (const auto& o : tune_overrides(spec, 0, res.best_x)) detail::apply_override(best, o);
  rebase_files(best, fs::path(s0.path).parent_path(), out);
  std::ostringstream bt;
  bt << "# Best gains from dfmrac tune " << spec.path << " (" << spec.algorithm << ", " << res.evaluations
     << " evaluations, seed " << spec.seed << "), dfmrac " << kVersion << ".\n"
     << "# Combined cost " << num(res.best.cost) << "; this scenario's cost " << num(res.best.scenarios[0].cost) << ".\n\n"
     << toml::toml_formatter{best} << "\n";
  AtomicFiles files;
  files.stage((out / "best.toml").string(), bt.str());
  files.stage((out / "report.md").string(), report(spec, res));
  files.stage(hist_final, history);
  nlohmann::ordered_json meta = {{"program", "dfmrac"}, {"version", kVersion}, {"git_commit", kGitCommit},
                                 {"tuning_file", spec.path}, {"algorithm", spec.algorithm}, {"seed", spec.seed},
                                 {"starts", spec.starts}, {"evaluations", res.evaluations},
                                 {"refine_evaluations", res.refine_evaluations}, {"stop", res.stop_reason},
                                 {"history_fnv1a", hex64(fnv1a64(history))},
                                 {"fingerprint", nlohmann::ordered_json::parse(fp.json())}};
  files.stage((out / "metadata.json").string(), meta.dump(2) + "\n");
  if (!spec.plot_script.empty()) {
    for (const auto& [name, x] : {std::pair{"start", res.start_x}, std::pair{"best", res.best_x}}) {
      std::vector<std::string> o = s0.overrides;
      const auto t = tune_overrides(spec, 0, x);
      o.insert(o.end(), t.begin(), t.end());
      const Problem p = build_scenario(s0, o);
      ensure_writable_dir((out / name).string());
      files.stage((out / name / "trajectory.csv").string(), trajectory_csv(p, simulate(p)));
    }
  }
  files.commit();
  hist.remove();
  if (!spec.plot_script.empty()) run_plot_step(spec.plot_script, out_dir);
  return res;
}

}  // namespace dfmrac
