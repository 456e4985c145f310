#pragma once
// Writing results whole or not at all: each file goes to a temporary name in the target folder
// and is renamed into place once complete, so a crash never leaves half a file.
#include <string>
#include <vector>

#include "dfmrac/problem.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/analysis.hpp"

namespace dfmrac {

/// Creates `dir` (and parents). Throws IoError naming the folder if it cannot be created or
/// written.
void ensure_writable_dir(const std::string& dir);

/// A set of files that appear together: `stage` writes each to a temporary name, `commit`
/// renames them all into place; the destructor removes whatever was not committed.
class AtomicFiles {
 public:
  AtomicFiles() = default;
  AtomicFiles(const AtomicFiles&) = delete;
  AtomicFiles& operator=(const AtomicFiles&) = delete;
  ~AtomicFiles();
  void stage(const std::string& path, const std::string& contents);
  void commit();

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  // (temporary, final)
};

/// trajectory.csv: t, r_i, x_i, xm_i, e_i, u_i, what_<i>_<j>, w_<i>_<j>, dhat_i (when the input
/// law is on). 1-based indices; W entries by (row, column) of the s x m matrix.
std::string trajectory_csv(const Problem& p, const SimulationResult& res);

/// summary.json: status, message, run length, metrics, bound values where they apply, and
/// provenance (program version, git commit, scenario source, overrides, seeds).
std::string summary_json(const Problem& p, const SimulationResult& res, const std::string& source,
                         const std::vector<std::string>& overrides);

/// Writes DIR/trajectory.csv and DIR/summary.json together.
void write_simulation(const std::string& dir, const Problem& p, const SimulationResult& res,
                      const std::string& source, const std::vector<std::string>& overrides);

}  // namespace dfmrac
