#include "dfmrac/batch.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/version.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

BatchFile load_batch(const std::string& path) {
  const toml::table root = detail::parse_toml(read_text_file(path), path);
  const fs::path base = fs::path(path).parent_path();
  BatchFile b;
  try {
    detail::TableReader top(root, "", schema_keys("batch", ""));
    if (const toml::table* t = top.table("batch")) {
      detail::TableReader r(*t, "batch", schema_keys("batch", "batch"));
      b.name = r.string("name", "");
      b.limits = r.boolean("limits", false);
      b.residual = r.boolean("residual", false);
      b.step_response = r.boolean("step_response", false);
      b.states = r.indices("states", 1L << 20, "state index");  // each run's size is checked at load
      if (b.step_response && b.states.empty())
        throw InputError("batch.step_response: needs batch.states, the states whose step response is tabulated");
      b.description = r.string("description", "");
      const std::string plot = r.string("plot", "");
      if (!plot.empty()) b.plot_script = (base / plot).string();
    }
    const toml::node* runs = root.get("run");
    if (!runs || !runs->is_array() || runs->as_array()->empty())
      throw InputError("missing [[run]] entries: need at least one run");
    const toml::array& arr = *runs->as_array();
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string key = element_key("run", i);
      if (!arr[i].is_table()) throw InputError(key + ": need a table");
      detail::TableReader r(*arr[i].as_table(), key, schema_keys("batch", "run[]"));
      r.require("name", "a folder name of letters, digits, '_' or '-'");
      r.require("scenario", "a scenario file path, relative to the batch file");
      BatchRun run;
      run.name = r.name("name", "");
      for (const auto& other : b.runs)
        if (other.name == run.name) throw InputError(r.key("name") + " = \"" + run.name + "\": used twice");
      run.scenario = (base / r.string("scenario", "")).string();
      run.caption = r.string("caption", "");
      run.overrides = r.strings("set");
      b.runs.push_back(std::move(run));
    }
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  return b;
}

