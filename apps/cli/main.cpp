// dfmrac: the command-line front end. Thin: parse arguments, call the library, map outcomes
// to exit codes (see docs/cli.md, "Exit codes"):
//   0 success, 1 internal error, 2 bad input, 3 output could not be written, 4 diverged run,
//   130 interrupted (Ctrl-C / SIGTERM; a study or tuning run resumes with --resume).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/batch.hpp"
#include "dfmrac/config/input_files.hpp"
#include "dfmrac/config/schema.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/output/plot.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/version.hpp"
#include "dfmrac/workflows/check.hpp"
#ifdef DFMRAC_HAVE_MPI
#include "mpi_executor.hpp"
#endif

namespace {

constexpr int kExitInternal = 1, kExitInput = 2, kExitIo = 3, kExitDiverged = 4, kExitInterrupted = 130;

std::string joined_command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

int cmd_simulate(const std::string& scenario, const std::vector<std::string>& sets, const std::string& out) {
  const dfmrac::Problem p = dfmrac::load_scenario(scenario, sets);
  dfmrac::ensure_writable_dir(out);
  const dfmrac::OutputLock lock(out);  // a second run on the same folder fails now, not after its work
  for (const char* f : {"trajectory.csv", "summary.json"}) dfmrac::check_output_file(out + "/" + f);
  const dfmrac::SimulationResult res = dfmrac::simulate(p);
  dfmrac::write_simulation(out, p, res, scenario, sets);
  const auto& m = res.metrics;
  char last_half[32] = "not reached";
  if (!std::isnan(m.max_e_last_half)) std::snprintf(last_half, sizeof last_half, "%.4g", m.max_e_last_half);
  std::printf("%s: %s, %ld steps to t = %.6g s; max|e| = %.4g, RMS e = %.4g, max|e| last half = %s, max|u| = %.4g\n",
              p.name.empty() ? scenario.c_str() : p.name.c_str(), dfmrac::SimulationResult::status_name(res.status),
              res.steps, res.t_end, m.max_e, m.rms_e, last_half, m.max_u);
  if (res.step_check) std::printf("step check: %s\n", res.step_check->summary().c_str());
  std::printf("wrote %s/trajectory.csv and %s/summary.json\n", out.c_str(), out.c_str());
  if (!res.completed()) {
    std::fprintf(stderr, "dfmrac: %s\n", res.message.c_str());
    return kExitDiverged;
  }
  return 0;
}

int cmd_batch(const std::string& file, const std::vector<std::string>& sets, const std::string& out, int threads,
              const std::string& command_line, const dfmrac::Executor* executor) {
  const dfmrac::BatchFile b = dfmrac::load_batch(file);
  const dfmrac::BatchOutcome o = dfmrac::run_batch(b, out, threads, sets, command_line, executor);
  std::printf("%s: %d runs completed, %d diverged; wrote %s/ (metrics.csv, metrics.md, one folder per run%s)\n",
              b.name.c_str(), o.completed, o.diverged, out.c_str(), b.plot_script.empty() ? "" : ", plots");
  for (const auto& d : o.diverged_names) std::printf("  diverged: %s\n", d.c_str());
  return 0;  // a diverged run inside a study is a finding, reported in the table
}

struct BoundsArgs {
  dfmrac::BoundsQuery query;  // given_point and given_r_star are set from the options' counts
  bool json = false;
};

int cmd_bounds(const std::string& scenario, const std::vector<std::string>& sets, const BoundsArgs& a) {
  const dfmrac::BoundsAnalysis r = dfmrac::bounds_analysis(dfmrac::load_scenario(scenario, sets), scenario, a.query);
  std::fputs((a.json ? r.json : r.text).c_str(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef DFMRAC_HAVE_MPI
  // Under mpirun or srun (docs/cluster.md): every rank runs the command; only rank 0 prints.
  dfmrac::cli::MpiExecutor mpi(argc, argv);
  const bool rank0 = mpi.rank() == 0;
  if (!rank0 && (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr))) return kExitIo;
  const dfmrac::Executor* executor = &mpi;
#else
  const bool rank0 = true;
  const dfmrac::Executor* executor = nullptr;
#endif
  CLI::App app{"dfmrac: derivative-free model reference adaptive control toolkit (Yucelen & Calise 2011)"};
  app.set_version_flag("-V,--version", std::string("dfmrac ") + dfmrac::kVersion + " (" + dfmrac::kGitCommit + ")");
  app.require_subcommand(1);
  const CLI::Range kThreads(1, 1024);

  std::string scenario, out = "out", batch_file;
  std::vector<std::string> sets;
  int threads = 0;

  CLI::App* sim = app.add_subcommand("simulate", "Run one scenario; write DIR/trajectory.csv and DIR/summary.json");
  sim->add_option("scenario", scenario, "Scenario file (TOML)")->required();
  sim->add_option("--set", sets, "Override a scenario key, e.g. --set law.dfmrac.gamma2=300 (repeatable)");
  sim->add_option("--out", out, "Output folder (created if missing)")->capture_default_str();
  bool step_check = false;
  sim->add_flag("--step-check", step_check,
                "Also run at half the step and report each metric's change (run.step_check)");

  CLI::App* bat = app.add_subcommand("batch", "Run a batch study of scenarios in parallel and tabulate the metrics");
  bat->add_option("file", batch_file, "Batch file (TOML)")->required();
  bat->add_option("--set", sets, "Override a key in every run's scenario (repeatable)");
  bat->add_option("--out", out, "Output folder (created if missing)")->capture_default_str();
  bat->add_option("--threads", threads, "OpenMP threads, 1..1024 (default: OMP_NUM_THREADS or all cores)")
      ->check(kThreads);
  bat->add_flag("--step-check", step_check, "Check every run at half the step (run.step_check)");

  std::string study_file, study_out;
  dfmrac::StudyRunOptions sopt;
  CLI::App* stu = app.add_subcommand("study", "Evaluate a sweep study over a grid, in parallel, streamed to CSV");
  stu->add_option("file", study_file, "Study file (TOML)")->required();
  stu->add_option("--out", study_out, "CSV to write (default: out/<study name>.csv)");
  stu->add_option("--threads", sopt.threads, "OpenMP threads, 1..1024 (default: OMP_NUM_THREADS or all cores)")
      ->check(kThreads);
  stu->add_flag("--resume", sopt.resume, "Continue an interrupted run from its .partial file");
  bool no_progress = false;
  stu->add_flag("--no-progress", no_progress, "Do not print progress on stderr");

  std::string margin_file;
  CLI::App* mar = app.add_subcommand("margin", "Delay margins by simulation (bisection per channel), in parallel");
  mar->add_option("file", margin_file, "Margin study file (TOML)")->required();
  mar->add_option("--out", out, "Output folder (margins.csv, margins.md)")->capture_default_str();
  mar->add_option("--threads", threads, "OpenMP threads, 1..1024")->check(kThreads);

  std::string tune_file;
  dfmrac::TuneRunOptions topt;
  CLI::App* tun = app.add_subcommand("tune", "Search gains with NLopt against the simulated tracking cost");
  tun->add_option("file", tune_file, "Tuning file (TOML)")->required();
  tun->add_option("--out", out, "Output folder (best.toml, history.csv, report.md, plots)")->capture_default_str();
  tun->add_option("--threads", topt.threads, "OpenMP threads (inside each cost evaluation), 1..1024")->check(kThreads);
  tun->add_option("--set", sets, "Override a key of the tuning file, e.g. --set tune.evaluations=300 (repeatable)");
  tun->add_flag("--resume", topt.resume, "Replay OUT/history.csv(.partial) and continue");
  tun->add_flag("--no-progress", no_progress, "Do not print progress on stderr");

  std::vector<std::string> plot_runs;
  std::string plot_out;
  CLI::App* plt = app.add_subcommand("plot", "Draw x with x_m, e, u and W_hat of one or several run folders (gnuplot)");
  plt->add_option("runs", plot_runs, "Run folders written by simulate or batch (at most 8)")->required();
  plt->add_option("--out", plot_out, "Figure to write: .png, .svg or .pdf (default: RUN/plot.png for one run)");

  std::string check_path;
  CLI::App* chk =
      app.add_subcommand("check", "Validate a scenario, study, tuning, batch or margin file without running it");
  chk->add_option("file", check_path, "Any input file (TOML); its kind is found from its tables")->required();
  chk->add_option("--set", sets, "Override a scenario key (a scenario, or every run of a batch; repeatable)");

  std::string schema_file;
  CLI::App* sch = app.add_subcommand("schema", "Print every key of every input file kind (the text of docs/schema.md)");
  sch->add_option("kind", schema_file, "Only this kind: scenario, study, tune, batch or margin");

  BoundsArgs bargs;
  CLI::App* bnd = app.add_subcommand(
      "bounds", "Theorem 1 / Corollary 1-2 bounds (Theorem 4 with the input law) of a DF-MRAC scenario");
  bnd->add_option("scenario", scenario, "Scenario file (TOML)")->required();
  bnd->add_option("--set", sets, "Override a scenario key (repeatable)");
  CLI::Option* opt_gamma1 = bnd->add_option(
      "--gamma1", bargs.query.gamma1, "Analysis parameter gamma1 in (lambda_max(omega1'omega1), 1); default: argmin r");
  CLI::Option* opt_alpha = bnd->add_option("--alpha", bargs.query.alpha, "Analysis parameter alpha in (1, 1/gamma1)");
  CLI::Option* opt_r_star =
      bnd->add_option("--r-star", bargs.query.r_star, "Radius of the largest ball in D_q, for the Remark 5 conditions");
  bnd->add_flag("--json", bargs.json, "Print JSON instead of the table");

  dfmrac::install_interrupt_handlers();
  // The command line parsed; an error is kept (not returned at once) so that under MPI every rank
  // first learns whether every other one parsed its command line and runs the same command.
  int parse_code = 0;
  std::string parse_error;
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      parse_code = kExitInput;
      parse_error = "unknown command '" + dfmrac::one_line(argv[1]) + "' (allowed: " + names + ")";
    }
  }
  if (parse_code == 0) try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == 0) return app.exit(e);  // --version
      parse_code = kExitInput;
      parse_error = dfmrac::one_line(e.what()) + " (see dfmrac --help)";
    }
  if (parse_code == 0 && opt_gamma1->count() != opt_alpha->count()) {
    parse_code = kExitInput;
    parse_error = "--gamma1 and --alpha: give both or neither";
  }
