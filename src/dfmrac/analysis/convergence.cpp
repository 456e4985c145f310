#include "dfmrac/convergence.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {

namespace {

bool nonzero(const Eigen::MatrixXd& a) { return a.size() && a.cwiseAbs().maxCoeff() > 0.0; }

// The first assumption of the concurrent-learning guarantee that `p` breaks, or "".
std::string broken_assumption(const Problem& p) {
  if (p.law.kind != LawOptions::Kind::kClMrac) return "law.kind is not \"cl_mrac\"";
  if (p.law.modification != LawOptions::Modification::kNone)
    return "law.mrac.modification is not \"none\" (the leakage biases W_hat away from W)";
  if (p.has_drift() || p.has_delta())
    return "the plant's drift or Delta is given as a function (no ideal W to converge to)";
  if (p.w_signal.kind != Signal::Kind::kConstant) return "uncertainty.signal is not constant (the ideal weights vary)";
  if (nonzero(p.bias)) return "uncertainty.bias is not 0 (outside W' sigma)";
  if ((p.lambda.array() != 1.0).any()) return "plant.lambda is not 1 (the recorded model error is then not W' sigma)";
  if (!p.actuators.empty()) return "actuators are given (the plant's input is not the command)";
  if (p.damage.on) return "a damage switch changes the plant";
  if (nonzero(p.d0) || nonzero(p.unmatched)) return "plant.d0 or an unmatched term is not 0";
  if (!(p.G.rows() == p.G.cols() && p.G.isIdentity(0.0))) return "allocation.G is not I";
  if (!p.design_states.empty()) return "plant.design_states leaves states out of the design model";
  return "";
}

}  // namespace

ConvergenceReport concurrent_learning_report(const Problem& p, const SimulationResult& r) {
  ConvergenceReport c;
  c.reason = broken_assumption(p);
  if (!c.reason.empty()) return c;
  if (!r.history_stack || !r.history_stack->full_rank()) {
    c.reason = "the history stack never spanned R^s (add points, lower law.cl.min_spacing, or excite the plant)";
    return c;
  }
  if (!r.completed()) {
    c.reason = "the run diverged";
    return c;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> q(p.law.Q, Eigen::EigenvaluesOnly),
      pp(p.P, Eigen::EigenvaluesOnly);
  c.applicable = true;
  c.full_rank_time_s = r.history_stack->full_rank_time_s;
  c.lambda_min_q_over_p = q.eigenvalues()(0) / pp.eigenvalues()(pp.eigenvalues().size() - 1);
  c.stack_rate = 2.0 * p.law.cl_weight * p.law.gamma.minCoeff() * r.history_stack->lambda_min_at_full_rank;
  c.rate = std::min(c.lambda_min_q_over_p, c.stack_rate);
  c.last_change_time_s = r.history_stack->last_change_time_s;
  c.final_rate =
      std::min(c.lambda_min_q_over_p, 2.0 * p.law.cl_weight * p.law.gamma.minCoeff() * r.history_stack->lambda_min);
  return c;
}

namespace {

// The first assumption of the L1 condition that `p` breaks, or "".
std::string l1_broken_assumption(const Problem& p) {
  if (p.law.kind != LawOptions::Kind::kL1) return "law.kind is not \"l1\"";
  if (p.has_drift() || p.has_delta())
    return "the plant's drift or Delta is given as a function (the condition is for theta' x)";
  if (!(p.basis.kind == Basis::Kind::kLinear && p.s() == p.n()))
    return "the basis is not sigma = x over every state (the condition is for theta' x)";
  for (int i = 0; i < p.s(); ++i)
    if (p.basis.states[static_cast<std::size_t>(i)] != i) return "the basis is not sigma = x in state order";
  if (p.w_signal.kind != Signal::Kind::kConstant) return "uncertainty.signal is not constant (theta varies)";
  if (!p.actuators.empty()) return "actuators are given (the plant's input is not the command)";
  if (p.damage.on) return "a damage switch changes the plant";
  if (nonzero(p.d0) || nonzero(p.unmatched) || nonzero(p.Br)) return "plant.d0, plant.Br or an unmatched term is not 0";
  if (!p.design_states.empty()) return "plant.design_states leaves states out of the design model";
  // The truth, in the predictor's form eta_j = omega_j u_f,j + theta_j' x + sigma_j per input channel:
  // omega_j = Lambda_j, theta_j = (Lambda_j - 1) (G K1)_j' + Lambda_j W_j, sigma_j = Lambda_j b_j; each
  // inside its projection's inner set.
  const double c = 0.5 * (p.law.l1_omega_min + p.law.l1_omega_max);
  const double r = 0.5 * (p.law.l1_omega_max - p.law.l1_omega_min) / std::sqrt(1.0 + p.law.l1_epsilon);
  const Eigen::MatrixXd gk1 = p.G * p.K1;  // the nominal gain on the plant's inputs
  for (int j = 0; j < p.m(); ++j) {
    const std::string ch = p.m() > 1 ? " of input " + std::to_string(j + 1) : "";
    const double lam = p.lambda(j);
    const Eigen::VectorXd theta = (lam - 1.0) * gk1.row(j).transpose() + lam * p.W0.col(j) * p.w_signal(0.0);
    if (!(theta.norm() <= p.law.l1_theta_max))
      return "the true theta" + ch + " has |theta| = " + format_number(theta.norm()) + " > law.l1.theta_max";
    if (!(std::fabs(lam * p.bias(j)) <= p.law.l1_sigma_max))
      return "the true sigma = Lambda b" + ch + " is outside law.l1.sigma_max";
    if (!(std::fabs(lam - c) <= r)) return "plant.lambda" + ch + " is outside the inner set of law.l1.omega";
  }
  return "";
}

}  // namespace

L1Report l1_report(const Problem& p) {
  L1Report out;
  out.reason = l1_broken_assumption(p);
  if (!out.reason.empty()) return out;
  const Eigen::Index n = p.n();
  out.lipschitz = std::sqrt(static_cast<double>(p.s())) * std::sqrt(1.0 + p.law.l1_epsilon) * p.law.l1_theta_max;
  // G = H (I - C(s)) with C diagonal: column j of G is H's column j times (1 - C_j(s)) and depends on
  // omega_j alone, so over omega in [omega_min, omega_max]^m the largest row sum max_i sum_j int |g_ij|
  // is max_i sum_j of each entry's largest integral over omega_j: 21 values per channel give exactly
  // what the 21^m points of the grid would.
  Eigen::MatrixXd worst = Eigen::MatrixXd::Zero(n, p.m());
  for (int j = 0; j < p.m(); ++j)
    for (int i = 0; i <= 20; ++i) {
      const double omega = p.law.l1_omega_min + (p.law.l1_omega_max - p.law.l1_omega_min) * i / 20.0;
      const double a = omega * p.law.l1_k(j);
      // Column j: xi' = -a xi + v, y = v - a xi into x' = Am x + B_j y.
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 1, n + 1), B(n + 1, 1), C = Eigen::MatrixXd::Zero(n, n + 1);
      A.topLeftCorner(n, n) = p.Am;
      A.topRightCorner(n, 1) = -a * p.B.col(j);
      A(n, n) = -a;
      B.topRows(n) = p.B.col(j);
      B(n, 0) = 1.0;
      C.leftCols(n) = Eigen::MatrixXd::Identity(n, n);
      worst.col(j) = worst.col(j).cwiseMax(l1_integrals(A, B, C));
    }
  out.norm_g = worst.rowwise().sum().maxCoeff();
  out.condition = out.norm_g * out.lipschitz;
  out.applicable = out.condition < 1.0;
  if (!out.applicable)
    out.reason = "||G||_L1 L = " + format_number(out.condition) + " >= 1 (raise law.l1.k or lower law.l1.theta_max)";
  return out;
}

