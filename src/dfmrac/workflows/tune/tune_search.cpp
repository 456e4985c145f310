// The NLopt starts of a tuning run (tune.hpp): each start with its own optimiser, seed and
// budget, on the unit cube, with the constraints natively (COBYLA, ISRES) or as a penalty.
#include <cmath>
#include <cstdio>
#include <map>
#include <nlopt.hpp>

#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/core/progress.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/signals.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace dfmrac::tune_detail {

namespace {

const std::map<std::string, nlopt::algorithm> kAlgorithms = {
    {"GN_DIRECT_L", nlopt::GN_DIRECT_L}, {"GN_CRS2_LM", nlopt::GN_CRS2_LM},      {"GN_ISRES", nlopt::GN_ISRES},
    {"GN_MLSL_LDS", nlopt::GN_MLSL_LDS}, {"LN_BOBYQA", nlopt::LN_BOBYQA},        {"LN_SBPLX", nlopt::LN_SBPLX},
    {"LN_COBYLA", nlopt::LN_COBYLA},     {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}};

}  // namespace

bool is_nlopt_algorithm(const std::string& name) { return kAlgorithms.count(name) > 0; }

std::string nlopt_algorithm_names() {
  std::string s;
  for (const auto& [k, v] : kAlgorithms) s += (s.empty() ? "" : ", ") + k;
  return s;
}

std::atomic<bool> g_write_failed{false};
bool stop_now() { return interrupted() || g_write_failed; }

// a is better than b: completed before diverged, then feasible before infeasible, then the lower
// objective (for feasible completed points the objective is the cost).
bool better(const TuneEvaluation& a, const TuneEvaluation& b) {
  if (a.diverged() != b.diverged()) return !a.diverged();
  if (a.feasible != b.feasible) return a.feasible;
  return a.objective < b.objective;
}

std::size_t best_record(const std::vector<Record>& records) {
  std::size_t b = 0;
  for (std::size_t i = 1; i < records.size(); ++i)
    if (better(records[i].ev, records[b].ev)) b = i;
  return b;
}

void Shared::log(const Record& r) {
  if (!hist) return;
#pragma omp critical(dfmrac_tune_history)
  {
    const int k = ++made;
    if (write_error.empty()) {
      try {
        hist->write(checked_row(history_row(*spec, k, r.start, r.u, r.x, r.ev)));
      } catch (const IoError& e) {  // never across the OpenMP region: every search stops instead
        write_error = e.what();
        g_write_failed = true;
      }
    }
    best_cost = std::min(best_cost, r.ev.objective);
    // No line for the first evaluation (the command's last line gives the total): a short run prints
    // none, a long one a line every progress_interval() with what is left of the budget.
    const double el = elapsed();
    if (progress && el - last_report >= detail::progress_interval()) {
      const int budget = spec->evaluations;  // the search's; a refinement after it has its own
      const std::string count =
          k <= budget ? std::to_string(k) + " of at most " + std::to_string(budget) : std::to_string(k) + " (refining)";
      std::fprintf(stderr, "tune %s: %s evaluations, best objective %.6g, %.1f s%s\n", spec->name.c_str(),
                   count.c_str(), best_cost, el, detail::time_left(el, k, budget - k).c_str());
      last_report = el;
    }
  }
}

namespace {

// One NLopt start: its own optimiser, seed and budget; its records in the order it made them.
struct StartRun {
  Shared* shared = nullptr;
  const ReplayCache* cache = nullptr;
  bool spread = true;  // evaluations as executor requests; otherwise on this process's threads
  int index = 0, budget = 0, cached = 0;
  std::vector<Record> records;
  std::string stop = "evaluation budget", error;

  Record evaluate(const std::vector<double>& u) {
    const TuneSpec& spec = *shared->spec;
    Record r{index, u, to_physical(spec, u), {}};
    const auto hit = cache->find(u);
    if (hit != cache->end()) {
      r.ev = hit->second;
      ++cached;
    } else {
      r.ev = spread ? evaluate_points(*shared, {r.x}, nullptr)[0] : evaluate_tune(spec, r.x);
    }
    shared->log(r);
    records.push_back(r);
    return r;
  }

  static double objective(unsigned n, const double* up, double*, void* data) {
    auto* self = static_cast<StartRun*>(data);
    if (stop_now()) throw nlopt::forced_stop();
    try {
      return self->evaluate(std::vector<double>(up, up + n)).ev.objective;
    } catch (const std::exception& e) {
      self->error = e.what();
      throw nlopt::forced_stop();
    }
  }

  // NLopt calls the constraints right after the objective at the same point: the last record.
  struct ConstraintRef {
    StartRun* run;
    std::size_t k;
  };
  static double constraint(unsigned n, const double* up, double*, void* data) {
    auto* c = static_cast<ConstraintRef*>(data);
    std::vector<double> u(up, up + n);
    if (c->run->records.empty() || c->run->records.back().u != u) objective(n, up, nullptr, c->run);
    return c->run->records.back().ev.constraints[c->k];
  }

