// Runs a scenario through the installed library: consumer SCENARIO. Prints the status and max|e|
// with 17 digits, so the test can compare them with the installed program's summary.json.
#include <cstdio>
#include <dfmrac/scenario.hpp>
#include <dfmrac/simulator.hpp>
#include <dfmrac/version.hpp>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer SCENARIO\n");
    return 2;
  }
  try {
    const dfmrac::SimulationResult r = dfmrac::simulate(dfmrac::load_scenario(argv[1], {}));
    std::printf("dfmrac %s: %s max_e %.17g\n", dfmrac::kVersion, r.completed() ? "completed" : "diverged",
                r.metrics.max_e);
    return r.completed() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
