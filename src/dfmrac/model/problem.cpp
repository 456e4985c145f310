#include "dfmrac/problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "dfmrac/core/require.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {

const char* LawOptions::kind_name(Kind k) {
  switch (k) {
    case Kind::kNone:
      return "none";
    case Kind::kMrac:
      return "mrac";
    case Kind::kDfmrac:
      return "dfmrac";
    case Kind::kClMrac:
      return "cl_mrac";
    case Kind::kL1:
      return "l1";
  }
  return "?";
}

const char* LawOptions::modification_name(Modification m) {
  switch (m) {
    case Modification::kNone:
      return "none";
    case Modification::kSigma:
      return "sigma";
    case Modification::kE:
      return "e";
    case Modification::kAlr:
      return "alr";
    case Modification::kOptimal:
      return "optimal";
    case Modification::kQ:
      return "q";
    case Modification::kComposite:
      return "composite";
    case Modification::kK:
      return "k";
  }
  return "?";
}

long whole_steps(double seconds, double step_s, const std::string& key) {
  const double ratio = seconds / step_s;
  const double k = std::round(ratio);
  if (!std::isfinite(ratio) || std::fabs(ratio - k) > 1e-9 * std::max(1.0, k)) {
    std::ostringstream os;
    os.precision(12);
    os << key << " = " << seconds << ": need a whole number of steps of run.step_s = " << step_s << " (ratio is "
       << ratio << ")";
    throw InputError(os.str());
  }
  // A run, a delay line or a window of more than 1e9 steps would not fit in memory or time.
  if (std::fabs(k) > 1e9) {
    std::ostringstream os;
    os.precision(12);
    os << key << " = " << seconds << ": " << k << " steps of run.step_s = " << step_s << ", need at most 1e9";
    throw InputError(os.str());
  }
  return static_cast<long>(k);
}

std::vector<int> Problem::design_index() const {
  if (!design_states.empty()) return design_states;
  std::vector<int> all(static_cast<std::size_t>(n()));
  for (int i = 0; i < n(); ++i) all[static_cast<std::size_t>(i)] = i;
  return all;
}

long Problem::steps() const { return whole_steps(run.duration_s, run.step_s, "run.duration_s"); }
long Problem::record_every_steps() const {
  return run.record_every_s > 0.0 ? whole_steps(run.record_every_s, run.step_s, "run.record_every_s") : 1;
}
int Problem::tau_steps() const { return static_cast<int>(whole_steps(law.tau_s, run.step_s, "law.dfmrac.tau_s")); }
int Problem::tau_d_steps() const { return static_cast<int>(whole_steps(law.tau_d_s, run.step_s, "law.input.tau_s")); }
int Problem::window_steps() const {
  return static_cast<int>(whole_steps(law.window_s, run.step_s, "law.dfmrac.window_s"));
}

namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

void need_size(const Eigen::MatrixXd& M, Eigen::Index rows, Eigen::Index cols, const std::string& key) {
  if (M.rows() != rows || M.cols() != cols) {
    std::ostringstream os;
    os << key << " is " << M.rows() << " x " << M.cols() << ": need " << rows << " x " << cols;
    throw InputError(os.str());
  }
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      if (!std::isfinite(M(i, j))) {
        std::ostringstream os;
        os << element_key(element_key(key, i), j) << " = " << M(i, j) << ": need a finite number";
        throw InputError(os.str());
      }
}

void need_positive_entries(const Eigen::VectorXd& v, const std::string& key) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!(v(i) > 0.0)) throw InputError(element_key(key, i) + " = " + num(v(i)) + ": need > 0");
}

using detail::require_finite_nonnegative;
using detail::require_finite_positive;
using detail::require_nonnegative;
using detail::require_positive;

bool is_identity(const Eigen::MatrixXd& M) {
  return M.isApprox(Eigen::MatrixXd::Identity(M.rows(), M.cols()), 0.0) ||
         (M - Eigen::MatrixXd::Identity(M.rows(), M.cols())).cwiseAbs().maxCoeff() == 0.0;
}

}  // namespace

