#include "dfmrac/io.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dfmrac/bounds.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/version.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

void ensure_writable_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw IoError("output folder '" + dir + "': cannot create it (" + ec.message() + ")");
  if (::access(dir.c_str(), W_OK) != 0) throw IoError("output folder '" + dir + "': not writable");
}

AtomicFiles::~AtomicFiles() {
  for (auto& [tmp, fin] : staged_) {
    std::error_code ec;
    fs::remove(tmp, ec);
  }
}

void AtomicFiles::stage(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw IoError("cannot write '" + path + "': cannot open a temporary file there");
    staged_.emplace_back(tmp, path);
    os.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    os.flush();
    if (!os) throw IoError("cannot write '" + path + "': write failed (disk full?)");
  }
}

void AtomicFiles::commit() {
  for (auto& [tmp, fin] : staged_) {
    std::error_code ec;
    fs::rename(tmp, fin, ec);
    if (ec) throw IoError("cannot write '" + fin + "': rename failed (" + ec.message() + ")");
  }
  staged_.clear();
}

namespace {
void put(std::string& out, double v) {
  char buf[32];
  const int len = std::snprintf(buf, sizeof buf, "%.10g", v);
  out.append(buf, static_cast<std::size_t>(len));
}
}  // namespace

std::string trajectory_csv(const Problem& p, const SimulationResult& res) {
  const int n = p.n(), m = p.m(), s = p.s(), rd = p.rdim();
  std::string out = "t";
  for (int i = 1; i <= rd; ++i) out += ",r_" + std::to_string(i);
  for (int i = 1; i <= n; ++i) out += ",x_" + std::to_string(i);
  for (int i = 1; i <= n; ++i) out += ",xm_" + std::to_string(i);
  for (int i = 1; i <= n; ++i) out += ",e_" + std::to_string(i);
  for (int i = 1; i <= m; ++i) out += ",u_" + std::to_string(i);
  if (res.act.size())
    for (int i = 1; i <= m; ++i) out += ",act_" + std::to_string(i);
  for (int j = 1; j <= m; ++j)
    for (int i = 1; i <= s; ++i) out += ",what_" + std::to_string(i) + "_" + std::to_string(j);
  for (int j = 1; j <= m; ++j)
    for (int i = 1; i <= s; ++i) out += ",w_" + std::to_string(i) + "_" + std::to_string(j);
  if (p.law.input_law)
    for (int i = 1; i <= p.q(); ++i) out += ",dhat_" + std::to_string(i);
  out += '\n';
  out.reserve(out.size() + res.t.size() * static_cast<std::size_t>(12 * (1 + rd + 3 * n + m + 2 * s * m + m)));
  for (std::size_t k = 0; k < res.t.size(); ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    put(out, res.t[k]);
    auto cols = [&](const Eigen::MatrixXd& M) {
      for (Eigen::Index j = 0; j < M.cols(); ++j) {
        out += ',';
        put(out, M(row, j));
      }
    };
    cols(res.r);
    cols(res.x);
    cols(res.xm);
    for (int i = 0; i < n; ++i) {
      out += ',';
      put(out, res.x(row, i) - res.xm(row, i));
    }
    cols(res.u);
    if (res.act.size()) cols(res.act);
    cols(res.w_hat);
    cols(res.w_true);
    if (p.law.input_law) cols(res.d_hat);
    out += '\n';
  }
  return out;
}

std::string summary_json(const Problem& p, const SimulationResult& res, const std::string& source,
                         const std::vector<std::string>& overrides) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["name"] = p.name;
  j["status"] = SimulationResult::status_name(res.status);
  if (!res.message.empty()) j["message"] = res.message;
  j["duration_s"] = p.run.duration_s;
  j["t_end_s"] = res.t_end;
  j["step_s"] = p.run.step_s;
  j["steps"] = res.steps;
  j["law"] = LawOptions::kind_name(p.law.kind);
  j["modification"] = LawOptions::modification_name(p.law.modification);
  j["metrics"] = {{"max_e", res.metrics.max_e},
                  {"rms_e", res.metrics.rms_e},
                  {"max_e_last_half", res.metrics.max_e_last_half},
                  {"max_u", res.metrics.max_u},
                  {"tv_u", res.metrics.tv_u},
                  {"udot2", res.metrics.udot2},
                  {"tail_start_s", p.run.tail_start_s},
                  {"max_e_tail", res.metrics.max_e_tail},
                  {"max_w_tilde_tail", res.metrics.max_w_tilde_tail},
                  {"limit_time_s", res.metrics.limit_time_s},
                  {"max_abs_e_by_state", std::vector<double>(res.metrics.max_abs_e.data(),
                                                             res.metrics.max_abs_e.data() + res.metrics.max_abs_e.size())}};
  auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  j["metrics"]["max_abs_x_by_state"] = vec(res.metrics.max_abs_x);
  j["metrics"]["max_abs_xm_by_state"] = vec(res.metrics.max_abs_xm);
  if (res.metrics.settle_time_s.size() > 0) {
    j["metrics"]["settle_band"] = vec(p.run.settle_band);
    j["metrics"]["settle_time_s_by_state"] = vec(res.metrics.settle_time_s);
  }
  const BoundReport br = bound_report(p);
  if (br.applicable) {
    j["bounds"] = {{"w_star", br.w_star},
                   {"delta_star", br.delta_star},
                   {"psi1_inf", br.psi1_inf},
                   {"rigorous_lambda", br.rigorous_lambda},
                   {"rigorous_e_bound", br.rigorous_e_bound},
                   {"max_e_last_half_within_rigorous", res.metrics.max_e_last_half <= br.rigorous_e_bound}};
  } else {
    j["bounds"] = {{"applicable", false}, {"reason", br.reason}};
  }
  j["lyapunov_residual"] = p.lyapunov_residual;
  ordered_json seeds = ordered_json::array();
  auto seed_of = [&](const Signal& sg) {
    if (sg.kind == Signal::Kind::kNoise) seeds.push_back(sg.seed);
  };
  seed_of(p.w_signal);
  seed_of(p.unmatched_signal);
  for (const auto& sg : p.r) seed_of(sg);
  j["provenance"] = {{"program", "dfmrac"},
                     {"version", kVersion},
                     {"git_commit", kGitCommit},
                     {"scenario", source},
                     {"overrides", overrides},
                     {"seeds", seeds}};
  return j.dump(2) + "\n";
}

void write_simulation(const std::string& dir, const Problem& p, const SimulationResult& res,
                      const std::string& source, const std::vector<std::string>& overrides) {
  ensure_writable_dir(dir);
  AtomicFiles files;
  files.stage((fs::path(dir) / "trajectory.csv").string(), trajectory_csv(p, res));
  files.stage((fs::path(dir) / "summary.json").string(), summary_json(p, res, source, overrides));
  files.commit();
}

}  // namespace dfmrac
