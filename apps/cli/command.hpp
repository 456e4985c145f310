#pragma once
// One command of the dfmrac program: its CLI11 subcommand and what it runs. Each command lives in
// commands/<name>.cpp and adds itself with add_<name>(app); main.cpp parses the command line and
// runs the one chosen, mapping the library's exceptions to exit codes (docs/cli.md, "Exit codes").
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "dfmrac/executor.hpp"

namespace dfmrac::cli {

constexpr int kExitInternal = 1, kExitInput = 2, kExitIo = 3, kExitDiverged = 4, kExitInterrupted = 130;

/// What a command needs from the program around it.
struct Context {
  const Executor* executor = nullptr;  ///< the MPI executor, or null: this process's threads
  bool rank0 = true;                   ///< false on an MPI worker rank (which prints nothing)
  std::string command_line;            ///< argv joined, for the outputs' provenance
};

struct Command {
  CLI::App* app = nullptr;  ///< the subcommand
  bool spread = false;      ///< runs on every MPI rank (study, batch, margin, tune); else on rank 0 alone
  /// After parsing: "" or a one-line error about the options' combination (exit 2).
  std::function<std::string()> check = [] { return std::string(); };
  /// Runs the command and returns its exit code; throws the library's errors.
  std::function<int(const Context&)> run;
};

/// --threads: 1 to 1024.
inline const CLI::Range& thread_range() {
  static const CLI::Range range(1, 1024);
  return range;
}

Command add_simulate(CLI::App& app);
Command add_batch(CLI::App& app);
Command add_study(CLI::App& app);
Command add_margin(CLI::App& app);
Command add_tune(CLI::App& app);
Command add_plot(CLI::App& app);
Command add_check(CLI::App& app);
Command add_schema(CLI::App& app);
Command add_bounds(CLI::App& app);
Command add_loop(CLI::App& app);

}  // namespace dfmrac::cli
