// run_tune (tune.hpp): the output folder and its lock, the resume, the search, the refinement and
// the outputs, written whole at the end. The rooms it joins are in tune_*.cpp (tune_detail.hpp).
#include "dfmrac/tune.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/output/plot.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/version.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

using namespace tune_detail;

const char* stop_name(TuneStop stop) {
  switch (stop) {
    case TuneStop::kEvaluationBudget:
      return "evaluation budget";
    case TuneStop::kConverged:
      return "converged";
    case TuneStop::kTimeLimit:
      return "time limit";
    case TuneStop::kInterrupted:
      return "interrupted";
    case TuneStop::kError:
      return "error";
  }
  return "unknown";
}

namespace {

// Every output (and the plot step's folders and files) can be written: refused before the first
// evaluation, not after the search.
void check_outputs(const TuneSpec& spec, const fs::path& out) {
  for (const char* f : {"best.toml", "report.md", "history.csv", "metadata.json"})
    check_output_file((out / f).string());
  if (!spec.plot_script.empty()) {  // the plot step's folders and files, before the first evaluation
    check_output_file((out / "scenarios.csv").string());
    for (const char* name : {"start", "best"}) {
      check_output_subdir((out / name).string());
      for (std::size_t k = 0; k < spec.scenarios.size(); ++k)
        check_output_file((out / name / ("trajectory_" + std::to_string(k + 1) + ".csv")).string());
    }
  }
}

// Levenberg-Marquardt from the best point; its evaluations join `all`.
void refine_best(const TuneSpec& spec, Shared& shared, std::vector<Record>& all, TuneResult& res) {
  const RefineOutcome ref = refine(spec, shared, all[best_record(all)], all);
  res.refine_from = ref.from;
  res.refine_evaluations = static_cast<int>(ref.records.size());
  res.refine_report = ref.report;
  all.insert(all.end(), ref.records.begin(), ref.records.end());
  if (stop_now())
    res.stop = TuneStop::kInterrupted;
  else if (shared.elapsed() >= spec.time_limit_s)
    res.stop = TuneStop::kTimeLimit;
}

// metadata.json: the provenance, the counts, the stop and the history's checksum.
std::string metadata_json(const TuneSpec& spec, const TuneResult& res, const std::string& history,
                          const Fingerprint& fp) {
  nlohmann::ordered_json meta = {{"program", "dfmrac"},
                                 {"version", kVersion},
                                 {"git_commit", kGitCommit},
                                 {"tuning_file", spec.path},
                                 {"algorithm", spec.algorithm},
                                 {"seed", spec.seed},
                                 {"starts", spec.starts},
                                 {"evaluations", res.evaluations},
                                 {"refine_evaluations", res.refine_evaluations},
                                 {"stop", stop_name(res.stop)},
                                 {"history_fnv1a", hex64(fnv1a64(history))},
                                 {"fingerprint", nlohmann::ordered_json::parse(fp.json())}};
  return meta.dump(2) + "\n";
}

// The start and best responses of every scenario, for the plot step (start/trajectory_K.csv).
// The start and best runs of every scenario (start/, best/ trajectory_<k>.csv) and scenarios.csv,
// which a plot script or the default figure reads; returns what the default figure needs of them.
std::vector<FigureScenario> stage_plot_inputs(const TuneSpec& spec, const TuneResult& res, const fs::path& out,
                                              AtomicFiles& files) {
  files.stage((out / "scenarios.csv").string(), scenarios_csv(spec, res));
  std::vector<FigureScenario> figure(spec.scenarios.size());
  for (const auto& [name, x] : {std::pair{"start", res.start_x}, std::pair{"best", res.best_x}}) {
    ensure_output_subdir((out / name).string());
    const bool best = std::string(name) == "best";
    for (std::size_t k = 0; k < spec.scenarios.size(); ++k) {
      std::vector<std::string> o = spec.scenarios[k].overrides;
      const auto t = tune_overrides(spec, k, x);
      o.insert(o.end(), t.begin(), t.end());
      const Problem p = build_scenario(spec.scenarios[k], o);
      const SimulationResult r = simulate(p);
      files.stage((out / name / ("trajectory_" + std::to_string(k + 1) + ".csv")).string(), trajectory_csv(p, r));
      FigureScenario& f = figure[k];
      (best ? f.best_completed : f.start_completed) = r.completed();
      (best ? f.best_t_end : f.start_t_end) = r.t_end;
      if (!best) continue;
      f.label = fs::path(spec.scenarios[k].path).filename().string();
      f.states = figure_states(spec, p.n());
      add_figure_ranges(f, r);
    }
  }
  return figure;
}

// The default figure, OUT/tuning.png (tune_figure.cpp), from the staged runs; "" if not drawn.
std::string draw_default_figure(const std::vector<FigureScenario>& figure, const std::vector<Record>& all,
                                const fs::path& out) {
  double min_cost = INFINITY;
  for (const Record& r : all)
    if (std::isfinite(r.ev.cost)) min_cost = std::min(min_cost, r.ev.cost);
  int rows = 1;
  const std::string body = tuning_figure(figure, min_cost, rows);
  std::string png = (out / "tuning.png").string();
  draw_figure(body, rows, png, out.string());
  return png;
}

}  // namespace

