#pragma once
// Writing results whole or not at all: each file goes to a temporary name in the target folder
// and is renamed into place once complete, so a crash never leaves half a file.
#include <string>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac {

/// Creates `dir` (and parents). Throws IoError naming the folder if it cannot be created or
/// written.
void ensure_writable_dir(const std::string& dir);

/// Throws IoError when `path` exists and is not a regular file (a symlink, a device, a FIFO, a
/// folder): an output is only ever created or replaced as a regular file. Also when `path` is a
/// file that the run reads as an input (input_files.hpp): an output never replaces an input.
void check_output_file(const std::string& path);

/// A folder that the program creates inside an output folder (a batch's run folder, a tuning
/// run's start/ and best/): IoError if it exists as anything but a folder, a symlink to a folder
/// included (no output is written through a symlink). check_output_subdir checks only (before any
/// work); ensure_output_subdir also creates it (its parent must exist).
void check_output_subdir(const std::string& dir);
void ensure_output_subdir(const std::string& dir);

/// An exclusive lock (flock) on an output folder or stream, held while the object lives; a second
/// dfmrac run on the same output fails at once with IoError.
class OutputLock {
 public:
  explicit OutputLock(const std::string& dir);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

/// The stream of a resumable output (OUT.partial, history.csv.partial): opened without following
/// a symlink, refused unless a regular file, locked against a second run, emptied unless
/// `keep` (a resume). Every write is checked: a short write (a full disk) is an IoError.
class PartialStream {
 public:
  PartialStream(const std::string& path, bool keep);
  ~PartialStream();
  PartialStream(const PartialStream&) = delete;
  PartialStream& operator=(const PartialStream&) = delete;

  const std::string& path() const { return path_; }
  /// What the file held when it was opened (empty unless `keep`).
  const std::string& previous() const { return previous_; }
  /// Cuts the file to its first `bytes` bytes and appends from there.
  void truncate(std::size_t bytes);
  void write(const std::string& text);
  /// Deletes the file (once its contents are safely elsewhere); the lock is held until destroyed.
  void remove();

 private:
  std::string path_, previous_;
  int fd_ = -1;
};

/// The program `name` on PATH (what execvp would run), or "".
std::string find_on_path(const std::string& name);

/// Checks, before any work, that a plot step can run: the script is a readable regular file and
/// gnuplot is on PATH. IoError otherwise.
void check_plot_step(const std::string& script);
/// Runs gnuplot on `script` inside `dir` (as its working folder, with dir = '.'), without a shell:
/// the paths are passed as data. IoError in one line if it fails; the data outputs stay.
void run_plot_step(const std::string& script, const std::string& dir);

/// A set of files that appear together: `stage` writes each to a temporary name (created
/// exclusively, never through a symlink; removed if a signal ends the program), `commit` renames
/// them all into place; the destructor removes whatever was not committed. A target that exists
/// and is not a regular file is refused (check_output_file).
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

/// The fields of one CSV line as csv_field writes them ("..." with "" for a quote inside).
std::vector<std::string> csv_fields(const std::string& line);
/// One CSV field as RFC 4180 writes it: quoted when it holds a comma, a quote, CR or LF, with
/// quotes doubled (line breaks kept inside the quotes).
std::string csv_field(const std::string& text);
/// Text for a Markdown table cell: '|' escaped, line breaks as spaces.
std::string md_cell(const std::string& text);

/// trajectory.csv: t, r_i, x_i, xm_i, e_i, u_i, what_<i>_<j>, w_<i>_<j>, dhat_i (when the input
/// law is on). 1-based indices; W entries by (row, column) of the s x m matrix.
std::string trajectory_csv(const Problem& p, const SimulationResult& res);

/// summary.json: status, message, run length, metrics, bound values where they apply, and
/// provenance (program version, git commit, scenario source, overrides, seeds).
std::string summary_json(const Problem& p, const SimulationResult& res, const std::string& source,
                         const std::vector<std::string>& overrides);

/// Writes DIR/trajectory.csv and DIR/summary.json together.
void write_simulation(const std::string& dir, const Problem& p, const SimulationResult& res, const std::string& source,
                      const std::vector<std::string>& overrides);

}  // namespace dfmrac