void Problem::set_matching_gains() {
  if (B.rows() != A.rows() || B.cols() < 1) throw InputError("plant.B: need n rows and at least one column");
  if (G.size() == 0) G = Eigen::MatrixXd::Identity(B.cols(), B.cols());
  const Eigen::MatrixXd Bp = (B * G).completeOrthogonalDecomposition().pseudoInverse();
  K1 = Bp * (Am - A);
  Eigen::MatrixXd Brr = Br.size() ? Br : Eigen::MatrixXd::Zero(Bm.rows(), Bm.cols());
  K2 = Bp * (Bm - Brr);
  const double e1 = (A + B * G * K1 - Am).norm(), e2 = (B * G * K2 + Brr - Bm).norm();
  const double tol = 1e-9 * (1.0 + Am.norm() + Bm.norm());
  if (e1 > tol)
    throw InputError("reference.Am = " + format_matrix(Am) +
                     ": not matchable, Am - A is not in the range of B (eq. 12 residual " + num(e1) + ")");
  if (e2 > tol)
    throw InputError("reference.Bm = " + format_matrix(Bm) +
                     ": not matchable, Bm - Br is not in the range of B (eq. 13 residual " + num(e2) + ")");
}

void Problem::validate_plant_shapes() {
  const Eigen::Index n = A.rows();
  if (n < 1) throw InputError("plant.A: need a non-empty square matrix");
  need_size(A, n, n, "plant.A");
  if (B.rows() != n || B.cols() < 1) need_size(B, n, std::max<Eigen::Index>(B.cols(), 1), "plant.B");
  need_size(B, n, B.cols(), "plant.B");
  const Eigen::Index m = B.cols();
  if (r.empty()) throw InputError("reference.signals: need at least one reference signal");
  const Eigen::Index rd = static_cast<Eigen::Index>(r.size());
  if (Br.size() == 0) Br = Eigen::MatrixXd::Zero(n, rd);
  need_size(Br, n, rd, "plant.Br");
  if (G.size() == 0) G = Eigen::MatrixXd::Identity(m, m);
  if (G.rows() != m || G.cols() < 1) need_size(G, m, std::max<Eigen::Index>(G.cols(), 1), "allocation.G");
  need_size(G, m, G.cols(), "allocation.G");
}

void Problem::validate_basis() {
  if (basis.kind == Basis::Kind::kExpressions) {
    if (!basis.functions) throw InputError("uncertainty.functions: an expressions basis needs its functions");
    if (basis.functions->states() != A.rows())
      throw InputError("uncertainty.functions: written for " + std::to_string(basis.functions->states()) +
                       " states, the plant has " + std::to_string(A.rows()));
  }
  const std::size_t ns = basis.states.size();
  const std::string k = std::string("uncertainty.") + Basis::kind_name(basis.kind);
  if (basis.kind == Basis::Kind::kRbf) {
    if (basis.centres.rows() < 1) throw InputError(k + ".centres: need at least one centre (or a grid)");
    if (static_cast<std::size_t>(basis.centres.cols()) != ns)
      throw InputError(k + ".centres: " + std::to_string(basis.centres.cols()) +
                       " columns: need one per state of the basis (" + std::to_string(ns) + ", uncertainty.states)");
    if (!basis.centres.allFinite()) throw InputError(k + ".centres: need finite entries");
    if (!(basis.width > 0.0) || !std::isfinite(basis.width))
      throw InputError(k + ".width = " + num(basis.width) + ": need a finite width > 0");
  }
  if (basis.kind == Basis::Kind::kPolynomial) {
    if (basis.exponents.rows() < 1) throw InputError(k + ": need at least one monomial (degree or exponents)");
    if (static_cast<std::size_t>(basis.exponents.cols()) != ns)
      throw InputError(k + ".exponents: " + std::to_string(basis.exponents.cols()) +
                       " columns: need one per state of the basis (" + std::to_string(ns) + ", uncertainty.states)");
    if (basis.exponents.size() && (basis.exponents.minCoeff() < 0 || basis.exponents.maxCoeff() > kMaxDegree))
      throw InputError(k + ".exponents: need whole powers 0 .. " + std::to_string(kMaxDegree));
    for (Eigen::Index a = 0; a < basis.exponents.rows(); ++a)
      for (Eigen::Index b = a + 1; b < basis.exponents.rows(); ++b)
        if (basis.exponents.row(a) == basis.exponents.row(b))
          throw InputError(k + ".exponents: rows " + std::to_string(a) + " and " + std::to_string(b) +
                           " are the same monomial: need distinct ones");
  }
  if (basis.size() > kMaxBasis)
    throw InputError("uncertainty.basis: " + std::to_string(basis.size()) + " functions: at most " +
                     std::to_string(kMaxBasis));
}

