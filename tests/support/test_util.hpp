#pragma once
// Shared helpers for the tests: scenario paths and small builders.
#include <random>
#include <string>
#include <vector>

#include "dfmrac/scenario.hpp"

namespace dfmrac::test {

/// Uniform(-1, 1) entries drawn from `g`: the tests' seeded stand-in for Eigen's Random, which
/// reads the process-wide std::rand state.
inline Eigen::MatrixXd uniform_matrix(Eigen::Index rows, Eigen::Index cols, std::mt19937& g) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) M(i, j) = u(g);
  return M;
}
inline Eigen::VectorXd uniform_vector(Eigen::Index n, std::mt19937& g) { return uniform_matrix(n, 1, g); }

inline std::string scenario_path(const std::string& name) {
  return std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/" + name;
}

inline Problem load(const std::string& name, const std::vector<std::string>& sets = {}) {
  return load_scenario(scenario_path(name), sets);
}

// A 6-state plant with m inputs, sigma = x, a 5 s square-wave weight and the Optimal row.
inline Problem optimal_row_problem(int m) {
  std::mt19937 g(7);
  const int n = 6;
  Problem p;
  p.A = -2.0 * Eigen::MatrixXd::Identity(n, n) + 0.3 * uniform_matrix(n, n, g);  // Gershgorin: Hurwitz
  p.B = uniform_matrix(n, m, g);
  p.Am = p.A;
  p.Bm = p.B * uniform_matrix(m, 1, g);
  p.W0 = 0.1 * uniform_matrix(n, m, g);
  p.w_signal.kind = Signal::Kind::kSquare;
  p.w_signal.period_s = 5.0;
  Signal r;
  r.kind = Signal::Kind::kSine;
  p.r.push_back(r);
  p.law.kind = LawOptions::Kind::kDfmrac;
  p.law.Q = Eigen::MatrixXd::Identity(n, n);
  p.law.omega1 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  p.law.gamma2 = Eigen::VectorXd::Constant(1, 10.0);
  p.law.tau_s = 0.01;
  p.law.modification = LawOptions::Modification::kOptimal;
  p.law.kappa = 0.05;
  p.run.duration_s = 2.0;
  p.validate();
  return p;
}

}  // namespace dfmrac::test
