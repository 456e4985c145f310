#include "dfmrac/study.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "dfmrac/analysis.hpp"
#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/core/fit.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/core/progress.hpp"
#include "dfmrac/core/require.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/output/plot.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/sim/lanes.hpp"
#include "dfmrac/sim/tail_gradient.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/version.hpp"
#include "dfmrac/workflows/study_detail.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

namespace {

const std::vector<std::string> kBoundsAxes = {"gamma1", "alpha",  "alpha_frac",   "mu",    "gamma2",
                                              "tau_s",  "omega1", "lambda_min_q", "w_star"};
const std::vector<std::string> kBoundsOutputs = {"gamma1",
                                                 "alpha",
                                                 "mu",
                                                 "beta",
                                                 "c1",
                                                 "c2",
                                                 "c3",
                                                 "d",
                                                 "psi1",
                                                 "psi2",
                                                 "psi3",
                                                 "r",
                                                 "r_printed",
                                                 "eta",
                                                 "cr_printed",
                                                 "cr_ecr1",
                                                 "cr_ecr2",
                                                 "delta_star",
                                                 "psi1_inf",
                                                 "rigorous_e_bound",
                                                 "rigorous_lambda"};
const std::vector<std::string> kSimulationOutputs = {"status_time_s",
                                                     "max_e",
                                                     "rms_e",
                                                     "ise",
                                                     "max_e_tail",
                                                     "max_w_tilde_tail",
                                                     "rms_w_tilde_tail",
                                                     "rel_rms_w_tilde_tail",
                                                     "max_residual_tail",
                                                     "rms_residual_tail",
                                                     "worst_family_member",
                                                     "max_u",
                                                     "tv_u",
                                                     "udot2",
                                                     "limit_time_s",
                                                     "psi1_inf",
                                                     "psi1_at_r",
                                                     "rigorous_e_bound",
                                                     "ratio_rigorous",
                                                     "cr_printed",
                                                     "cr_ecr1",
                                                     "cr_ecr2",
                                                     "worst_max_e_tail",
                                                     "worst_ratio_rigorous",
                                                     "bang_bang_max_e_tail",
                                                     "gradient_max_e_tail",
                                                     "adversary_max_e_tail",
                                                     "adversary_ratio_rigorous",
                                                     "fit_rate",
                                                     "fit_e_inf"};

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// "<prefix><i>" with i a 1-based index (no leading zero, at most 4 digits): returns i, or 0 for
// another name.
long indexed_output(const std::string& name, const std::string& prefix) {
  if (name.compare(0, prefix.size(), prefix) != 0 || name.size() == prefix.size() || name.size() > prefix.size() + 4)
    return 0;
  long i = 0;
  for (std::size_t k = prefix.size(); k < name.size(); ++k) {
    if (name[k] < '0' || name[k] > '9') return 0;
    i = 10 * i + (name[k] - '0');
  }
  return name[prefix.size()] == '0' ? 0 : i;
}

// The per-state outputs "<prefix><i>" of state i (1-based, after keep_states and the integrators):
// max_t |e_i(t)|, the integral of e_i^2, and the step-response figures of merit (simulator.hpp,
// Metrics::step_*).
const std::vector<std::pair<std::string, Eigen::VectorXd Metrics::*>> kStateOutputs = {
    {"max_abs_e_", &Metrics::max_abs_e},
    {"ise_", &Metrics::ise},
    {"step_overshoot_pct_", &Metrics::step_overshoot_pct},
    {"step_rise_time_s_", &Metrics::step_rise_time_s},
    {"step_settling_time_s_", &Metrics::step_settling_time_s},
    {"step_peak_time_s_", &Metrics::step_peak_time_s}};

// The state index of a per-state output, or 0 for another name.
long state_output(const std::string& name) {
  for (const auto& [prefix, field] : kStateOutputs)
    if (const long i = indexed_output(name, prefix)) return i;
  return 0;
}

// The value of a per-state output; NaN (an empty cell) where the run has none (no step command).
double state_value(const Metrics& m, const std::string& name) {
  for (const auto& [prefix, field] : kStateOutputs)
    if (const long i = indexed_output(name, prefix)) return i <= (m.*field).size() ? (m.*field)(i - 1) : NAN;
  return NAN;
}
// "member_max_e_tail_<i>": the tail max |e| of the weight family's member i (1-based).
long member_output(const std::string& name) { return indexed_output(name, "member_max_e_tail_"); }

std::string num(double v) { return format_number(v); }

// A signal table as a one-line TOML inline table, for a --set override.
std::string inline_toml(const toml::table& t) {
  toml::table copy = t;
  copy.is_inline(true);
  std::ostringstream os;
  os << toml::toml_formatter{copy, toml::format_flags::none};
  std::string s = os.str();
  for (char& c : s)
    if (c == '\n') c = ' ';
  return s;
}

std::string sim_key(const std::string& axis) {
  if (axis == "gamma2") return "law.dfmrac.gamma2";
  if (axis == "tau_s") return "law.dfmrac.tau_s";
  if (axis == "omega1") return "law.dfmrac.omega1";
  return axis;
}

}  // namespace

void detail::check_axis_name(const std::string& kind, const std::string& key, const std::string& name) {
  if (kind == "simulation") {
    if (name.find('.') == std::string::npos && sim_key(name) == name)
      throw InputError(key + " = \"" + name +
                       "\": a simulation axis is a scenario key (e.g. law.dfmrac.gamma2), gamma2, tau_s or omega1");
  } else if (!contains(kBoundsAxes, name)) {
    throw InputError(key + " = \"" + name + "\": unknown axis for a bounds study (allowed: " + join(kBoundsAxes) + ")");
  }
}

long StudySpec::points() const {
  if (sampling) return sampling->rows();
  long n = 1;
  for (const auto& a : axes) n *= static_cast<long>(a.values.size());
  return n;
}

std::vector<double> StudySpec::point(long index) const {
  std::vector<double> p(axes.size());
  if (sampling) {
    for (std::size_t i = 0; i < axes.size(); ++i) p[i] = axes[i].values[static_cast<std::size_t>(index)];
    return p;
  }
  for (std::size_t i = axes.size(); i-- > 0;) {
    const long n = static_cast<long>(axes[i].values.size());
    p[i] = axes[i].values[static_cast<std::size_t>(index % n)];
    index /= n;
  }
  return p;
}

