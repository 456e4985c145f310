#pragma once
// Shared helpers for the tests: scenario paths and small builders.
#include <cstdlib>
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

// A 6-state plant with m inputs, sigma = x, a 5 s square-wave weight and the Optimal row.
inline Problem optimal_row_problem(int m) {
  std::srand(7);
  const int n = 6;
  Problem p;
  p.A = -2.0 * Eigen::MatrixXd::Identity(n, n) + 0.3 * Eigen::MatrixXd::Random(n, n);  // Gershgorin: Hurwitz
  p.B = Eigen::MatrixXd::Random(n, m);
  p.Am = p.A;
  p.Bm = p.B * Eigen::MatrixXd::Random(m, 1);
  p.W0 = 0.1 * Eigen::MatrixXd::Random(n, m);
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
