// Fuzz target: study files. A bounds study that parses is evaluated at its first and last points.
#include <cstddef>
#include <cstdint>
#include <string>

#include "dfmrac/study.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dfmrac::fuzz::expect_clean([&] {
    const dfmrac::StudySpec spec = dfmrac::parse_study(text, dfmrac::fuzz::data_dir() + "/study.toml");
    (void)spec.header();
    if (spec.kind == "bounds") {
      (void)dfmrac::evaluate_point(spec, spec.point(0));
      (void)dfmrac::evaluate_point(spec, spec.point(spec.points() - 1));
    }
  });
  return 0;
}
