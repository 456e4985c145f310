// A plant of one's own (issue 33): expressions and C++ functions for the truth's drift and Delta,
// the rbf and polynomial bases. Each identity below would fail if the new path differed from the
// matrix plant it is written to equal, or if a basis differed from its closed form.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "dfmrac/analysis.hpp"
#include "dfmrac/batch.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/expressions.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

std::string file_text(const std::string& name) {
  std::ifstream f(test::scenario_path(name));
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

double max_abs_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return INFINITY;
  return (a - b).cwiseAbs().maxCoeff();
}

// The same closed loop: trajectories of x, u and W_hat agree to 1e-12.
void expect_same_run(const Problem& matrices, const Problem& own) {
  const SimulationResult a = simulate(matrices), b = simulate(own);
  ASSERT_EQ(a.status, SimulationResult::Status::kCompleted);
  ASSERT_EQ(b.status, SimulationResult::Status::kCompleted);
  EXPECT_LE(max_abs_diff(a.x, b.x), 1e-12);
  EXPECT_LE(max_abs_diff(a.u, b.u), 1e-12);
  EXPECT_LE(max_abs_diff(a.w_hat, b.w_hat), 1e-12);
  EXPECT_NEAR(a.metrics.max_e, b.metrics.max_e, 1e-12);
  // The residual Delta - W_hat' sigma: from W(t)' sigma + b in one, from the expressions in the other.
  EXPECT_NEAR(a.metrics.rms_residual_tail, b.metrics.rms_residual_tail, 1e-12);
  EXPECT_NEAR(a.metrics.max_residual_tail, b.metrics.max_residual_tail, 1e-12);
  EXPECT_GT(a.metrics.max_e, 1e-3);  // the run has something to compare
}

// VI.A with the square-wave weight W(t) = sq(t) and Delta = W(t) x, written as expressions.
std::string vi_a_expressions() {
  std::string t = file_text("vi_a_square.toml");
  t = replaced(t, "A = [[-1.0]]", "A = [[-1.0]]\ndrift = [\"-x1\"]");
  t = replaced(t, "weights = [[1.0]]\nsignal = { kind = \"square\", amplitude = 1.0, period_s = 5.0 }",
               "delta = [\"(t / P - floor(t / P) < 0.5 ? 1 : -1) * x1\"]\n[parameters]\nP = 5.0");
  return t;
}

TEST(OwnPlant, ExpressionsEqualTheMatrixPlantOnVIA) {
  const std::string text = vi_a_expressions();
  for (const char* law : {"dfmrac", "mrac"}) {
    const std::string set = std::string("law.kind=\"") + law + "\"";
    const Problem own = parse_scenario(text, "vi_a_expressions.toml", {set});
    ASSERT_TRUE(own.has_drift() && own.has_delta());
    expect_same_run(test::load("vi_a_square.toml", {set}), own);
  }
}

TEST(OwnPlant, ExpressionsEqualTheMatrixPlantOnVIB) {
  std::string t = file_text("vi_b.toml");
  t = replaced(t, "Br = [[0.0], [1.0]]", "Br = [[0.0], [1.0]]\ndrift = [\"-x1\", \"-x1\"]");
  t = replaced(t, "weights = [[1.0], [5.0], [0.0]]", "delta = [\"w0 + w1 * x1\"]\n[parameters]\nw0 = 1.0\nw1 = 5");
  for (const char* law : {"dfmrac", "mrac"}) {
    const std::string set = std::string("law.kind=\"") + law + "\"";
    expect_same_run(test::load("vi_b.toml", {set}), parse_scenario(t, "vi_b_expressions.toml", {set}));
  }
}

TEST(OwnPlant, CxxFunctionsEqualTheMatrixPlantOnVIB) {
  const Problem matrices = test::load("vi_b.toml");
  Problem own = test::load("vi_b.toml");
  own.W0.setZero();
  own.dynamics = make_dynamics(
      2, 1, [](double, const double* x, double* f) { f[0] = f[1] = -x[0]; },
      [](double, const double* x, double* d) { d[0] = 1.0 + 5.0 * x[0]; });
  own.validate();
  expect_same_run(matrices, own);
}

