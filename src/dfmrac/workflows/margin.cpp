#include "dfmrac/margin.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/core/require.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

namespace {
bool within(const Problem& p, const std::vector<int>& states, double tolerance) {
  const SimulationResult r = simulate(p);
  if (!r.completed()) return false;
  if (states.empty()) return r.metrics.max_abs_e.maxCoeff() <= tolerance;
  for (int i : states)
    if (r.metrics.max_abs_e(i) > tolerance) return false;
  return true;
}

// The run completes and, on every listed state, max |e_i| over the last quarter of the recorded
// samples is at most kGrowth times (plus 1e-9) its max over the quarter before.
bool stable(const Problem& p, const std::vector<int>& states) {
  const SimulationResult r = simulate(p);
  if (!r.completed()) return false;
  const Eigen::Index n = static_cast<Eigen::Index>(r.t.size()), q = n / 4;
  for (Eigen::Index i = 0; i < p.n(); ++i) {
    if (!states.empty() && std::find(states.begin(), states.end(), static_cast<int>(i)) == states.end()) continue;
    const Eigen::VectorXd e = (r.x.col(i) - r.xm.col(i)).cwiseAbs();
    const double before = e.segment(n - 2 * q, q).maxCoeff(), last = e.tail(q).maxCoeff();
    if (last > kGrowth * before + 1e-9) return false;
  }
  return true;
}

void check_margin_inputs(const Problem& base, int channel, const std::vector<int>& states) {
  if (channel < 0 || channel >= base.m())
    throw InputError("delay margin: channel " + std::to_string(channel + 1) + " outside [1, " +
                     std::to_string(base.m()) + "]");
  for (int i : states)
    if (i < 0 || i >= base.n())
      throw InputError("margin.states: state " + std::to_string(i + 1) + " outside the plant");
}

// The bisection over whole steps of the delay on `channel`, with `ok` the test of a trial problem.
template <class Ok>
DelayMarginResult bisect_delay(const Problem& base, int channel, double max_delay_s, Ok test) {
  check_max_delay(max_delay_s, base, "margin.max_delay_s");
  const long max_steps = whole_steps(max_delay_s, base.run.step_s, "margin.max_delay_s");
  Problem p = base;
  if (p.actuators.empty()) p.actuators.assign(static_cast<std::size_t>(p.m()), Actuator{});
  DelayMarginResult res;
  auto ok = [&](long steps) {
    p.actuators[static_cast<std::size_t>(channel)].delay_s = static_cast<double>(steps) * p.run.step_s;
    ++res.simulations;
    return test(p);
  };
  if (!ok(0)) {
    res.note = "fails with no delay";
    return res;
  }
  if (ok(max_steps)) {
    res.margin_s = max_delay_s;
    res.note = "no failure up to max_delay_s";
    return res;
  }
  long lo = 0, hi = max_steps;  // ok(lo), !ok(hi)
  while (hi - lo > 1) {
    const long mid = lo + (hi - lo) / 2;
    (ok(mid) ? lo : hi) = mid;
  }
  res.margin_s = static_cast<double>(lo) * p.run.step_s;
  res.bracketed = true;
  res.note = "ok";
  return res;
}
}  // namespace

void check_max_delay(double max_delay_s, const Problem& p, const std::string& key) {
  if (!(max_delay_s <= 0.5 * p.run.duration_s))
    throw InputError(key + " = " + format_number(max_delay_s) +
                     ": need at most half of run.duration_s = " + format_number(p.run.duration_s) +
                     " (a longer delay acts over too little of the run to show a margin)");
}

DelayMarginResult delay_margin(const Problem& base, int channel, double max_delay_s, double tolerance,
                               const std::vector<int>& states) {
  check_margin_inputs(base, channel, states);
  detail::require_finite_positive(tolerance, "margin.tolerance");
  return bisect_delay(base, channel, max_delay_s, [&](const Problem& p) { return within(p, states, tolerance); });
}

DelayMarginResult stability_delay_margin(const Problem& base, int channel, double max_delay_s,
                                         const std::vector<int>& states) {
  check_margin_inputs(base, channel, states);
  if (base.recorded_samples(base.record_every_steps()) < 8)
    throw InputError("stability margin: need at least 8 recorded samples (run.record_every_s = " +
                     format_number(base.run.record_every_s) +
                     " over run.duration_s = " + format_number(base.run.duration_s) + ")");
  return bisect_delay(base, channel, max_delay_s, [&](const Problem& p) { return stable(p, states); });
}