TuneResult run_tune(const TuneSpec& spec, const std::string& out_dir, const TuneRunOptions& options) {
  const fs::path out(out_dir);
  const std::string hist_final = (out / "history.csv").string(), hist_partial = hist_final + ".partial";
  const std::string header = history_header(spec);
  const Executor& executor = options.executor ? *options.executor : local_executor();
  if (options.threads > 0) omp_set_num_threads(options.threads);
  const Fingerprint fp = tune_fingerprint(spec);
  if (!executor.writer()) {  // an MPI worker: computes what rank 0's requests hand it, writes nothing
    const CooperativeStop cooperative;
    Shared shared;
    shared.spec = &spec;
    shared.executor = &executor;
    shared.inputs = fp.json();
    shared.t0 = std::chrono::steady_clock::now();
    serve_tune(spec, shared);
    return {};
  }
  if (!spec.plot_script.empty()) check_plot_step(spec.plot_script);
  const bool default_figure = spec.plot_script.empty() && options.figure && gnuplot_on_path();
  ensure_writable_dir(out_dir);
  const OutputLock lock(out_dir);
  check_outputs(spec, out);
  if (default_figure) check_output_file((out / "tuning.png").string());

  // Resume: every evaluation already in the history is answered from it, so the deterministic
  // searches retrace their paths without simulating and then continue.
  const bool existed = fs::exists(fs::symlink_status(hist_partial));
  PartialStream hist(hist_partial, options.resume);
  ReplayCache cache;
  try {
    if (options.resume) cache = replay_cache(spec, hist.previous(), hist_partial, out, fp, header);
  } catch (...) {
    if (!existed) hist.remove();  // a refused resume leaves nothing new behind
    throw;
  }
  hist.truncate(0);
  hist.write(stream_head(fp) + header);

  g_write_failed = false;
  const CooperativeStop cooperative;
  Shared shared;
  shared.spec = &spec;
  shared.hist = &hist;
  shared.executor = &executor;
  shared.inputs = fp.json();
  shared.t0 = std::chrono::steady_clock::now();
  shared.progress = options.progress;
  TuneResult res;

  SearchOutcome search = run_search(spec, shared, cache);
  std::vector<Record>& all = search.records;
  res.stop = search.stop;

  // Levenberg-Marquardt from the best point.
  if (spec.refine.enabled && !stop_now() && res.stop != TuneStop::kTimeLimit) refine_best(spec, shared, all, res);
  if (!shared.write_error.empty()) throw IoError(shared.write_error);

  res.evaluations = static_cast<int>(all.size());
  res.cached = search.cached;
  const std::size_t b = best_record(all);
  res.best = all[b].ev;
  res.best_x = all[b].x;
  res.start = all[0].ev;
  res.start_x = all[0].x;
  std::string history = header;
  for (std::size_t i = 0; i < all.size(); ++i)
    history += history_row(spec, static_cast<int>(i + 1), all[i].start, all[i].u, all[i].x, all[i].ev);

  AtomicFiles files;
  files.stage((out / "best.toml").string(), best_toml(spec, res, out));
  files.stage((out / "report.md").string(), report(spec, res));
  files.stage(hist_final, history);
  files.stage((out / "metadata.json").string(), metadata_json(spec, res, history, fp));
  std::vector<FigureScenario> figure;
  if (!spec.plot_script.empty() || default_figure) figure = stage_plot_inputs(spec, res, out, files);
  files.commit();
  hist.remove();
  if (!spec.plot_script.empty()) run_plot_step(spec.plot_script, out_dir);
  if (default_figure) res.figure = draw_default_figure(figure, all, out);
  return res;
}

}  // namespace dfmrac