// The [uncertainty] table: the basis states, the basis, the truth (weights, signal, bias, unmatched
// term, or Delta and the drift from code).
void Problem::validate_uncertainty() {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (basis.states.empty())
    for (int i = 0; i < n; ++i) basis.states.push_back(i);
  for (std::size_t a = 0; a < basis.states.size(); ++a)
    for (std::size_t b = a + 1; b < basis.states.size(); ++b)
      if (basis.states[a] == basis.states[b])
        throw InputError("uncertainty.states lists state " + std::to_string(basis.states[a] + 1) +
                         " twice: need distinct states");
  for (int i : basis.states)
    if (i < 0 || i >= n)
      throw InputError("uncertainty.states contains " + std::to_string(i + 1) + ": need 1-based indices in [1, " +
                       std::to_string(n) + "]");
  validate_basis();
  const Eigen::Index s = basis.size();
  if (has_delta() && (W0.size() != 0 || bias.size() != 0) && (W0.cwiseAbs().sum() > 0.0 || bias.cwiseAbs().sum() > 0.0))
    throw InputError(
        "uncertainty.weights, uncertainty.bias: the truth's Delta(x, t) is given as a function "
        "(uncertainty.delta); give one or the other");
  if (has_delta() && w_signal.kind != Signal::Kind::kConstant)
    throw InputError(
        std::string("uncertainty.signal.kind = \"") + Signal::kind_name(w_signal.kind) +
        "\": W(t)'s signal scales uncertainty.weights, which uncertainty.delta replaces (write t into it)");
  if (dynamics) {
    if (dynamics->states() != n || dynamics->inputs() != m)
      throw InputError("dynamics (" + dynamics->description() + "): written for " + std::to_string(dynamics->states()) +
                       " states and " + std::to_string(dynamics->inputs()) + " inputs, the plant has " +
                       std::to_string(n) + " and " + std::to_string(m));
    if (has_drift() && damage.on)
      throw InputError(
          "damage: plant.drift replaces A x, so damage.A has nothing to replace (write the change into the "
          "drift with t)");
  }
  if (W0.size() == 0) W0 = Eigen::MatrixXd::Zero(s, m);
  need_size(W0, s, m, "uncertainty.weights");
  w_signal.validate("uncertainty.signal");
  if (bias.size() == 0) bias = Eigen::VectorXd::Zero(m);
  need_size(bias, m, 1, "uncertainty.bias");
  if (unmatched.size() == 0) unmatched = Eigen::VectorXd::Zero(n);
  need_size(unmatched, n, 1, "uncertainty.unmatched");
  unmatched_signal.validate("uncertainty.unmatched_signal");
}

// plant.x0, plant.d0 and the [damage] table.
void Problem::validate_initial_state_and_damage() {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (x0.size() == 0) x0 = Eigen::VectorXd::Zero(n);
  need_size(x0, n, 1, "plant.x0");
  if (d0.size() == 0) d0 = Eigen::VectorXd::Zero(n);
  need_size(d0, n, 1, "plant.d0");
  if (damage.on) {
    need_size(damage.A, n, n, "damage.A");
    need_size(damage.B, n, m, "damage.B");
    if (damage.d0.size() == 0) damage.d0 = Eigen::VectorXd::Zero(n);
    need_size(damage.d0, n, 1, "damage.d0");
    require_nonnegative(damage.time_s, "damage.time_s");
  }
}

