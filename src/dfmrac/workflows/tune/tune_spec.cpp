// Reading a tuning file (tune.hpp): the spec, the variables' maps between the unit cube and the
// scenarios' units, and the fingerprint a history is tied to.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/core/require.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace tune_detail {

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

Problem build_scenario(const TuneScenario& sc, const std::vector<std::string>& overrides) {
  return sc.parsed ? sc.parsed->build(overrides) : parse_scenario(sc.text, sc.path, overrides);
}

double settle_band_of(const TuneConstraint& c, int state) {
  if (c.states.empty()) return c.band[0];
  for (std::size_t k = 0; k < c.states.size(); ++k)
    if (c.states[k] == state) return c.band[c.band.size() == 1 ? 0 : k];
  return 0.0;
}

}  // namespace tune_detail

using tune_detail::build_scenario;
using tune_detail::num;
using tune_detail::settle_band_of;

namespace {

// The value at a dotted key of a scenario (after its overrides), as numbers.
std::vector<double> base_value(const TuneScenario& sc, const std::string& key) {
  toml::table root = detail::parse_toml(sc.text, sc.path);
  for (const auto& o : sc.overrides) detail::apply_override(root, o);
  const toml::node* n = root.at_path(key).node();
  if (!n) throw InputError("variable " + key + " (mode = \"scale\"): the scenario " + sc.path + " has no such key");
  std::vector<double> out;
  auto take = [&](const toml::node& v) {
    if (auto f = v.as_floating_point())
      out.push_back(f->get());
    else if (auto i = v.as_integer())
      out.push_back(static_cast<double>(i->get()));
    else
      throw InputError("variable " + key +
                       " (mode = \"scale\"): the scenario's value is not a number or an array of numbers");
  };
  if (const toml::array* a = n->as_array())
    for (const auto& e : *a) take(e);
  else
    take(*n);
  return out;
}

// 1-based state indices -> 0-based; empty if absent.
std::vector<int> state_list(const detail::TableReader& r, const std::string& k) {
  return r.indices(k, 1L << 20, "state index");
}

// [[constraint]] kind = "delay_margin": channel, min_s, tolerance, and optionally states and
// max_delay_s (whole steps are checked per scenario, where run.step_s is known).
TuneConstraint read_delay_margin(const detail::TableReader& c) {
  for (const char* k : {"max", "band"})
    if (c.has(k))
      throw InputError(c.key(k) + ": a delay_margin constraint takes min_s (the smallest margin allowed), not " + k);
  c.require("channel", "the 1-based input channel whose delay margin is bounded");
  c.require("min_s", "the smallest delay margin allowed, in seconds");
  c.require("tolerance", "the largest max_t |e_i| of a run that counts as OK");
  TuneConstraint tc;
  tc.kind = TuneConstraint::Kind::kDelayMargin;
  tc.channel = static_cast<int>(c.integer_in("channel", 1, 1, 1000)) - 1;
  tc.max = c.number("min_s", 0.0);
  detail::require_finite_positive(tc.max, c.key("min_s"));
  tc.tolerance = c.number("tolerance", 0.0);
  detail::require_finite_positive(tc.tolerance, c.key("tolerance"));
  tc.max_delay_s = c.number("max_delay_s", 0.0);
  if (c.has("max_delay_s") && !(tc.max_delay_s >= tc.max && std::isfinite(tc.max_delay_s)))
    throw InputError(c.key("max_delay_s") + " = " + num(tc.max_delay_s) +
                     ": need a finite value >= min_s = " + num(tc.max));
  tc.states = state_list(c, "states");
  return tc;
}

// One past the largest state two constraints list (at least 1, for "all states").
int max_state(const TuneConstraint& a, const TuneConstraint& b) {
  int m = 1;
  for (const auto* c : {&a, &b})
    for (int i : c->states) m = std::max(m, i + 1);
  return m;
}

}  // namespace

TuneSpec load_tune(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_tune(read_text_file(path), path, overrides);
}

