#pragma once
// A batch study: a list of runs (a scenario file plus --set overrides each), simulated in
// parallel with OpenMP, each written to OUT/<name>/, with a metrics table for all of them
// (metrics.csv, metrics.md) and an optional gnuplot script run afterwards.
//
//   [batch]  name, description, plot = "script.gp" (relative to the batch file; run as
//            gnuplot -e "dir='OUT'" script), states = [i, ...] (1-based: also tabulate max|e_i|),
//            limits = true (also tabulate the time on an actuator limit, and per channel the
//            command and deflection peaks and the limit time)
//   [[run]]  name (required, [A-Za-z0-9_-]), scenario (required, relative to the batch file),
//            set = ["key=value", ...], caption
//
// Every scenario is loaded and validated before anything runs or is written.
#include <memory>
#include <string>
#include <vector>

#include "dfmrac/dynamics.hpp"
#include "dfmrac/executor.hpp"

namespace dfmrac {

struct BatchRun {
  std::string name, scenario, caption;
  std::vector<std::string> overrides;
};

struct BatchFile {
  std::string name, description, plot_script;  ///< plot_script resolved to a path, or empty
  std::vector<int> states;                     ///< 0-based states whose max|e_i| is tabulated
  bool limits = false;
  /// Also tabulate the residual |Delta - W_hat' sigma| over the tail (its max and RMS): how much of the
  /// matched uncertainty the adaptive term leaves, defined also when Delta is outside the basis.
  bool residual = false;
  /// Also tabulate the step-response figures of merit of the listed states (simulator.hpp).
  bool step_response = false;
  /// A truth from code for every run (C++ users; attach_dynamics, scenario.hpp); null: none. Not in
  /// the batch's fingerprint.
  std::shared_ptr<const Dynamics> dynamics;
  std::vector<BatchRun> runs;  ///< scenario paths resolved
};

BatchFile load_batch(const std::string& path);

struct BatchOutcome {
  int completed = 0, diverged = 0;
  std::vector<std::string> diverged_names;
};

/// Runs every run (OpenMP over runs; `threads` <= 0 keeps the default) and writes the results.
/// Extra overrides are applied to every run after its own. `executor` (executor.hpp) says where
/// the runs are computed; null: this process.
BatchOutcome run_batch(const BatchFile& batch, const std::string& out_dir, int threads,
                       const std::vector<std::string>& extra_overrides, const std::string& command_line,
                       const Executor* executor = nullptr);

}  // namespace dfmrac
