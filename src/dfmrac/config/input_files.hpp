#pragma once
// The files a run reads, so that no output of the run replaces one of them.
//
// While an InputScope lives, every input file read through the readers (a scenario, a study,
// tuning, batch or margin file, a {file = ...} matrix) is recorded by its device and inode.
// check_output_file (io.hpp) then refuses an output path that is the same file as one of them,
// whatever the path says (a relative path, a symlink, a hard link). The program opens one scope
// for its whole run; the Python module one per call; a library user may open one around a run.
#include <sys/types.h>

#include <string>

namespace dfmrac {

class InputScope {
 public:
  /// The outermost scope starts an empty record; nested scopes share it.
  InputScope();
  ~InputScope();
  InputScope(const InputScope&) = delete;
  InputScope& operator=(const InputScope&) = delete;
};

/// Records the file (device, inode) read as `path`, if a scope is open. Thread-safe.
void record_input_file(dev_t device, ino_t inode, const std::string& path);

/// The same for a file that another program reads for the run (a gnuplot script, a trajectory it
/// plots); nothing if `path` does not exist.
void record_input_path(const std::string& path);

/// The path under which the file at `path` was read as an input in the open scope, or "" if it
/// was not (or `path` does not exist, or no scope is open).
std::string input_file_at(const std::string& path);

}  // namespace dfmrac