MarginStudy load_margin_study(const std::string& path, const std::vector<std::string>& scenario_overrides) {
  return parse_margin_study(read_text_file(path), path, scenario_overrides);
}

MarginStudy parse_margin_study(const std::string& text, const std::string& path,
                               const std::vector<std::string>& scenario_overrides) {
  const toml::table root = detail::parse_toml(text, path);
  const fs::path base = fs::path(path).parent_path();
  MarginStudy s;
  try {
    detail::TableReader top(root, "", schema_keys("margin", ""));
    const toml::table* mt = top.table("margin");
    if (!mt) throw InputError("missing table [margin]");
    detail::TableReader r(*mt, "margin", schema_keys("margin", "margin"));
    r.require("tolerance", "the largest allowed max|e_i| (> 0)");
    r.require("channels", "the 1-based actuator channels to test");
    s.name = r.string("name", fs::path(path).stem().string());
    s.max_delay_s = r.number("max_delay_s", s.max_delay_s);
    s.tolerance = r.number("tolerance", 0.0);
    detail::require_finite_positive(s.max_delay_s, "margin.max_delay_s");
    detail::require_finite_positive(s.tolerance, "margin.tolerance");
    s.states = r.indices("states", 1L << 20, "state index");
    s.channels = r.indices("channels", 1L << 20, "channel index");
    const toml::node* runs = root.get("run");
    if (!runs || !runs->is_array() || runs->as_array()->empty()) throw InputError("missing [[run]] entries");
    const toml::array& arr = *runs->as_array();
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string key = element_key("run", i);
      if (!arr[i].is_table()) throw InputError(key + ": need a table");
      detail::TableReader rr(*arr[i].as_table(), key, schema_keys("margin", "run[]"));
      rr.require("name", "a run name");
      rr.require("scenario", "a scenario file");
      MarginStudy::Run run;
      run.name = rr.string("name", "");
      run.caption = rr.string("caption", "");
      run.scenario = (base / rr.string("scenario", "")).string();
      run.overrides = rr.strings("set");
      run.overrides.insert(run.overrides.end(), scenario_overrides.begin(), scenario_overrides.end());
      s.runs.push_back(std::move(run));
    }
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  return s;
}

namespace {

// What every rank must have read alike: each run's scenario with its overrides and data files,
// and the bisection's settings.
Fingerprint margin_fingerprint(const MarginStudy& study) {
  Fingerprint f;
  for (const auto& run : study.runs)
    f.add_toml("run '" + run.name + "'", read_text_file(run.scenario), run.scenario, run.overrides, true);
  std::string settings = format_number(study.max_delay_s) + " " + format_number(study.tolerance);
  for (int c : study.channels) settings += " c" + std::to_string(c);
  for (int s : study.states) settings += " s" + std::to_string(s);
  f.add("the margin settings", settings);
  f.add_program();
  return f;
}

}  // namespace

namespace {

// Every run's problem, with what every item would find wrong found before any output exists.
std::vector<Problem> load_margin_runs(const MarginStudy& study) {
  std::vector<Problem> problems;
  for (const auto& run : study.runs) problems.push_back(load_scenario(run.scenario, run.overrides));
  // What every item would find wrong, found before any output exists.
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const Problem& p = problems[i];
    const std::string where = "run '" + study.runs[i].name + "': ";
    for (int c : study.channels)
      if (c >= p.m())
        throw InputError(where + "margin.channels lists channel " + std::to_string(c + 1) + ", beyond its " +
                         std::to_string(p.m()) + " input channel" + (p.m() == 1 ? "" : "s"));
    for (int s : study.states)
      if (s >= p.n())
        throw InputError(where + "margin.states lists state " + std::to_string(s + 1) + ", beyond its " +
                         std::to_string(p.n()) + " states");
    check_max_delay(study.max_delay_s, p, where + "margin.max_delay_s");
  }
  return problems;
}