TEST(OwnPlant, ParametersAreVariedByOverrides) {
  // Delta = k x with k = 0 is the plant without uncertainty: W_hat stays near 0; k = 1 is VI.A's.
  std::string t = file_text("vi_a_square.toml");
  t = replaced(t, "weights = [[1.0]]\nsignal = { kind = \"square\", amplitude = 1.0, period_s = 5.0 }",
               "delta = [\"k * x1\"]\n[parameters]\nk = 1.0");
  const Problem one = parse_scenario(t, "k.toml"), zero = parse_scenario(t, "k.toml", {"parameters.k=0.0"});
  const SimulationResult a = simulate(one), b = simulate(zero);
  EXPECT_GT(a.w_hat.cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT(b.w_hat.cwiseAbs().maxCoeff(), a.w_hat.cwiseAbs().maxCoeff() / 10.0);
}

TEST(OwnPlant, NoBoundAndNoWeightErrorWithoutWInTheBasis) {
  const Problem own = parse_scenario(vi_a_expressions(), "x.toml");
  const BoundReport br = bound_report(own);
  EXPECT_FALSE(br.applicable);
  EXPECT_NE(br.reason.find("plant.drift"), std::string::npos) << br.reason;
  std::string t = file_text("vi_a_square.toml");
  t = replaced(t, "weights = [[1.0]]\nsignal = { kind = \"square\", amplitude = 1.0, period_s = 5.0 }",
               "delta = [\"x1\"]");
  const Problem delta_only = parse_scenario(t, "d.toml");
  const BoundReport bd = bound_report(delta_only);
  EXPECT_FALSE(bd.applicable);
  EXPECT_NE(bd.reason.find("uncertainty.delta"), std::string::npos) << bd.reason;
  const SimulationResult r = simulate(delta_only);
  EXPECT_TRUE(std::isnan(r.metrics.max_w_tilde_tail));
  EXPECT_TRUE(std::isnan(r.metrics.rms_w_tilde_tail));
  EXPECT_TRUE(std::isnan(r.metrics.rms_w_tail));
  EXPECT_TRUE(std::isfinite(r.metrics.max_e_tail));
}

TEST(OwnPlant, TheDriftIsWhatIsIntegrated) {
  // x' = -2 x (the drift) while the design model says x' = -x; no law, no nominal control, r = 0:
  // x(t) = e^{-2 t} (RK4 at h = 1e-3: error far below 1e-10).
  const Problem p = parse_scenario(R"([plant]
A = [[-1.0]]
B = [[1.0]]
drift = ["-2 * x1"]
x0 = [1.0]
[reference]
Am = [[-1.0]]
Bm = [[1.0]]
signals = { kind = "constant", amplitude = 0.0 }
[nominal]
K1 = [[0.0]]
K2 = [[0.0]]
[law]
kind = "none"
[run]
duration_s = 1.0
record_every_s = 0.5
)",
                                   "drift.toml");
  const SimulationResult r = simulate(p);
  ASSERT_EQ(r.t.size(), 3u);
  EXPECT_NEAR(r.x(1, 0), std::exp(-1.0), 1e-12);
  EXPECT_NEAR(r.x(2, 0), std::exp(-2.0), 1e-12);
}

TEST(OwnPlant, TheResidualIsTheWeightErrorTimesSigmaInTheSpan) {
  // VI.A, truth in the basis: |Delta - W_hat' sigma| = |(W(t) - W_hat) x| at every grid point.
  const Problem p = test::load("vi_a_square.toml", {"run.record_every_s=0.0"});
  const SimulationResult r = simulate(p);
  const long tail = std::lround(p.run.tail_start_s / p.run.step_s);
  double sum = 0.0, mx = 0.0;
  for (long k = tail; k < static_cast<long>(r.t.size()); ++k) {
    const double res = std::fabs((r.w_true(k, 0) - r.w_hat(k, 0)) * r.x(k, 0));
    sum += res * res;
    mx = std::max(mx, res);
  }
  EXPECT_NEAR(r.metrics.rms_residual_tail, std::sqrt(sum / static_cast<double>(r.t.size() - tail)), 1e-14);
  EXPECT_NEAR(r.metrics.max_residual_tail, mx, 1e-14);
  EXPECT_GT(r.metrics.rms_residual_tail, 1e-4);
}

