// Fuzz target: named-row CSV matrix files ({file = "name.csv"} in a scenario).
#include <cstddef>
#include <cstdint>
#include <string>

#include "dfmrac/config/toml_reader.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dfmrac::fuzz::expect_clean([&] {
    const Eigen::MatrixXd M = dfmrac::detail::parse_matrix_csv(text, "fuzz.csv", "plant.A");
    if (M.size() == 0 || !M.allFinite()) {
      std::fprintf(stderr, "fuzz: accepted an empty or non-finite matrix\n");
      std::abort();
    }
  });
  return 0;
}
