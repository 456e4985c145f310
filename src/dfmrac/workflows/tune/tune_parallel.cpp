// Where a tuning run's work is computed (tune_detail.hpp): the scenarios of the points to evaluate,
// and the NLopt starts, as items of executor requests (executor.hpp). With the local executor they
// run on this process's threads; under MPI on every rank, rank 0 running the optimiser and the
// other ranks serving its requests (docs/cluster.md). A request's bytes carry what its items need:
//   "E" (evaluate): whether residuals are wanted, and the points; item i is scenario i % S of point
//                   i / S, sent back as its cost terms, constraint values, residuals and error;
//   "S" (starts):   the replayed history (rows as history.csv writes them); item k is start k, sent
//                   back as its records (history rows), replay count, stop reason and error.
// Numbers travel exactly (raw doubles, or the history's shortest exact form), so every process
// computes and combines the same values, and the history has the same bytes on any count of
// threads or ranks.
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "dfmrac/error.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace dfmrac::tune_detail {

namespace {

std::string to_bytes(const std::vector<double>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
}

std::vector<double> from_bytes(const std::string& b) {
  if (b.size() % sizeof(double) != 0) throw std::invalid_argument("tune: a cut array of numbers in a message");
  std::vector<double> v(b.size() / sizeof(double));
  if (!v.empty()) std::memcpy(v.data(), b.data(), b.size());
  return v;
}

std::string pack_outcome(const ScenarioOutcome& o) {
  const ScenarioCost& c = o.cost;
  std::vector<double> terms = {c.cost,         c.track,      c.tv,        c.udot, c.limit, c.diverged ? 1.0 : 0.0,
                               c.end_fraction, c.duration_s, c.step_ratio};
  terms.insert(terms.end(), c.constraints.begin(), c.constraints.end());
  return pack_strings({o.error, to_bytes(terms), to_bytes(o.residuals)});
}

ScenarioOutcome unpack_outcome(const std::string& bytes) {
  const std::vector<std::string> f = unpack_strings(bytes);
  if (f.size() != 3)
    throw std::invalid_argument("tune: a scenario's result with " + std::to_string(f.size()) + " parts");
  ScenarioOutcome o;
  o.error = f[0];
  const std::vector<double> t = from_bytes(f[1]);
  if (t.size() < 9) throw std::invalid_argument("tune: a scenario's result with too few terms");
  o.cost = {t[0], t[1], t[2], t[3], t[4], t[5] != 0.0, t[6], std::vector<double>(t.begin() + 9, t.end()), t[7], t[8]};
  o.residuals = from_bytes(f[2]);
  return o;
}

std::string pack_start(const TuneSpec& spec, const StartOutcome& s, bool logged) {
  std::vector<std::string> parts = {logged ? "1" : "0", std::to_string(s.cached), s.stop, s.error};
  for (const Record& r : s.records) parts.push_back(history_row(spec, 0, r.start, r.u, r.x, r.ev));
  return pack_strings(parts);
}

StartOutcome unpack_start(const TuneSpec& spec, int k, const std::string& bytes, bool& logged) {
  const std::vector<std::string> f = unpack_strings(bytes);
  if (f.size() < 4) throw std::invalid_argument("tune: a start's result with " + std::to_string(f.size()) + " parts");
  StartOutcome s;
  logged = f[0] == "1";
  s.cached = std::stoi(f[1]);
  s.stop = f[2];
  s.error = f[3];
  for (std::size_t i = 4; i < f.size(); ++i) {
    Record r{k, {}, {}, {}};
    if (!parse_history_row(spec, f[i].substr(0, f[i].size() - 1), r.u, r.ev))
      throw std::invalid_argument("tune: a start's record does not parse");
    r.x = to_physical(spec, r.u);
    s.records.push_back(std::move(r));
  }
  return s;
}

std::string pack_cache(const TuneSpec& spec, const ReplayCache& cache) {
  std::vector<std::string> parts = {"S"};
  for (const auto& [u, ev] : cache) parts.push_back(history_row(spec, 0, 0, u, to_physical(spec, u), ev));
  return pack_strings(parts);
}

ReplayCache unpack_cache(const TuneSpec& spec, const std::vector<std::string>& parts) {
  ReplayCache cache;
  std::vector<double> u;
  TuneEvaluation ev;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    if (!parse_history_row(spec, parts[i].substr(0, parts[i].size() - 1), u, ev))
      throw std::invalid_argument("tune: a replayed row in a message does not parse");
    cache[u] = ev;
  }
  return cache;
}