TEST(OwnPlant, WithoutALawTheResidualIsDeltaItself) {
  // VI.A, no adaptation: W_hat = 0 and |Delta| = |sq(t) x| = |x|, so the tail RMS is that of x.
  const Problem p = parse_scenario(vi_a_expressions(), "x.toml", {"law.kind=\"none\"", "run.record_every_s=0.0"});
  const SimulationResult r = simulate(p);
  const long tail = std::lround(p.run.tail_start_s / p.run.step_s);
  double sum = 0.0, mx = 0.0;
  for (long k = tail; k < static_cast<long>(r.t.size()); ++k) {
    sum += r.x(k, 0) * r.x(k, 0);
    mx = std::max(mx, std::fabs(r.x(k, 0)));
  }
  EXPECT_NEAR(r.metrics.rms_residual_tail, std::sqrt(sum / static_cast<double>(r.t.size() - tail)), 1e-12);
  EXPECT_NEAR(r.metrics.max_residual_tail, mx, 1e-15);
  EXPECT_GT(mx, 0.1);
}

TEST(OwnPlant, ANonFiniteExpressionEndsTheRunAsDiverged) {
  std::string t = file_text("vi_a_square.toml");
  t = replaced(t, "weights = [[1.0]]\nsignal = { kind = \"square\", amplitude = 1.0, period_s = 5.0 }",
               "delta = [\"t > 1.5 ? sqrt(-1) : x1\"]");
  const SimulationResult r = simulate(parse_scenario(t, "nan.toml"));
  EXPECT_EQ(r.status, SimulationResult::Status::kDiverged);
  EXPECT_NEAR(r.t_end, 1.5, 2e-3);
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("expressions"), std::string::npos) << r.message;
}

TEST(OwnPlant, ABatchRunsATruthFromCode) {
  // VI.B through a batch with its truth as C++ functions equals the batch on the matrices.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("dfmrac_own_batch_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream(dir / "b.toml") << "[batch]\nname = \"b\"\n[[run]]\nname = \"vib\"\nscenario = \""
                                  << test::scenario_path("vi_b.toml") << "\"\nset = [\"run.duration_s=4.0\"]\n";
  }
  BatchFile plain = load_batch((dir / "b.toml").string()), own = plain;
  own.dynamics = make_dynamics(
      2, 1, [](double, const double* x, double* f) { f[0] = f[1] = -x[0]; },
      [](double, const double* x, double* d) { d[0] = 1.0 + 5.0 * x[0]; });
  run_batch(plain, (dir / "plain").string(), 1, {}, "test");
  run_batch(own, (dir / "own").string(), 1, {}, "test");
  auto max_e = [&](const char* which) {
    std::ifstream f(dir / which / "metrics.csv");
    std::string head, row;
    std::getline(f, head);
    std::getline(f, row);
    std::vector<std::string> h, c;
    std::string cell;
    for (std::istringstream hs(head); std::getline(hs, cell, ',');) h.push_back(cell);
    for (std::istringstream rs(row); std::getline(rs, cell, ',');) c.push_back(cell);
    for (std::size_t i = 0; i < h.size(); ++i)
      if (h[i] == "max_e") return std::stod(c.at(i));
    return std::nan("");
  };
  EXPECT_NEAR(max_e("plain"), max_e("own"), 1e-12);
  EXPECT_GT(max_e("own"), 1e-3);
  fs::remove_all(dir);
}

// --- wing rock against an independent reference (tests/reference/wing_rock/wing_rock.py) ---------------