std::vector<std::string> StudySpec::header() const {
  std::vector<std::string> h = {"index"};
  for (const auto& a : axes) h.push_back(a.name);
  h.insert(h.end(), outputs.begin(), outputs.end());
  h.push_back("status");
  return h;
}

StudySpec load_study(const std::string& path, const std::vector<std::string>& scenario_overrides) {
  return parse_study(read_text_file(path), path, scenario_overrides);
}

namespace {

// [study]: the kind, the scenario and its overrides, the outputs.
void read_study_table(const detail::TableReader& r, const std::string& path, const fs::path& base, StudySpec& spec) {
  r.require("kind", "\"bounds\" or \"simulation\"");
  r.require("scenario", "the base scenario file, relative to the study file");
  spec.name = r.has("name") ? r.name("name", "") : fs::path(path).stem().string();
  spec.description = r.string("description", "");
  spec.kind = r.string("kind", "");
  if (spec.kind != "bounds" && spec.kind != "simulation")
    throw InputError("study.kind = \"" + spec.kind + "\": unknown kind (allowed: bounds, simulation)");
  const bool sim = spec.kind == "simulation";
  spec.scenario_path = (base / r.string("scenario", "")).string();
  spec.scenario_text = read_text_file(spec.scenario_path);
  spec.scenario = std::make_shared<const ParsedScenario>(spec.scenario_text, spec.scenario_path);
  spec.overrides = r.strings("set");
  spec.outputs = r.strings("outputs");
  const std::vector<std::string>& allowed_out = sim ? kSimulationOutputs : kBoundsOutputs;
  if (spec.outputs.empty()) spec.outputs = allowed_out;
  for (const auto& o : spec.outputs)
    if (!contains(allowed_out, o) && !(sim && (state_output(o) > 0 || member_output(o) > 0 || o == "step_change")))
      throw InputError(
          "study.outputs contains '" + o + "': unknown output for a " + spec.kind +
          " study (allowed: " + join(allowed_out) +
          (sim ? ", max_abs_e_<i>, ise_<i>, step_overshoot_pct_<i>, step_rise_time_s_<i>, step_settling_time_s_<i> and "
                 "step_peak_time_s_<i> for state i, member_max_e_tail_<i> for member i of study.weights, step_change "
                 "(with run.step_check)"
               : "") +
          ")");
}

// study.weights: the weight families a simulation study runs as members.
void read_weight_members(const detail::TableReader& r, StudySpec& spec) {
  const bool sim = spec.kind == "simulation";
  if (const toml::node* n = r.node("weights")) {
    if (!sim) throw InputError("study.weights: only a simulation study takes weight families");
    const toml::array* a = n->as_array();
    if (!a || a->empty()) throw InputError("study.weights: need an array of signal tables");
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!(*a)[i].is_table()) throw InputError(element_key("study.weights", i) + ": need a signal table");
      spec.weights.push_back(inline_toml(*(*a)[i].as_table()));
      parse_signal_table(spec.weights.back(), element_key("study.weights", i));  // a bad kind is a file error
    }
  }
  for (const auto& o : spec.outputs)
    if (const long i = member_output(o); i > static_cast<long>(spec.weights.size()))
      throw InputError("study.outputs contains '" + o + "': study.weights has " + std::to_string(spec.weights.size()) +
                       " members (" + (spec.weights.empty() ? "none" : "1.." + std::to_string(spec.weights.size())) +
                       ")");
}

// One [[axis]]: its values, listed or spaced; `total` is the grid's size so far (overflow-checked).
StudyAxis read_axis(const toml::table& node, const std::string& key, long& total, const StudySpec& spec) {
  detail::TableReader a(node, key, schema_keys("study", "axis[]"));
  a.require("name", "an axis name");
  StudyAxis ax;
  ax.name = a.string("name", "");
  detail::check_axis_name(spec.kind, a.key("name"), ax.name);
  for (const auto& other : spec.axes)
    if (other.name == ax.name) throw InputError(a.key("name") + " = \"" + ax.name + "\": axis given twice");
  if (a.has("values")) {
    if (a.has("from") || a.has("to") || a.has("count") || a.has("scale"))
      throw InputError(key + ": give either values or from/to/count/scale, not both");
    const Eigen::VectorXd v = a.vector("values");
    ax.values.assign(v.data(), v.data() + v.size());
  } else {
    a.require("from", "the first value");
    a.require("to", "the last value");
    a.require("count", "the number of values (>= 1)");
    const double from = a.number("from", 0), to = a.number("to", 0);
    const long count = a.integer("count", 0);
    const std::string scale = a.string("scale", "linear");
    if (count < 1 || count > 100000000)
      throw InputError(a.key("count") + " = " + std::to_string(count) + ": need 1 <= count <= 1e8");
    if (total > StudySpec::kMaxPoints / count)
      throw InputError(a.key("count") + " = " + std::to_string(count) + ": the grid would have more than " +
                       std::to_string(StudySpec::kMaxPoints) + " points (the product of the axes' counts)");
    if (!std::isfinite(from) || !std::isfinite(to)) throw InputError(key + ": need finite from and to");
    if (scale != "linear" && scale != "log")
      throw InputError(a.key("scale") + " = \"" + scale + "\": need \"linear\" or \"log\"");
    if (scale == "log" && !(from > 0.0 && to > 0.0))
      throw InputError(key + ": a log scale needs from > 0 and to > 0 (from = " + num(from) + ", to = " + num(to) +
                       ")");
    for (long k = 0; k < count; ++k) {
      const double f = count == 1 ? 0.0 : static_cast<double>(k) / static_cast<double>(count - 1);
      ax.values.push_back(scale == "log" ? std::exp(std::log(from) + f * (std::log(to) - std::log(from)))
                                         : from + f * (to - from));
    }
  }
  if (ax.values.empty()) throw InputError(key + ": need at least one value");
  if (total > StudySpec::kMaxPoints / static_cast<long>(ax.values.size()))
    throw InputError(key + ": the grid would have more than " + std::to_string(StudySpec::kMaxPoints) +
                     " points (the product of the axes' counts)");
  total *= static_cast<long>(ax.values.size());
  for (double v : ax.values)
    if (!std::isfinite(v)) throw InputError(key + ": value " + num(v) + " is not finite");
  return ax;
}

