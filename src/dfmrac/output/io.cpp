#include "dfmrac/output/io.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dfmrac/bounds.hpp"
#include "dfmrac/config/input_files.hpp"
#include "dfmrac/convergence.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/loop.hpp"
#include "dfmrac/version.hpp"

namespace fs = std::filesystem;

extern char** environ;

namespace dfmrac {

void ensure_writable_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError("output folder '" + dir + "': cannot create it (" + ec.message() + ")");
  if (::access(dir.c_str(), W_OK) != 0) throw IoError("output folder '" + dir + "': not writable");
}

void check_output_file(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;  // absent
  const std::string input = input_file_at(path);
  if (!input.empty())
    throw IoError("output '" + path + "' is the input '" + input +
                  "' that this run reads: refusing to replace it (give another output path)");
  if (S_ISREG(st.st_mode)) return;
  const char* what = S_ISLNK(st.st_mode) ? "a symlink" : S_ISDIR(st.st_mode) ? "a folder" : "not a regular file";
  throw IoError("output '" + path + "' exists and is " + what + ": refusing to replace it (give a new path)");
}

void check_output_subdir(const std::string& dir) {
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) return;  // absent: created by ensure_output_subdir
  if (S_ISDIR(st.st_mode)) return;
  const char* what = S_ISLNK(st.st_mode) ? "a symlink" : "not a folder";
  throw IoError("output folder '" + dir + "' exists and is " + what +
                ": refusing to write into it (remove it or give a new --out)");
}

void ensure_output_subdir(const std::string& dir) {
  check_output_subdir(dir);
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
    throw IoError("output folder '" + dir + "': cannot create it (" + std::strerror(errno) + ")");
  check_output_subdir(dir);  // a symlink put there in between is refused too
}

namespace {
// An exclusive lock on the open `fd`, or IoError (the descriptor is closed then).
void lock_or_throw(int fd, const std::string& path) {
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return;
  ::close(fd);
  throw IoError("output '" + path + "' is in use by another dfmrac run (locked); wait for it or choose another --out");
}

// Writes all of `text` to `fd`, or IoError naming `path` (a short write is a full disk).
void write_all(int fd, const std::string& text, const std::string& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw IoError("cannot write '" + path + "' (" + std::strerror(n < 0 ? errno : ENOSPC) + ")");
    done += static_cast<std::size_t>(n);
  }
}
}  // namespace

OutputLock::OutputLock(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError("output '" + dir + "': cannot open it to lock it (" + std::strerror(errno) + ")");
  lock_or_throw(fd, dir);
  fd_ = fd;
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);
}

PartialStream::PartialStream(const std::string& path, bool keep) : path_(path) {
  check_output_file(path);
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK, 0644);
  if (fd < 0) {
    if (errno == ELOOP) throw IoError("output '" + path + "' is a symlink: refusing to write through it");
    throw IoError("cannot write '" + path + "' (" + std::strerror(errno) + ")");
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw IoError("output '" + path + "' exists and is not a regular file: refusing to write to it");
  }
  lock_or_throw(fd, path);
  // A throwing constructor runs no destructor: close the descriptor before each throw below.
  ssize_t got = 0;
  char buf[65536];
  while (keep && (got = ::read(fd, buf, sizeof buf)) > 0) previous_.append(buf, static_cast<std::size_t>(got));
  if (got < 0 || (!keep && ::ftruncate(fd, 0) != 0)) {
    const int err = errno;
    ::close(fd);
    throw IoError("cannot " + std::string(keep ? "read" : "write") + " '" + path + "' (" + std::strerror(err) + ")");
  }
  fd_ = fd;
}

PartialStream::~PartialStream() {
  if (fd_ >= 0) ::close(fd_);
}

void PartialStream::truncate(std::size_t bytes) {
  if (::ftruncate(fd_, static_cast<off_t>(bytes)) != 0 || ::lseek(fd_, static_cast<off_t>(bytes), SEEK_SET) < 0)
    throw IoError("cannot write '" + path_ + "' (" + std::strerror(errno) + ")");
}

void PartialStream::write(const std::string& text) { write_all(fd_, text, path_); }