// The [actuators] table: one channel per input.
void Problem::validate_actuators() {
  const Eigen::Index m = B.cols();
  if (!actuators.empty() && static_cast<Eigen::Index>(actuators.size()) != m)
    throw InputError("actuators.channels has " + std::to_string(actuators.size()) + " entries: need one per input (" +
                     std::to_string(m) + ")");
  for (std::size_t i = 0; i < actuators.size(); ++i) {
    const Actuator& a = actuators[i];
    const std::string k = element_key("actuators.channels", i);
    require_finite_nonnegative(a.bandwidth_rad_s, k + ".bandwidth_rad_s", " (0: no servo)");
    require_positive(a.rate_limit, k + ".rate_limit");
    if (a.bandwidth_rad_s == 0.0 && std::isfinite(a.rate_limit))
      throw InputError(k + ".rate_limit = " + num(a.rate_limit) + ": a rate limit needs a servo (bandwidth_rad_s > 0)");
    if (!(a.min < a.max)) throw InputError(k + ": min = " + num(a.min) + ", max = " + num(a.max) + ": need min < max");
    require_nonnegative(a.delay_s, k + ".delay_s");
  }
}

// The [reference] table.
void Problem::validate_reference() {
  const Eigen::Index n = A.rows(), rd = static_cast<Eigen::Index>(r.size());
  need_size(Am, n, n, "reference.Am");
  need_size(Bm, n, rd, "reference.Bm");
  for (std::size_t i = 0; i < r.size(); ++i) r[i].validate(element_key("reference.signals", i));
  if (xm0.size() == 0) xm0 = Eigen::VectorXd::Zero(n);
  need_size(xm0, n, 1, "reference.xm0");
}

// The [run] table's step and duration, and the step-grid conditions other tables put on them
// (the damage time, hold times, delays, the sample-and-hold mode).
void Problem::validate_run() {
  require_finite_positive(run.step_s, "run.step_s");
  require_finite_positive(run.duration_s, "run.duration_s");
  if (steps() < 1)
    throw InputError("run.duration_s = " + num(run.duration_s) +
                     ": need at least one step of run.step_s = " + num(run.step_s));
  if (damage.on) {
    whole_steps(damage.time_s, run.step_s, "damage.time_s");
    if (damage.time_s > run.duration_s)
      throw InputError("damage.time_s = " + num(damage.time_s) + ": need <= run.duration_s = " + num(run.duration_s) +
                       " (the damage must happen within the run)");
  }
  // A sample-and-hold signal indexes its samples by t / hold_s: at most 1e15 samples in a run.
  auto check_hold = [&](const Signal& sg, const std::string& key) {
    if ((sg.kind == Signal::Kind::kNoise || sg.kind == Signal::Kind::kPiecewise) && run.duration_s / sg.hold_s > 1e15)
      throw InputError(key + ".hold_s = " + num(sg.hold_s) +
                       ": need >= run.duration_s / 1e15 = " + num(run.duration_s / 1e15));
  };
  check_hold(w_signal, "uncertainty.signal");
  // The feedback adversary decides W(t) from the state at grid points: only for W(t), every whole
  // number of steps.
  if (w_signal.kind == Signal::Kind::kFeedback) {
    whole_steps(w_signal.hold_s, run.step_s, "uncertainty.signal.hold_s");
    if (w_signal.policy == Signal::Policy::kLyapunov && law.kind != LawOptions::Kind::kDfmrac)
      throw InputError(
          std::string("uncertainty.signal.policy = \"lyapunov\": needs law.kind = \"dfmrac\" (its gamma2), "
                      "not \"") +
          LawOptions::kind_name(law.kind) + "\"");
  }
  auto no_feedback = [](const Signal& sg, const std::string& key) {
    if (sg.kind == Signal::Kind::kFeedback)
      throw InputError(key +
                       ".kind = \"feedback\": a state-feedback signal is allowed only as uncertainty.signal "
                       "(the adversary for W(t))");
  };
  no_feedback(unmatched_signal, "uncertainty.unmatched_signal");
  for (std::size_t i = 0; i < r.size(); ++i) no_feedback(r[i], element_key("reference.signals", i));
  check_hold(unmatched_signal, "uncertainty.unmatched_signal");
  for (std::size_t i = 0; i < r.size(); ++i) check_hold(r[i], element_key("reference.signals", i));
  for (std::size_t i = 0; i < actuators.size(); ++i) {
    const std::string key = element_key("actuators.channels", i) + ".delay_s";
    whole_steps(actuators[i].delay_s, run.step_s, key);
    if (actuators[i].delay_s > run.duration_s)
      throw InputError(key + " = " + num(actuators[i].delay_s) + ": need <= run.duration_s = " + num(run.duration_s));
  }
  if (run.sample_hold && run.step_check)
    throw InputError(
        "run.step_check with run.sample_hold: the step is the controller's sample time, a design choice "
        "(halving it changes the controller); compare sample times in a study instead");
  if (run.sample_hold && w_signal.kind == Signal::Kind::kFeedback)
    throw InputError(
        "run.sample_hold with uncertainty.signal.kind = \"feedback\": the adversary reads the law's "
        "weights inside the kernel, which the sampled controller keeps apart");
}

