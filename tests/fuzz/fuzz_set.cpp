// Fuzz target: `--set key=value` overrides (one per input line) applied to the VI.A scenario.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "dfmrac/scenario.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string base = dfmrac::read_text_file(dfmrac::fuzz::data_dir() + "/vi_a.toml");
  std::vector<std::string> sets;
  std::istringstream is(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(is, line);) sets.push_back(line);
  dfmrac::fuzz::expect_clean(
      [&] { (void)dfmrac::parse_scenario(base, dfmrac::fuzz::data_dir() + "/vi_a.toml", sets); });
  return 0;
}
