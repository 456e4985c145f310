#pragma once
// What a resumable run was started from, so that a resume continues the same work or refuses.
//
// A fingerprint is a list of named parts, each the 64-bit FNV-1a hash of its bytes: the study or
// tuning file as parsed (comments and layout do not count), every scenario it reaches as parsed
// with its overrides, every data file ({file = "..."}) those name, and the program's version and
// commit. It is written as one JSON line at the top of a .partial stream and into metadata.json.
// FNV-1a detects changes; it is not a cryptographic hash (nothing here defends against forgery).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dfmrac {

std::uint64_t fnv1a64(const std::string& bytes);
/// 16 lower-case hex digits.
std::string hex64(std::uint64_t v);

class Fingerprint {
 public:
  void add(const std::string& what, const std::string& bytes);
  /// `what` names the part by its role ("the study file"), not its path, so that a resume from
  /// another working folder matches. TOML text as parsed and written back by toml++ (so comments and layout do not
  /// count), after `overrides`; for a scenario, every {file = ...} table in it adds that file's bytes.
  void add_toml(const std::string& what, const std::string& text, const std::string& source,
                const std::vector<std::string>& overrides = {}, bool data_files = false);
  void add_program();

  /// {"what": "hash", ...} on one line.
  std::string json() const;
  /// Parses json(); false if `line` is not a fingerprint.
  static bool parse(const std::string& line, Fingerprint& out);
  /// "" if equal, else one phrase naming what changed ("the scenario 'a.toml' changed").
  std::string difference(const Fingerprint& before) const;

  const std::vector<std::pair<std::string, std::string>>& parts() const { return parts_; }

 private:
  std::vector<std::pair<std::string, std::string>> parts_;
};

/// A resumable stream (OUT.partial, history.csv.partial) is: stream_head(fingerprint), the CSV
/// header, then one checked_row per row. The final file is the header and the plain rows.
constexpr const char* kStreamTag = "#dfmrac-fingerprint ";
std::string stream_head(const Fingerprint& f);
/// `line` (a CSV row ending in a newline) with ",#<FNV-1a of the row>" before the newline.
std::string checked_row(const std::string& line);
/// InputError "PREFIX: <what changed> since it was started; rerun without --resume" unless
/// `before` equals `now`.
void require_same_inputs(const Fingerprint& now, const Fingerprint& before, const std::string& prefix);
/// Checks a stream's first line: InputError "PREFIX: ..." if it is not a fingerprint line or if its
/// inputs differ from `now`. Returns the offset just after the line.
std::size_t check_stream_head(const std::string& text, const Fingerprint& now, const std::string& prefix);
/// The row of a checked stream line (without its newline), or false if its checksum is wrong.
bool unchecked_row(const std::string& stream_line, std::string& row);

}  // namespace dfmrac