// The [[axis]] tables of a grid study; an axis already in the outputs leaves them (`outputs_given`:
// study.outputs was written, so listing an axis there is an error).
void read_axes(const toml::table& root, bool outputs_given, StudySpec& spec) {
  const toml::node* axes = root.get("axis");
  if (!spec.sampling && (!axes || !axes->is_array() || axes->as_array()->empty()))
    throw InputError("missing [[axis]]: need at least one axis (or [sampling] with [[variable]])");
  const toml::array empty;
  const toml::array& arr = spec.sampling ? empty : *axes->as_array();
  long total = 1;  // the grid's size so far, checked (overflow-safe) before each axis is made
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string key = element_key("axis", i);
    if (!arr[i].is_table()) throw InputError(key + ": need a table");
    spec.axes.push_back(read_axis(*arr[i].as_table(), key, total, spec));
  }
  // An axis is already a column: drop it from the default outputs, refuse it in explicit ones.
  for (const auto& ax : spec.axes)
    if (contains(spec.outputs, ax.name)) {
      if (outputs_given) throw InputError("study.outputs lists '" + ax.name + "', which is already an axis");
      spec.outputs.erase(std::find(spec.outputs.begin(), spec.outputs.end(), ax.name));
    }
  int analysis = 0;
  for (const auto& ax : spec.axes)
    if (ax.name == "alpha" || ax.name == "alpha_frac" || ax.name == "mu") ++analysis;
  if (analysis > 1) throw InputError("axes: give at most one of alpha, alpha_frac, mu");
}

// [worst_case]: the worst-case weight searches of a simulation study.
void read_worst_case(const toml::table& w, StudySpec& spec) {
  if (spec.kind != "simulation") throw InputError("worst_case: only a simulation study searches worst-case weights");
  detail::TableReader wr(w, "worst_case", schema_keys("study", "worst_case"));
  spec.worst_segments = static_cast<int>(wr.integer_in("segments", 8, 0, 200));
  spec.worst_evaluations = static_cast<int>(wr.integer_in("evaluations", 200, 10, 10000000));
  spec.worst_switches = static_cast<int>(wr.integer_in("switches", 0, 0, 200));
  spec.worst_starts = static_cast<int>(wr.integer_in("starts", 4, 1, 1000));
  spec.worst_switch_evaluations = static_cast<int>(wr.integer_in("switch_evaluations", 100, 10, 10000000));
  spec.worst_gradient_segments = static_cast<int>(wr.integer_in("gradient_segments", 0, 0, 1000000));
  spec.worst_gradient_evaluations = static_cast<int>(wr.integer_in("gradient_evaluations", 100, 10, 10000000));
  if (spec.worst_segments == 0 && spec.worst_switches == 0 && spec.worst_gradient_segments == 0)
    throw InputError(
        "worst_case: segments = 0, switches = 0 and gradient_segments = 0: need at least one search (one of them > "
        "0)");
}

// [fit]: the envelope fit of a simulation study.
void read_fit(const toml::table& f, StudySpec& spec) {
  if (spec.kind != "simulation") throw InputError("fit: only a simulation study fits envelopes");
  detail::TableReader fr(f, "fit", schema_keys("study", "fit"));
  spec.fit_window_s = fr.number("window_s", 0.1);
  detail::require_finite_positive(spec.fit_window_s, "fit.window_s");
}

// What needs the scenario built: the bounds outputs' columns, a simulation axis that must name a
// scenario key and state outputs within the states, and a bounds study's base design.
void check_against_scenario(const std::string& path, StudySpec& spec) {
  if (spec.kind == "bounds")
    for (const auto& o : spec.outputs)
      spec.output_index.push_back(
          static_cast<int>(std::find(kBoundsOutputs.begin(), kBoundsOutputs.end(), o) - kBoundsOutputs.begin()));
  // A simulation axis must name a scenario key: try the first point (an unknown key is an error of
  // the study file; a value the scenario rejects stays a finding in that point's status).
  if (spec.kind == "simulation") {
    std::vector<std::string> sets = spec.overrides;
    for (const auto& ax : spec.axes) sets.push_back(sim_key(ax.name) + "=" + num(ax.values[0]));
    long states = -1;
    std::optional<Problem> first;
    try {
      first = spec.scenario->build(sets);
      states = first->A.rows();
    } catch (const InputError& e) {
      const std::string what = e.what();
      if (what.find("unknown key") != std::string::npos || what.find("--set") != std::string::npos)
        throw InputError(path + ": an axis or study.set does not fit the scenario: " + what);
    }
    // The gradient search runs on the scalar row only: a study outside it is refused here.
    if (first && spec.worst_gradient_segments > 0)
      detail::TailGradient(*first, spec.worst_gradient_segments, path + ": worst_case.gradient_segments");
    for (const auto& o : spec.outputs)
      if (states >= 0 && state_output(o) > states)
        // NOLINTNEXTLINE(performance-inefficient-string-concatenation): an error message, made once
        throw InputError(path + ": study.outputs contains '" + o + "': the scenario has " + std::to_string(states) +
                         " states (after keep_states and the integrators)");
  }
  // The base design of a bounds study.
  if (spec.kind == "bounds") {
    const Problem p = spec.scenario->build(spec.overrides);
    std::string why;
    if (!theorem1_design(p, spec.base, why))
      throw InputError(path + ": the bounds do not apply to the scenario: " + why);
    spec.base_w_star = weight_bound(p);
    if (p.w_signal.kind == Signal::Kind::kConstant) spec.constant_weight_norm = spec.base_w_star;
  }
}

}  // namespace

