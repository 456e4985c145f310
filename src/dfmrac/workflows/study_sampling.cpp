// Sampled studies: reading [sampling] and [[variable]], and the statistics written beside the rows.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/sampling.hpp"
#include "dfmrac/sensitivity.hpp"
#include "dfmrac/statistics.hpp"
#include "dfmrac/workflows/study_detail.hpp"

namespace dfmrac::detail {

namespace {

SampledVariable parse_variable(const toml::node& node, const std::string& key, const std::string& kind) {
  if (!node.is_table()) throw InputError(key + ": need a table");
  const toml::table& t = *node.as_table();
  SampledVariable v;
  const toml::node* dn = t.get("distribution");
  if (!dn) throw InputError(key + ".distribution: required (uniform, normal, lognormal, truncated_normal, discrete)");
  if (!dn->is_string()) throw InputError(key + ".distribution: need a string");
  const std::string distribution = dn->as_string()->get();
  v.distribution.kind = Distribution::kind_from_string(distribution, key + ".distribution");
  // The keys besides name and distribution; a key the distribution does not take is refused here.
  const std::vector<std::string> allowed = schema_keys("study", "variable: " + distribution);
  const std::vector<std::string> params(allowed.begin() + 2, allowed.end());
  TableReader r(t, key, allowed);
  r.require("name", "a scenario key or a bounds axis, as for [[axis]]");
  v.name = r.string("name", "");
  check_axis_name(kind, r.key("name"), v.name);
  Distribution& d = v.distribution;
  for (const std::string& p : params) {
    if (p == "weights") continue;
    r.require(p, "a parameter of this distribution");
  }
  if (d.kind == Distribution::Kind::kDiscrete) {
    const Eigen::VectorXd values = r.vector("values");
    d.values.assign(values.data(), values.data() + values.size());
    if (r.has("weights")) {
      const Eigen::VectorXd w = r.vector("weights");
      d.weights.assign(w.data(), w.data() + w.size());
    } else {
      d.weights.assign(d.values.size(), 1.0);
    }
  } else {
    d.low = r.number("low", d.low);
    d.high = r.number("high", d.high);
    d.mean = r.number("mean", d.mean);
    d.sd = r.number("sd", d.sd);
    d.log_mean = r.number("log_mean", d.log_mean);
    d.log_sd = r.number("log_sd", d.log_sd);
  }
  d.validate(key);
  return v;
}

// The fields of one CSV line as csv_field writes them (RFC 4180 quoting).
std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        out.back() += line[++i];
      else if (c == '"')
        quoted = false;
      else
        out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// A finite number, or NaN for an empty cell, text or a non-finite value.
double cell_value(const std::string& s) {
  double v = NAN;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  return res.ec == std::errc() && res.ptr == s.data() + s.size() && std::isfinite(v) ? v : NAN;
}

std::string cell(double v) { return std::isnan(v) ? "" : format_number(v); }

std::string with_suffix(const std::string& csv_path, const char* suffix) {
  std::filesystem::path p(csv_path);
  if (p.extension() == ".csv") p.replace_extension();
  return p.string() + suffix;
}

struct Event {
  std::string name, definition;
  long trials = 0, successes = 0;
};

// The pass/fail outputs of a sampled study over its rows (docs/sampling.md, section 3).
std::vector<Event> events(const StudySpec& spec, const std::vector<std::string>& header,
                          const std::vector<std::vector<std::string>>& rows) {
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  const std::size_t status = header.size() - 1;
  if (spec.kind == "bounds") {
    Event ok{"theorem1_applies", "status is ok: the point meets Theorem 1's conditions (docs/theory.md, section 8)"};
    for (const auto& r : rows) {
      ++ok.trials;
      ok.successes += r[status] == "ok";
    }
    std::vector<Event> out = {ok};
    for (const auto& [name, threshold] : spec.at_most) {
      Event below{name + "<=" + format_number(threshold), "status ok with " + name + " at most " +
                                                              format_number(threshold) +
                                                              " (sampling.at_most); trials: every sample"};
      for (const auto& r : rows) {
        ++below.trials;
        below.successes += r[status] == "ok" && cell_value(r[col[name]]) <= threshold;
      }
      out.push_back(below);
    }
    return out;
  }
  auto is_run = [&](const std::vector<std::string>& r) { return r[status] == "completed" || r[status] == "diverged"; };
  Event evaluated{"evaluated",
                  "the sample gave a valid scenario and was simulated (else its status names the problem)"};
  Event completed{"completed", "the run reached run.duration_s without diverging; trials: the simulated samples"};
  for (const auto& r : rows) {
    ++evaluated.trials;
    evaluated.successes += is_run(r);
    if (!is_run(r)) continue;
    ++completed.trials;
    completed.successes += r[status] == "completed";
  }
  std::vector<Event> out = {evaluated, completed};
  const bool tail = col.count("max_e_tail") > 0;
  for (const auto& [name, threshold] : spec.at_most) {
    Event below{name + "<=" + format_number(threshold), "completed with " + name + " at most " +
                                                            format_number(threshold) +
                                                            " (sampling.at_most); trials: the simulated samples"};
    for (const auto& r : rows) {
      if (!is_run(r)) continue;
      ++below.trials;
      below.successes += r[status] == "completed" && cell_value(r[col[name]]) <= threshold;
    }
    out.push_back(below);
  }
  if (spec.at_most.size() > 1) {
    Event all{"all_at_most",
              "completed with every output of sampling.at_most at most its threshold; trials: the simulated samples"};
    for (const auto& r : rows) {
      if (!is_run(r)) continue;
      ++all.trials;
      bool pass = r[status] == "completed";
      for (const auto& [name, threshold] : spec.at_most) pass = pass && cell_value(r[col[name]]) <= threshold;
      all.successes += pass;
    }
    out.push_back(all);
  }
  if (tail && col.count("rigorous_e_bound")) {
    Event within{"within_rigorous_bound",
                 "completed with max|e| over the tail at most the rigorous bound (docs/theory.md, section 3); trials: "
                 "the simulated samples Theorem 1 covers (rigorous_e_bound given); a diverged run there fails"};
    for (const auto& r : rows) {
      const double bound = cell_value(r[col["rigorous_e_bound"]]);
      if (!is_run(r) || std::isnan(bound)) continue;
      ++within.trials;
      within.successes += r[status] == "completed" && cell_value(r[col["max_e_tail"]]) <= bound;
    }
    out.push_back(within);
  }
  return out;
}

}  // namespace

void parse_sampling(const toml::table& root, StudySpec& spec) {
  const toml::node* s = root.get("sampling");
  const toml::node* vars = root.get("variable");
  if (!s) {
    if (vars) throw InputError("variable: [[variable]] needs a [sampling] table (or use [[axis]] for a grid)");
    return;
  }
  if (root.get("axis")) throw InputError("give either [[axis]] (a grid) or [sampling] with [[variable]], not both");
  if (!s->is_table()) throw InputError("sampling: need a table");
  TableReader r(*s->as_table(), "sampling", schema_keys("study", "sampling"));
  r.require("method", "monte_carlo, latin_hypercube, sobol, saltelli or morris");
  r.require("count", "the number of samples");
  auto design = std::make_shared<SamplingDesign>();
  design->method = SamplingDesign::method_from_string(r.string("method", ""), r.key("method"));
  design->count = r.integer_in("count", 0, 1, SamplingDesign::kMaxCount);
  if ((design->method == SamplingDesign::Method::kSobol || design->method == SamplingDesign::Method::kSaltelli) &&
      r.has("seed"))
    throw InputError("sampling.seed: the Sobol sequence here is unscrambled and takes no seed; remove the key");
  design->seed = static_cast<std::uint64_t>(r.integer_in("seed", 1, 0, std::numeric_limits<long>::max()));
  if (const toml::table* t = r.table("at_most")) {
    for (const auto& [k, node] : *t) {
      const std::string name(k.str()), key = "sampling.at_most." + name;
      if (std::find(spec.outputs.begin(), spec.outputs.end(), name) == spec.outputs.end())
        throw InputError(key + ": '" + name + "' is not an output of this study (study.outputs)");
      const std::optional<double> v = node.value<double>();
      if (!v || !std::isfinite(*v)) throw InputError(key + ": need a finite number (the largest passing value)");
      spec.at_most.emplace_back(name, *v);
    }
  }
  if (!vars || !vars->is_array() || vars->as_array()->empty())
    throw InputError("missing [[variable]]: a sampling study needs at least one variable");
  const toml::array& arr = *vars->as_array();
  for (std::size_t i = 0; i < arr.size(); ++i) {
    SampledVariable v = parse_variable(arr[i], element_key("variable", i), spec.kind);
    for (const auto& other : design->variables)
      if (other.name == v.name)
        throw InputError(element_key("variable", i) + ".name = \"" + v.name + "\": variable given twice");
    design->variables.push_back(std::move(v));
  }
  design->validate("sampling");
  const std::vector<std::vector<double>> values = design->values();
  for (std::size_t j = 0; j < values.size(); ++j) spec.axes.push_back({design->variables[j].name, values[j]});
  spec.sampling = std::move(design);
}

bool sensitivity_design(const StudySpec& spec) {
  return spec.sampling && (spec.sampling->method == SamplingDesign::Method::kSaltelli ||
                           spec.sampling->method == SamplingDesign::Method::kMorris);
}

namespace {

// OUT.sensitivity.csv: per output and variable, the Sobol indices (saltelli) or the Morris effects.
std::string sensitivity_table(const StudySpec& spec, const std::vector<std::string>& header,
                              const std::vector<std::vector<std::string>>& rows) {
  const SamplingDesign& d = *spec.sampling;
  const int k = static_cast<int>(d.variables.size());
  const bool sobol = d.method == SamplingDesign::Method::kSaltelli;
  std::string out = sobol ? "output,variable,base_points,left_out,S1,S1_lo95,S1_hi95,ST,ST_lo95,ST_hi95,flag,"
                            "advised_base_points\n"
                          : "output,variable,effects,mu_star,mu,sigma\n";
  const std::vector<double> u = sobol ? std::vector<double>() : d.unit_points();
  for (std::size_t c = 1 + static_cast<std::size_t>(k); c + 1 < header.size(); ++c) {  // the outputs
    std::vector<double> f;
    // A row that did not complete, or is not converged in the step, has no value here.
    for (const auto& r : rows) f.push_back(r.back() == "completed" ? cell_value(r[c]) : NAN);
    if (!sobol) {
      const std::vector<MorrisEffect> m = morris_effects(u, f, k);
      for (int j = 0; j < k; ++j) {
        const MorrisEffect& e = m[static_cast<std::size_t>(j)];
        out += csv_field(header[c]) + "," + csv_field(d.variables[static_cast<std::size_t>(j)].name) + "," +
               std::to_string(e.effects) + "," + cell(e.mu_star) + "," + cell(e.mu) + "," + cell(e.sigma) + "\n";
      }
      continue;
    }
    SobolAnalysis a;
    std::string why;
    try {
      a = sobol_indices(f, k, 1000, 1);
    } catch (const InputError& e) {
      why = e.what();
    }
    for (int j = 0; j < k; ++j) {
      out += csv_field(header[c]) + "," + csv_field(d.variables[static_cast<std::size_t>(j)].name) + ",";
      if (!why.empty()) {
        out += ",,,,,,,," + csv_field(why) + ",\n";
        continue;
      }
      const SobolIndex& s = a.indices[static_cast<std::size_t>(j)];
      const std::string flag = a.variance > 0.0 ? s.flag : "the output does not vary: no index";
      out += std::to_string(a.base_points) + "," + std::to_string(a.left_out) + "," + cell(s.first) + "," +
             cell(s.first_lo) + "," + cell(s.first_hi) + "," + cell(s.total) + "," + cell(s.total_lo) + "," +
             cell(s.total_hi) + "," + csv_field(flag) + "," + std::to_string(a.advised_base_points) + "\n";
    }
  }
  return out;
}

}  // namespace

void stage_sample_statistics(const StudySpec& spec, const std::string& csv_text, const std::string& csv_path,
                             AtomicFiles& files) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header;
  for (std::size_t pos = 0; pos < csv_text.size();) {
    const std::size_t end = csv_text.find('\n', pos);
    std::vector<std::string> f = split_csv_line(csv_text.substr(pos, end - pos));
    if (header.empty())
      header = std::move(f);
    else
      rows.push_back(std::move(f));
    pos = end + 1;
  }
  std::string stats = "quantity,n,missing,mean,sd,min,q05,q50,q95,max\n";
  for (std::size_t c = 1; c + 1 < header.size(); ++c) {  // the variables and outputs (not index, status)
    std::vector<double> v;
    for (const auto& r : rows)
      if (const double x = cell_value(r[c]); !std::isnan(x)) v.push_back(x);
    const SummaryStatistics s = summarize(v);
    stats += csv_field(header[c]) + "," + std::to_string(s.n) + "," +
             std::to_string(static_cast<long>(rows.size()) - s.n) + "," + cell(s.mean) + "," + cell(s.sd) + "," +
             cell(s.min) + "," + cell(s.q05) + "," + cell(s.q50) + "," + cell(s.q95) + "," + cell(s.max) + "\n";
  }
  std::string prob = "event,trials,successes,p,wilson95_lo,wilson95_hi,definition\n";
  for (const Event& e : events(spec, header, rows)) {
    const Proportion p = wilson_interval(e.successes, e.trials);
    prob += csv_field(e.name) + "," + std::to_string(e.trials) + "," + std::to_string(e.successes) + "," + cell(p.p) +
            "," + cell(p.lo) + "," + cell(p.hi) + "," + csv_field(e.definition) + "\n";
  }
  files.stage(sample_stats_path(csv_path), stats);
  files.stage(sample_probabilities_path(csv_path), prob);
  if (sensitivity_design(spec)) files.stage(sample_sensitivity_path(csv_path), sensitivity_table(spec, header, rows));
}

}  // namespace dfmrac::detail

namespace dfmrac {

std::string sample_stats_path(const std::string& csv_path) { return detail::with_suffix(csv_path, ".stats.csv"); }
std::string sample_sensitivity_path(const std::string& csv_path) {
  return detail::with_suffix(csv_path, ".sensitivity.csv");
}
std::string sample_probabilities_path(const std::string& csv_path) {
  return detail::with_suffix(csv_path, ".probabilities.csv");
}

}  // namespace dfmrac