// The [run] table's outputs: the divergence limit, the recording, the tail and the settling band.
void Problem::validate_run_outputs() {
  const Eigen::Index n = A.rows(), m = B.cols(), rd = static_cast<Eigen::Index>(r.size());
  require_positive(run.divergence_limit, "run.divergence_limit");
  require_finite_nonnegative(run.record_every_s, "run.record_every_s");
  if (!(run.step_tolerance > 0.0 && run.step_tolerance < 1.0))
    throw InputError("run.step_tolerance = " + num(run.step_tolerance) + ": need a relative change in (0, 1)");
  if (run.tail_start_s < 0.0) run.tail_start_s = 0.5 * run.duration_s;
  if (!(run.tail_start_s <= run.duration_s))
    throw InputError("run.tail_start_s = " + num(run.tail_start_s) +
                     ": need 0 <= tail_start_s <= run.duration_s = " + num(run.duration_s));
  {
    // The recorded trajectory must fit in memory: at most 1.25e8 numbers (1 GB).
    const long every = record_every_steps();
    if (every < 1)
      throw InputError("run.record_every_s = " + num(run.record_every_s) + ": need 0 or at least run.step_s");
    const auto rows = static_cast<double>(recorded_samples(every));
    const double cols =
        static_cast<double>(rd) + 2.0 * n + 2.0 * m + 2.0 * basis.size() * m + static_cast<double>(G.cols()) + 2.0;
    if (rows * cols > 1.25e8) {
      std::ostringstream os;
      os << "run.record_every_s = " << run.record_every_s << ": " << rows << " samples x " << cols
         << " columns exceed the 1.25e8 numbers (1 GB) a recording may hold; need run.record_every_s >= "
         << std::ceil(rows * cols / 1.25e8) * static_cast<double>(every) * run.step_s;
      throw InputError(os.str());
    }
  }
  if (!(run.step_band > 0.0 && run.step_band < 1.0))
    throw InputError("run.step_band = " + num(run.step_band) + ": need a fraction of the move in (0, 1)");
  if (run.settle_band.size() == 1 && n > 1) run.settle_band = Eigen::VectorXd::Constant(n, run.settle_band(0));
  if (run.settle_band.size() != 0) {
    need_size(run.settle_band, n, 1, "run.settle_band");
    for (Eigen::Index i = 0; i < run.settle_band.size(); ++i)
      if (!(run.settle_band(i) > 0.0) || !std::isfinite(run.settle_band(i)))
        throw InputError(element_key("run.settle_band", i) + " = " + num(run.settle_band(i)) +
                         ": need a finite value > 0");
  }
}

