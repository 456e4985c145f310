// Fuzz target: tuning files. A file that parses is mapped from the middle of the unit cube to
// scenario overrides, which every scenario must accept (nothing is simulated).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dfmrac/scenario.hpp"
#include "dfmrac/tune.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dfmrac::fuzz::expect_clean([&] {
    const dfmrac::TuneSpec spec = dfmrac::parse_tune(text, dfmrac::fuzz::data_dir() + "/tune.toml");
    const std::vector<double> x = dfmrac::to_physical(spec, std::vector<double>(spec.variables.size(), 0.5));
    for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
      std::vector<std::string> o = spec.scenarios[s].overrides;
      const auto t = dfmrac::tune_overrides(spec, s, x);
      o.insert(o.end(), t.begin(), t.end());
      (void)dfmrac::parse_scenario(spec.scenarios[s].text, spec.scenarios[s].path, o);
    }
  });
  return 0;
}