// One run's two margins on `channel`, as its rows of margins.csv and margins.md (packed with an
// empty error).
std::string margin_rows(const MarginStudy& study, const Problem& p, const MarginStudy::Run& run, int channel) {
  const DelayMarginResult r = delay_margin(p, channel, study.max_delay_s, study.tolerance, study.states);
  const DelayMarginResult s = stability_delay_margin(p, channel, study.max_delay_s, study.states);
  auto value = [](const DelayMarginResult& x) {
    char m[32];
    std::snprintf(m, sizeof m, "%.4g", x.margin_s);
    return std::string(m);
  };
  auto shown = [&](const DelayMarginResult& x) {
    return (x.note == "no failure up to max_delay_s" ? ">= " : "") + value(x);
  };
  std::ostringstream csv, md;
  csv << csv_field(run.name) << ',' << csv_field(run.caption) << ',' << channel + 1 << ',' << value(r) << ','
      << (r.bracketed ? "true" : "false") << ',' << csv_field(r.note) << ',' << r.simulations << ',' << value(s) << ','
      << (s.bracketed ? "true" : "false") << ',' << csv_field(s.note) << ',' << s.simulations << '\n';
  md << "| " << md_cell(run.name) << " | " << md_cell(run.caption) << " | " << channel + 1 << " | " << shown(r) << " | "
     << r.note << " | " << shown(s) << " | " << s.note << " |\n";
  return pack_strings({"", csv.str(), md.str()});
}

// The heads of margins.csv and margins.md (what the margins mean, with the study's numbers).
void table_heads(const MarginStudy& study, std::ostringstream& csv, std::ostringstream& md) {
  csv << "run,caption,channel,margin_s,bracketed,note,simulations,stability_margin_s,stability_bracketed,"
         "stability_note,stability_simulations\n";
  md << "# " << study.name
     << " delay margins\n\nLargest pure delay (s) on each channel for which the run completes with max|e_i| <= "
     << study.tolerance << " on the listed states (bisection over whole steps, up to " << study.max_delay_s
     << " s), and the stability margin: the largest delay at which the run completes and the error envelope of "
        "each listed state does not grow (max |e_i| over the recorded samples of the last quarter of the run at most "
     << kGrowth << " times its max over the quarter before).\n\n";
  md << "| run | figure | channel | margin (s) | note | stability margin (s) | note |\n|---|---|---|---|---|---|---|\n";
}

}  // namespace

void run_margin_study(const MarginStudy& study, const std::string& out_dir, int threads, const Executor* executor) {
  const Executor& ex = executor ? *executor : local_executor();
  const std::vector<Problem> problems = load_margin_runs(study);
  const int nc = static_cast<int>(study.channels.size());
  const long total = static_cast<long>(problems.size()) * nc;
  // Item k: the bisection of run k / nc on channel k % nc, as its rows of margins.csv and
  // margins.md, or the error that stopped it.
  const Executor::Item item = [&](long k) {
    if (interrupted()) return std::string();
    const auto& run = study.runs[static_cast<std::size_t>(k / nc)];
    const int channel = study.channels[static_cast<std::size_t>(k % nc)];
    try {
      return margin_rows(study, problems[static_cast<std::size_t>(k / nc)], run, channel);
    } catch (const std::exception& e) {  // never let an exception cross the OpenMP region
      return pack_strings({e.what(), "", ""});
    }
  };
  if (threads > 0) omp_set_num_threads(threads);
  const long chunk = 2L * omp_get_max_threads();
  const Fingerprint fp = margin_fingerprint(study);
  // Ctrl-C or SIGTERM while the items run stops them cleanly; at any other time it exits at once.
  const auto run_items = [&](long end, const Executor::Emit& emit) {
    const CooperativeStop cooperative;
    return ex.run(fp.json(), 0, end, chunk, item, emit);
  };
  if (!ex.writer()) {
    run_items(0, {});
    return;
  }
  ensure_writable_dir(out_dir);
  const OutputLock lock(out_dir);
  for (const char* f : {"margins.csv", "margins.md"}) check_output_file((fs::path(out_dir) / f).string());
  std::ostringstream csv, md;
  table_heads(study, csv, md);
  std::string first_error;
  const Executor::Emit emit = [&](long, std::vector<std::string>& items) {
    for (const std::string& bytes : items) {
      const std::vector<std::string> f = unpack_strings(bytes);
      if (!f.at(0).empty() && first_error.empty()) first_error = f[0];
      csv << f.at(1);
      md << f.at(2);
    }
  };
  const long done = run_items(total, emit);
  if (!first_error.empty()) throw InputError(first_error);
  if (done < total || interrupted())  // a signal while the last items ran still means "nothing written"
    throw Interrupted("interrupted after " + std::to_string(done) + " of " + std::to_string(total) +
                      " margins; nothing is written");
  AtomicFiles files;
  files.stage((fs::path(out_dir) / "margins.csv").string(), csv.str());
  files.stage((fs::path(out_dir) / "margins.md").string(), md.str());
  files.commit();
}

}  // namespace dfmrac
