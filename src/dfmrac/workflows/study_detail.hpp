#pragma once
// Internal to the study engine (study.cpp, study_sampling.cpp, study_worst.cpp); not installed.
#include <toml++/toml.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/signals.hpp"
#include "dfmrac/study.hpp"

namespace dfmrac::detail {

/// Throws InputError if `name` (at `key`) is not an axis of a study of `kind`: a scenario key or a
/// shorthand for a simulation study, one of the bounds axes for a bounds study.
void check_axis_name(const std::string& kind, const std::string& key, const std::string& name);

/// The problem of a simulation study's point (`weight`: the W(t) family member, or -1 for the
/// scenario's own), as its row builds it; throws InputError as the row would report it.
Problem study_point_problem(const StudySpec& spec, const std::vector<double>& point, int weight = -1);

/// Reads [sampling] and [[variable]] into spec.sampling, spec.at_most and spec.axes (one axis per
/// variable, holding its sampled values). Needs spec.kind and spec.outputs.
void parse_sampling(const toml::table& root, StudySpec& spec);
/// What a worst-case search maximises: the objective of one admissible W(t) signal, or NaN when
/// the run it stands for never reached its tail (diverged).
using SignalObjective = std::function<double(const Signal&)>;
/// The largest value `f` returned over piecewise-constant signals of amplitude `amplitude` on
/// `segments` equal intervals of [0, duration_s] with values in [-1, 1], found by NLopt (DIRECT-L
/// for two thirds of `evaluations`, then BOBYQA from the best point). The largest seen, not the
/// last; NaN once `f` returned NaN (a diverged run is worse than any, and its size unknown). `best`,
/// when given, receives the signal of the largest.
double search_piecewise(const SignalObjective& f, double amplitude, double duration_s, int segments, int evaluations,
                        Signal* best = nullptr);
/// The same over bang-bang signals of amplitude `amplitude` with `switches` switching times in
/// [0, duration_s]: BOBYQA from `starts` starts (equal spacing, then fixed pseudo-random times).
double search_bang_bang(const SignalObjective& f, double amplitude, double duration_s, int switches, int starts,
                        int evaluations_per_start, Signal* best = nullptr);
/// search_piecewise of the tail max |e| of p with W(t) = W0 w* v(t); w* is the bound of p's W(t)
/// signal, so Theorem 1's w* is unchanged. Its runs have no step check (the caller checks `best`).
double worst_piecewise(const Problem& p, int segments, int evaluations, Signal* best = nullptr);
/// search_bang_bang of the tail max |e| of p with W(t) = +-W0 w*.
double worst_bang_bang(const Problem& p, int switches, int starts, int evaluations_per_start, Signal* best = nullptr);

/// The gradient search (docs/theory.md section 6): W(t) = W0 w* v(t) with v piecewise constant on
/// `segments` equal pieces, maximising the tail max |e| by NLopt's MMA with the adjoint gradient
/// (sim/tail_gradient.hpp), `evaluations` runs and gradients from one start: the greedy drive_error
/// policy decided at each piece's start (each piece's mean of it where a piece is not whole steps).
/// value: the largest tail max |e| it saw (NaN once a run diverged); start_value: the start's; values:
/// the pieces' values of the largest, and signal its W(t) signal. Throws InputError when p is outside
/// the scalar row.
struct GradientSearch {
  double value = NAN, start_value = NAN;
  std::vector<double> values;
  Signal signal;
};
GradientSearch worst_gradient(const Problem& p, int segments, int evaluations);

/// Stages both files, computed from the final CSV text (header and rows).
/// The design is saltelli or morris: the study writes OUT.sensitivity.csv.
bool sensitivity_design(const StudySpec& spec);
void stage_sample_statistics(const StudySpec& spec, const std::string& csv_text, const std::string& csv_path,
                             AtomicFiles& files);

/// The gnuplot body of a finished study's default figure (study_figure.cpp) from its CSV text, for
/// plot.hpp's draw_figure; `rows` is set to its panel rows. "" when no output has a value.
std::string study_figure(const StudySpec& spec, const std::string& csv, int& rows);

}  // namespace dfmrac::detail

namespace dfmrac {

/// What a study's stream is tied to: the study file as parsed, its scenario with the overrides and
/// data files, the program (output/fingerprint.hpp).
Fingerprint study_fingerprint(const StudySpec& spec);

}  // namespace dfmrac