StudySpec parse_study(const std::string& text, const std::string& path,
                      const std::vector<std::string>& scenario_overrides) {
  const toml::table root = detail::parse_toml(text, path);
  const fs::path base = fs::path(path).parent_path();
  StudySpec spec;
  spec.path = path;
  spec.text = text;
  try {
    detail::TableReader top(root, "", schema_keys("study", ""));
    const toml::table* st = top.table("study");
    if (!st) throw InputError("missing table [study]");
    detail::TableReader r(*st, "study", schema_keys("study", "study"));
    read_study_table(r, path, base, spec);
    spec.overrides.insert(spec.overrides.end(), scenario_overrides.begin(), scenario_overrides.end());
    read_weight_members(r, spec);
    detail::parse_sampling(root, spec);
    read_axes(root, r.has("outputs"), spec);
    if (const toml::table* w = top.table("worst_case")) read_worst_case(*w, spec);
    if (const toml::table* f = top.table("fit")) read_fit(*f, spec);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  check_against_scenario(path, spec);
  return spec;
}

namespace {

// "ok", or which assumption of Theorem 1's design a bounds study's point breaks.
const char* bounds_design_status(const DesignScalars& d, double w_star) {
  if (!(d.gamma2 > 0.0)) return "need gamma2 > 0 (eq. 21)";
  if (!(d.a < 1.0)) return "need lambda_max(omega1' omega1) < 1 (eq. 20)";
  if (!(d.tau_s > 0.0)) return "need tau > 0 (eq. 19)";
  if (!(d.lambda_min_q > 0.0)) return "need lambda_min(Q) > 0 (eq. 9)";
  if (!(w_star >= 0.0) || !std::isfinite(w_star)) return "need a finite w* >= 0 (a bound on ||W(t)||_F, eq. 22)";
  return "ok";
}

std::vector<std::string> bounds_row(const StudySpec& spec, const std::vector<double>& pt) {
  DesignScalars d = DesignScalars::of(spec.base);
  double gamma1 = -1, alpha = -1, alpha_frac = -1, mu = -1, w_star = spec.base_w_star;
  double omega = -2;
  for (std::size_t i = 0; i < spec.axes.size(); ++i) {
    const std::string& n = spec.axes[i].name;
    const double v = pt[i];
    if (n == "gamma1")
      gamma1 = v;
    else if (n == "alpha")
      alpha = v;
    else if (n == "alpha_frac")
      alpha_frac = v;
    else if (n == "mu")
      mu = v;
    else if (n == "gamma2")
      d.gamma2 = v;
    else if (n == "tau_s")
      d.tau_s = v;
    else if (n == "omega1")
      omega = v;
    else if (n == "w_star")
      w_star = v;
    else if (n == "lambda_min_q") {
      // Q -> f Q scales P -> f P (eq. 9 is linear in (P, Q)).
      const double f = v / d.lambda_min_q;
      d.lambda_min_q = v;
      d.lambda_min_p *= f;
      d.lambda_max_p *= f;
    }
  }
  // delta* (22): spectral form for a time-varying W, exact ||(I - Omega1) W|| for a constant one.
  const double omega_norm = omega > -2 ? std::fabs(omega) : std::sqrt(d.a);
  if (omega > -2) d.a = omega * omega;
  const double scale = spec.base_w_star > 0 ? w_star / spec.base_w_star : 0.0;
  if (spec.constant_weight_norm >= 0.0 && omega > -2)
    d.delta_star = std::fabs(1.0 - omega) * spec.constant_weight_norm * scale;
  else if (spec.constant_weight_norm >= 0.0)
    d.delta_star *= scale;
  else
    d.delta_star = w_star * (1.0 + omega_norm);

  std::vector<std::string> out;
  std::string status = bounds_design_status(d, w_star);
  Theorem1Bounds b{};
  RigorousBound rb{};
  double p1inf = NAN;
  bool have_b = false;
  if (status == "ok") {
    p1inf = psi1_infimum(d);
    rb = rigorous_bound(d);
    if (gamma1 < 0) {  // no analysis axes: the point that minimises r
      BoundObjective by_r;
      by_r.w_psi1 = 0.0;
      by_r.w_r = 1.0;
      b = tightest_bound(d, by_r, 600).at;
      have_b = true;
    } else {
      if (alpha_frac >= 0) alpha = 1.0 + alpha_frac * (1.0 / gamma1 - 1.0);
      if (mu >= 0) alpha = 1.0 / gamma1 - mu;
      if (alpha < 0) alpha = 1.0 / std::sqrt(gamma1);  // argmin Psi2 when alpha is not swept
      if (const char* err = theorem1_domain_error(d, gamma1, alpha))
        status = err;
      else {
        b = theorem1_bounds(d, gamma1, alpha);
        have_b = true;
      }
    }
  }
  // In the order of kBoundsOutputs; the last four are design-level (no analysis point needed).
  const double v[] = {b.gamma1,     b.alpha,   b.mu,      b.beta,       b.c1,  b.c2,        b.c3,
                      b.d,          b.psi1,    b.psi2,    b.psi3,       b.r,   b.r_printed, b.eta,
                      b.cr_printed, b.cr_ecr1, b.cr_ecr2, d.delta_star, p1inf, rb.e_bound,  rb.lambda};
  static_assert(sizeof v / sizeof v[0] == 21, "one value per bounds output");
  for (int i : spec.output_index) {
    const bool design_level = i >= 17;
    out.push_back(have_b || (design_level && std::isfinite(p1inf)) ? num(v[i]) : "");
  }
  out.push_back(status);
  return out;
}

// The problem of the point's scenario with the W(t) family member `weight` (-1: the scenario's own W(t)).
Problem member_problem(const StudySpec& spec, const std::vector<std::string>& sets, int weight) {
  std::vector<std::string> all = sets;
  if (weight >= 0) all.push_back("uncertainty.signal=" + spec.weights[static_cast<std::size_t>(weight)]);
  Problem p = spec.scenario ? spec.scenario->build(all) : parse_scenario(spec.scenario_text, spec.scenario_path, all);
  // A residual the study reports is one its step check judges.
  p.run.check_residual = std::any_of(spec.outputs.begin(), spec.outputs.end(), [](const std::string& o) {
    return o == "max_residual_tail" || o == "rms_residual_tail";
  });
  return p;
}

// One simulation of the point's member `weight`; fills `p` with its problem for the bound outputs.
SimulationResult simulate_member(const StudySpec& spec, const std::vector<std::string>& sets, int weight, Problem& p) {
  p = member_problem(spec, sets, weight);
  // A row needs the metrics alone, unless it fits the envelope of |e(t)|.
  return spec.fit_window_s > 0.0 ? simulate_every_step(p) : simulate(p, Recording::kEnds);
}

// The overrides of a point: the study's own, then its axes' values.
std::vector<std::string> point_sets(const StudySpec& spec, const std::vector<double>& pt) {
  std::vector<std::string> sets = spec.overrides;
  for (std::size_t i = 0; i < spec.axes.size(); ++i) sets.push_back(sim_key(spec.axes[i].name) + "=" + num(pt[i]));
  return sets;
}

// A point's one run, made before its row (study_rows: in lanes with its neighbours').
struct MemberRun {
  Problem p;
  SimulationResult res;
};

// A step check judged on one metric alone: a search reports only its run's max_e_tail.
StepCheck judged_on(const StepCheck& c, const std::string& metric) {
  StepCheck one = c;
  one.changes.clear();
  for (const auto& [name, change] : c.changes)
    if (name == metric) one.changes.emplace_back(name, change);
  if (one.changes.size() != 1) throw std::logic_error("judged_on: the step check has no metric " + metric);
  one.max_change = one.changes[0].second;
  one.worst = metric;
  one.converged = c.status_half == "completed" && one.max_change <= c.tolerance;
  return one;
}

// The [worst_case] searches at a point whose family run completed (p: its problem); the adversary
// output is the worst of the family and every search, unknown (NaN) if one of them diverged. With
// run.step_check, each search's best W(t) is run again at h / 2, as the family's members are, and
// judged on what the search reports, its max_e_tail: the change joins step_change, and a search
// result that moves is not converged.
void worst_case(const StudySpec& spec, const Problem& p, std::map<std::string, double>& v, std::string& not_converged) {
  double adversary = v["max_e_tail"];
  auto include = [&](const char* name, double worst, const Signal& best) {
    v[name] = worst;
    adversary = std::isnan(worst) || std::isnan(adversary) ? NAN : std::max(adversary, worst);
    if (!p.run.step_check || std::isnan(worst)) return;
    Problem q = p;
    q.w_signal = best;
    const StepCheck c = judged_on(*simulate(q).step_check, "max_e_tail");
    v["step_change"] = std::max(v["step_change"], c.max_change);
    if (!c.converged && not_converged.empty()) not_converged = std::string(name) + ": " + c.summary();
  };
  Signal best;
  if (spec.worst_segments > 0)
    include("worst_max_e_tail", detail::worst_piecewise(p, spec.worst_segments, spec.worst_evaluations, &best), best);
  if (spec.worst_switches > 0)
    include("bang_bang_max_e_tail",
            detail::worst_bang_bang(p, spec.worst_switches, spec.worst_starts, spec.worst_switch_evaluations, &best),
            best);
  if (spec.worst_gradient_segments > 0) {
    const detail::GradientSearch g =
        detail::worst_gradient(p, spec.worst_gradient_segments, spec.worst_gradient_evaluations);
    include("gradient_max_e_tail", g.value, g.signal);
  }
  v["adversary_max_e_tail"] = adversary;
  if (v.count("rigorous_e_bound")) {
    if (v.count("worst_max_e_tail")) v["worst_ratio_rigorous"] = v["worst_max_e_tail"] / v["rigorous_e_bound"];
    v["adversary_ratio_rigorous"] = adversary / v["rigorous_e_bound"];
  }
}

// A run's metrics, by output name, into v.
void metric_values(const StudySpec& spec, const SimulationResult& res, std::map<std::string, double>& v) {
  v["status_time_s"] = res.t_end;
  v["max_e"] = res.metrics.max_e;
  v["rms_e"] = res.metrics.rms_e;
  // The tuning cost's tracking term with every state and weight 1 (tune/tune_evaluate.cpp): an
  // integral over [0, T], so none for a run that never reached T (as the tuner has none).
  v["ise"] = res.completed() ? res.metrics.ise.sum() : NAN;
  v["max_e_tail"] = res.metrics.max_e_tail;
  v["max_u"] = res.metrics.max_u;
  v["tv_u"] = res.metrics.tv_u;
  v["udot2"] = res.metrics.udot2;
  v["limit_time_s"] = res.metrics.limit_time_s;
  v["rms_w_tilde_tail"] = res.metrics.rms_w_tilde_tail;
  v["max_residual_tail"] = res.metrics.max_residual_tail;
  v["rms_residual_tail"] = res.metrics.rms_residual_tail;
  // Relative to the RMS of W itself; undefined (empty) where W is 0 over the whole tail.
  const double rms_w = res.metrics.rms_w_tail;
  v["rel_rms_w_tilde_tail"] = rms_w > 0.0 ? res.metrics.rms_w_tilde_tail / rms_w : NAN;
  for (const auto& o : spec.outputs)
    if (state_output(o) > 0) v[o] = res.completed() || !indexed_output(o, "ise_") ? state_value(res.metrics, o) : NAN;
}

// The bound outputs of a point's problem p and its run res, into v.
void bound_values(const StudySpec& spec, const Problem& p, const SimulationResult& res,
                  std::map<std::string, double>& v) {
  // The rigorous bound where Theorem 1 or 4 covers the run; the Corollary 1-2 columns for Theorem 1.
  if (const BoundReport br = bound_report(p); br.applicable) {
    v["psi1_inf"] = br.psi1_inf;
    v["rigorous_e_bound"] = br.rigorous_e_bound;
    if (res.completed()) v["ratio_rigorous"] = res.metrics.max_e_tail / v["rigorous_e_bound"];
  }
  BoundsDesign d;
  std::string why;
  const bool corollaries = std::any_of(spec.outputs.begin(), spec.outputs.end(), [](const std::string& o) {
    return o == "psi1_at_r" || o == "cr_printed" || o == "cr_ecr1" || o == "cr_ecr2";
  });  // the tightest bound's search costs more than a VI.A run in the lanes: only when asked for
  if (corollaries && theorem1_design(p, d, why)) {
    const DesignScalars ds = DesignScalars::of(d);
    BoundObjective by_r;
    by_r.w_psi1 = 0.0;
    by_r.w_r = 1.0;
    const Theorem1Bounds b = tightest_bound(ds, by_r, 600).at;
    v["psi1_at_r"] = b.psi1;
    v["cr_printed"] = b.cr_printed;
    v["cr_ecr1"] = b.cr_ecr1;
    v["cr_ecr2"] = b.cr_ecr2;
  }
}

// The row of a point; `pre`, when given, is its one run (a study with no W(t) family), already made
// (moved from).
std::vector<std::string> simulation_row(const StudySpec& spec, const std::vector<double>& pt,
                                        MemberRun* pre = nullptr) {
  const std::vector<std::string> sets = point_sets(spec, pt);
  std::map<std::string, double> v;
  std::string status, not_converged;
  try {
    // The scenario's own W(t), or every member of the weight family: the family's worst case.
    Problem p;
    SimulationResult res;
    const int members = spec.weights.empty() ? 1 : static_cast<int>(spec.weights.size());
    for (int w = 0; w < members; ++w) {
      Problem pw;
      SimulationResult rw;
      if (pre) {
        pw = std::move(pre->p);
        rw = std::move(pre->res);
      } else {
        rw = simulate_member(spec, sets, spec.weights.empty() ? -1 : w, pw);
      }
      v["member_max_e_tail_" + std::to_string(w + 1)] = rw.metrics.max_e_tail;
      if (rw.step_check) {  // the family's largest change; the first member that is not converged
        v["step_change"] = std::max(w > 0 ? v["step_change"] : 0.0, rw.step_check->max_change);
        if (!rw.step_check->converged && not_converged.empty()) not_converged = rw.step_check->summary();
      }
      const bool worse = w == 0 || (!rw.completed() && res.completed()) ||
                         (rw.completed() == res.completed() && rw.metrics.max_e_tail > res.metrics.max_e_tail);
      if (worse) {
        p = std::move(pw);
        res = std::move(rw);
        v["worst_family_member"] = w + 1;  // 1-based, as member_max_e_tail_<i>
      }
      // The family's worst; unknown (NaN) as soon as one member never reached the tail.
      const double wt = rw.metrics.max_w_tilde_tail, prev = w > 0 ? v["max_w_tilde_tail"] : wt;
      v["max_w_tilde_tail"] = std::isnan(wt) || std::isnan(prev) ? NAN : std::max(prev, wt);
    }
    const bool fit = spec.fit_window_s > 0.0;
    status = SimulationResult::status_name(res.status);
    metric_values(spec, res, v);
    bound_values(spec, p, res, v);
    if (fit && res.completed()) {
      std::vector<double> abs_e(res.t.size());
      for (std::size_t k = 0; k < res.t.size(); ++k)
        abs_e[k] = (res.x.row(static_cast<Eigen::Index>(k)) - res.xm.row(static_cast<Eigen::Index>(k))).norm();
      const EnvelopeFit f = fit_envelope(res.t, abs_e, spec.fit_window_s);
      v["fit_rate"] = f.rate;
      v["fit_e_inf"] = f.e_inf;
    }
    if ((spec.worst_segments > 0 || spec.worst_switches > 0 || spec.worst_gradient_segments > 0) && res.completed())
      worst_case(spec, p, v, not_converged);
    // Never a plain result: the row keeps its numbers, its status says they are not converged.
    if (!not_converged.empty()) status = not_converged;
  } catch (const InputError& e) {
    status = e.what();
  }
  std::vector<std::string> out;
  // NaN: a window the run never reached (simulator.hpp): an empty cell, never a number.
  for (const auto& o : spec.outputs) out.push_back(v.count(o) && !std::isnan(v.at(o)) ? num(v.at(o)) : "");
  out.push_back(status);
  return out;
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + csv_field(fields[i]);
  return line + "\n";
}

}  // namespace

Problem detail::study_point_problem(const StudySpec& spec, const std::vector<double>& point, int weight) {
  return member_problem(spec, point_sets(spec, point), weight);
}

std::vector<std::string> evaluate_point(const StudySpec& spec, const std::vector<double>& point) {
  return spec.kind == "bounds" ? bounds_row(spec, point) : simulation_row(spec, point);
}

namespace {}  // namespace

Fingerprint study_fingerprint(const StudySpec& spec) {
  Fingerprint f;
  f.add_toml("the study file", spec.text, spec.path);
  f.add_toml("the scenario (study.scenario)", spec.scenario_text, spec.scenario_path, spec.overrides, true);
  f.add_program();
  if (spec.sampling) f.add("the sampling library", sampling_library_version());
  return f;
}

namespace {

// The rows of a .partial stream that can be kept: refuses (InputError) a stream of other inputs or
// a damaged row; returns how many rows are good and the byte length they end at. A last line
// without its newline (cut by a kill or a full disk) is dropped.
long check_stream(const std::string& text, const std::string& stream_path, const Fingerprint& now,
                  const std::string& header, long total, std::size_t& keep_bytes) {
  const std::string cannot = "cannot resume '" + stream_path + "': ";
  std::size_t pos = check_stream_head(text, now, "cannot resume '" + stream_path + "'");
  if (text.compare(pos, header.size(), header) != 0) throw InputError(cannot + "its header differs from this study's");
  pos += header.size();
  long rows = 0;
  while (true) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a cut last line: evaluated again
    std::string row;
    const std::string index = std::to_string(rows);
    if (!unchecked_row(text.substr(pos, end - pos), row) || row.compare(0, index.size() + 1, index + ",") != 0)
      throw InputError(cannot + "row " + std::to_string(rows + 1) +
                       " is damaged or out of order; rerun without --resume");
    if (rows >= total)
      throw InputError(cannot + "it has a row " + std::to_string(rows + 1) + " beyond the study's " +
                       std::to_string(total) + " points; rerun without --resume");
    ++rows;
    pos = end + 1;
  }
  keep_bytes = pos;
  return rows;
}

// The last field of a CSV line, unquoted (a quoted field's doubled quotes undone).
std::string last_field(const std::string& line) {
  if (line.empty() || line.back() != '"') return line.substr(line.rfind(',') + 1);
  std::size_t q = line.size() - 1;  // the closing quote; find its opening one, skipping "" pairs
  while (q > 0) {
    const std::size_t open = line.rfind('"', q - 1);
    if (open == std::string::npos) return line;
    if (open > 0 && line[open - 1] == '"') {
      q = open - 1;
      continue;
    }
    std::string out;
    for (std::size_t i = open + 1; i + 1 < line.size(); ++i) {
      out += line[i];
      if (line[i] == '"') ++i;
    }
    return out;
  }
  return line;
}

// The status of the first row that computed nothing, if every row of the final CSV is one (a bounds
// point outside a theorem's domain, a simulation point whose scenario was refused); else "". A
// diverged run is a finding, not a failure.
std::string all_failed(const std::string& csv) {
  std::size_t pos = csv.find('\n') + 1;
  std::string first;
  while (pos < csv.size()) {
    const std::size_t end = csv.find('\n', pos);
    const std::string status = last_field(csv.substr(pos, end - pos));
    if (status == "ok" || status == "completed" || status == "diverged") return "";
    if (first.empty()) first = status;
    pos = end + 1;
  }
  return first;
}

// The final CSV from the stream: the header and the rows without their checksums.
std::string final_csv(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  std::size_t pos = text.find('\n') + 1;  // after the fingerprint line
  const std::size_t header_end = text.find('\n', pos) + 1;
  out.append(text, pos, header_end - pos);
  pos = header_end;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    const std::size_t mark = text.rfind(",#", end);
    out.append(text, pos, mark - pos);
    out += '\n';
    pos = end + 1;
  }
  return out;
}

}  // namespace