void PartialStream::remove() { ::unlink(path_.c_str()); }

// The program on PATH, or "" (what execvp would run).
std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t colon = dirs.find(':', start);
    const std::string d = dirs.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (std::string candidate = (d.empty() ? std::string(".") : d) + "/" + name; ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return "";
}

void check_plot_step(const std::string& script) {
  struct stat st {};
  if (::stat(script.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || ::access(script.c_str(), R_OK) != 0)
    throw IoError("plot script '" + script + "': not a readable file");
  record_input_path(script);
  if (find_on_path("gnuplot").empty())
    throw IoError("plot script '" + script + "': gnuplot is not on PATH (install gnuplot-nox)");
}

namespace {

// The regular files in `dir` and its subfolders (two levels down) with their modification times
// and sizes: what a plot step changed is what differs afterwards.
using FileStates = std::map<std::string, std::pair<fs::file_time_type, std::uintmax_t>>;
FileStates file_states(const std::string& dir) {
  FileStates states;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it.depth() >= 2) it.disable_recursion_pending();
    if (it->is_regular_file(ec) && !it->is_symlink(ec))
      states[it->path().string()] = {it->last_write_time(ec), it->file_size(ec)};
  }
  return states;
}

// After a failed plot step: removes the files it created or changed (a half-drawn figure), and
// names them for the message.
std::string remove_changed(const std::string& dir, const FileStates& before) {
  std::string removed;
  for (const auto& [path, state] : file_states(dir)) {
    const auto was = before.find(path);
    if (was != before.end() && was->second == state) continue;
    std::error_code ec;
    if (fs::remove(path, ec))
      removed += (removed.empty() ? "" : ", ") + fs::path(path).lexically_relative(dir).string();
  }
  return removed.empty() ? "" : "; removed what it had drawn: " + removed;
}

}  // namespace

void run_plot_step(const std::string& script, const std::string& dir) {
  const std::string abs_script = fs::absolute(script).string();
  const auto before = file_states(dir);
  // gnuplot's messages go to a temporary file; on failure its first error line is reported.
  char log[] = "/tmp/dfmrac_plot_XXXXXX";
  const int log_fd = ::mkstemp(log);
  if (log_fd < 0) throw IoError("plot step: cannot create a temporary log (" + std::string(std::strerror(errno)) + ")");
  ::close(log_fd);
  register_temporary(log);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addchdir_np(&fa, dir.c_str());
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, log, O_WRONLY | O_TRUNC, 0);
  std::string a0 = "gnuplot", a1 = "-e", a2 = "dir='.'";
  std::string a3 = abs_script;
  char* argv[] = {a0.data(), a1.data(), a2.data(), a3.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  int status = 0;
  if (rc == 0)
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  std::string first_error;
  {
    std::ifstream is(log);
    for (std::string line; std::getline(is, line);)
      if (!line.empty() && line.find_first_not_of(" \t^") != std::string::npos) {
        first_error = line;
        if (line.find("rror") != std::string::npos) break;
      }
  }
  ::unlink(log);
  unregister_temporary(log);
  if (rc != 0)
    throw IoError("plot step: cannot start gnuplot (" + std::string(std::strerror(rc)) + "); the data outputs in '" +
                  dir + "' are complete");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw IoError("plot step: gnuplot " + abs_script + " failed (" + first_error + ")" + remove_changed(dir, before) +
                  "; the data outputs in '" + dir + "' are complete");
}

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted_field = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted_field && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"', ++i;
    } else if (c == '"') {
      quoted_field = !quoted_field;
    } else if (c == ',' && !quoted_field) {
      out.emplace_back();
    } else if (c != '\r') {
      out.back() += c;
    }
  }
  return out;
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string md_cell(const std::string& text) {
  std::string out;
  for (char c : text)
    out += c == '|' ? std::string("\\|") : c == '\n' || c == '\r' ? std::string(" ") : std::string(1, c);
  return out;
}

AtomicFiles::~AtomicFiles() {
  for (auto& [tmp, fin] : staged_) {
    ::unlink(tmp.c_str());
    unregister_temporary(tmp);
  }
}

