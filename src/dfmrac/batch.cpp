#include "dfmrac/batch.hpp"

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/toml_reader.hpp"
#include "dfmrac/version.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

BatchFile load_batch(const std::string& path) {
  const toml::table root = detail::parse_toml(read_text_file(path), path);
  const fs::path base = fs::path(path).parent_path();
  BatchFile b;
  try {
    detail::TableReader top(root, "", {"batch", "run"});
    if (const toml::table* t = top.table("batch")) {
      detail::TableReader r(*t, "batch", {"name", "description", "plot", "states", "limits"});
      b.name = r.string("name", "");
      b.limits = r.boolean("limits", false);
      b.states = r.indices("states", 1L << 20, "state index");  // each run's size is checked at load
      b.description = r.string("description", "");
      const std::string plot = r.string("plot", "");
      if (!plot.empty()) b.plot_script = (base / plot).string();
    }
    const toml::node* runs = root.get("run");
    if (!runs || !runs->is_array() || runs->as_array()->empty())
      throw InputError("missing [[run]] entries: need at least one run");
    const toml::array& arr = *runs->as_array();
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string key = "run[" + std::to_string(i) + "]";
      if (!arr[i].is_table()) throw InputError(key + ": need a table");
      detail::TableReader r(*arr[i].as_table(), key, {"name", "scenario", "set", "caption"});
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

BatchOutcome run_batch(const BatchFile& batch, const std::string& out_dir, int threads,
                       const std::vector<std::string>& extra_overrides, const std::string& command_line) {
  // Load and validate everything first: a typo anywhere stops the batch before it writes.
  std::vector<Problem> problems;
  std::vector<std::vector<std::string>> overrides;
  for (const auto& run : batch.runs) {
    std::vector<std::string> o = run.overrides;
    o.insert(o.end(), extra_overrides.begin(), extra_overrides.end());
    problems.push_back(load_scenario(run.scenario, o));
    overrides.push_back(std::move(o));
  }
  for (std::size_t k = 0; k < problems.size(); ++k)
    for (int s : batch.states)
      if (s >= problems[k].n())
        throw InputError("batch.states: state " + std::to_string(s + 1) + " is beyond run '" + batch.runs[k].name + "' (" +
                         std::to_string(problems[k].n()) + " states)");
  if (!batch.plot_script.empty()) check_plot_step(batch.plot_script);
  ensure_writable_dir(out_dir);
  const OutputLock lock(out_dir);
  for (const char* f : {"metrics.csv", "metrics.md", "metadata.json"}) check_output_file((fs::path(out_dir) / f).string());

  const int count = static_cast<int>(problems.size());
  std::vector<SimulationResult> results(static_cast<std::size_t>(count));
  std::vector<std::string> errors(static_cast<std::size_t>(count));
  if (threads > 0) omp_set_num_threads(threads);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    try {
      results[k] = simulate(problems[k]);
      write_simulation((fs::path(out_dir) / batch.runs[k].name).string(), problems[k], results[k],
                       batch.runs[k].scenario, overrides[k]);
    } catch (const std::exception& e) {  // never let an exception cross the OpenMP region
      errors[k] = e.what();
    }
  }
  for (int i = 0; i < count; ++i)
    if (!errors[static_cast<std::size_t>(i)].empty())
      throw IoError("run '" + batch.runs[static_cast<std::size_t>(i)].name + "': " + errors[static_cast<std::size_t>(i)]);

  BatchOutcome out;
  std::ostringstream csv, md;
  std::string extra_csv, extra_md, extra_sep;
  for (int i : batch.states) {
    extra_csv += ",max_abs_e_" + std::to_string(i + 1);
    extra_md += " max abs e_" + std::to_string(i + 1) + " |";
    extra_sep += "---|";
  }
  if (batch.limits) {
    extra_csv += ",limit_time_s";
    extra_md += " time on a limit (s) |";
    extra_sep += "---|";
  }
  csv << "name,caption,law,modification,status,t_end_s,max_e,rms_e,max_e_last_half,max_u,tv_u,rigorous_e_bound"
      << extra_csv << "\n";
  md << "# " << (batch.name.empty() ? "batch" : batch.name) << " metrics\n\n";
  if (!batch.description.empty()) md << batch.description << "\n\n";
  md << "| run | figure | law | status | max abs e | RMS e | max abs e, last half | max abs u | TV(u) | rigorous bound on e |"
     << extra_md << "\n|---|---|---|---|---|---|---|---|---|---|" << extra_sep << "\n";
  for (int i = 0; i < count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Problem& p = problems[k];
    const SimulationResult& r = results[k];
    const BoundReport br = bound_report(p);
    std::string law = LawOptions::kind_name(p.law.kind);
    if (p.law.modification != LawOptions::Modification::kNone)
      law += std::string("+") + LawOptions::modification_name(p.law.modification);
    if (p.law.input_law) law += "+input";
    const std::string bound = br.applicable ? fmt(br.rigorous_e_bound) : "";
    csv << csv_field(batch.runs[k].name) << ',' << csv_field(batch.runs[k].caption) << ','   << LawOptions::kind_name(p.law.kind) << ','
        << LawOptions::modification_name(p.law.modification) << ',' << SimulationResult::status_name(r.status) << ','
        << fmt(r.t_end) << ',' << fmt(r.metrics.max_e) << ',' << fmt(r.metrics.rms_e) << ','
        << fmt(r.metrics.max_e_last_half) << ',' << fmt(r.metrics.max_u) << ',' << fmt(r.metrics.tv_u) << ',' << bound;
    std::string extra;
    for (int s : batch.states) {
      csv << ',' << fmt(r.metrics.max_abs_e(s));
      extra += " " + fmt(r.metrics.max_abs_e(s)) + " |";
    }
    if (batch.limits) {
      csv << ',' << fmt(r.metrics.limit_time_s);
      extra += " " + fmt(r.metrics.limit_time_s) + " |";
    }
    csv << '\n';
    md << "| " << md_cell(batch.runs[k].name) << " | " << md_cell(batch.runs[k].caption) << " | " << law << " | "
       << SimulationResult::status_name(r.status) << " | " << fmt(r.metrics.max_e) << " | " << fmt(r.metrics.rms_e)
       << " | " << fmt(r.metrics.max_e_last_half) << " | " << fmt(r.metrics.max_u) << " | " << fmt(r.metrics.tv_u)
       << " | " << bound << " |" << extra << "\n";
    if (r.completed()) {
      ++out.completed;
    } else {
      ++out.diverged;
      out.diverged_names.push_back(batch.runs[k].name + " (" + r.message + ")");
    }
  }
  nlohmann::ordered_json meta = {{"program", "dfmrac"},
                                 {"version", kVersion},
                                 {"git_commit", kGitCommit},
                                 {"command", command_line},
                                 {"batch", batch.name},
                                 {"runs", count}};
  AtomicFiles files;
  files.stage((fs::path(out_dir) / "metrics.csv").string(), csv.str());
  files.stage((fs::path(out_dir) / "metrics.md").string(), md.str());
  files.stage((fs::path(out_dir) / "metadata.json").string(), meta.dump(2) + "\n");
  files.commit();

  if (!batch.plot_script.empty()) run_plot_step(batch.plot_script, out_dir);
  return out;
}

}  // namespace dfmrac
