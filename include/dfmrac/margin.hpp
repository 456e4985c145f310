#pragma once
// Delay margin by simulation: the largest pure input delay on one actuator channel for which the
// run stays bounded and within a tracking tolerance, found by bisection over whole steps.
//
// "Within tolerance" means: the run completes and max_t |e_i(t)| <= tolerance for every listed
// state i (all states if none are listed). The search assumes that property is monotone in the
// delay; it reports whether the result is bracketed (OK at the margin, not OK one step above).
//
// The stability margin uses the same bisection with another test, "stable": the run completes and
// the error envelope does not grow, max |e_i| over the last quarter of the run at most kGrowth
// times its max over the quarter before (plus 1e-9), for every listed state. It needs a run whose
// commands are over before its last half, so that a stable loop's error decays there; a loop that
// chatters on a limit cycle has a flat envelope and counts as stable (bounded).
//
// A margin study file (dfmrac margin FILE):
//   [margin]  name, max_delay_s, tolerance, states = [...] (1-based), channels = [...] (1-based)
//   [[run]]   name, scenario (relative to the file), set = [...], caption
#include <string>
#include <vector>

#include "dfmrac/executor.hpp"
#include "dfmrac/problem.hpp"

namespace dfmrac {

struct DelayMarginResult {
  double margin_s = 0.0;
  bool bracketed = false;  ///< OK at margin_s and not OK at margin_s + h
  std::string note;        ///< "ok", "fails with no delay", "no failure up to max_delay_s"
  int simulations = 0;
};

/// InputError "KEY = D: need at most half of run.duration_s = T ..." unless max_delay_s <= T / 2: a
/// longer delay acts over too little of the run to show a margin (a margin never exceeds what the
/// run's length can show).
void check_max_delay(double max_delay_s, const Problem& p, const std::string& key);

/// `channel` 0-based. The problem's own delay on that channel is replaced by the trial delay;
/// without an [actuators] table, ideal channels (no servo, no limits) are added.
DelayMarginResult delay_margin(const Problem& base, int channel, double max_delay_s, double tolerance,
                               const std::vector<int>& states);

/// The envelope growth over a quarter of the run that counts as unstable (above).
inline constexpr double kGrowth = 1.1;

/// The stability margin (above): the largest delay at which the run stays stable.
DelayMarginResult stability_delay_margin(const Problem& base, int channel, double max_delay_s,
                                         const std::vector<int>& states);

struct MarginStudy {
  std::string name;
  double max_delay_s = 0.5, tolerance = 0.0;
  std::vector<int> states, channels;  // 0-based
  struct Run {
    std::string name, caption, scenario;
    std::vector<std::string> overrides;
  };
  std::vector<Run> runs;
};

/// `scenario_overrides` ("key=value", as `margin --set`) apply to every run's scenario, after its own.
MarginStudy load_margin_study(const std::string& path, const std::vector<std::string>& scenario_overrides = {});
/// Parses margin-study text; `path` names it in messages and is the folder scenario files are relative to.
MarginStudy parse_margin_study(const std::string& text, const std::string& path,
                               const std::vector<std::string>& scenario_overrides = {});

/// Evaluates every (run, channel) pair in parallel (OpenMP) and writes OUT/margins.csv and
/// OUT/margins.md whole. `executor` (executor.hpp) says where the bisections run; null: this process.
void run_margin_study(const MarginStudy& study, const std::string& out_dir, int threads,
                      const Executor* executor = nullptr);

}  // namespace dfmrac
