// Inputs of the cluster model (docs/cluster.md, scripts/bench/cluster_model.py): the cost of every
// point of a study on one thread, and the writer's (rank 0's) cost per row: unpacking a chunk of
// rows as they arrive and appending them to the stream.
// Run: build/bench/point_costs STUDY.toml COSTS.csv   (prints a summary; COSTS.csv: index,seconds)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "dfmrac/executor.hpp"
#include "dfmrac/study.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string row_text(long i, const std::vector<double>& pt, const std::vector<std::string>& out) {
  std::string row = std::to_string(i);
  for (double v : pt) row += "," + std::to_string(v);
  for (const auto& f : out) row += "," + f;
  return row + ",#0123456789abcdef\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: point_costs STUDY.toml COSTS.csv\n");
    return 2;
  }
  const dfmrac::StudySpec spec = dfmrac::load_study(argv[1]);
  std::vector<double> cost(static_cast<std::size_t>(spec.points()));
  std::vector<std::string> rows(cost.size());
  for (long i = 0; i < spec.points(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<double> pt = spec.point(i);
    const std::vector<std::string> out = dfmrac::evaluate_point(spec, pt);
    cost[static_cast<std::size_t>(i)] = seconds_since(t0);
    rows[static_cast<std::size_t>(i)] = row_text(i, pt, out);
  }
  // The writer's side, repeated over all rows 20 times: unpack each 16-row chunk, append, write.
  const std::size_t chunk = 16;
  std::vector<std::string> packed;
  for (std::size_t b = 0; b < rows.size(); b += chunk)
    packed.push_back(dfmrac::pack_strings(
        {rows.begin() + static_cast<long>(b), rows.begin() + static_cast<long>(std::min(rows.size(), b + chunk))}));
  const std::string sink = std::string(argv[2]) + ".sink";
  const auto t0 = std::chrono::steady_clock::now();
  for (int rep = 0; rep < 20; ++rep) {
    std::ofstream os(sink, std::ios::binary | std::ios::trunc);
    for (const auto& p : packed) {
      std::string text;
      for (const auto& r : dfmrac::unpack_strings(p)) text += r;
      os.write(text.data(), static_cast<std::streamsize>(text.size()));
      os.flush();
    }
  }
  const double per_row = seconds_since(t0) / (20.0 * static_cast<double>(rows.size()));
  std::remove(sink.c_str());
  std::ofstream csv(argv[2]);
  csv << "index,seconds\n";
  for (std::size_t i = 0; i < cost.size(); ++i) csv << i << ',' << cost[i] << '\n';
  csv << "# writer_seconds_per_row," << per_row << '\n';
  std::vector<double> sorted = cost;
  std::sort(sorted.begin(), sorted.end());
  double sum = 0.0;
  for (double c : cost) sum += c;
  const auto q = [&](double p) { return sorted[static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1))]; };
  std::printf("%zu points: mean %.3g ms, q05 %.3g, q50 %.3g, q95 %.3g, max %.3g ms; writer %.3g us per row\n",
              cost.size(), 1e3 * sum / static_cast<double>(cost.size()), 1e3 * q(0.05), 1e3 * q(0.5), 1e3 * q(0.95),
              1e3 * sorted.back(), 1e6 * per_row);
  return 0;
}