TEST(OwnPlant, WingRockMatchesTheIndependentReference) {
  for (const char* name : {"wing_rock_dfmrac_exact", "wing_rock_mrac_rbf3"}) {
    std::ifstream f(std::string(DFMRAC_SOURCE_DIR) + "/tests/reference/wing_rock/" + name + ".csv");
    ASSERT_TRUE(f) << name;
    std::string head, columns, line;
    std::getline(f, head);
    std::getline(f, columns);
    ASSERT_EQ(columns, "t,x1,x2,u");
    std::istringstream words(head.substr(2));
    std::string scenario, w;
    words >> scenario;
    std::vector<std::string> sets;
    while (words >> w) sets.push_back(w);
    const SimulationResult r = simulate(test::load(scenario, sets));
    ASSERT_EQ(r.status, SimulationResult::Status::kCompleted) << name;
    std::size_t row = 0;
    double worst = 0.0, scale_u = 0.0;
    while (std::getline(f, line)) {
      std::istringstream cells(line);
      std::string c;
      std::vector<double> v;
      while (std::getline(cells, c, ',')) v.push_back(std::stod(c));
      ASSERT_EQ(v.size(), 4u);
      ASSERT_LT(row, r.t.size()) << name;
      EXPECT_NEAR(r.t[row], v[0], 1e-12);
      const auto k = static_cast<Eigen::Index>(row);
      worst = std::max({worst, std::fabs(r.x(k, 0) - v[1]), std::fabs(r.x(k, 1) - v[2]), std::fabs(r.u(k, 0) - v[3])});
      scale_u = std::max(scale_u, std::fabs(v[3]));
      ++row;
    }
    EXPECT_EQ(row, r.t.size()) << name;
    EXPECT_LT(worst, 1e-9) << name;
    EXPECT_GT(scale_u, 0.3) << name;  // the loop acts
  }
}

// --- bases ----------------------------------------------------------------------------------

Basis rbf(bool bias, bool normalized) {
  Basis b;
  b.kind = Basis::Kind::kRbf;
  b.states = {0, 2};
  b.centres.resize(3, 2);
  b.centres << 0.0, 0.0, 1.0, -0.5, -0.3, 2.0;
  b.width = 0.7;
  b.bias = bias;
  b.normalized = normalized;
  return b;
}

TEST(Bases, RbfIsItsClosedForm) {
  const Eigen::Vector3d x(0.4, 9.0, -0.2);  // state 2 is not in the basis
  for (bool normalized : {false, true}) {
    const Basis b = rbf(true, normalized);
    ASSERT_EQ(b.size(), 4);
    Eigen::VectorXd sigma(4);
    b.eval(x, sigma);
    Eigen::Vector3d phi;
    for (int i = 0; i < 3; ++i) {
      const double d2 = std::pow(x(0) - b.centres(i, 0), 2) + std::pow(x(2) - b.centres(i, 1), 2);
      phi(i) = std::exp(-d2 / (2.0 * 0.49));
    }
    if (normalized) phi /= phi.sum();
    EXPECT_EQ(sigma(0), 1.0);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(sigma(1 + i), phi(i), 1e-15 * (1.0 + phi(i)));
  }
}

TEST(Bases, NormalizedRbfFarFromEveryCentreIsNotNaN) {
  const Basis b = rbf(false, true);
  Eigen::VectorXd sigma(3);
  b.eval(Eigen::Vector3d(1e3, 0.0, 1e3), sigma);  // every exp(-d^2 / 2w^2) underflows to 0
  EXPECT_TRUE(sigma.allFinite());
  EXPECT_NEAR(sigma.sum(), 1.0, 1e-15);
}

TEST(Bases, PolynomialIsItsClosedForm) {
  Basis b;
  b.kind = Basis::Kind::kPolynomial;
  b.states = {1, 0};
  b.exponents.resize(4, 2);
  b.exponents << 0, 0, 1, 2, 3, 0, 0, 1;
  const Eigen::Vector2d x(-1.5, 0.7);
  Eigen::VectorXd sigma(4);
  b.eval(x, sigma);
  EXPECT_EQ(sigma(0), 1.0);
  EXPECT_DOUBLE_EQ(sigma(1), 0.7 * 1.5 * 1.5);
  EXPECT_DOUBLE_EQ(sigma(2), 0.7 * 0.7 * 0.7);
  EXPECT_DOUBLE_EQ(sigma(3), -1.5);
}

