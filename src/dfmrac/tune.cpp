#include "dfmrac/tune.hpp"

#include <omp.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <sstream>

#include "dfmrac/error.hpp"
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

std::atomic<bool> g_interrupted{false};
extern "C" void on_sigint(int) { g_interrupted = true; }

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

}  // namespace

TuneSpec load_tune(const std::string& path) {
  const toml::table root = detail::parse_toml(read_text_file(path), path);
  const fs::path base = fs::path(path).parent_path();
  TuneSpec spec;
  spec.path = path;
  try {
    detail::TableReader top(root, "", {"tune", "variable", "scenario", "cost"});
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
      if (!(sc.weight > 0.0)) throw InputError(s.key("weight") + " = " + num(sc.weight) + ": need > 0");
      sc.overrides = s.strings("set");
      spec.scenarios.push_back(std::move(sc));
    }
    if (const toml::table* c = top.table("cost")) {
      detail::TableReader cr(*c, "cost", {"track_weight", "tv_weight", "limit_weight", "divergence_penalty", "states"});
      spec.cost.track_weight = cr.number("track_weight", spec.cost.track_weight);
      spec.cost.tv_weight = cr.number("tv_weight", spec.cost.tv_weight);
      spec.cost.limit_weight = cr.number("limit_weight", spec.cost.limit_weight);
      spec.cost.divergence_penalty = cr.number("divergence_penalty", spec.cost.divergence_penalty);
      for (double w : {spec.cost.track_weight, spec.cost.tv_weight, spec.cost.limit_weight, spec.cost.divergence_penalty})
        if (!(w >= 0.0) || !std::isfinite(w)) throw InputError("cost: weights and the divergence penalty need finite values >= 0");
      const Eigen::VectorXd st = cr.vector("states");
      for (Eigen::Index i = 0; i < st.size(); ++i) {
        if (st(i) < 1 || st(i) != std::floor(st(i))) throw InputError("cost.states: need 1-based state indices");
        spec.cost.states.push_back(static_cast<int>(st(i)) - 1);
      }
    }
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  // Every scenario must accept the start point.
  std::vector<double> x0;
  for (const auto& v : spec.variables) x0.push_back(v.start);
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    std::vector<std::string> o = spec.scenarios[s].overrides;
    const auto t = tune_overrides(spec, s, x0);
    o.insert(o.end(), t.begin(), t.end());
    const Problem p = parse_scenario(spec.scenarios[s].text, spec.scenarios[s].path, o);
    for (int i : spec.cost.states)
      if (i >= p.n()) throw InputError(path + ": cost.states lists state " + std::to_string(i + 1) + ", beyond " + spec.scenarios[s].path);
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
    const std::vector<double> b = base_value(spec.scenarios[s], v.key);
    std::string val = b.size() == 1 ? "" : "[";
    for (std::size_t k = 0; k < b.size(); ++k) val += (k ? ", " : "") + num(b[k] * x[i]);
    if (b.size() != 1) val += "]";
    out.push_back(v.key + "=" + val);
  }
  return out;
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
      const Problem p = parse_scenario(spec.scenarios[0].text, spec.scenarios[0].path, spec.scenarios[0].overrides);
      const double h = p.run.step_s;
      x[i] = std::max(1.0, std::round(x[i] / h)) * h;
    }
  return x;
}