namespace {

// Row `index` of the study: the index, the inputs, the outputs and the status, with its checksum;
// "" if interrupted before it was computed.
std::string study_row(const StudySpec& spec, long index, MemberRun* pre = nullptr) {
  if (interrupted()) return "";  // the rows before it are still written
  const std::vector<double> pt = spec.point(index);
  std::vector<std::string> fields = {std::to_string(index)};
  for (double v : pt) fields.push_back(num(v));
  try {
    const std::vector<std::string> rest = pre ? simulation_row(spec, pt, pre) : evaluate_point(spec, pt);
    fields.insert(fields.end(), rest.begin(), rest.end());
  } catch (const std::exception& e) {  // never let an exception cross the OpenMP region
    fields.resize(1 + pt.size() + spec.outputs.size(), "");
    fields.push_back(std::string("error: ") + e.what());
  }
  return checked_row(csv_line(fields));
}

// Whether a study's rows are made in groups (study_rows): a simulation study whose points have one run.
bool runs_in_groups(const StudySpec& spec) {
  return spec.kind == "simulation" && spec.weights.empty() && spec.fit_window_s == 0.0;
}

// Points per item of a study (run_study), for a simulation study whose runs the lanes take (judged on
// point 0, not on the CPU, so that every process of an MPI run agrees): 8 lanes' worth, or 64 from 2,048
// points on, where simulate_all sorts 64 members by tau into groups that read their delay lines in one
// load, and 32 items per core still balance; else 1.
long point_group(const StudySpec& spec) {
  if (!runs_in_groups(spec) || spec.points() < 2) return 1;
  try {
    return detail::lane_structure(member_problem(spec, point_sets(spec, spec.point(0)), -1)).empty() ? 1
           : spec.points() >= 2048 ? 8 * detail::kMaxLanes
                                   : detail::kMaxLanes;
  } catch (const std::exception&) {  // point 0 cannot be built: its row says why
    return 1;
  }
}

// The rows of points [first, first + n), in order, as study_row makes each: a simulation study with
// no W(t) family builds the points' problems and runs them together (simulate_all: the members that
// share a lane structure in the CPU's vector lanes), then makes each row from its run. A point whose
// problem cannot be built makes its row alone (which says why). "" if interrupted.
std::string study_rows(const StudySpec& spec, long first, long n) {
  std::vector<MemberRun> runs;
  std::vector<long> built;
  if (n > 1 && runs_in_groups(spec)) {
    std::vector<Problem> ps;
    for (long i = first; i < first + n; ++i) {
      try {
        ps.push_back(member_problem(spec, point_sets(spec, spec.point(i)), -1));
        built.push_back(i);
      } catch (const std::exception&) {  // its own row reports it
      }
    }
    try {
      std::vector<SimulationResult> rs = simulate_all(ps, Recording::kEnds);
      for (std::size_t j = 0; j < ps.size(); ++j) runs.push_back({std::move(ps[j]), std::move(rs[j])});
    } catch (const std::exception&) {  // an interrupt: the rows below find it; any other error, row by row
      built.clear();
    }
  }
  std::string text;
  std::size_t next = 0;
  for (long i = first; i < first + n; ++i) {
    const bool pre = next < built.size() && built[next] == i;
    const std::string row = study_row(spec, i, pre ? &runs[next] : nullptr);
    if (pre) ++next;
    if (row.empty()) return "";
    text += row;
  }
  return text;
}

}  // namespace

