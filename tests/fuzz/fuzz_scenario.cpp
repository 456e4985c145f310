// Fuzz target: scenario files. A scenario that parses is also simulated for a few steps, so that
// the validation is checked against what the kernel needs (sizes, finite values, delays).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dfmrac::fuzz::expect_clean([&] {
    dfmrac::Problem p = dfmrac::parse_scenario(text, dfmrac::fuzz::data_dir() + "/scenario.toml");
    p.run.duration_s = p.run.step_s * static_cast<double>(std::min(20L, p.steps()));
    (void)dfmrac::simulate(p);
  });
  return 0;
}