  void run(const std::vector<double>& u_first) {
    const TuneSpec& spec = *shared->spec;
    const std::size_t d = spec.variables.size();
    std::vector<double> u = u_first;
    nlopt::srand(spec.seed + static_cast<unsigned long>(index));  // thread-local in NLopt
    nlopt::opt opt(kAlgorithms.at(spec.algorithm), static_cast<unsigned>(d));
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_min_objective(&StartRun::objective, this);
    std::vector<ConstraintRef> refs;
    if (native_constraints(spec)) {
      refs.reserve(spec.constraints.size());
      for (std::size_t k = 0; k < spec.constraints.size(); ++k) refs.push_back({this, k});
      for (auto& ref : refs) opt.add_inequality_constraint(&StartRun::constraint, &ref, 1e-9);
    }
    opt.set_maxeval(budget);
    const double elapsed = shared->elapsed();
    if (elapsed >= spec.time_limit_s) {
      stop = "time limit";
      return;
    }
    opt.set_maxtime(spec.time_limit_s - elapsed);
    opt.set_xtol_rel(1e-10);
    if (spec.algorithm == "GN_MLSL_LDS") {
      nlopt::opt local(kAlgorithms.at(spec.local_algorithm), static_cast<unsigned>(d));
      local.set_xtol_rel(1e-6);
      opt.set_local_optimizer(local);
    }
    double f = 0.0;
    try {
      const nlopt::result rc = opt.optimize(u, f);
      if (rc == nlopt::MAXTIME_REACHED)
        stop = "time limit";
      else if (rc != nlopt::MAXEVAL_REACHED)
        stop = "converged";
    } catch (const nlopt::forced_stop&) {
      stop = error.empty() ? "interrupted" : "error";
    } catch (const nlopt::roundoff_limited&) {
      stop = "round-off limited";
    } catch (const std::exception& e) {
      error = e.what();
      stop = "error";
    }
  }
};

}  // namespace

StartOutcome run_start(const TuneSpec& spec, Shared& shared, const ReplayCache& cache, int k, bool spread) {
  // Fixed budgets (the remainder to the last), so that what a start does does not depend on the
  // others; start 0 at the declared start, the others at seeded points of the cube.
  const int budget_all = spec.evaluations - 1;
  StartRun r;
  r.shared = &shared;
  r.cache = &cache;
  r.spread = spread;
  r.index = k;
  r.budget = budget_all / spec.starts + (k + 1 == spec.starts ? budget_all % spec.starts : 0);
  if (r.budget >= 1 && !stop_now()) {
    const std::size_t d = spec.variables.size();
    std::vector<double> u = start_on_cube(spec);
    if (k > 0)
      for (std::size_t i = 0; i < d; ++i) u[i] = hash_uniform(spec.seed, static_cast<std::uint64_t>(k) * 1000 + i);
    r.run(u);
  }
  return {std::move(r.records), r.cached, r.stop, r.error};
}

SearchOutcome run_search(const TuneSpec& spec, Shared& shared, ReplayCache& cache) {
  SearchOutcome out;
  // The declared start (e.g. the paper's gains) is evaluated first: the report compares with it.
  const std::vector<double> u_start = start_on_cube(spec);
  {
    StartRun s0;
    s0.shared = &shared;
    s0.cache = &cache;
    try {
      s0.evaluate(u_start);
    } catch (const std::exception& e) {
      throw InputError(e.what());
    }
    out.records = s0.records;
    out.cached += s0.cached;
    cache[u_start] = out.records[0].ev;  // a search that starts there does not simulate it again
  }

  // One start spreads each evaluation's scenarios; several starts run at once (on the threads, and
  // under MPI on the ranks), each evaluating on the threads of its process.
  const std::vector<StartOutcome> runs = spec.starts == 1
                                             ? std::vector<StartOutcome>{run_start(spec, shared, cache, 0, true)}
                                             : run_starts(spec, shared, cache);
  std::string error;
  out.stop = TuneStop::kEvaluationBudget;
  bool all_converged = true;
  for (const StartOutcome& r : runs) {
    out.records.insert(out.records.end(), r.records.begin(), r.records.end());
    out.cached += r.cached;
    if (error.empty() && !r.error.empty()) error = r.error;
    if (r.stop == "interrupted")
      out.stop = TuneStop::kInterrupted;
    else if (r.stop == "error")
      out.stop = TuneStop::kError;
    else if (r.stop == "time limit" && out.stop != TuneStop::kInterrupted)
      out.stop = TuneStop::kTimeLimit;
    all_converged = all_converged && (r.stop == "converged" || r.stop == "round-off limited");
  }
  if (all_converged && out.stop == TuneStop::kEvaluationBudget) out.stop = TuneStop::kConverged;
  if (!error.empty()) throw InputError(error);
  return out;
}

}  // namespace dfmrac::tune_detail
