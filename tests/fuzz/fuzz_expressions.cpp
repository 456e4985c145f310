// Fuzz target: the expression keys (issue 33). Input lines are, in order, plant.drift[1] (the second
// state's drift; the first is x2), uncertainty.delta[0] and uncertainty.functions[0 .. ] of a
// two-state plant with an expressions basis, each written as a TOML string with every byte escaped.
// The scenario must load or be refused with one line; a loaded one runs 50 steps, which must end
// completed or diverged (a NaN from an expression is a divergence, not a crash).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "fuzz_check.hpp"

namespace {

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const unsigned char c : s) {
    char buf[8];
    if (c == '"' || c == '\\' || c < 0x20 || c >= 0x7f) {
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> lines;
  std::istringstream is(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(is, line) && lines.size() < 8;) lines.push_back(line);
  while (lines.size() < 3) lines.push_back("x1");
  std::string functions;
  for (std::size_t i = 2; i < lines.size(); ++i) functions += (i > 2 ? ", " : "") + toml_string(lines[i]);
  const std::string text =
      "[parameters]\nk = 2.0\n[plant]\nA = [[0.0, 1.0], [0.0, 0.0]]\nB = [[0.0], [1.0]]\n"
      "drift = [\"x2\", " +
      toml_string(lines[0]) +
      "]\n"
      "[uncertainty]\nbasis = \"expressions\"\ndelta = [" +
      toml_string(lines[1]) +
      "]\n"
      "functions = [" +
      functions +
      "]\n"
      "[reference]\nAm = [[0.0, 1.0], [-1.0, -1.4]]\nBm = [[0.0], [1.0]]\n"
      "signals = {kind = \"sine\", amplitude = 0.5}\n"
      "[law]\nkind = \"dfmrac\"\nQ = [[1.0, 0.0], [0.0, 1.0]]\n"
      "[law.dfmrac]\nomega1 = 0.5\ngamma2 = 10.0\ntau_s = 0.01\n"
      "[run]\nduration_s = 0.05\nstep_s = 0.001\n";
  dfmrac::fuzz::expect_clean([&] {
    const dfmrac::Problem p = dfmrac::parse_scenario(text, "fuzz.toml");
    const dfmrac::SimulationResult r = dfmrac::simulate(p);
    if (!r.completed() && r.message.empty()) {
      std::fprintf(stderr, "fuzz: a run that did not complete has no message\n");
      std::abort();
    }
  });
  return 0;
}