namespace {

// The output files can be written (and the path names a file, not a folder): refused before the
// first point.
void check_study_outputs(const StudySpec& spec, const std::string& csv_path, bool figure) {
  const fs::path parent = fs::path(csv_path).parent_path();
  const std::string leaf = fs::path(csv_path).filename().string();
  if (leaf.empty() || leaf == "." || leaf == "..")
    throw IoError("output '" + csv_path + "' names a folder: a study writes one CSV file; give its file name (e.g. " +
                  (fs::path(csv_path) / "study.csv").lexically_normal().string() + ")");
  // The folder first, so that a path through it ("new/../s.toml") names the file it will replace.
  if (!parent.empty()) ensure_writable_dir(parent.string());
  check_output_file(csv_path);
  check_output_file(csv_path + ".json");
  if (spec.sampling) {
    check_output_file(sample_stats_path(csv_path));
    check_output_file(sample_probabilities_path(csv_path));
    if (detail::sensitivity_design(spec)) check_output_file(sample_sensitivity_path(csv_path));
  }
  if (figure) check_output_file(study_figure_path(csv_path));
}

// The default figure, once the CSV is written: none where no output has a value.
void draw_study_figure(const StudySpec& spec, const std::string& csv, const std::string& csv_path, std::string* drawn) {
  int rows = 1;
  const std::string body = detail::study_figure(spec, csv, rows);
  if (body.empty()) return;
  draw_figure(body, rows, study_figure_path(csv_path));
  if (drawn) *drawn = study_figure_path(csv_path);
}

// OUT.json: the provenance, the fingerprint and, for a sampled study, its design (nothing thread-
// or time-dependent, so reruns are byte-identical).
std::string study_metadata(const StudySpec& spec, const std::string& csv_path, long total, const Fingerprint& fp) {
  nlohmann::ordered_json meta = {
      {"program", "dfmrac"},         {"version", kVersion}, {"git_commit", kGitCommit},
      {"study", spec.name},          {"kind", spec.kind},   {"scenario", spec.scenario_path},
      {"overrides", spec.overrides}, {"points", total},     {"fingerprint", nlohmann::ordered_json::parse(fp.json())}};
  if (spec.sampling)
    meta["sampling"] = {{"method", SamplingDesign::method_name(spec.sampling->method)},
                        {"count", spec.sampling->count},
                        {"seed", spec.sampling->method == SamplingDesign::Method::kSobol ||
                                         spec.sampling->method == SamplingDesign::Method::kSaltelli
                                     ? nlohmann::ordered_json()
                                     : nlohmann::ordered_json(spec.sampling->seed)},
                        {"statistics", fs::path(sample_stats_path(csv_path)).filename().string()},
                        {"probabilities", fs::path(sample_probabilities_path(csv_path)).filename().string()}};
  if (spec.sampling && detail::sensitivity_design(spec))
    meta["sampling"]["sensitivity"] = fs::path(sample_sensitivity_path(csv_path)).filename().string();
  return meta.dump(2) + "\n";
}

}  // namespace