// The nominal gains and the design: K1, K2 against (12)-(13), law.Q and P from (9).
void Problem::validate_nominal() {
  const Eigen::Index n = A.rows(), rd = static_cast<Eigen::Index>(r.size()), q = G.cols();
  if (K1.size() == 0 && K2.size() == 0) set_matching_gains();
  need_size(K1, q, n, "nominal.K1");
  need_size(K2, q, rd, "nominal.K2");

  // Law
  // With plant.design_states, law.Q, P and the matching conditions are the design model's (its
  // states D); P is zero outside D.
  const std::vector<int> D = design_index();
  const auto nd = static_cast<Eigen::Index>(D.size());
  if (law.kind == LawOptions::Kind::kNone) {
    if (law.Q.size() == 0) law.Q = Eigen::MatrixXd::Identity(nd, nd);
  }
  need_size(law.Q, nd, nd, design_states.empty() ? "law.Q" : "law.Q (on plant.design_states and the integrators)");
  {
    const LyapunovSolution sol = solve_lyapunov(Am(D, D), law.Q, "reference.Am");
    P = Eigen::MatrixXd::Zero(n, n);
    P(D, D) = sol.P;
    lyapunov_residual = sol.residual;
  }
  // The matching conditions are what makes (16) hold; check given gains against them.
  if (law.kind != LawOptions::Kind::kNone) {
    const double e1 = Eigen::MatrixXd(A + B * G * K1 - Am)(D, D).norm();
    if (e1 > 1e-9 * (1.0 + Am.norm()))
      throw InputError("nominal.K1 = " + format_matrix(K1) + ": violates Am = A + B G K1 (eq. 12), residual " +
                       num(e1));
    const double e2 = Eigen::MatrixXd(B * G * K2 + Br - Bm)(D, Eigen::all).norm();
    if (e2 > 1e-9 * (1.0 + Bm.norm()))
      throw InputError("nominal.K2 = " + format_matrix(K2) + ": violates Bm = B G K2 + Br (eq. 13), residual " +
                       num(e2));
  }
}

// The MRAC law (7) and its rows.
void Problem::validate_mrac() {
  using Mod = LawOptions::Modification;
  const Eigen::Index s = basis.size(), m = B.cols();
  if (law.gamma.size() == 1 && s > 1) law.gamma = Eigen::VectorXd::Constant(s, law.gamma(0));
  need_size(law.gamma, s, 1, "law.mrac.gamma");
  need_positive_entries(law.gamma, "law.mrac.gamma");
  if (law.w_hat_history.size() == 0) law.w_hat_history = Eigen::MatrixXd::Zero(s, m);
  need_size(law.w_hat_history, s, m, "law.mrac.w_hat0");
  if (law.modification != Mod::kNone && law.modification != Mod::kSigma && law.modification != Mod::kE)
    throw InputError(std::string("law.mrac.modification = \"") + LawOptions::modification_name(law.modification) +
                     "\": MRAC (7) allows none, sigma (10) or e (11)");
  if (law.input_law) throw InputError("law.input: the input-uncertainty law (58) needs law.kind = \"dfmrac\"");
}

// Concurrent-learning MRAC (docs/theory.md section 11): the stack's settings; its model-error
// estimate Delta = B^+ (xdot - A x) - u needs B of full column rank; the embeddable controller has
// no measured xdot, so the sample-and-hold mode is refused.
void Problem::validate_concurrent() {
  if (!(law.cl_points >= 1 && law.cl_points <= LawOptions::kMaxClPoints))
    throw InputError("law.cl.points = " + std::to_string(law.cl_points) + ": need 1 to " +
                     std::to_string(LawOptions::kMaxClPoints));
  require_finite_nonnegative(law.cl_min_spacing, "law.cl.min_spacing");
  require_finite_nonnegative(law.cl_weight, "law.cl.weight");
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(B);
  const Eigen::VectorXd& sv = svd.singularValues();
  if (sv.size() < B.cols() || !(sv(sv.size() - 1) > 1e-12 * sv(0)))
    throw InputError("law.kind = \"cl_mrac\": plant.B = " + format_matrix(B) +
                     " has not full column rank, so the recorded model error B^+ (xdot - A x) - u is not defined");
  if (run.sample_hold)
    throw InputError(
        "run.sample_hold = true: concurrent-learning MRAC records xdot, which the sampled controller does not "
        "measure (allowed with law.kind = \"cl_mrac\": false)");
}

// L1 adaptive control (docs/theory.md section 12): the gains and the projection sets, the initial
// estimates inside them; the control u = G K1 x + u_f (on the plant's inputs) needs no modification
// or input law.
void LawOptions::check_l1_settings() const {
  require_finite_nonnegative(l1_gamma, "law.l1.gamma", " (0: no adaptation)");
  for (Eigen::Index j = 0; j < l1_k.size(); ++j)
    if (!(l1_k(j) > 0.0) || !std::isfinite(l1_k(j)))
      throw InputError("law.l1.k = " + format_matrix(l1_k.transpose()) + ": need finite entries > 0");
  require_finite_positive(l1_theta_max, "law.l1.theta_max");
  require_finite_nonnegative(l1_sigma_max, "law.l1.sigma_max");
  if (!(l1_omega_min > 0.0 && l1_omega_min <= l1_omega_max && std::isfinite(l1_omega_max)))
    throw InputError("law.l1.omega = [" + num(l1_omega_min) + ", " + num(l1_omega_max) +
                     "]: need 0 < omega_min <= omega_max, finite");
  require_finite_positive(l1_epsilon, "law.l1.epsilon");
}