TuneEvaluation evaluate_tune(const TuneSpec& spec, const std::vector<double>& x) {
  const int n = static_cast<int>(spec.scenarios.size());
  TuneEvaluation ev;
  ev.scenarios.resize(static_cast<std::size_t>(n));
  std::vector<std::string> errors(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < n; ++s) {
    const auto k = static_cast<std::size_t>(s);
    try {
      std::vector<std::string> o = spec.scenarios[k].overrides;
      const auto t = tune_overrides(spec, k, x);
      o.insert(o.end(), t.begin(), t.end());
      const Problem p = parse_scenario(spec.scenarios[k].text, spec.scenarios[k].path, o);
      const SimulationResult r = simulate(p);
      ScenarioCost& c = ev.scenarios[k];
      if (spec.cost.states.empty()) c.track = r.metrics.ise.sum();
      else
        for (int i : spec.cost.states) c.track += r.metrics.ise(i);
      c.tv = r.metrics.tv_u;
      c.limit = r.metrics.limit_time_s;
      c.diverged = !r.completed();
      c.cost = spec.cost.track_weight * c.track + spec.cost.tv_weight * c.tv + spec.cost.limit_weight * c.limit;
      if (c.diverged) c.cost += spec.cost.divergence_penalty * (2.0 - r.t_end / p.run.duration_s);
    } catch (const std::exception& e) {  // never let an exception cross the OpenMP region
      errors[k] = e.what();
    }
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
  return ev;
}

namespace {

std::string history_header(const TuneSpec& spec) {
  std::string h = "evaluation,start";
  for (std::size_t i = 0; i < spec.variables.size(); ++i) h += ",u_" + std::to_string(i + 1);
  for (const auto& v : spec.variables) h += "," + v.key;
  h += ",cost";
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const std::string k = std::to_string(s + 1);
    h += ",cost_" + k + ",track_" + k + ",tv_" + k + ",limit_" + k + ",diverged_" + k;
  }
  return h + "\n";
}

std::string history_row(int eval, int start, const std::vector<double>& u, const std::vector<double>& x,
                        const TuneEvaluation& ev) {
  char buf[40];
  std::string row = std::to_string(eval) + "," + std::to_string(start);
  for (double v : u) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    row += buf;
  }
  for (double v : x) row += "," + num(v);
  row += "," + num(ev.cost);
  for (const auto& c : ev.scenarios)
    row += "," + num(c.cost) + "," + num(c.track) + "," + num(c.tv) + "," + num(c.limit) + "," + (c.diverged ? "1" : "0");
  return row + "\n";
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
  os << "\nCombined cost (" << spec.combine << "): start " << num(r.start.cost) << ", best " << num(r.best.cost)
     << ".\n\n| scenario | weight | cost start | cost best | track start | track best | TV(u) start | TV(u) best | limit s start | limit s best | diverged start / best |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const ScenarioCost &a = r.start.scenarios[s], &b = r.best.scenarios[s];
    std::string sets;
    for (const auto& o : spec.scenarios[s].overrides) sets += (sets.empty() ? " " : ", ") + o;
    os << "| " << fs::path(spec.scenarios[s].path).filename().string() << sets << " | " << num(spec.scenarios[s].weight)
       << " | " << num(a.cost) << " | " << num(b.cost) << " | " << num(a.track) << " | " << num(b.track) << " | "
       << num(a.tv) << " | " << num(b.tv) << " | " << num(a.limit) << " | " << num(b.limit) << " | "
       << (a.diverged ? "yes" : "no") << " / " << (b.diverged ? "yes" : "no") << " |\n";
  }
  os << "\nCost per scenario: " << num(spec.cost.track_weight) << " x sum int e_i^2 dt"
     << (spec.cost.states.empty() ? " (all states)" : " (listed states)") << " + " << num(spec.cost.tv_weight) << " x TV(u) + "
     << num(spec.cost.limit_weight) << " x time on a limit + " << num(spec.cost.divergence_penalty)
     << " x (2 - t_end/T) if diverged.\n";
  return os.str();
}

}  // namespace

