#pragma once
// Sweep studies as data: a grid over design and analysis parameters, evaluated point by point
// through one pure function (a point in, a row out), in parallel with OpenMP, streamed to CSV in
// grid order (so 1 and 2 threads give the same bytes), resumable after an interruption.
//
//   [study]   name, description,
//             kind = "bounds"      closed-form bounds of bounds.hpp at every point
//                  | "simulation"  simulate every point, with optional weight families
//             scenario (the base design; relative to the study file), set = ["key=value", ...],
//             outputs = [...] (default: all of the kind's outputs),
//             weights = [{kind = ...}, ...] (simulation: a family of W(t) signals simulated at every
//             point; the tail outputs are the family's worst)
//   [[axis]]  name, and either values = [...] or from, to, count, scale = "linear" | "log"
//   [worst_case] (simulation only) segments, evaluations: also search, with NLopt (DIRECT-L then
//             BOBYQA), the piecewise-constant W(t) with |w| <= w* that maximises max_e_tail;
//             switches, starts, switch_evaluations: and the bang-bang W(t) = +-w* with that many
//             switching times (BOBYQA, multi-start); gradient_segments, gradient_evaluations: and
//             the piecewise-constant W(t) on that many pieces by gradient ascent (MMA with the
//             adjoint gradient, from the greedy drive_error policy; the scalar row only)
//   [fit]     (simulation only) window_s: fit |e(t)| ~ k e^{-c t} + e_inf to the windowed peaks of
//             |e| with Ceres and report c as fit_rate
//   [sampling] method, count, seed, at_most = {output = threshold, ...}, with [[variable]] name,
//             distribution, ...:
//             instead of [[axis]], `count` samples of the variables (sampling.hpp); the rows carry
//             the sample index and values, and OUT.stats.csv, OUT.probabilities.csv summarise them
//
// Axes of a bounds study: gamma1, alpha, alpha_frac (alpha = 1 + f (1/gamma1 - 1), f in (0, 1)),
// mu (alpha = 1/gamma1 - mu), gamma2, tau_s, omega1 (Omega1 = omega1 I), lambda_min_q (Q scaled
// so that lambda_min(Q) = value; P scales with it), w_star. Axes of a simulation study: any
// scenario key (law.dfmrac.gamma2, ...), with the shorthands gamma2, tau_s, omega1.
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dfmrac/bounds.hpp"
#include "dfmrac/executor.hpp"
#include "dfmrac/sampling.hpp"
#include "dfmrac/scenario.hpp"

namespace dfmrac {

struct StudyAxis {
  std::string name;
  std::vector<double> values;
};

struct StudySpec {
  static constexpr long kMaxPoints = 1000000000;  ///< at most 1e9 grid points
  std::string name, description, kind, scenario_path, scenario_text;
  std::shared_ptr<const ParsedScenario> scenario;  ///< scenario_text parsed once (load_study)
  std::string path, text;                          ///< the study file and its text (for the resume fingerprint)
  std::vector<std::string> overrides;
  std::vector<StudyAxis> axes;  ///< a grid's axes, or a sampled study's variables (one value per sample)
  std::shared_ptr<const SamplingDesign> sampling;       ///< null for a grid
  std::vector<std::pair<std::string, double>> at_most;  ///< sampling.at_most: pass/fail thresholds on outputs
  std::vector<std::string> outputs;
  std::vector<int> output_index;     ///< bounds: position of each output in the evaluator's list
  std::vector<std::string> weights;  ///< simulation: TOML inline tables for uncertainty.signal
  int worst_segments = 0, worst_evaluations = 0;
  int worst_switches = 0, worst_starts = 0, worst_switch_evaluations = 0;
  int worst_gradient_segments = 0, worst_gradient_evaluations = 0;
  double fit_window_s = 0.0;
  // Derived when loading a bounds study: the base design of the scenario.
  BoundsDesign base;
  double base_w_star = 0.0, constant_weight_norm = -1.0;  ///< ||W0 w|| for a constant W, else < 0

  long points() const;
  /// Axis values of point `index` (a grid's first axis slowest; a sampled study's sample `index`).
  std::vector<double> point(long index) const;
  std::vector<std::string> header() const;
};

/// `scenario_overrides` ("key=value", as `study --set`) apply to the scenario after the study's own
/// study.set, and are part of the study (its fingerprint, its rows, a resume).
StudySpec load_study(const std::string& path, const std::vector<std::string>& scenario_overrides = {});
/// Parses study text; `path` names it in messages and is the folder the scenario is relative to.
StudySpec parse_study(const std::string& text, const std::string& path,
                      const std::vector<std::string>& scenario_overrides = {});

/// Evaluates one point: the CSV fields after the inputs (outputs, then status). Pure; never
/// throws for a point outside a theorem's domain (the status field says which condition failed).
std::vector<std::string> evaluate_point(const StudySpec& spec, const std::vector<double>& point);

struct StudyRunOptions {
  int threads = 0;       ///< <= 0: OpenMP default
  bool resume = false;   ///< continue OUT.partial if it exists
  bool progress = true;  ///< progress lines on stderr
  /// Where the points are computed (executor.hpp); null: this process's threads.
  const Executor* executor = nullptr;
  /// Also draw the default figure (study_figure_path) when gnuplot is on PATH: a grid's outputs
  /// against its first axis, a curve per value of its second; a sampled study's histograms. The
  /// program turns it on (`--no-figure` turns it off).
  bool figure = false;
  /// If not null, set to the default figure's path when one was drawn (else left as it is).
  std::string* figure_drawn = nullptr;
};

/// The default figure of the study written to `csv_path`: OUT.png for OUT.csv, else csv_path + ".png".
std::string study_figure_path(const std::string& csv_path);

/// Writes the grid to `csv_path`, streamed to csv_path + ".partial" (a fingerprint line of the
/// inputs, the header, then each row with its checksum), written whole when complete, with
/// csv_path + ".json" (provenance and the fingerprint). A resume whose inputs differ, or whose
/// stream is damaged, is refused (InputError naming what); a last row cut short is dropped and
/// evaluated again. Ctrl-C stops after the rows in hand (Interrupted). Returns the number of
/// points evaluated in this call.
long run_study(const StudySpec& spec, const std::string& csv_path, const StudyRunOptions& options);

/// The statistics files a sampled study writes beside OUT.csv: OUT.stats.csv, OUT.probabilities.csv.
std::string sample_stats_path(const std::string& csv_path);
std::string sample_probabilities_path(const std::string& csv_path);
/// With the saltelli or morris design also OUT.sensitivity.csv (sensitivity.hpp, docs/sampling.md).
std::string sample_sensitivity_path(const std::string& csv_path);

}  // namespace dfmrac