void Problem::validate_l1() {
  const Eigen::Index s = basis.size(), m = B.cols();
  law.check_l1_settings();
  if (law.l1_k.size() == 1 && m > 1) law.l1_k = Eigen::VectorXd::Constant(m, law.l1_k(0));
  need_size(law.l1_k, m, 1, "law.l1.k");
  if (law.l1_theta0.size() == 0) law.l1_theta0 = Eigen::MatrixXd::Zero(s, m);
  need_size(law.l1_theta0, s, m, "law.l1.theta0");
  if (law.l1_sigma0.size() == 0) law.l1_sigma0 = Eigen::VectorXd::Zero(m);
  need_size(law.l1_sigma0, m, 1, "law.l1.sigma0");
  if (law.l1_omega0.size() == 0)
    law.l1_omega0 = Eigen::VectorXd::Constant(m, std::clamp(1.0, law.l1_omega_min, law.l1_omega_max));
  need_size(law.l1_omega0, m, 1, "law.l1.omega0");
  const double bound = std::sqrt(1.0 + law.l1_epsilon) * law.l1_theta_max;  // the projection's outer set
  for (Eigen::Index j = 0; j < m; ++j) {
    if (!(law.l1_theta0.col(j).norm() <= bound))
      throw InputError("law.l1.theta0: column " + std::to_string(j + 1) + " has norm " +
                       num(law.l1_theta0.col(j).norm()) +
                       ", outside |theta| <= sqrt(1 + epsilon) theta_max = " + num(bound));
    if (!(std::fabs(law.l1_sigma0(j)) <= std::sqrt(1.0 + law.l1_epsilon) * law.l1_sigma_max))
      throw InputError(element_key("law.l1.sigma0", j) + " = " + num(law.l1_sigma0(j)) +
                       ": outside |sigma| <= sqrt(1 + epsilon) sigma_max");
    if (!(law.l1_omega0(j) >= law.l1_omega_min && law.l1_omega0(j) <= law.l1_omega_max))
      throw InputError(element_key("law.l1.omega0", j) + " = " + num(law.l1_omega0(j)) + ": outside [" +
                       num(law.l1_omega_min) + ", " + num(law.l1_omega_max) + "]");
  }
  if (run.sample_hold)
    throw InputError(
        "run.sample_hold = true: the L1 law runs in the continuous kernel only (allowed with law.kind = \"l1\": "
        "false)");
}