// Central differences, error O(h^2): agree with the analytic Jacobian to 1e-7.
void expect_jacobian_matches_differences(const Basis& b, const Eigen::VectorXd& x) {
  const int s = b.size(), n = static_cast<int>(x.size());
  Eigen::MatrixXd jac(s, n), fd(s, n);
  b.jacobian(x, jac);
  const double h = 1e-5;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd xp = x, xm = x, sp(s), sm(s);
    xp(j) += h;
    xm(j) -= h;
    b.eval(xp, sp);
    b.eval(xm, sm);
    fd.col(j) = (sp - sm) / (2.0 * h);
  }
  EXPECT_LE((jac - fd).cwiseAbs().maxCoeff(), 1e-7) << "analytic\n" << jac << "\ndifferences\n" << fd;
  EXPECT_GT(jac.cwiseAbs().maxCoeff(), 0.05);
}

TEST(Bases, JacobiansMatchFiniteDifferences) {
  const Eigen::Vector3d x(0.4, 9.0, -0.2);
  for (bool bias : {false, true})
    for (bool normalized : {false, true}) expect_jacobian_matches_differences(rbf(bias, normalized), x);
  Basis p;
  p.kind = Basis::Kind::kPolynomial;
  p.states = {0, 2};
  p.exponents.resize(5, 2);
  p.exponents << 0, 0, 1, 0, 2, 1, 0, 3, 4, 4;
  expect_jacobian_matches_differences(p, Eigen::Vector3d(0.8, 2.0, -1.1));
}

const char* kTwoState = R"(
[plant]
A = [[0.0, 1.0], [0.0, 0.0]]
B = [[0.0], [1.0]]
[reference]
Am = [[0.0, 1.0], [-1.0, -1.4]]
Bm = [[0.0], [1.0]]
signals = { kind = "square", amplitude = 0.5, period_s = 10.0 }
[law]
kind = "dfmrac"
Q = [[1.0, 0.0], [0.0, 1.0]]
[law.dfmrac]
omega1 = 0.5
gamma2 = 20.0
tau_s = 0.01
[run]
duration_s = 1.0
)";

TEST(Bases, RbfGridAndPolynomialDegreeFromTheScenario) {
  const Problem g = parse_scenario(std::string(kTwoState) + R"(
[uncertainty]
basis = "rbf"
rbf = { grid_min = [-1.0, -2.0], grid_max = [1.0, 2.0], grid_points = [2, 3], width = 0.5, bias = true }
)",
                                   "grid.toml");
  ASSERT_EQ(g.s(), 7);
  Eigen::MatrixXd want(6, 2);
  want << -1, -2, -1, 0, -1, 2, 1, -2, 1, 0, 1, 2;
  EXPECT_EQ(g.basis.centres, want);
  const Problem p = parse_scenario(std::string(kTwoState) + R"(
[uncertainty]
basis = "polynomial"
polynomial = { degree = 2 }
)",
                                   "poly.toml");
  Eigen::MatrixXi exps(6, 2);
  exps << 0, 0, 1, 0, 0, 1, 2, 0, 1, 1, 0, 2;
  EXPECT_EQ(p.basis.exponents, exps);
}

// --- bad input: one line naming the key -------------------------------------------------------