namespace {
// NaN is a window the run never reached (simulator.hpp): an empty cell.
std::string fmt(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

namespace {

// One run's outputs as the writer needs them: its two files and its table rows, or the error that
// stopped it. Computed wherever the executor puts the run, written by the writer.
struct RunOutputs {
  std::string error, trajectory, summary, csv_row, md_row, diverged;  // diverged: "" if completed
  std::string act_md;  // the run's rows of the actuator table (batch.limits)
  std::string pack() const { return pack_strings({error, trajectory, summary, csv_row, md_row, diverged, act_md}); }
  static RunOutputs unpack(const std::string& bytes) {
    const std::vector<std::string> f = unpack_strings(bytes);
    return {f.at(0), f.at(1), f.at(2), f.at(3), f.at(4), f.at(5), f.at(6)};
  }
};

// The step check's cell: "ok (0.31 %)", "NOT CONVERGED (tv_u 12 %)", or "" without a check.
std::string step_cell(const SimulationResult& r) {
  if (!r.step_check) return "";
  const StepCheck& c = *r.step_check;
  char buf[96];
  if (c.converged)
    std::snprintf(buf, sizeof buf, "ok (%.2g %%)", 100.0 * c.max_change);
  else if (!std::isfinite(c.max_change) || c.max_change <= c.tolerance)
    std::snprintf(buf, sizeof buf, "NOT CONVERGED (%s at h/2)", c.status_half.c_str());
  else
    std::snprintf(buf, sizeof buf, "NOT CONVERGED (%s %.2g %%)", c.worst.c_str(), 100.0 * c.max_change);
  return buf;
}

// Run k's rows of metrics.csv and metrics.md; `checked`: some run of the batch has a step check.
void table_rows(const BatchFile& batch, std::size_t k, const Problem& p, const SimulationResult& r, bool checked,
                RunOutputs& o) {
  const BoundReport br = bound_report(p);
  std::string law = LawOptions::kind_name(p.law.kind);
  if (p.law.modification != LawOptions::Modification::kNone)
    law += std::string("+") + LawOptions::modification_name(p.law.modification);
  if (p.law.input_law) law += "+input";
  const std::string bound = br.applicable ? fmt(br.rigorous_e_bound) : "";
  std::ostringstream csv, md;
  csv << csv_field(batch.runs[k].name) << ',' << csv_field(batch.runs[k].caption) << ','
      << LawOptions::kind_name(p.law.kind) << ',' << LawOptions::modification_name(p.law.modification) << ','
      << SimulationResult::status_name(r.status) << ',' << fmt(r.t_end) << ',' << fmt(r.metrics.max_e) << ','
      << fmt(r.metrics.rms_e) << ',' << fmt(r.metrics.max_e_last_half) << ',' << fmt(r.metrics.max_u) << ','
      << fmt(r.metrics.tv_u) << ',' << bound << ',' << fmt(p.run.step_s);
  if (checked)
    csv << ',' << (r.step_check ? fmt(r.step_check->max_change) : "") << ','
        << (r.step_check ? (r.step_check->converged ? "true" : "false") : "");
  // metrics.md: the listed states' errors right after the status, each in its own unit; the norms
  // over all states only without a list (with one they mix units); metrics.csv keeps every column.
  std::string per_state;
  for (int s : batch.states) {
    csv << ',' << fmt(r.metrics.max_abs_e(s));
    per_state += " " + fmt(r.metrics.max_abs_e(s)) + " |";
  }
  std::string limit;
  if (batch.limits) {
    csv << ',' << fmt(r.metrics.limit_time_s);
    limit = " " + fmt(r.metrics.limit_time_s) + " |";
  }
  if (batch.residual) {
    csv << ',' << fmt(r.metrics.max_residual_tail) << ',' << fmt(r.metrics.rms_residual_tail);
    limit += " " + fmt(r.metrics.max_residual_tail) + " | " + fmt(r.metrics.rms_residual_tail) + " |";
  }
  if (batch.step_response)  // empty cells where a figure is undefined (not a step, never settled, ...)
    for (int s : batch.states)
      for (const Eigen::VectorXd* f : {&r.metrics.step_overshoot_pct, &r.metrics.step_rise_time_s,
                                       &r.metrics.step_settling_time_s, &r.metrics.step_peak_time_s}) {
        const std::string v = s < f->size() ? fmt((*f)(s)) : "";
        csv << ',' << v;
        limit += " " + v + " |";
      }
  csv << '\n';
  md << "| " << md_cell(batch.runs[k].name) << " | " << md_cell(batch.runs[k].caption) << " | " << law << " | "
     << SimulationResult::status_name(r.status) << " | " << fmt(p.run.step_s) << " |"
     << (checked ? " " + step_cell(r) + " |" : "") << per_state;
  if (batch.states.empty())
    md << " " << fmt(r.metrics.max_e) << " | " << fmt(r.metrics.rms_e) << " | " << fmt(r.metrics.max_e_last_half)
       << " |";
  md << " " << fmt(r.metrics.max_u) << " | " << fmt(r.metrics.tv_u) << " | " << bound << " |" << limit << "\n";
  o.csv_row = csv.str();
  o.md_row = md.str();
  const Metrics& m = r.metrics;
  for (Eigen::Index i = 0; batch.limits && i < m.limit_time_by_channel_s.size(); ++i) {
    const auto j = static_cast<std::size_t>(i);
    const std::string channel = j < p.input_names.size() ? p.input_names[j] : "u_" + std::to_string(i + 1);
    const Actuator& a = p.actuators[j];
    o.act_md += "| " + md_cell(batch.runs[k].name) + " | " + md_cell(channel) + " | " + fmt(a.min) + " to " +
                fmt(a.max) + " | " + fmt(m.max_abs_command(i)) + " | " + fmt(m.max_abs_deflection(i)) + " | " +
                fmt(m.limit_time_by_channel_s(i)) + " |\n";
  }
  o.diverged = r.completed() ? "" : batch.runs[k].name + " (" + r.message + ")";
}

// The table headers of metrics.csv and metrics.md.
// The table headers of metrics.csv and metrics.md; the per-state columns of metrics.md carry the
// first run's state names and units (plant.state_names, plant.state_units) when it has them.
void table_heads(const BatchFile& batch, const Problem& first, bool checked, std::ostringstream& csv,
                 std::ostringstream& md) {
  std::string extra_csv = checked ? ",step_max_change,step_converged" : "", per_state_md, limit_md, extra_sep;
  for (int i : batch.states) {
    const auto k = static_cast<std::size_t>(i);
    std::string label;
    if (k < first.state_names.size()) label = first.state_names[k];
    if (k < first.state_units.size() && !first.state_units[k].empty())
      label += (label.empty() ? "" : ", ") + first.state_units[k];
    extra_csv += ",max_abs_e_" + std::to_string(i + 1);
    per_state_md += " max abs e_" + std::to_string(i + 1) + (label.empty() ? "" : " (" + md_cell(label) + ")") + " |";
    extra_sep += "---|";
  }
  if (batch.limits) {
    extra_csv += ",limit_time_s";
    limit_md = " time on a limit (s) |";
    extra_sep += "---|";
  }
  if (batch.residual) {
    extra_csv += ",max_residual_tail,rms_residual_tail";
    limit_md += " max abs residual, tail | RMS residual, tail |";
    extra_sep += "---|---|";
  }
  if (batch.step_response)
    for (int i : batch.states) {
      const std::string k = std::to_string(i + 1);
      for (const char* f : {"step_overshoot_pct_", "step_rise_time_s_", "step_settling_time_s_", "step_peak_time_s_"})
        extra_csv.append(",").append(f).append(k);
      for (const char* f : {" overshoot % x_", " | rise (s) x_", " | settling (s) x_", " | peak (s) x_"})
        limit_md.append(f).append(k);
      limit_md += " |";
      extra_sep += "---|---|---|---|";
    }
  csv << "name,caption,law,modification,status,t_end_s,max_e,rms_e,max_e_last_half,max_u,tv_u,rigorous_e_bound,step_s"
      << extra_csv << "\n";
  md << "# " << (batch.name.empty() ? "batch" : batch.name) << " metrics\n\n";
  if (!batch.description.empty()) md << batch.description << "\n\n";
  const bool norms = batch.states.empty();
  if (checked)
    md << "Step check: each run again at h/2; a run is converged when no metric (the errors, max|u|, TV(u), the time "
          "on a limit) moves by more than run.step_tolerance (the largest relative change is shown). A run that is "
          "NOT CONVERGED is no result at its step.\n\n";
  md << "| run | caption | law | status | h (s) |" << (checked ? " step check |" : "") << per_state_md
     << (norms ? " max abs e | RMS e | max abs e, last half |" : "") << " max abs u | TV(u) | rigorous bound on e |"
     << limit_md << "\n|---|---|---|---|---|" << (checked ? "---|" : "") << (norms ? "---|---|---|" : "")
     << "---|---|---|" << extra_sep << "\n";
}

// What every rank must have read alike: each run's scenario with its overrides and data files.
Fingerprint batch_fingerprint(const BatchFile& batch, const std::vector<std::vector<std::string>>& overrides) {
  Fingerprint f;
  for (std::size_t k = 0; k < batch.runs.size(); ++k)
    f.add_toml("run '" + batch.runs[k].name + "'", read_text_file(batch.runs[k].scenario), batch.runs[k].scenario,
               overrides[k], true);
  f.add_program();
  return f;
}

}  // namespace

namespace {

// Every run's problem and overrides (the run's, then the command line's), with the truth from
// code attached; batch.states within every run.
void load_runs(const BatchFile& batch, const std::vector<std::string>& extra_overrides, std::vector<Problem>& problems,
               std::vector<std::vector<std::string>>& overrides) {
  for (const auto& run : batch.runs) {
    std::vector<std::string> o = run.overrides;
    o.insert(o.end(), extra_overrides.begin(), extra_overrides.end());
    problems.push_back(load_scenario(run.scenario, o));
    attach_dynamics(problems.back(), batch.dynamics);
    problems.back().run.check_residual = batch.residual;  // a residual the table shows is one its step check judges
    overrides.push_back(std::move(o));
  }
  for (std::size_t k = 0; k < problems.size(); ++k)
    for (int s : batch.states)
      if (s >= problems[k].n())
        throw InputError("batch.states: state " + std::to_string(s + 1) + " is beyond run '" + batch.runs[k].name +
                         "' (" + std::to_string(problems[k].n()) + " states)");
}

// The tables and every run's folder and files can be written: refused before the first run.
void check_outputs(const BatchFile& batch, const std::string& out_dir) {
  for (const char* f : {"metrics.csv", "metrics.md", "metadata.json"})
    check_output_file((fs::path(out_dir) / f).string());
  for (const BatchRun& run : batch.runs) {
    const fs::path dir = fs::path(out_dir) / run.name;
    check_output_subdir(dir.string());
    for (const char* f : {"trajectory.csv", "summary.json"}) check_output_file((dir / f).string());
  }
}

// One run's folder, whole or not at all; "" or why it could not be written.
std::string write_run_folder(const std::string& out_dir, const std::string& name, const RunOutputs& o) {
  try {
    const std::string dir = (fs::path(out_dir) / name).string();
    ensure_output_subdir(dir);
    AtomicFiles files;
    files.stage((fs::path(dir) / "trajectory.csv").string(), o.trajectory);
    files.stage((fs::path(dir) / "summary.json").string(), o.summary);
    files.commit();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// metrics.csv, metrics.md (with the actuator table when the runs have limits) and metadata.json.
void write_tables(const BatchFile& batch, const std::string& out_dir, const std::string& command_line, long count,
                  const std::string& csv, std::string md, const std::string& act_md) {
  nlohmann::ordered_json meta = {{"program", "dfmrac"},     {"version", kVersion}, {"git_commit", kGitCommit},
                                 {"command", command_line}, {"batch", batch.name}, {"runs", count}};
  AtomicFiles files;
  files.stage((fs::path(out_dir) / "metrics.csv").string(), csv);
  if (batch.limits)
    md +=
        "\n## Actuators\n\nPer channel: the position limits, the largest |command| u, the largest |deflection| (the "
        "position the plant sees, after the servo and the limits), and the time on a position or rate limit, where "
        "a one-sided surface (a limit at 0, a spoiler) held at its rest position 0 does not count.\n\n"
        "| run | channel | limits | max abs command | max abs deflection | time on a limit (s) |\n"
        "|---|---|---|---|---|---|\n" +
        act_md;
  files.stage((fs::path(out_dir) / "metrics.md").string(), md);
  files.stage((fs::path(out_dir) / "metadata.json").string(), meta.dump(2) + "\n");
  files.commit();
}

}  // namespace

BatchOutcome run_batch(const BatchFile& batch, const std::string& out_dir, int threads,
                       const std::vector<std::string>& extra_overrides, const std::string& command_line,
                       const Executor* executor) {
  const Executor& ex = executor ? *executor : local_executor();
  // Load and validate everything first: a typo anywhere stops the batch before it writes.
  std::vector<Problem> problems;
  std::vector<std::vector<std::string>> overrides;
  load_runs(batch, extra_overrides, problems, overrides);
  const bool checked = std::any_of(problems.begin(), problems.end(), [](const Problem& p) { return p.run.step_check; });
  const Executor::Item item = [&](long k) {
    if (interrupted()) return std::string();
    const auto i = static_cast<std::size_t>(k);
    RunOutputs o;
    try {
      const SimulationResult r = simulate(problems[i]);
      o.trajectory = trajectory_csv(problems[i], r);
      o.summary = summary_json(problems[i], r, batch.runs[i].scenario, overrides[i]);
      table_rows(batch, i, problems[i], r, checked, o);
    } catch (const std::exception& e) {  // never let an exception cross the OpenMP region
      o.error = e.what();
    }
    return o.pack();
  };
  if (threads > 0) omp_set_num_threads(threads);
  const long chunk = 2L * omp_get_max_threads();
  const Fingerprint fp = batch_fingerprint(batch, overrides);
  // Ctrl-C or SIGTERM while the items run stops them cleanly; at any other time it exits at once.
  const auto run_items = [&](long end, const Executor::Emit& emit) {
    const CooperativeStop cooperative;
    return ex.run(fp.json(), 0, end, chunk, item, emit);
  };
  if (!ex.writer()) {
    run_items(0, {});
    return {};
  }
  if (!batch.plot_script.empty()) check_plot_step(batch.plot_script);
  ensure_writable_dir(out_dir);
  const OutputLock lock(out_dir);
  check_outputs(batch, out_dir);

  BatchOutcome out;
  std::ostringstream csv, md, act_md;
  table_heads(batch, problems.front(), checked, csv, md);
  std::string first_error;
  // Each run's folder is written as its outputs arrive, in run order.
  const Executor::Emit emit = [&](long first, std::vector<std::string>& items) {
    for (std::size_t j = 0; j < items.size(); ++j) {
      const std::size_t k = static_cast<std::size_t>(first) + j;
      const RunOutputs o = RunOutputs::unpack(items[j]);
      const std::string error = o.error.empty() ? write_run_folder(out_dir, batch.runs[k].name, o) : o.error;
      if (!error.empty() && first_error.empty()) first_error = "run '" + batch.runs[k].name + "': " + error;
      csv << o.csv_row;
      md << o.md_row;
      act_md << o.act_md;
      if (o.diverged.empty())
        ++out.completed;
      else {
        ++out.diverged;
        out.diverged_names.push_back(o.diverged);
      }
    }
  };
  const long count = static_cast<long>(problems.size());
  const long done = run_items(count, emit);
  if (!first_error.empty()) throw IoError(first_error);
  if (done < count || interrupted())
    throw Interrupted("interrupted after " + std::to_string(done) + " of " + std::to_string(count) +
                      " runs; their folders are written, metrics.csv is not");
  write_tables(batch, out_dir, command_line, count, csv.str(), md.str(), act_md.str());

  if (!batch.plot_script.empty()) run_plot_step(batch.plot_script, out_dir);
  return out;
}

}  // namespace dfmrac