TuneResult run_tune(const TuneSpec& spec, const std::string& out_dir, const TuneRunOptions& options) {
  ensure_writable_dir(out_dir);
  const std::size_t d = spec.variables.size();
  const fs::path out(out_dir);
  const std::string hist_final = (out / "history.csv").string(), hist_partial = hist_final + ".partial";
  const std::string header = history_header(spec);

  // Resume: every evaluation already in the history is answered from it, so the deterministic
  // search retraces its path without simulating and then continues.
  std::map<std::vector<double>, TuneEvaluation> cache;
  if (options.resume) {
    const std::string src = fs::exists(hist_partial) ? hist_partial : fs::exists(hist_final) ? hist_final : "";
    if (!src.empty()) {
      std::ifstream is(src);
      std::string line;
      std::getline(is, line);
      if (line + "\n" != header) throw InputError("cannot resume from '" + src + "': its header is not this tuning file's");
      while (std::getline(is, line)) {
        if (is.eof() && !line.empty() && line.back() != '\n') {
          // std::getline strips the newline; a last line without one was cut: skip it.
        }
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
        const std::size_t want = 2 + 2 * d + 1 + 5 * spec.scenarios.size();
        if (f.size() != want) continue;  // a half-written last row
        std::vector<double> u(d);
        for (std::size_t i = 0; i < d; ++i) u[i] = std::stod(f[2 + i]);
        TuneEvaluation ev;
        ev.cost = std::stod(f[2 + 2 * d]);
        for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
          const std::size_t b = 3 + 2 * d + 5 * s;
          ScenarioCost c;
          c.cost = std::stod(f[b]);
          c.track = std::stod(f[b + 1]);
          c.tv = std::stod(f[b + 2]);
          c.limit = std::stod(f[b + 3]);
          c.diverged = f[b + 4] == "1";
          ev.scenarios.push_back(c);
        }
        cache[u] = ev;
      }
    }
  }
  std::FILE* hist = std::fopen(hist_partial.c_str(), "wb");
  if (!hist) throw IoError("cannot write '" + hist_partial + "'");
  std::fputs(header.c_str(), hist);

  if (options.threads > 0) omp_set_num_threads(options.threads);
  g_interrupted = false;
  auto previous = std::signal(SIGINT, on_sigint);
  const auto t0 = std::chrono::steady_clock::now();
  TuneResult res;
  res.best.cost = INFINITY;
  int start_index = 0;
  double last_report = -1e9;
  std::string error;

  struct Ctx {
    const TuneSpec* spec;
    TuneResult* res;
    std::map<std::vector<double>, TuneEvaluation>* cache;
    std::FILE* hist;
    int* start;
    std::chrono::steady_clock::time_point t0;
    double* last_report;
    bool progress;
    std::string* error;
  } ctx{&spec, &res, &cache, hist, &start_index, t0, &last_report, options.progress, &error};

  auto objective = [](unsigned n, const double* up, double*, void* data) -> double {
    auto* c = static_cast<Ctx*>(data);
    if (g_interrupted) throw nlopt::forced_stop();
    const std::vector<double> u(up, up + n);
    const std::vector<double> x = to_physical(*c->spec, u);
    TuneEvaluation ev;
    auto hit = c->cache->find(u);
    if (hit != c->cache->end()) {
      ev = hit->second;
      ++c->res->cached;
    } else {
      try {
        ev = evaluate_tune(*c->spec, x);
      } catch (const std::exception& e) {
        *c->error = e.what();
        throw nlopt::forced_stop();
      }
    }
    ++c->res->evaluations;
    std::fputs(history_row(c->res->evaluations, *c->start, u, x, ev).c_str(), c->hist);
    std::fflush(c->hist);
    if (c->res->evaluations == 1) {
      c->res->start = ev;
      c->res->start_x = x;
    }
    if (ev.cost < c->res->best.cost) {
      c->res->best = ev;
      c->res->best_x = x;
    }
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - c->t0).count();
    if (c->progress && el - *c->last_report >= 2.0) {
      std::fprintf(stderr, "tune %s: %d evaluations, best cost %.6g, %.1f s\n", c->spec->name.c_str(), c->res->evaluations,
                   c->res->best.cost, el);
      *c->last_report = el;
    }
    return ev.cost;
  };

  // The declared start (e.g. the paper's gains) is evaluated first: the report compares with it.
  std::vector<double> u_start(d);
  for (std::size_t i = 0; i < d; ++i) {
    const TuneVariable& v = spec.variables[i];
    u_start[i] = v.log ? (std::log(v.start) - std::log(v.lower)) / (std::log(v.upper) - std::log(v.lower))
                       : (v.start - v.lower) / (v.upper - v.lower);
  }
  try {
    const double f0 = objective(static_cast<unsigned>(d), u_start.data(), nullptr, &ctx);
    (void)f0;
    cache[u_start] = res.start;  // a search that starts there does not simulate it again
  } catch (const nlopt::forced_stop&) {
    std::signal(SIGINT, previous);
    std::fclose(hist);
    throw InputError(error.empty() ? "interrupted before the first evaluation" : error);
  }
  const int per_start = std::max(1, (spec.evaluations - 1) / spec.starts);
  res.stop_reason = "evaluation budget";
  for (start_index = 0; start_index < spec.starts; ++start_index) {
    std::vector<double> u(d);
    // Start 0 at the declared start; further starts at seeded points of the cube.
    for (std::size_t i = 0; i < d; ++i)
      u[i] = start_index == 0 ? u_start[i]
                              : hash_uniform(spec.seed, static_cast<std::uint64_t>(start_index * 1000 + static_cast<int>(i)));
    nlopt::srand(spec.seed + static_cast<unsigned long>(start_index));
    nlopt::opt opt(kAlgorithms.at(spec.algorithm), static_cast<unsigned>(d));
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_min_objective(objective, &ctx);
    const int budget = start_index + 1 == spec.starts ? spec.evaluations - res.evaluations : per_start;
    if (budget < 1) break;
    opt.set_maxeval(budget);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (elapsed >= spec.time_limit_s) {
      res.stop_reason = "time limit";
      break;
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
      if (rc == nlopt::MAXTIME_REACHED) res.stop_reason = "time limit";
      else if (rc != nlopt::MAXEVAL_REACHED) res.stop_reason = "converged";
    } catch (const nlopt::forced_stop&) {
      res.stop_reason = error.empty() ? "interrupted" : "error";
    } catch (const nlopt::roundoff_limited&) {
      res.stop_reason = "round-off limited";
    }
    if (g_interrupted || !error.empty() || res.stop_reason == "time limit") break;
  }
  std::signal(SIGINT, previous);
  std::fclose(hist);
  if (!error.empty()) throw InputError(error);
  if (res.evaluations == 0) throw InputError(spec.path + ": no evaluation was made");

  // The best gains as a scenario file of the first scenario.
  const TuneScenario& s0 = spec.scenarios[0];
  toml::table best = detail::parse_toml(s0.text, s0.path);
  for (const auto& o : s0.overrides) detail::apply_override(best, o);
  for (const auto& o : tune_overrides(spec, 0, res.best_x)) detail::apply_override(best, o);
  rebase_files(best, fs::path(s0.path).parent_path(), out);
  std::ostringstream bt;
  bt << "# Best gains from dfmrac tune " << spec.path << " (" << spec.algorithm << ", " << res.evaluations
     << " evaluations, seed " << spec.seed << "), dfmrac " << kVersion << " (" << kGitCommit << ").\n"
     << "# Combined cost " << num(res.best.cost) << "; this scenario's cost " << num(res.best.scenarios[0].cost) << ".\n\n"
     << toml::toml_formatter{best} << "\n";
  AtomicFiles files;
  files.stage((out / "best.toml").string(), bt.str());
  files.stage((out / "report.md").string(), report(spec, res));
  nlohmann::ordered_json meta = {{"program", "dfmrac"}, {"version", kVersion}, {"git_commit", kGitCommit},
                                 {"tuning_file", spec.path}, {"algorithm", spec.algorithm}, {"seed", spec.seed},
                                 {"evaluations", res.evaluations}, {"stop", res.stop_reason}};
  files.stage((out / "metadata.json").string(), meta.dump(2) + "\n");
  if (!spec.plot_script.empty()) {
    for (const auto& [name, x] : {std::pair{"start", res.start_x}, std::pair{"best", res.best_x}}) {
      std::vector<std::string> o = s0.overrides;
      const auto t = tune_overrides(spec, 0, x);
      o.insert(o.end(), t.begin(), t.end());
      const Problem p = parse_scenario(s0.text, s0.path, o);
      ensure_writable_dir((out / name).string());
      files.stage((out / name / "trajectory.csv").string(), trajectory_csv(p, simulate(p)));
    }
  }
  files.commit();
  std::error_code ec;
  fs::rename(hist_partial, hist_final, ec);
  if (ec) throw IoError("cannot write '" + hist_final + "': " + ec.message());
  if (!spec.plot_script.empty()) {
    const std::string cmd = "gnuplot -e \"dir='" + out_dir + "'\" '" + spec.plot_script + "'";
    if (std::system(cmd.c_str()) != 0) throw IoError("plot script failed: " + cmd);
  }
  return res;
}

}  // namespace dfmrac
