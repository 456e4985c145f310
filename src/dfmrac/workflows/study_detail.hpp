#pragma once
// Internal to the study engine (study.cpp, study_sampling.cpp, study_worst.cpp); not installed.
#include <toml++/toml.h>

#include <string>
#include <vector>

#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/study.hpp"

namespace dfmrac::detail {

/// Throws InputError if `name` (at `key`) is not an axis of a study of `kind`: a scenario key or a
/// shorthand for a simulation study, one of the bounds axes for a bounds study.
void check_axis_name(const std::string& kind, const std::string& key, const std::string& name);

/// Reads [sampling] and [[variable]] into spec.sampling, spec.at_most and spec.axes (one axis per
/// variable, holding its sampled values). Needs spec.kind and spec.outputs.
void parse_sampling(const toml::table& root, StudySpec& spec);
/// The largest tail max |e| over W(t) = W0 w* v(t), v piecewise constant on `segments` equal
/// intervals with |v| <= 1, found by NLopt (DIRECT-L for two thirds of `evaluations`, then
/// BOBYQA); w* is the bound of p's W(t) signal. NaN when a searched W(t) made the run diverge.
double worst_piecewise(const Problem& p, int segments, int evaluations);
/// The same over bang-bang W(t) = +-W0 w* with `switches` switching times in [0, duration] (BOBYQA
/// from `starts` starts: equal spacing, then fixed pseudo-random times).
double worst_bang_bang(const Problem& p, int switches, int starts, int evaluations_per_start);

/// Stages both files, computed from the final CSV text (header and rows).
void stage_sample_statistics(const StudySpec& spec, const std::string& csv_text, const std::string& csv_path,
                             AtomicFiles& files);

}  // namespace dfmrac::detail

namespace dfmrac {

/// What a study's stream is tied to: the study file as parsed, its scenario with the overrides and
/// data files, the program (output/fingerprint.hpp).
Fingerprint study_fingerprint(const StudySpec& spec);

}  // namespace dfmrac
