// The tuning history (tune.hpp): its header and rows in the shortest exact number form, and the
// replay of an earlier run's rows for --resume, tied to the inputs by their fingerprint.
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"

namespace fs = std::filesystem;

namespace dfmrac::tune_detail {

// History rows: evaluation, start, u_1..u_d, the variables, cost, objective, feasible, c_1..c_K, then
// per scenario cost, track, tv, udot, limit, diverged, end_fraction (t_end / T) and its K constraint values. Numbers
// are written in their shortest exact form, so that --resume reads back the very values.
std::string history_header(const TuneSpec& spec) {
  std::string h = "evaluation,start";
  for (std::size_t i = 0; i < spec.variables.size(); ++i) h += ",u_" + std::to_string(i + 1);
  for (const auto& v : spec.variables) h += "," + v.key;
  h += ",cost,objective,feasible";
  for (std::size_t c = 0; c < spec.constraints.size(); ++c)
    h += ",c_" + std::to_string(c + 1) + "_" + spec.constraints[c].name();
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    const std::string k = std::to_string(s + 1);
    h += ",cost_" + k + ",track_" + k + ",tv_" + k + ",udot_" + k + ",limit_" + k + ",diverged_" + k +
         ",end_fraction_" + k;
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) h += "," + spec.constraints[c].name() + "_" + k;
    if (spec.scenarios[s].step_check) h += ",step_ratio_" + k;
  }
  return h + "\n";
}

std::string history_row(const TuneSpec& spec, int eval, int start, const std::vector<double>& u,
                        const std::vector<double>& x, const TuneEvaluation& ev) {
  std::string row = std::to_string(eval) + "," + std::to_string(start);
  for (double v : u) row += "," + num(v);
  for (double v : x) row += "," + num(v);
  row += "," + num(ev.cost) + "," + num(ev.objective) + "," + (ev.feasible ? "1" : "0");
  for (double c : ev.constraints) row += "," + num(c);
  for (std::size_t s = 0; s < ev.scenarios.size(); ++s) {
    const ScenarioCost& c = ev.scenarios[s];
    row += "," + num(c.cost) + "," + num(c.track) + "," + num(c.tv) + "," + num(c.udot) + "," + num(c.limit) + "," +
           (c.diverged ? "1" : "0") + "," + num(c.end_fraction);
    for (double v : c.constraints) row += "," + num(v);
    if (spec.scenarios[s].step_check) row += "," + num(c.step_ratio);
  }
  return row + "\n";
}

namespace {

// One number that fills its whole field ("1.5x", "" and "1.5 " are not numbers).
bool parse_number(const std::string& field, double& v) {
  if (field.empty()) return false;
  char* end = nullptr;
  v = std::strtod(field.c_str(), &end);
  return end == field.c_str() + field.size();
}

}  // namespace

// Reads a history row back: every field must be complete, or the row is refused (false).
bool parse_history_row(const TuneSpec& spec, const std::string& line, std::vector<double>& u, TuneEvaluation& ev) {
  std::vector<std::string> f;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = line.find(',', pos);
    f.push_back(line.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  const std::size_t d = spec.variables.size(), K = spec.constraints.size();
  std::size_t checked = 0;
  for (const TuneScenario& sc : spec.scenarios) checked += sc.step_check ? 1 : 0;
  if (f.size() != 2 + 2 * d + 3 + K + spec.scenarios.size() * (7 + K) + checked) return false;
  double v = 0.0;
  bool ok = true;
  auto take = [&](std::size_t i) {
    ok = ok && parse_number(f[i], v);
    return v;
  };
  auto flag = [&](std::size_t i) {
    ok = ok && (f[i] == "0" || f[i] == "1");
    return f[i] == "1";
  };
  take(0);  // evaluation and start: checked, not kept
  take(1);
  for (std::size_t k = 2 + d; k < 2 + 2 * d; ++k) take(k);  // the variables (recomputed from u on replay)
  std::size_t i = 2;
  u.assign(d, 0.0);
  for (auto& x : u) x = take(i++);
  i += d;
  ev = TuneEvaluation{};
  ev.cost = take(i++);
  ev.objective = take(i++);
  ev.feasible = flag(i++);
  for (std::size_t c = 0; c < K; ++c) ev.constraints.push_back(take(i++));
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    ScenarioCost c;
    c.cost = take(i++);
    c.track = take(i++);
    c.tv = take(i++);
    c.udot = take(i++);
    c.limit = take(i++);
    c.diverged = flag(i++);
    c.end_fraction = take(i++);
    for (std::size_t k = 0; k < K; ++k) c.constraints.push_back(take(i++));
    if (spec.scenarios[s].step_check) c.step_ratio = take(i++);
    ev.scenarios.push_back(c);
  }
  return ok;
}

// The evaluations of an earlier run of the same inputs, from OUT/history.csv.partial (checked row
// by row) or from a finished OUT/history.csv (checked whole against metadata.json). Refuses
// (InputError) a history of other inputs or a damaged one; a last row cut short is dropped.
ReplayCache replay_cache(const TuneSpec& spec, const std::string& partial_text, const std::string& partial,
                         const fs::path& out, const Fingerprint& now, const std::string& header) {
  ReplayCache cache;
  std::vector<double> u;
  TuneEvaluation ev;
  std::string text = partial_text, src = partial;
  bool streamed = !text.empty();
  if (!streamed) {
    const std::string fin = (out / "history.csv").string();
    if (!fs::exists(fin)) return cache;
    src = fin;
    text = detail::read_input_file(fin, "'" + fin + "'", false);  // the run's own output, continued
    const std::string meta_path = (out / "metadata.json").string();
    nlohmann::json meta = nlohmann::json::parse(
        fs::exists(meta_path) ? detail::read_input_file(meta_path, meta_path, false) : "", nullptr, false);
    Fingerprint before;
    if (!meta.is_object() || !meta.contains("fingerprint") || !meta.contains("history_fnv1a") ||
        !Fingerprint::parse(meta["fingerprint"].dump(), before))
      throw InputError("cannot resume from '" + src + "': " + meta_path + " has no fingerprint of its inputs");
    require_same_inputs(now, before, "cannot resume from '" + src + "'");
    if (meta["history_fnv1a"] != hex64(fnv1a64(text)))
      throw InputError("cannot resume from '" + src + "': it differs from the history " + meta_path +
                       " describes (edited or damaged)");
  }
  const std::string cannot = "cannot resume from '" + src + "': ";
  std::size_t pos = 0;
  if (streamed) pos = check_stream_head(text, now, "cannot resume from '" + src + "'");
  if (text.compare(pos, header.size(), header) != 0) throw InputError(cannot + "its header is not this tuning file's");
  pos += header.size();
  for (long row = 1;; ++row) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a cut last row: evaluated again
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (streamed && !unchecked_row(std::string(line), line))
      throw InputError(cannot + "row " + std::to_string(row) + " is damaged; rerun without --resume");
    if (!parse_history_row(spec, line, u, ev))
      throw InputError(cannot + "row " + std::to_string(row) + " does not parse; rerun without --resume");
    cache[u] = ev;
  }
  return cache;
}

}  // namespace dfmrac::tune_detail