namespace {

// [tune]: the algorithm and its budget.
void read_tune_table(const detail::TableReader& top, const std::string& path, const fs::path& base, TuneSpec& spec) {
  const toml::table* t = top.table("tune");
  if (!t) throw InputError("missing table [tune]");
  detail::TableReader r(*t, "tune", schema_keys("tune", "tune"));
  spec.name = r.string("name", fs::path(path).stem().string());
  spec.algorithm = r.string("algorithm", spec.algorithm);
  spec.local_algorithm = r.string("local_algorithm", spec.local_algorithm);
  for (const std::string* a : {&spec.algorithm, &spec.local_algorithm})
    if (!tune_detail::is_nlopt_algorithm(*a))
      throw InputError("tune." + std::string(a == &spec.algorithm ? "algorithm" : "local_algorithm") + " = \"" + *a +
                       "\": unknown algorithm (allowed: " + tune_detail::nlopt_algorithm_names() + ")");
  if (spec.local_algorithm.rfind("LN_", 0) != 0)
    throw InputError("tune.local_algorithm = \"" + spec.local_algorithm + "\": need a local (LN_) algorithm");
  const long ev = r.integer("evaluations", spec.evaluations);
  if (ev < 1 || ev > 10000000) throw InputError("tune.evaluations = " + std::to_string(ev) + ": need 1 to 1e7");
  spec.evaluations = static_cast<int>(ev);
  spec.time_limit_s = r.number("time_limit_s", spec.time_limit_s);
  detail::require_positive(spec.time_limit_s, "tune.time_limit_s");  // infinity: no limit
  const long seed = r.integer("seed", 1);
  if (seed < 0) throw InputError("tune.seed = " + std::to_string(seed) + ": need >= 0");
  spec.seed = static_cast<unsigned long>(seed);
  const long starts = r.integer("starts", 1);
  if (starts < 1 || starts > ev)
    throw InputError("tune.starts = " + std::to_string(starts) + ": need 1 <= starts <= evaluations");
  spec.starts = static_cast<int>(starts);
  spec.combine = r.string("combine", spec.combine);
  if (spec.combine != "mean" && spec.combine != "max" && spec.combine != "weighted")
    throw InputError("tune.combine = \"" + spec.combine + "\": need mean, max or weighted");
  const std::string plot = r.string("plot", "");
  if (!plot.empty()) spec.plot_script = (base / plot).string();
}

// [[variable]]: what is tuned, on which scale and bounds.
void read_variables(const toml::table& root, TuneSpec& spec) {
  const toml::node* vars = root.get("variable");
  if (!vars || !vars->is_array() || vars->as_array()->empty())
    throw InputError("missing [[variable]]: need at least one");
  for (std::size_t i = 0; i < vars->as_array()->size(); ++i) {
    const std::string key = element_key("variable", i);
    const toml::node& vn = (*vars->as_array())[i];
    if (!vn.is_table()) throw InputError(key + ": need a table");
    detail::TableReader v(*vn.as_table(), key, schema_keys("tune", "variable[]"));
    v.require("key", "the scenario key to tune, e.g. law.dfmrac.gamma2");
    v.require("lower", "the lower bound");
    v.require("upper", "the upper bound");
    TuneVariable tv;
    tv.key = v.string("key", "");
    tv.lower = v.number("lower", 0);
    tv.upper = v.number("upper", 0);
    const std::string scale = v.string("scale", "linear"), mode = v.string("mode", "set"),
                      round = v.string("round", "none");
    if (!std::isfinite(tv.lower) || !std::isfinite(tv.upper) || !(tv.lower < tv.upper))
      throw InputError(key + ": lower = " + num(tv.lower) + ", upper = " + num(tv.upper) +
                       ": need finite lower < upper");
    if (scale != "linear" && scale != "log")
      throw InputError(v.key("scale") + " = \"" + scale + "\": need linear or log");
    tv.log = scale == "log";
    if (tv.log && !(tv.lower > 0.0))
      throw InputError(key + ": a log scale needs lower > 0 (lower = " + num(tv.lower) + ")");
    if (mode != "set" && mode != "scale") throw InputError(v.key("mode") + " = \"" + mode + "\": need set or scale");
    tv.scale_mode = mode == "scale";
    if (round != "none" && round != "steps")
      throw InputError(v.key("round") + " = \"" + round + "\": need none or steps");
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
}

// [[scenario]]: the scenarios the cost is evaluated on, each parsed once.
void read_scenarios(const toml::table& root, const fs::path& base, TuneSpec& spec) {
  const toml::node* scs = root.get("scenario");
  if (!scs || !scs->is_array() || scs->as_array()->empty()) throw InputError("missing [[scenario]]: need at least one");
  for (std::size_t i = 0; i < scs->as_array()->size(); ++i) {
    const std::string key = element_key("scenario", i);
    const toml::node& sn = (*scs->as_array())[i];
    if (!sn.is_table()) throw InputError(key + ": need a table");
    detail::TableReader s(*sn.as_table(), key, schema_keys("tune", "scenario[]"));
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
}

// [cost]: the weights of the terms and the divergence rank.
void read_cost(const toml::table& c, TuneSpec& spec) {
  detail::TableReader cr(c, "cost", schema_keys("tune", "cost"));
  TuneCost& tc = spec.cost;
  for (auto [name, w] :
       {std::pair{"track_weight", &tc.track_weight}, std::pair{"tv_weight", &tc.tv_weight},
        std::pair{"udot_weight", &tc.udot_weight}, std::pair{"limit_weight", &tc.limit_weight},
        std::pair{"divergence_floor", &tc.divergence_floor}, std::pair{"constraint_penalty", &tc.constraint_penalty}}) {
    *w = cr.number(name, *w);
    detail::require_finite_nonnegative(*w, std::string("cost.") + name);
  }
  if (!(tc.divergence_floor > 0.0))
    throw InputError("cost.divergence_floor = " + num(tc.divergence_floor) +
                     ": need a finite value > 0 (above every completed point's objective)");
  tc.states = state_list(cr, "states");
}

// A settling_time constraint's band: one number, or one per listed state, agreeing with the bands
// earlier constraints give the same states (the kernel watches one band per state).
void read_settling_band(const detail::TableReader& c, const Eigen::VectorXd& band, const TuneSpec& spec,
                        TuneConstraint& tc) {
  if (band.size() == 0)
    throw InputError(c.key("band") + ": a settling_time constraint needs the band |x_i - x_m,i| <= band");
  if (tc.states.empty() && band.size() != 1)
    throw InputError(c.key("band") + ": with no states listed (all states) the band must be one number");
  if (band.size() != 1 && band.size() != static_cast<Eigen::Index>(tc.states.size()))
    throw InputError(c.key("band") + ": need one number or one per listed state (" + std::to_string(tc.states.size()) +
                     ")");
  for (Eigen::Index k = 0; k < band.size(); ++k) {
    if (!(band(k) > 0.0) || !std::isfinite(band(k)))
      throw InputError(c.key("band") + " = " + num(band(k)) + ": need finite values > 0");
    tc.band.push_back(band(k));
  }
  // The kernel watches one band per state: another settling constraint on a state must agree.
  for (std::size_t j = 0; j < spec.constraints.size(); ++j)
    if (spec.constraints[j].kind == TuneConstraint::Kind::kSettlingTime)
      for (int state = 0; state < max_state(tc, spec.constraints[j]); ++state) {
        const double a = settle_band_of(tc, state), b = settle_band_of(spec.constraints[j], state);
        if (a > 0.0 && b > 0.0 && a != b)
          throw InputError(c.key("band") + ": state " + std::to_string(state + 1) + " already has band " + num(b) +
                           " from " + element_key("constraint", j));
      }
}

// One [[constraint]].
TuneConstraint read_constraint(const detail::TableReader& c, const TuneSpec& spec) {
  const std::vector<std::pair<std::string, TuneConstraint::Kind>> kinds = {
      {"overshoot", TuneConstraint::Kind::kOvershoot},
      {"settling_time", TuneConstraint::Kind::kSettlingTime},
      {"rigorous_bound", TuneConstraint::Kind::kRigorousBound},
      {"delay_margin", TuneConstraint::Kind::kDelayMargin},
      {"step_overshoot", TuneConstraint::Kind::kStepOvershoot},
      {"rise_time", TuneConstraint::Kind::kRiseTime},
      {"step_settling_time", TuneConstraint::Kind::kStepSettlingTime}};
  std::string allowed;
  for (const auto& k : kinds) allowed += (allowed.empty() ? "" : ", ") + k.first;
  c.require("kind", allowed.c_str());
  TuneConstraint tc;
  const std::string kind = c.string("kind", "");
  const auto found = std::find_if(kinds.begin(), kinds.end(), [&](const auto& k) { return k.first == kind; });
  if (found == kinds.end())
    throw InputError(c.key("kind") + " = \"" + kind + "\": unknown constraint (allowed: " + allowed + ")");
  if (kind == "delay_margin") {
    return read_delay_margin(c);
  }
  for (const char* k : {"channel", "min_s", "tolerance", "max_delay_s"})
    if (c.has(k)) throw InputError(c.key(k) + ": only a delay_margin constraint takes " + k);
  c.require("max", "the largest value allowed");
  tc.kind = found->second;
  tc.max = c.number("max", 0.0);
  detail::require_finite_positive(tc.max, c.key("max"));
  tc.states = state_list(c, "states");
  const Eigen::VectorXd band = c.vector("band");
  if (tc.kind == TuneConstraint::Kind::kRigorousBound) {
    // The bound is on |e|, the whole error vector: states and bands have no meaning here.
    if (!tc.states.empty())
      throw InputError(c.key("states") + ": a rigorous_bound constraint bounds |e| over every state; give no states");
    if (band.size()) throw InputError(c.key("band") + ": only a settling_time constraint takes a band");
    return tc;
  }
  if (tc.states.empty()) tc.states = spec.cost.states;
  if (tc.kind != TuneConstraint::Kind::kSettlingTime) {  // step_settling_time's band is run.step_band
    if (band.size()) throw InputError(c.key("band") + ": only a settling_time constraint takes a band");
  } else {
    read_settling_band(c, band, spec, tc);
  }
  return tc;
}

// [[constraint]] tables, in order.
void read_constraints(const toml::node& cs, TuneSpec& spec) {
  if (!cs.is_array_of_tables()) throw InputError("constraint: need [[constraint]] tables");
  for (std::size_t i = 0; i < cs.as_array()->size(); ++i) {
    const std::string key = element_key("constraint", i);
    detail::TableReader c(*(*cs.as_array())[i].as_table(), key, schema_keys("tune", "constraint[]"));
    spec.constraints.push_back(read_constraint(c, spec));
  }
}

// [refine]: the Levenberg-Marquardt refinement after the search.
void read_refine(const toml::table& rf, TuneSpec& spec) {
  detail::TableReader rr(rf, "refine", schema_keys("tune", "refine"));
  spec.refine.enabled = true;
  const long it = rr.integer("iterations", spec.refine.iterations);
  if (it < 1 || it > 1000) throw InputError("refine.iterations = " + std::to_string(it) + ": need 1 to 1000");
  spec.refine.iterations = static_cast<int>(it);
  spec.refine.fd_step = rr.number("fd_step", spec.refine.fd_step);
  if (!(spec.refine.fd_step > 0.0 && spec.refine.fd_step <= 0.1))
    throw InputError("refine.fd_step = " + num(spec.refine.fd_step) +
                     ": need 0 < fd_step <= 0.1 (a step on the unit cube)");
  if (spec.combine == "max")
    throw InputError(
        "refine: Levenberg-Marquardt needs a sum of squares: combine = \"mean\" or \"weighted\", not \"max\"");
  if (std::all_of(spec.variables.begin(), spec.variables.end(), [](const TuneVariable& v) { return v.round_steps; }))
    throw InputError("refine: every variable has round = \"steps\"; there is nothing continuous to refine");
}

// What every evaluation needs from the scenarios, read once, and the checks that need the
// scenarios built at the start point (found here, before any output exists).
void check_against_scenarios(const std::string& path, TuneSpec& spec) {
  for (TuneScenario& sc : spec.scenarios)
    for (const TuneVariable& v : spec.variables)
      sc.scale_base.push_back(v.scale_mode ? base_value(sc, v.key) : std::vector<double>{});
  for (const TuneVariable& v : spec.variables)
    if (v.round_steps) spec.round_step_s = build_scenario(spec.scenarios[0], spec.scenarios[0].overrides).run.step_s;
  // Every scenario must accept the start point, as it is evaluated (rounded where round = "steps").
  const std::vector<double> x0 = to_physical(spec, start_on_cube(spec));
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    std::vector<std::string> o = spec.scenarios[s].overrides;
    const auto t = tune_overrides(spec, s, x0);
    o.insert(o.end(), t.begin(), t.end());
    const Problem p = build_scenario(spec.scenarios[s], o);
    spec.scenarios[s].step_check = p.run.step_check;
    for (int i : spec.cost.states)
      if (i >= p.n())
        throw InputError(path + ": cost.states lists state " + std::to_string(i + 1) + ", beyond " +
                         spec.scenarios[s].path);
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
      const TuneConstraint& con = spec.constraints[c];
      const std::string key = path + ": " + element_key("constraint", c);
      for (int i : con.states)
        if (i >= p.n())
          throw InputError(key + ".states lists state " + std::to_string(i + 1) + ", beyond " + spec.scenarios[s].path);
      const bool settling =
          con.kind == TuneConstraint::Kind::kSettlingTime || con.kind == TuneConstraint::Kind::kStepSettlingTime;
      if (settling && !(con.max < p.run.duration_s))
        throw InputError(key + ".max = " + num(con.max) + ": need < run.duration_s = " + num(p.run.duration_s) +
                         " of " + spec.scenarios[s].path + " (a settling time beyond the run cannot be observed)");
      if (con.kind != TuneConstraint::Kind::kDelayMargin) continue;
      // Found here, before any output exists, not at the first evaluation.
      if (con.channel >= p.m())
        throw InputError(key + ".channel = " + std::to_string(con.channel + 1) + ": " + spec.scenarios[s].path +
                         " has " + std::to_string(p.m()) + " input channel" + (p.m() == 1 ? "" : "s"));
      check_max_delay(tune_detail::delay_margin_top(con, p), p, key + ".max_delay_s");
    }
  }
}

}  // namespace