void AtomicFiles::stage(const std::string& path, const std::string& contents) {
  check_output_file(path);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  ::unlink(tmp.c_str());  // a stale one of a process with our pid (never a symlink's target: unlink removes the link)
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0)
    throw IoError("cannot write '" + path + "': cannot create a temporary file there (" + std::strerror(errno) + ")");
  register_temporary(tmp);
  staged_.emplace_back(tmp, path);
  try {
    write_all(fd, contents, path);
  } catch (const IoError&) {
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) throw IoError("cannot write '" + path + "': close failed (" + std::strerror(errno) + ")");
}

void AtomicFiles::commit() {
  for (auto& [tmp, fin] : staged_) {
    check_output_file(fin);
    if (::rename(tmp.c_str(), fin.c_str()) != 0)
      throw IoError("cannot write '" + fin + "': rename failed (" + std::strerror(errno) + ")");
    unregister_temporary(tmp);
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
  const bool w_true = !p.has_delta();  // with uncertainty.delta there is no W(t) in the basis
  for (int j = 1; j <= m && w_true; ++j)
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
    if (w_true) cols(res.w_true);
    if (p.law.input_law) cols(res.d_hat);
    out += '\n';
  }
  return out;
}

namespace {

using nlohmann::ordered_json;

std::vector<double> vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// summary.json's "metrics": every metric over its window (NaN, written null, where the run never
// reached it).
ordered_json metrics_json(const Problem& p, const SimulationResult& res) {
  ordered_json out;
  out = {{"max_e", res.metrics.max_e},
         {"rms_e", res.metrics.rms_e},
         {"max_e_last_half", res.metrics.max_e_last_half},
         {"max_u", res.metrics.max_u},
         {"tv_u", res.metrics.tv_u},
         {"udot2", res.metrics.udot2},
         {"tail_start_s", p.run.tail_start_s},
         {"max_e_tail", res.metrics.max_e_tail},
         {"max_w_tilde_tail", res.metrics.max_w_tilde_tail},
         {"rms_w_tilde_tail", res.metrics.rms_w_tilde_tail},
         {"rms_w_tail", res.metrics.rms_w_tail},
         {"max_residual_tail", res.metrics.max_residual_tail},
         {"rms_residual_tail", res.metrics.rms_residual_tail},
         {"limit_time_s", res.metrics.limit_time_s},
         {"max_abs_e_by_state", std::vector<double>(res.metrics.max_abs_e.data(),
                                                    res.metrics.max_abs_e.data() + res.metrics.max_abs_e.size())}};
  out["max_abs_x_by_state"] = vec(res.metrics.max_abs_x);
  out["max_abs_xm_by_state"] = vec(res.metrics.max_abs_xm);
  if (res.metrics.limit_time_by_channel_s.size() > 0) {
    out["limit_time_by_channel_s"] = vec(res.metrics.limit_time_by_channel_s);
    out["max_abs_command_by_channel"] = vec(res.metrics.max_abs_command);
    out["max_abs_deflection_by_channel"] = vec(res.metrics.max_abs_deflection);
  }
  if (res.metrics.settle_time_s.size() > 0) {
    out["settle_band"] = vec(p.run.settle_band);
    out["settle_time_s_by_state"] = vec(res.metrics.settle_time_s);
  }
  const Metrics& m = res.metrics;
  ordered_json step;
  if (m.step_overshoot_pct.size() == 0) {
    step["applicable"] = false;
    step["reason"] = m.step_response_reason.empty() ? "the run did not measure them" : m.step_response_reason;
  } else {
    step["applicable"] = true;
    step["band"] = p.run.step_band;
    step["overshoot_pct_by_state"] = vec(m.step_overshoot_pct);
    step["rise_time_s_by_state"] = vec(m.step_rise_time_s);
    step["settling_time_s_by_state"] = vec(m.step_settling_time_s);
    step["peak_time_s_by_state"] = vec(m.step_peak_time_s);
    step["null"] = "a state the command does not move, a figure never reached, or a run that diverged";
  }
  out["step_response"] = step;
  return out;
}

// summary.json's "step_check": each metric's relative change at half the step.
ordered_json step_check_json(const StepCheck& c) {
  ordered_json changes = ordered_json::object();
  for (const auto& [name, v] : c.changes)
    changes[name] = std::isfinite(v) ? ordered_json(v) : ordered_json("a number at one step only");
  return {{"step_s", c.step_s},
          {"half_step_s", c.step_s / 2.0},
          {"tolerance", c.tolerance},
          {"converged", c.converged},
          {"status_at_half_step", c.status_half},
          {"max_relative_change", std::isfinite(c.max_change) ? ordered_json(c.max_change) : ordered_json()},
          {"worst", c.worst},
          {"relative_change", changes},
          {"summary", c.summary()}};
}

// summary.json's "bounds": the theorem whose assumptions were checked, and its bound only where
// they hold.
ordered_json bounds_json(const Problem& p, const SimulationResult& res) {
  const BoundReport br = bound_report(p);
  // The theorem whose assumptions were checked; a law row only where its bound is reported.
  ordered_json out = {{"theorem", br.theorem},
                      {"law_row", br.applicable ? nlohmann::ordered_json(br.law_row) : nlohmann::ordered_json()},
                      {"applicable", br.applicable}};
  if (br.applicable) {
    out["w_star"] = br.w_star;
    out["delta_star"] = br.delta_star;
    if (br.delta_d_star.size() > 0) out["delta_d_star"] = vec(br.delta_d_star);
    out["psi1_inf"] = br.psi1_inf;
    out["rigorous_lambda"] = br.rigorous_lambda;
    out["rigorous_e_bound"] = br.rigorous_e_bound;
    // A limsup bound says nothing about a run that ended early: no comparison is made then.
    if (res.completed() && !std::isnan(res.metrics.max_e_last_half)) {
      out["max_e_last_half_within_rigorous"] = res.metrics.max_e_last_half <= br.rigorous_e_bound;
    } else {
      out["max_e_last_half_within_rigorous"] = nullptr;
      out["comparison"] = "not made: the run did not complete (" + res.message + ")";
    }
  } else {
    out["reason"] = br.reason;
  }
  return out;
}

// summary.json's "concurrent_learning": the history stack at the end and the law's guarantee, its
// rate only where its assumptions hold (docs/theory.md section 11).
ordered_json concurrent_learning_json(const Problem& p, const SimulationResult& res) {
  const HistoryStackReport& h = *res.history_stack;
  const ConvergenceReport c = concurrent_learning_report(p, res);
  auto number_or_null = [](double v) { return std::isnan(v) ? ordered_json() : ordered_json(v); };
  ordered_json g = {{"guarantee", ConvergenceReport::kGuarantee}, {"applicable", c.applicable}};
  if (c.applicable) {
    g["full_rank_time_s"] = c.full_rank_time_s;
    g["rate_per_s"] = c.rate;
    g["rate_terms"] = {{"lambda_min_Q_over_lambda_max_P", c.lambda_min_q_over_p},
                       {"two_wc_gamma_min_lambda_min_Omega", c.stack_rate}};
    g["last_change_time_s"] = c.last_change_time_s;
    g["final_rate_per_s"] = c.final_rate;
  } else {
    g["reason"] = c.reason;
  }
  return {{"capacity", h.capacity},
          {"points", h.size},
          {"replacements", h.replacements},
          {"full_rank_time_s", number_or_null(h.full_rank_time_s)},
          {"lambda_min_Omega", h.lambda_min},
          {"lambda_min_Omega_at_full_rank", h.full_rank() ? ordered_json(h.lambda_min_at_full_rank) : ordered_json()},
          {"convergence", g}};
}

// summary.json's "loop": the margins of the loop with the weights frozen at the run's last grid
// point (loop.hpp); for a run that diverged or is not converged in h, the reason only.
ordered_json loop_summary_json(const Problem& p, const SimulationResult& res) {
  LoopAnalysis a;
  if (const std::string why = not_a_freeze_point(res); !why.empty()) {
    a.reason = why;
  } else {
    a = loop_analysis(p, last_point(p, res));
  }
  return ordered_json::parse(loop_json(a, false, false));
}

// summary.json's "l1": L1 adaptive control's condition, its numbers only where its assumptions hold
// (docs/theory.md section 12).
ordered_json l1_json(const Problem& p) {
  const L1Report r = l1_report(p);
  ordered_json out = {{"guarantee", L1Report::kGuarantee}, {"applicable", r.applicable}};
  if (!std::isnan(r.condition)) {
    out["norm_G_L1"] = r.norm_g;
    out["L"] = r.lipschitz;
    out["norm_G_L1_times_L"] = r.condition;
    out["omega_values_checked"] = 21;
  }
  if (!r.applicable) out["reason"] = r.reason;
  return out;
}

// summary.json's "design": the nominal gains, the reference model, P of (9), the poles of Am.
ordered_json design_json(const Problem& p) {
  auto rows = [](const Eigen::MatrixXd& M) {
    ordered_json a = ordered_json::array();
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      ordered_json row = ordered_json::array();
      for (Eigen::Index k = 0; k < M.cols(); ++k) row.push_back(M(i, k));
      a.push_back(row);
    }
    return a;
  };
  ordered_json poles = ordered_json::array();
  const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(p.Am, false).eigenvalues();
  for (Eigen::Index i = 0; i < eig.size(); ++i) poles.push_back({eig(i).real(), eig(i).imag()});
  return {{"K1", rows(p.K1)}, {"K2", rows(p.K2)}, {"Am", rows(p.Am)},
          {"Bm", rows(p.Bm)}, {"P", rows(p.P)},   {"closed_loop_poles", poles}};
}