// The DF-MRAC law (19)-(21) and its rows.
void Problem::validate_dfmrac() {
  using Mod = LawOptions::Modification;
  const Eigen::Index s = basis.size(), m = B.cols();
  if (law.omega1.size() == 1 && s > 1) law.omega1 = law.omega1(0, 0) * Eigen::MatrixXd::Identity(s, s);
  need_size(law.omega1, s, s, "law.dfmrac.omega1");
  const double nrm = norm2(law.omega1);
  if (!(nrm < 1.0) && !is_identity(law.omega1))
    throw InputError("law.dfmrac.omega1 = " + format_matrix(law.omega1) + ": ||omega1||_2 = " + num(nrm) +
                     ", need < 1 (eq. 20), or exactly the identity (Theorem 2)");
  if (law.gamma2.size() == 1 && m > 1) law.gamma2 = Eigen::VectorXd::Constant(m, law.gamma2(0));
  need_size(law.gamma2, m, 1, "law.dfmrac.gamma2");
  need_positive_entries(law.gamma2, "law.dfmrac.gamma2");
  if (!(law.tau_s > 0.0 && law.tau_s <= run.duration_s))
    throw InputError("law.dfmrac.tau_s = " + num(law.tau_s) +
                     ": need 0 < tau_s <= run.duration_s = " + num(run.duration_s) + " (eq. 19)");
  tau_steps();
  if (law.w_hat_history.size() == 0) law.w_hat_history = Eigen::MatrixXd::Zero(s, m);
  need_size(law.w_hat_history, s, m, "law.dfmrac.w_hat_history");
  if (law.modification == Mod::kQ || law.modification == Mod::kK) {
    if (!(law.window_s > 0.0 && law.window_s <= run.duration_s))
      throw InputError("law.dfmrac.window_s = " + num(law.window_s) + ": need 0 < window_s <= run.duration_s = " +
                       num(run.duration_s) + " for the q and k modifications");
    window_steps();
  }
  if (law.modification == Mod::kAlr && !basis.diagonal_gram())
    throw InputError(std::string("law.dfmrac.modification = \"alr\" with uncertainty.basis = \"") +
                     Basis::kind_name(basis.kind) +
                     "\": the ALR row needs a basis whose sigma_x sigma_x' is diagonal (linear, bias_linear, sigmoid)");
  const bool composite = law.modification == Mod::kComposite;
  if ((law.modification == Mod::kQ || composite) && (B.transpose() * B).fullPivLu().rank() < m)
    throw InputError(std::string("law.dfmrac.modification = \"") + LawOptions::modification_name(law.modification) +
                     "\": needs B of full column rank for B^+");
  if (!(law.projection_radius > 0.0))
    throw InputError("law.dfmrac.projection_radius = " + num(law.projection_radius) +
                     ": need a radius > 0 (inf: no projection)");
  if (composite && !(law.filter_rad_s > 0.0 && std::isfinite(law.filter_rad_s)))
    throw InputError("law.dfmrac.filter_rad_s = " + num(law.filter_rad_s) +
                     ": need a finite lambda_f > 0 for the composite modification");
}

// The input-uncertainty law (58)-(59).
void Problem::validate_input_law() {
  const Eigen::Index q = G.cols();
  if (law.phi_d.size() == 1 && q > 1) law.phi_d = Eigen::VectorXd::Constant(q, law.phi_d(0));
  if (law.gamma_d.size() == 1 && q > 1) law.gamma_d = Eigen::VectorXd::Constant(q, law.gamma_d(0));
  need_size(law.phi_d, q, 1, "law.input.phi");
  need_size(law.gamma_d, q, 1, "law.input.gamma");
  for (Eigen::Index i = 0; i < q; ++i)
    if (!(std::fabs(law.phi_d(i)) < 1.0) && law.phi_d(i) != 1.0)
      throw InputError(element_key("law.input.phi", i) + " = " + num(law.phi_d(i)) +
                       ": need |phi| < 1 (eq. 58), or exactly 1 (Remark 11)");
  need_positive_entries(law.gamma_d, "law.input.gamma");
  if (!(law.tau_d_s > 0.0 && law.tau_d_s <= run.duration_s))
    throw InputError("law.input.tau_s = " + num(law.tau_d_s) +
                     ": need 0 < tau_s <= run.duration_s = " + num(run.duration_s) + " (eq. 58)");
  tau_d_steps();
  require_finite_nonnegative(law.kappa_d, "law.input.kappa");
}

void Problem::validate() {
  validate_plant_shapes();
  if (lambda.size() == 0) lambda = Eigen::VectorXd::Ones(B.cols());
  need_size(lambda, B.cols(), 1, "plant.lambda");
  need_positive_entries(lambda, "plant.lambda");
  validate_uncertainty();
  validate_initial_state_and_damage();
  validate_actuators();
  validate_reference();
  validate_run();
  validate_run_outputs();
  validate_nominal();
  require_finite_nonnegative(law.kappa, law.integrating() ? "law.mrac.kappa" : "law.dfmrac.kappa");
  if (law.integrating()) validate_mrac();
  if (law.kind == LawOptions::Kind::kClMrac) validate_concurrent();
  if (law.kind == LawOptions::Kind::kL1) validate_l1();
  if (law.kind == LawOptions::Kind::kDfmrac) {
    validate_dfmrac();
    if (law.input_law) validate_input_law();
  }
}

}  // namespace dfmrac