#ifdef DFMRAC_HAVE_MPI
  // The command must be the same on every rank; its inputs are compared later, by fingerprint.
  parse_error = mpi.agree(argc > 1 ? argv[1] : "", parse_code, parse_error);
#endif
  if (parse_code != 0) {
    if (rank0) std::fprintf(stderr, "dfmrac: %s\n", parse_error.c_str());
    return parse_code;
  }

  sopt.progress = topt.progress = !no_progress;
  if (step_check) sets.push_back("run.step_check=true");
  bargs.query.given_point = opt_gamma1->count() > 0;
  bargs.query.given_r_star = opt_r_star->count() > 0;
  sopt.executor = topt.executor = executor;
  // Only study, batch, margin and tune are spread over MPI ranks; any other command runs on rank 0 alone.
  const bool spread = *stu || *bat || *mar || *tun;
  if (!rank0 && !spread) return 0;
#ifdef DFMRAC_HAVE_MPI
  if (spread) mpi.distribute();
#endif
  // An error is printed by rank 0; a worker rank hands its error to rank 0, which reports it.
  auto report = [&](int code, const std::string& message) {
#ifdef DFMRAC_HAVE_MPI
    if (!rank0) {
      mpi.fail(code, message);
      return 0;
    }
#endif
    std::fprintf(stderr, "dfmrac: %s\n", message.c_str());
    return code;
  };
  const dfmrac::InputScope inputs;  // no output of this run replaces a file it reads
  try {
    if (*sim) return cmd_simulate(scenario, sets, out);
    if (*plt) {
      if (plot_out.empty() && plot_runs.size() > 1)
        throw dfmrac::InputError("plot: several runs: name the figure with --out");
      const std::string figure = plot_out.empty() ? plot_runs[0] + "/plot.png" : plot_out;
      dfmrac::plot_runs(plot_runs, figure);
      std::printf("wrote %s (%zu run%s)\n", figure.c_str(), plot_runs.size(), plot_runs.size() == 1 ? "" : "s");
      return 0;
    }
    if (*chk) {
      const dfmrac::CheckReport r = dfmrac::check_file(check_path, sets);
      std::printf("%s: a valid %s file: %s\n", check_path.c_str(), r.kind.c_str(), r.summary.c_str());
      return 0;
    }
    if (*sch) {
      std::fputs(dfmrac::schema_markdown(schema_file).c_str(), stdout);
      return 0;
    }
    if (*bnd) return cmd_bounds(scenario, sets, bargs);
    if (*tun) {
      const dfmrac::TuneSpec ts = dfmrac::load_tune(tune_file, sets);
      const dfmrac::TuneResult r = dfmrac::run_tune(ts, out, topt);
      if (!rank0) return 0;
      std::printf(
          "%s: %d evaluations (%d replayed), stopped on %s; cost %.6g -> %.6g; wrote %s/best.toml, history.csv, "
          "report.md\n",
          ts.name.c_str(), r.evaluations, r.cached, dfmrac::stop_name(r.stop), r.start.cost, r.best.cost, out.c_str());
      if (r.stop == dfmrac::TuneStop::kInterrupted) {
        std::fprintf(stderr,
                     "dfmrac: interrupted after %d evaluations; the best so far is written, and --resume continues\n",
                     r.evaluations);
        return kExitInterrupted;
      }
      return 0;
    }
    if (*mar) {
      const dfmrac::MarginStudy ms = dfmrac::load_margin_study(margin_file);
      dfmrac::run_margin_study(ms, out, threads, executor);
      std::printf("%s: %zu runs x %zu channels; wrote %s/margins.csv and margins.md\n", ms.name.c_str(), ms.runs.size(),
                  ms.channels.size(), out.c_str());
      return 0;
    }
    if (*stu) {
      const dfmrac::StudySpec spec = dfmrac::load_study(study_file);
      const std::string out_csv = study_out.empty() ? "out/" + spec.name + ".csv" : study_out;
      const long n = dfmrac::run_study(spec, out_csv, sopt);
      std::printf("%s: %ld of %ld points evaluated; wrote %s\n", spec.name.c_str(), n, spec.points(), out_csv.c_str());
      return 0;
    }
    if (*bat) return cmd_batch(batch_file, sets, out, threads, joined_command_line(argc, argv), executor);
  } catch (const dfmrac::Interrupted& e) {
    return report(kExitInterrupted, e.what());
  } catch (const dfmrac::InputError& e) {
    return report(kExitInput, e.what());
  } catch (const dfmrac::IoError& e) {
    return report(kExitIo, e.what());
  } catch (const std::exception& e) {
    return report(kExitInternal, std::string("internal error: ") + dfmrac::one_line(e.what()));
  }
  return kExitInternal;
}