void expect_refused(const std::string& extra, const std::string& needle) {
  try {
    (void)parse_scenario(std::string(kTwoState) + extra, "bad.toml");
    ADD_FAILURE() << "accepted: " << extra;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(OwnPlant, BadExpressionsAreRefusedNamingTheKey) {
  const std::string unc = "\n[uncertainty]\n";
  expect_refused(unc + "delta = [\"x1 +* 2\"]", "uncertainty.delta[1]");
  expect_refused(unc + "delta = [\"y * x1\"]", "uncertainty.delta[1] = \"y * x1\"");
  expect_refused(unc + "delta = [\"x3\"]", "uncertainty.delta[1]");
  expect_refused(unc + "delta = [\"x1\", \"x2\"]", "uncertainty.delta: 2 expressions: need 1");
  expect_refused(unc + "delta = [\"x1, x2\"]", "one expression per entry");
  expect_refused(unc + "delta = [\"  \"]", "an empty expression");
  expect_refused(unc + "delta = [1.0]", "uncertainty.delta[1]: need a string");
  expect_refused(unc + "delta = [\"x1\"]\nweights = [[1.0], [0.0]]", "give one or the other");
  expect_refused(unc + "delta = [\"" + std::string(5000, '1') + "\"]", "at most 4096");
  expect_refused("\n[parameters]\nx2 = 1.0", "parameters.x2");
  expect_refused("\n[parameters]\nsin = 1.0", "parameters.sin");
  expect_refused("\n[parameters]\nk = \"a\"", "parameters.k: need a number");
  expect_refused("\n[parameters]\nk = nan", "parameters.k = nan: need a finite number");
  expect_refused(unc + "basis = \"rbf\"\nrbf = { centres = [[0.0, 0.0]], width = 0.0 }", "uncertainty.rbf.width");
  expect_refused(unc + "basis = \"rbf\"\nrbf = { centres = [[0.0]], width = 1.0 }",
                 "uncertainty.rbf.centres: 1 columns");
  expect_refused(
      unc + "basis = \"rbf\"\nrbf = { grid_min = [0, 0], grid_max = [1, 1], grid_points = [100, 100], width = 1.0 }",
      "at most 1024");
  expect_refused(unc + "basis = \"polynomial\"\npolynomial = { degree = 17 }", "uncertainty.polynomial.degree");
  expect_refused(unc + "basis = \"polynomial\"\npolynomial = { exponents = [[1, 0], [1, 0]] }", "the same monomial");
  expect_refused(unc + "basis = \"polynomial\"\npolynomial = { exponents = [[1.5, 0]] }", "whole numbers");
  expect_refused(unc + "rbf = { centres = [[0.0, 0.0]], width = 1.0 }", "needs uncertainty.basis = \"rbf\"");
}

TEST(OwnPlant, TheAlrRowIsRefusedWithANonDiagonalBasis) {
  std::string t = std::string(kTwoState);
  t = replaced(t, "tau_s = 0.01", "tau_s = 0.01\nmodification = \"alr\"\nkappa = 0.1");
  try {
    (void)parse_scenario(t + "\n[uncertainty]\nbasis = \"rbf\"\nrbf = { centres = [[0.0, 0.0]], width = 1.0 }",
                         "alr.toml");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_x sigma_x' is diagonal"), std::string::npos) << e.what();
  }
}

TEST(OwnPlant, TheDesignModelIsTheDriftsJacobianAtTheTrimState) {
  // A pendulum: f = (x2, -g sin(x1) - c x2); at theta = 0 and at theta = pi (upright).
  const std::string plant =
      "[parameters]\ng = 9.81\n" + replaced(kTwoState, "A = [[0.0, 1.0], [0.0, 0.0]]",
                                            "trim_state = [TRIM, 0.0]\ndrift = [\"x2\", \"-g * sin(x1) - 0.1 * x2\"]");
  for (double trim : {0.0, M_PI}) {
    const Problem p = parse_scenario(replaced(plant, "TRIM", std::to_string(trim)), "trim.toml");
    Eigen::Matrix2d want;
    want << 0.0, 1.0, -9.81 * std::cos(trim), -0.1;
    EXPECT_LT((p.A - want).cwiseAbs().maxCoeff(), 1e-8) << p.A;
    // The nominal gains come from that model: Am = A + B K1 (eq. 12).
    EXPECT_LT((p.A + p.B * p.K1 - p.Am).cwiseAbs().maxCoeff(), 1e-8);
  }
  try {
    (void)parse_scenario(
        replaced(replaced(plant, "TRIM", "0.0"), "B = [[0.0], [1.0]]", "B = [[0.0], [1.0]]\nA = [[0.0]]"), "both.toml");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("give one of A and trim_state"), std::string::npos) << e.what();
  }
}

TEST(OwnPlant, DriftIsRefusedWithDamageAndStateEdits) {
  std::string t =
      replaced(kTwoState, "B = [[0.0], [1.0]]", "B = [[0.0], [1.0]]\ndrift = [\"x2\", \"0\"]\nkeep_states = [1, 2]");
  try {
    (void)parse_scenario(t, "keep.toml");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("plant.drift with plant.keep_states"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dfmrac
