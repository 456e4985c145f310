#pragma once
// Shared helpers for the tests: scenario paths and small builders.
#include <string>
#include <vector>

#include "dfmrac/scenario.hpp"

namespace dfmrac::test {

inline std::string scenario_path(const std::string& name) {
  return std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/" + name;
}

inline Problem load(const std::string& name, const std::vector<std::string>& sets = {}) {
  return load_scenario(scenario_path(name), sets);
}

}  // namespace dfmrac::test