std::string study_figure_path(const std::string& csv_path) {
  const fs::path p(csv_path);
  return p.extension() == ".csv" ? fs::path(p).replace_extension(".png").string() : csv_path + ".png";
}

long run_study(const StudySpec& spec, const std::string& csv_path, const StudyRunOptions& options) {
  const Executor& executor = options.executor ? *options.executor : local_executor();
  detail::lane_isa();  // DFMRAC_LANES, if set, is checked before any work
  // An item is a group of `group` consecutive points (the last one shorter), which study_rows runs
  // together; its size depends on the inputs alone, so every process of an MPI run agrees on it.
  const long total = spec.points(), group = point_group(spec);
  const Executor::Item item = [&spec, group, total](long j) {
    return study_rows(spec, j * group, std::min(group, total - j * group));
  };
  if (options.threads > 0) omp_set_num_threads(options.threads);
  // Items per chunk: 16 points per thread, and at least 4 items per thread to share.
  const long threads = omp_get_max_threads();
  const long chunk = spec.kind == "bounds" ? 16384 : std::max(4 * threads, 16 * threads / group);
  const Fingerprint fp = study_fingerprint(spec);
  const CooperativeStop cooperative;
  if (!executor.writer()) return executor.run(fp.json(), 0, 0, chunk, item, {});

  const std::string header = csv_line(spec.header());
  const std::string partial = csv_path + ".partial";
  const bool figure = options.figure && gnuplot_on_path();
  check_study_outputs(spec, csv_path, figure);  // everything that can be checked, before the first point
  PartialStream stream(partial, options.resume);
  long start = 0;
  if (options.resume && !stream.previous().empty()) {
    std::size_t keep = 0;
    start = check_stream(stream.previous(), partial, fp, header, spec.points(), keep);
    stream.truncate(keep);
  } else {
    stream.truncate(0);
    stream.write(stream_head(fp) + header);
  }
  const auto t0 = std::chrono::steady_clock::now();
  double last_report = -1e9;
  // A resume inside a group first completes that group here, so that the items are whole groups.
  const long aligned = std::min(total, (start + group - 1) / group * group);
  long done = start;
  if (start < aligned) {
    const std::string head = study_rows(spec, start, aligned - start);
    if (!head.empty()) stream.write(head), done = aligned;
  }
  const Executor::Emit emit = [&](long first, std::vector<std::string>& rows) {
    std::string text;
    for (const std::string& r : rows) text += r;
    stream.write(text);
    done = std::min(total, (first + static_cast<long>(rows.size())) * group);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (options.progress && (done == total || el - last_report >= detail::progress_interval())) {
      std::fprintf(stderr, "study %s: %ld/%ld points (%.0f%%), %.2f s%s\n", spec.name.c_str(), done, total,
                   100.0 * static_cast<double>(done) / static_cast<double>(total), el,
                   detail::time_left(el, done - start, total - done).c_str());
      last_report = el;
    }
  };
  if (done == aligned) executor.run(fp.json(), aligned / group, (total + group - 1) / group, chunk, item, emit);
  if (done < total)
    throw Interrupted("interrupted after " + std::to_string(done) + " of " + std::to_string(total) + " points; '" +
                      partial + "' resumes with --resume");
  // The CSV and its provenance (nothing thread- or time-dependent, so reruns are byte-identical).
  std::string text;
  {
    std::ifstream is(partial, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>());
  }
  AtomicFiles files;
  const std::string csv = final_csv(text);
  files.stage(csv_path, csv);
  files.stage(csv_path + ".json", study_metadata(spec, csv_path, total, fp));
  if (spec.sampling) detail::stage_sample_statistics(spec, csv, csv_path, files);
  files.commit();
  stream.remove();
  // Written whole (each row says why), but not a success: a study that computed nothing.
  if (const std::string first = all_failed(csv); !first.empty())
    throw InputError("study " + spec.name + ": every one of its " + std::to_string(total) +
                     " points failed (first: " + one_line(first) + "); '" + csv_path + "' lists each reason");
  if (figure) draw_study_figure(spec, csv, csv_path, options.figure_drawn);
  return total - start;
}

}  // namespace dfmrac