namespace {

// int_0^t_end |C e^{At} B| dt by the trapezoid rule with step dt (over a step where an entry changes
// sign, the two triangles either side of its zero), per entry.
Eigen::MatrixXd trapezoid_abs(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, double dt,
                              long steps) {
  const Eigen::MatrixXd phi = (A * dt).exp();
  Eigen::MatrixXd state = B, next = B, g = C * state, before = g;  // e^{At} B, g(t) and g(t - dt)
  Eigen::MatrixXd integral = Eigen::MatrixXd::Zero(C.rows(), B.cols());
  for (long k = 0; k < steps; ++k) {
    next.noalias() = phi * state;
    state.swap(next);
    g.noalias() = C * state;
    for (Eigen::Index i = 0; i < g.rows(); ++i)
      for (Eigen::Index j = 0; j < g.cols(); ++j) {
        const double a = before(i, j), b = g(i, j);
        integral(i, j) += (a > 0.0) != (b > 0.0) && a != 0.0 && b != 0.0
                              ? 0.5 * dt * (a * a + b * b) / (std::fabs(a) + std::fabs(b))
                              : 0.5 * dt * (std::fabs(a) + std::fabs(b));
      }
    before = g;
  }
  return integral;
}

}  // namespace

double l1_norm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C) {
  return l1_integrals(A, B, C).rowwise().sum().maxCoeff();
}

Eigen::MatrixXd l1_integrals(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C) {
  const Eigen::VectorXcd ev = A.eigenvalues();
  double slowest = -INFINITY, fastest = 0.0;
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    slowest = std::max(slowest, ev(i).real());
    fastest = std::max(fastest, std::abs(ev(i)));
  }
  if (!(slowest < 0.0))
    throw InputError("l1_norm: A is not Hurwitz (an eigenvalue with real part " + format_number(slowest) + ")");
  const double dt = 0.01 / fastest, t_end = 32.0 / -slowest;  // e^{-32} < 1e-13
  const double steps = std::ceil(t_end / dt);
  if (steps > 1e7) throw InputError("l1_norm: the system is too stiff (" + format_number(steps) + " steps)");
  const long n = static_cast<long>(steps);
  // Richardson: the trapezoid's error is O(dt^2), so (4 I(dt/2) - I(dt)) / 3 leaves O(dt^4).
  const Eigen::MatrixXd coarse = trapezoid_abs(A, B, C, dt, n), fine = trapezoid_abs(A, B, C, 0.5 * dt, 2 * n);
  return (4.0 * fine - coarse) / 3.0;
}

}  // namespace dfmrac
