#pragma once
// Validating an input file without running it (`dfmrac check FILE`): the file's kind is found from
// its top-level tables (a [study], [tune], [margin] table, a [batch] table or [[run]] list, else a
// scenario), and the file is read exactly as its command reads it, with every scenario it names
// built (the nominal design, P, the matching conditions). Bad input throws the command's InputError.
#include <string>
#include <vector>

namespace dfmrac {

struct CheckReport {
  std::string kind;     ///< "scenario", "study", "tune", "batch" or "margin"
  std::string summary;  ///< one line: what the file describes
};

/// `overrides` apply to a scenario, and to every run of a batch (as the commands' --set do);
/// for the other kinds they are refused.
CheckReport check_file(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace dfmrac
