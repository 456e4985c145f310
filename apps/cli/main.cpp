// dfmrac: the command-line front end. Thin: each command (commands/<name>.cpp) parses its options
// and calls the library; this file parses the command line, agrees on it across MPI ranks, runs the
// chosen command and maps outcomes to exit codes (docs/cli.md, "Exit codes"):
//   0 success, 1 internal error, 2 bad input, 3 output could not be written, 4 diverged run,
//   130 interrupted (Ctrl-C / SIGTERM; a study or tuning run resumes with --resume).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "command.hpp"
#include "dfmrac/config/input_files.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/version.hpp"
#ifdef DFMRAC_HAVE_MPI
#include "mpi_executor.hpp"
#endif

namespace {

using namespace dfmrac::cli;

std::string joined_command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

// "" if argv[1] is an option or a known command, else the one-line error naming the commands.
std::string unknown_command(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return "";
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_name() == argv[1]) return "";
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  return "unknown command '" + dfmrac::one_line(argv[1]) + "' (allowed: " + names + ")";
}

// Runs `command`, mapping the library's exceptions to exit codes through `report`.
template <class Report>
int run_command(const Command& command, const Context& ctx, Report report) {
  const dfmrac::InputScope inputs;  // no output of this run replaces a file it reads
  try {
    return command.run(ctx);
  } catch (const dfmrac::Interrupted& e) {
    return report(kExitInterrupted, e.what());
  } catch (const dfmrac::InputError& e) {
    return report(kExitInput, e.what());
  } catch (const dfmrac::IoError& e) {
    return report(kExitIo, e.what());
  } catch (const std::exception& e) {
    return report(kExitInternal, std::string("internal error: ") + dfmrac::one_line(e.what()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  Context ctx;
#ifdef DFMRAC_HAVE_MPI
  // Under mpirun or srun (docs/cluster.md): every rank runs the command; only rank 0 prints.
  MpiExecutor mpi(argc, argv);
  ctx.rank0 = mpi.rank() == 0;
  if (!ctx.rank0 && (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr)))
    return kExitIo;
  ctx.executor = &mpi;
#endif
  ctx.command_line = joined_command_line(argc, argv);
  CLI::App app{"dfmrac: derivative-free model reference adaptive control toolkit (Yucelen & Calise 2011)"};
  app.set_version_flag("-V,--version", std::string("dfmrac ") + dfmrac::kVersion + " (" + dfmrac::kGitCommit + ")");
  app.require_subcommand(1);
  const std::vector<Command> commands = {add_simulate(app), add_batch(app), add_study(app), add_margin(app),
                                         add_tune(app),     add_plot(app),  add_check(app), add_schema(app),
                                         add_bounds(app),   add_loop(app)};

  dfmrac::install_interrupt_handlers();
  // The command line parsed; an error is kept (not returned at once) so that under MPI every rank
  // first learns whether every other one parsed its command line and runs the same command.
  std::string parse_error = unknown_command(app, argc, argv);
  if (parse_error.empty()) try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == 0) return app.exit(e);  // --version
      parse_error = dfmrac::one_line(e.what()) + " (see dfmrac --help)";
    }
  const Command* chosen = nullptr;
  for (const Command& c : commands)
    if (*c.app) chosen = &c;
  if (parse_error.empty() && chosen) parse_error = chosen->check();
  int parse_code = parse_error.empty() ? 0 : kExitInput;
#ifdef DFMRAC_HAVE_MPI
  // The command must be the same on every rank; its inputs are compared later, by fingerprint.
  parse_error = mpi.agree(argc > 1 ? argv[1] : "", parse_code, parse_error);
#endif
  if (parse_code != 0 || !chosen) {
    if (ctx.rank0) std::fprintf(stderr, "dfmrac: %s\n", parse_error.c_str());
    return parse_code != 0 ? parse_code : kExitInternal;
  }
  // Only study, batch, margin and tune are spread over MPI ranks; any other command runs on rank 0 alone.
  if (!ctx.rank0 && !chosen->spread) return 0;
#ifdef DFMRAC_HAVE_MPI
  if (chosen->spread) mpi.distribute();
#endif
  // An error is printed by rank 0; a worker rank hands its error to rank 0, which reports it.
  auto report = [&](int code, const std::string& message) {
#ifdef DFMRAC_HAVE_MPI
    if (!ctx.rank0) {
      mpi.fail(code, message);
      return 0;
    }
#endif
    std::fprintf(stderr, "dfmrac: %s\n", message.c_str());
    return code;
  };
  return run_command(*chosen, ctx, report);
}
