#pragma once
// Strict reading of toml++ tables (internal): every key must be known, every value of the
// expected type, and every message names the full dotted key.
#include <toml++/toml.h>

#include <Eigen/Dense>
#include <set>
#include <string>
#include <vector>

namespace dfmrac::detail {

class TableReader {
 public:
  /// Throws InputError if `table` holds a key that is not in `allowed`.
  TableReader(const toml::table& table, std::string path, std::vector<std::string> allowed);

  bool has(const std::string& key) const { return table_.contains(key); }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }

  double number(const std::string& k, double fallback) const;
  long integer(const std::string& k, long fallback) const;
  /// An integer in [lo, hi] (checked as a 64-bit value before any narrowing), or InputError
  /// "key = value: need lo..hi".
  long integer_in(const std::string& k, long fallback, long lo, long hi) const;
  /// An array of 1-based indices, each an integer in [1, max], none twice; returned 0-based.
  /// Empty if absent or [] (so that --set key=[] unsets it). `what` names the indices in messages ("state index").
  std::vector<int> indices(const std::string& k, long max, const std::string& what) const;
  bool boolean(const std::string& k, bool fallback) const;
  std::string string(const std::string& k, const std::string& fallback) const;
  /// A name that becomes part of an output path: letters, digits, '_' or '-' only (so never
  /// "..", a "/" or a hidden file), 1 to 200 characters.
  std::string name(const std::string& k, const std::string& fallback) const;
  /// A matrix (array of arrays), or a number as 1 x 1, or a flat array as a column, or
  /// {file = "name.csv"} (a header row, then one row per line with its name first; the path is
  /// relative to the base folder); empty if the key is absent.
  Eigen::MatrixXd matrix(const std::string& k) const;
  /// The folder that {file = ...} paths are relative to.
  TableReader& with_base(std::string dir) {
    base_ = std::move(dir);
    return *this;
  }
  /// A number or a flat array; empty if absent.
  Eigen::VectorXd vector(const std::string& k) const;
  const toml::table* table(const std::string& k) const;
  /// An array of strings (e.g. set = ["key=value", ...]); empty if absent.
  std::vector<std::string> strings(const std::string& k) const;
  const toml::node* node(const std::string& k) const { return table_.get(k); }
  void require(const std::string& k, const char* what) const;

 private:
  const toml::table& table_;
  std::string path_;
  std::string base_;
};

/// Applies one `key.path=value` override; the value is read as TOML, or as a string if it
/// does not parse. Path segments may index arrays, 1-based as in the files, and an element of an
/// element: reference.signals[1].period_s, uncertainty.weights[2][1].
void apply_override(toml::table& root, const std::string& assignment);

/// The largest input file read (a scenario, a study, a tuning file, a CSV matrix): 64 MiB.
constexpr long long kMaxInputBytes = 64LL << 20;
/// The bytes of a regular file of at most kMaxInputBytes. Anything else (missing, unreadable, a
/// directory, a device, a FIFO, too large) is an InputError "PREFIX: why"; nothing blocks.
/// It is recorded as an input of the run (input_files.hpp) unless `record` is false (a run's own
/// earlier output that it continues, a finished tuning history).
std::string read_input_file(const std::string& path, const std::string& prefix, bool record = true);

/// Reads a named-row CSV matrix (header row; first column the row name). InputError naming `key`.
Eigen::MatrixXd read_matrix_csv(const std::string& path, const std::string& key);
/// The same from text; `source` names the file in messages.
Eigen::MatrixXd parse_matrix_csv(const std::string& text, const std::string& source, const std::string& key);

/// How deep tables and arrays may nest in an input (a scenario needs a few levels).
constexpr int kMaxNesting = 64;
/// InputError "SOURCE:LINE: ... nested more than 64 levels deep" for text nested deeper (table
/// headers, dotted keys, inline tables, arrays), found without parsing it.
void check_nesting(const std::string& text, const std::string& source);

/// `table` as TOML text for a person to read (best.toml): toml++'s layout, with every float written
/// as the shortest text that reads back to the same double (0.007, where toml++ 3.3, built without
/// floating-point std::to_chars, writes 0.0070000000000000001).
std::string toml_text(const toml::table& table);

/// Parses TOML text (after check_nesting); throws InputError with the source, line and the parser's message.
toml::table parse_toml(const std::string& text, const std::string& source);

}  // namespace dfmrac::detail