// Item i of a request, on whichever process computes it (never throws out of an item that can
// report its error in its result).
std::string tune_item(const TuneSpec& spec, Shared& shared, const std::string& request, long i) {
  const std::vector<std::string> parts = unpack_strings(request);
  if (parts.at(0) == "E") {
    const std::vector<double> flat = from_bytes(parts.at(2));
    const std::size_t d = spec.variables.size(), S = spec.scenarios.size(), p = static_cast<std::size_t>(i) / S;
    const std::vector<double> x(flat.begin() + static_cast<long>(p * d), flat.begin() + static_cast<long>((p + 1) * d));
    return pack_outcome(evaluate_scenario(spec, static_cast<std::size_t>(i) % S, x, parts.at(1) == "1"));
  }
  const ReplayCache cache = unpack_cache(spec, parts);
  return pack_start(spec, run_start(spec, shared, cache, static_cast<int>(i), false), shared.hist != nullptr);
}

Executor::RequestItem item_of(const TuneSpec& spec, Shared& shared) {
  return [&spec, &shared](const std::string& request, long i) { return tune_item(spec, shared, request, i); };
}

// One request's chunk: all its items at once here (one dynamic loop over the threads); under MPI a
// rank's threads' worth, so that the ranks share even a few items.
long chunk_of(const Shared& shared, long n) {
  return shared.executor->processes() > 1 ? std::min<long>(n, omp_get_max_threads()) : n;
}

}  // namespace

std::vector<TuneEvaluation> evaluate_points(Shared& shared, const std::vector<std::vector<double>>& xs,
                                            std::vector<std::vector<double>>* residuals) {
  const TuneSpec& spec = *shared.spec;
  const long S = static_cast<long>(spec.scenarios.size()), n = static_cast<long>(xs.size()) * S;
  std::vector<double> flat;
  for (const auto& x : xs) flat.insert(flat.end(), x.begin(), x.end());
  const std::string request = pack_strings({"E", residuals ? "1" : "0", to_bytes(flat)});
  std::vector<ScenarioOutcome> outcomes(static_cast<std::size_t>(n));
  const Executor::Emit emit = [&](long first, std::vector<std::string>& items) {
    for (std::size_t k = 0; k < items.size(); ++k)
      outcomes[static_cast<std::size_t>(first) + k] = unpack_outcome(items[k]);
  };
  // Evaluations never return an empty item, so a request is always whole.
  if (shared.executor->request(shared.inputs, request, n, chunk_of(shared, n), item_of(spec, shared), emit) != n)
    throw std::logic_error("tune: an evaluation request came back incomplete");
  std::vector<TuneEvaluation> evs;
  if (residuals) residuals->assign(xs.size(), {});
  for (std::size_t p = 0; p < xs.size(); ++p) {
    std::vector<ScenarioOutcome> one(std::make_move_iterator(outcomes.begin() + static_cast<long>(p) * S),
                                     std::make_move_iterator(outcomes.begin() + static_cast<long>(p + 1) * S));
    evs.push_back(combine_scenarios(spec, one, residuals ? &(*residuals)[p] : nullptr));
  }
  return evs;
}

std::vector<StartOutcome> run_starts(const TuneSpec& spec, Shared& shared, const ReplayCache& cache) {
  std::vector<StartOutcome> outcomes(static_cast<std::size_t>(spec.starts));
  // A start made on another process is logged as it arrives (in start order); one made here
  // logged its records as it went.
  const Executor::Emit emit = [&](long first, std::vector<std::string>& items) {
    for (std::size_t k = 0; k < items.size(); ++k) {
      const int index = static_cast<int>(first) + static_cast<int>(k);
      bool logged = false;
      outcomes[static_cast<std::size_t>(index)] = unpack_start(spec, index, items[k], logged);
      if (!logged)
        for (const Record& r : outcomes[static_cast<std::size_t>(index)].records) shared.log(r);
    }
  };
  const long n = spec.starts;
  if (shared.executor->request(shared.inputs, pack_cache(spec, cache), n, chunk_of(shared, n), item_of(spec, shared),
                               emit) != n)
    throw std::logic_error("tune: the starts came back incomplete");
  return outcomes;
}

void serve_tune(const TuneSpec& spec, Shared& shared) { shared.executor->serve(shared.inputs, item_of(spec, shared)); }

}  // namespace dfmrac::tune_detail