// summary.json's "provenance": the program, the scenario and its overrides, the noise seeds.
ordered_json provenance_json(const Problem& p, const std::string& source, const std::vector<std::string>& overrides) {
  ordered_json seeds = ordered_json::array();
  auto seed_of = [&](const Signal& sg) {
    if (sg.kind == Signal::Kind::kNoise) seeds.push_back(sg.seed);
  };
  seed_of(p.w_signal);
  seed_of(p.unmatched_signal);
  for (const auto& sg : p.r) seed_of(sg);
  return {{"program", "dfmrac"}, {"version", kVersion},    {"git_commit", kGitCommit},
          {"scenario", source},  {"overrides", overrides}, {"seeds", seeds}};
}

}  // namespace

std::string summary_json(const Problem& p, const SimulationResult& res, const std::string& source,
                         const std::vector<std::string>& overrides) {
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
  // Labels only when the scenario gives them (plant.state_names, state_units, input_names).
  if (!p.state_names.empty() || !p.state_units.empty()) {
    ordered_json states = ordered_json::array();
    for (Eigen::Index i = 0; i < p.n(); ++i) {
      ordered_json s;
      s["column"] = "x_" + std::to_string(i + 1);
      if (!p.state_names.empty()) s["name"] = p.state_names[static_cast<std::size_t>(i)];
      if (!p.state_units.empty()) s["unit"] = p.state_units[static_cast<std::size_t>(i)];
      states.push_back(s);
    }
    j["states"] = states;
  }
  if (!p.input_names.empty()) j["inputs"] = p.input_names;
  j["metrics"] = metrics_json(p, res);
  if (res.step_check) j["step_check"] = step_check_json(*res.step_check);
  j["bounds"] = bounds_json(p, res);
  if (res.history_stack) j["concurrent_learning"] = concurrent_learning_json(p, res);
  if (p.law.kind == LawOptions::Kind::kL1) j["l1"] = l1_json(p);
  j["loop"] = loop_summary_json(p, res);
  j["lyapunov_residual"] = p.lyapunov_residual;
  j["design"] = design_json(p);
  j["provenance"] = provenance_json(p, source, overrides);
  return j.dump(2) + "\n";
}

void write_simulation(const std::string& dir, const Problem& p, const SimulationResult& res, const std::string& source,
                      const std::vector<std::string>& overrides) {
  ensure_writable_dir(dir);
  AtomicFiles files;
  files.stage((fs::path(dir) / "trajectory.csv").string(), trajectory_csv(p, res));
  files.stage((fs::path(dir) / "summary.json").string(), summary_json(p, res, source, overrides));
  files.commit();
}

}  // namespace dfmrac