TuneSpec parse_tune(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  if (!overrides.empty()) {  // the file's own keys changed first, then read as a file of that text
    toml::table root = detail::parse_toml(text, path);
    for (const auto& o : overrides) detail::apply_override(root, o);
    std::ostringstream os;
    os << toml::toml_formatter{root};
    return parse_tune(os.str(), path);
  }
  const toml::table root = detail::parse_toml(text, path);
  const fs::path base = fs::path(path).parent_path();
  TuneSpec spec;
  spec.path = path;
  spec.text = text;
  try {
    detail::TableReader top(root, "", schema_keys("tune", ""));
    read_tune_table(top, path, base, spec);
    read_variables(root, spec);
    read_scenarios(root, base, spec);
    if (const toml::table* c = top.table("cost")) read_cost(*c, spec);
    if (const toml::node* cs = root.get("constraint")) read_constraints(*cs, spec);
    if (const toml::table* rf = top.table("refine")) read_refine(*rf, spec);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  check_against_scenarios(path, spec);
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
      const double h = spec.round_step_s > 0.0
                           ? spec.round_step_s
                           : build_scenario(spec.scenarios[0], spec.scenarios[0].overrides).run.step_s;
      x[i] = std::max(1.0, std::round(x[i] / h)) * h;
    }
  return x;
}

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
    f.add_toml("the scenario of " + element_key("scenario", i), sc.text, sc.path, sc.overrides, true);
  }
  f.add_program();
  return f;
}

}  // namespace dfmrac
