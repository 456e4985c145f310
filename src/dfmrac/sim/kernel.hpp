#pragma once
// The simulation kernel, templated on the dimensions (n, m, s, rdim, q) so that small problems
// such as the scalar VI.A example run on fixed-size Eigen types; Eigen::Dynamic covers the rest.
// Internal to the simulator (recorder.hpp turns its steps into a SimulationResult) and the
// benchmark; the public API is simulator.hpp. The kernel knows the Problem, not the result types.
//
// Model (immutable, one per problem) and State (everything that changes, one per run) are kept
// apart, so parallel runs share a Model and need no locks. After construction nothing allocates.
//
// One evaluation of the right-hand side, eval(), runs in named stages:
//   signals_at    r(t), W(t)'s signal and g(t), once per distinct stage time (a feedback W(t)
//                 signal: the value held since the last decision, feedback_weight)
//   inputs        e, sigma(x), B'Pe, u_n = K1 x + K2 r
//   weights       W_hat: MRAC's state, or DF-MRAC's eq. (19) with the Table 1 row
//   control       the input law (58) and u = G (I - D_hat) u_n - W_hat' sigma
//   plant_rates   the actuators, xdot (with W(t), damage, feed-throughs), xm_dot
//   law_rates     MRAC's dW/dt and the window integrals of the q and k rows
// and step() is one RK4 step, the grid evaluation (reused as the next first stage; with a feedback
// W(t) signal, redone when the decision at that grid point changes W), the finite check and the
// push of the delayed quantities.
//
// Speed (bench_kernel, docs/testing.md "Tests and benchmarks"): an instantiation compiles in only
// the optional parts of its mask (kernel_terms.hpp), so VI.A's lean row has no branch, ODE state or
// delay line for the terms it does not use; delay lines of fixed-size kernels have a compile-time
// width (history.hpp); matrix-vector products are Eigen's coefficient-based lazyProduct, which
// for the small matrices of a plant avoids the blocked GEMV that a dynamic-size `*` dispatches to
// (outer products keep `*`: a lazy one allocates a temporary); and for small fixed sizes (n <= 4)
// the whole step is inlined into one function ([[gnu::flatten]], in optimised builds only: in a
// Debug or sanitizer build it makes one function of tens of thousands of instrumented statements,
// and minutes of compile time).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "dfmrac/dynamics.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/sim/history.hpp"
#include "dfmrac/sim/history_stack.hpp"
#include "dfmrac/sim/integrator.hpp"
#include "dfmrac/sim/kernel_terms.hpp"
#include "dfmrac/sim/laws.hpp"

namespace dfmrac::detail {

/// ODE state: plant x, reference model xm, MRAC weights w (unused for DF-MRAC, whose weights are
/// algebraic), servo positions act (unused without actuators) and the law's own states win: the
/// window integrals of the q and k rows, [int sigma; int e; int u_ad; vec(int W_hat)], or the
/// composite row's filter states [x_f; u_f; sigma_f; r_f] (empty unless one of those rows is used).
/// Members whose part the kernel leaves out (Parts, kernel_terms.hpp) stay as they start; at
/// dynamic size a member the problem does not use is empty.
template <int N, int M, int S, unsigned Parts>
struct OdeState {
  Eigen::Matrix<double, N, 1> x, xm;
  Eigen::Matrix<double, S, M> w;
  Eigen::Matrix<double, M, 1> act;
  Eigen::VectorXd win;
};

/// out = a + s b (out may be a).
template <int N, int M, int S, unsigned Parts>
void lincomb(OdeState<N, M, S, Parts>& out, const OdeState<N, M, S, Parts>& a, double s,
             const OdeState<N, M, S, Parts>& b) {
  out.x.noalias() = a.x + s * b.x;
  out.xm.noalias() = a.xm + s * b.xm;
  if constexpr ((Parts & part::kOtherLaws) != 0)
    if (a.w.size()) out.w.noalias() = a.w + s * b.w;
  if constexpr ((Parts & part::kActuators) != 0)
    if (a.act.size()) out.act.noalias() = a.act + s * b.act;
  if constexpr ((Parts & part::kWindow) != 0)
    if (a.win.size()) out.win.noalias() = a.win + s * b.win;
}

/// The kernel for sizes (N, M, S, R, Qd) with the optional parts in the mask Parts compiled in
/// (part::kAll: every problem of these sizes; a problem needing a part outside the mask is refused
/// by the Model). A part that is compiled in is still skipped at run time when the problem does
/// not use it.
template <int N, int M, int S, int R, int Qd, unsigned Parts = part::kAll>
class Kernel {
 public:
  static constexpr int D = Eigen::Dynamic;
  static_assert(D == kRuntimeWidth, "a dynamic size must give a delay line of run-time width");
  using VecN = Eigen::Matrix<double, N, 1>;
  using VecM = Eigen::Matrix<double, M, 1>;
  using VecS = Eigen::Matrix<double, S, 1>;
  using VecR = Eigen::Matrix<double, R, 1>;
  using VecQ = Eigen::Matrix<double, Qd, 1>;
  using MatNN = Eigen::Matrix<double, N, N>;
  using MatNM = Eigen::Matrix<double, N, M>;
  using MatNR = Eigen::Matrix<double, N, R>;
  using MatNQ = Eigen::Matrix<double, N, Qd>;
  using MatMQ = Eigen::Matrix<double, M, Qd>;
  using MatMN = Eigen::Matrix<double, M, N>;
  using MatQN = Eigen::Matrix<double, Qd, N>;
  using MatQR = Eigen::Matrix<double, Qd, R>;
  using MatMR = Eigen::Matrix<double, M, R>;
  using MatMM = Eigen::Matrix<double, M, M>;
  using MatSM = Eigen::Matrix<double, S, M>;
  using MatSS = Eigen::Matrix<double, S, S>;
  static constexpr int SM = (S == D || M == D) ? D : S * M;
  using VecSM = Eigen::Matrix<double, SM, 1>;
  using Z = OdeState<N, M, S, Parts>;
  using Kind = LawOptions::Kind;
  using Mod = LawOptions::Modification;

  /// Whether this instantiation compiles in the optional part p (a part:: bit).
  static constexpr bool compiled(unsigned p) { return (Parts & p) != 0; }

  /// Fixed-size copies of the problem's matrices, the derived constants and the problem's terms.
  struct Model : KernelTerms {
    int n, m, s, rd, q;
    MatNN A, Am, Ad;
    MatNM B, PB, Bd;
    MatNQ PBG;  // P B G: the input law's B_i are the columns of B G (docs/theory.md section 7)
    MatMQ G;
    MatNR Br, Bm;
    MatQN K1;
    MatMN Bplus;
    MatQR K2;
    VecM lambda, bias, gamma2;
    VecQ phi_d, gamma_d;
    MatSM W0, w_hist0;
    VecN unmatched, d0, d0d;
    MatSS omega1;
    VecS gamma;
    MatMM M0;  // B' P Am^{-1} B (Optimal row)
    VecM act_bw, act_rate, act_min, act_max;
    Basis basis;
    std::shared_ptr<const Dynamics> dynamics;  // null unless has_drift or has_delta
    Signal w_signal, unmatched_signal;
    std::vector<Signal> r;
    std::vector<int> act_delay_steps;
    Kind kind;
    Mod mod;
    double kappa, kappa_d, h, div_limit, damage_time;
    long w_hold_steps;
    long steps, record_every;
    int tau_steps, tau_d_steps, win_steps;
    double lambda_f, radius;
    int cl_points;  // concurrent-learning MRAC's stack (history_stack.hpp)
    double cl_min_spacing, cl_weight;
    // The sampled controller (controller.hpp): x is a measurement held over each step (xdot = 0, no
    // plant terms), and r is given from outside (State::r, not the scenario's signals).
    bool hold_x = false, external_r = false;
    // The plant of the sample-and-hold mode (run.sample_hold; recorder.hpp): u is given from outside
    // (State::u_ext, the sampled controller's), held over each step.
    bool external_u = false;
    int win_size() const {
      return has_window ? s + n + m + s * m : has_filter ? n + m + s + rd : l1 ? n + s * m + 3 * m : 0;
    }
    // L1 (docs/theory.md section 12): Gamma, k, the sets' radii (theta, sigma; omega as a radius about
    // its centre), the tolerance.
    double l1_gamma = 0.0, l1_theta_max = 0.0, l1_sigma_max = 0.0, l1_omega_c = 1.0, l1_omega_r = 0.0, l1_eps = 0.1;
    VecM l1_k;
    MatMN l1_K1;  // G K1 and G K2: the nominal gains on the plant's inputs (L1 acts there)
    MatMR l1_K2;

    explicit Model(const Problem& p)
        : KernelTerms(kernel_terms(p)),
          n(p.n()),
          m(p.m()),
          s(p.s()),
          rd(p.rdim()),
          q(p.q()),
          A(p.A),
          Am(p.Am),
          B(p.B),
          PB(p.P * p.B),
          PBG(p.P * p.B * p.G),
          G(p.G),
          Br(p.Br),
          Bm(p.Bm),
          K1(p.K1),
          K2(p.K2),
          lambda(p.lambda),
          bias(p.bias),
          W0(p.W0),
          unmatched(p.unmatched),
          d0(p.d0),
          basis(p.basis),
          dynamics(p.dynamics),
          w_signal(p.w_signal),
          unmatched_signal(p.unmatched_signal),
          r(p.r),
          kind(p.law.kind),
          mod(p.law.modification),
          kappa(p.law.kappa),
          kappa_d(p.law.kappa_d),
          h(p.run.step_s),
          div_limit(p.run.divergence_limit),
          lambda_f(p.law.filter_rad_s),
          radius(p.law.projection_radius),
          cl_points(p.law.cl_points),
          cl_min_spacing(p.law.cl_min_spacing),
          cl_weight(p.law.cl_weight) {
      if ((parts() & ~Parts) != 0)
        throw std::logic_error("kernel: the problem needs parts " + std::to_string(parts()) +
                               " outside this instantiation's " + std::to_string(Parts));
      Bplus = MatMN::Zero(m, n);
      M0 = MatMM::Zero(m, m);
      gamma2 = VecM::Ones(m);
      phi_d = VecQ::Zero(q);
      gamma_d = VecQ::Zero(q);
      omega1 = MatSS::Zero(s, s);
      gamma = VecS::Ones(s);
      w_hist0 = MatSM::Zero(s, m);
      damage_time = damage ? p.damage.time_s : INFINITY;
      Ad = damage ? MatNN(p.damage.A) : A;
      Bd = damage ? MatNM(p.damage.B) : B;
      d0d = damage ? VecN(p.damage.d0) : d0;
      act_bw = VecM::Zero(m);
      act_rate = VecM::Constant(m, INFINITY);
      act_min = VecM::Constant(m, -INFINITY);
      act_max = VecM::Constant(m, INFINITY);
      act_delay_steps.assign(static_cast<std::size_t>(m), 0);
      for (int i = 0; i < m && has_act; ++i) {
        const Actuator& a = p.actuators[static_cast<std::size_t>(i)];
        act_bw(i) = a.bandwidth_rad_s;
        act_rate(i) = a.rate_limit;
        act_min(i) = a.min;
        act_max(i) = a.max;
        act_delay_steps[static_cast<std::size_t>(i)] =
            static_cast<int>(whole_steps(a.delay_s, h, element_key("actuators.channels", i) + ".delay_s"));
      }
      w_hold_steps = feedback_w ? std::max(1L, whole_steps(p.w_signal.hold_s, h, "uncertainty.signal.hold_s")) : 1;
      steps = p.steps();
      record_every = p.record_every_steps();
      tau_steps = tau_d_steps = win_steps = 1;
      if (mrac) gamma = p.law.gamma;
      if (concurrent) Bplus = (p.B.transpose() * p.B).inverse() * p.B.transpose();
      l1_k = VecM::Zero(m);
      if (l1) {
        l1_gamma = p.law.l1_gamma;
        l1_K1 = p.G * p.K1;
        l1_K2 = p.G * p.K2;
        l1_k = p.law.l1_k;
        l1_eps = p.law.l1_epsilon;
        l1_theta_max = p.law.l1_theta_max;
        l1_sigma_max = p.law.l1_sigma_max;
        l1_omega_c = 0.5 * (p.law.l1_omega_min + p.law.l1_omega_max);
        l1_omega_r = 0.5 * (p.law.l1_omega_max - p.law.l1_omega_min) / std::sqrt(1.0 + l1_eps);  // outer = the range
      }
      if (kind == Kind::kDfmrac) {
        omega1 = p.law.omega1;
        gamma2 = p.law.gamma2;
        w_hist0 = p.law.w_hat_history;
        tau_steps = p.tau_steps();
        if (has_window) win_steps = p.window_steps();
        if (mod == Mod::kOptimal) M0 = p.B.transpose() * p.P * p.Am.inverse() * p.B;
        if (mod == Mod::kQ || mod == Mod::kComposite) Bplus = (p.B.transpose() * p.B).inverse() * p.B.transpose();
        if (input_law) {
          phi_d = p.law.phi_d;
          gamma_d = p.law.gamma_d;
          tau_d_steps = p.tau_d_steps();
        }
      }
    }
  };

  /// Everything that changes during a run.
  struct State {
    long k = 0;  // grid index of z
    Z z;
    Rk4Scratch<Z> rk;
    DelayLineOf<SM> w_line;  // W_hat, column-major
    DelayLineOf<Qd> d_line;  // D_hat of the input law
    DelayLine win_line;
    std::vector<DelayLineOf<1>> cmd_lines;  // one per actuator channel with a delay
    // Stage values (after a grid evaluation they hold the grid point's values).
    VecS sigma, q;
    VecN e, vn1, vn2;
    VecM pbe, u, uad, c, zm1, zm2, uact, saturated;
    VecQ un, pbg, dhat, dd, v;
    VecR r;                                    // r(t) at sig_t
    double sig_t = NAN, w_t = 0.0, g_t = 0.0;  // the time of r, W(t)'s signal and g(t)
    double w_hold = 0.0;                       // a feedback signal's current value
    MatSM what, wd, wtrue, wwin;
    MatMM mm;
    Eigen::PartialPivLU<MatMM> lu;
    Eigen::VectorXd win_read, win_push;
    VecS fb_sigma;  // feedback_weight's sigma(x) and B'Pe
    VecM fb_pbe;
    std::unique_ptr<ExpressionBasis::Evaluator> sigma_eval;  // an expressions basis's, this run's (or null)
    std::unique_ptr<Dynamics::Evaluator> dyn;                // this run's evaluator of md.dynamics (or null)
    VecN fx;                                                 // its drift f(x, t)
    VecM delta;                                              // its Delta(x, t)
    VecM residual;                                           // the recorder's Delta - W_hat' sigma at a grid point
    VecM u_ext;                                              // Model::external_u: the held input
    // Concurrent-learning MRAC: the stack, copies of its sums at this kernel's sizes, the rate's
    // scratch, and the grid point's xdot - A x and model error Delta = B^+ (xdot - A x) - u.
    HistoryStack cl;
    MatSS cl_omega;
    MatSM cl_cross, cl_rate;
    VecN cl_xdot;
    VecM cl_delta;
    // L1: the predictor error, B'P of it, eta_hat, u_f and a projected column (stage scratch).
    VecN l1_xt;
    VecM l1_pbx, l1_eta, l1_uf;
    VecS l1_col;

    State(const Model& md, const Problem& p)
        : z(make_z(md, p)),
          rk(z),
          sigma(VecS::Zero(md.s)),
          q(VecS::Zero(md.s)),
          e(VecN::Zero(md.n)),
          vn1(e),
          vn2(e),
          pbe(VecM::Zero(md.m)),
          u(pbe),
          uad(pbe),
          c(pbe),
          zm1(pbe),
          zm2(pbe),
          uact(pbe),
          saturated(pbe),
          un(VecQ::Zero(md.q)),
          pbg(un),
          dhat(un),
          dd(un),
          v(un),
          r(VecR::Zero(md.rd)),
          what(MatSM::Zero(md.s, md.m)),
          wd(what),
          wtrue(what),
          wwin(what),
          mm(MatMM::Zero(md.m, md.m)),
          lu(md.m),
          win_read(Eigen::VectorXd::Zero(md.has_window ? md.win_size() + md.n : 0)),
          win_push(win_read),
          fb_sigma(sigma),
          fb_pbe(pbe),
          sigma_eval(md.basis.kind == Basis::Kind::kExpressions ? md.basis.functions->evaluator() : nullptr),
          dyn(md.dynamics && (md.has_drift || md.has_delta) ? md.dynamics->evaluator() : nullptr),
          fx(e),
          delta(pbe),
          residual(pbe),
          u_ext(pbe),
          cl(md.concurrent ? HistoryStack(md.s, md.m, md.cl_points, md.cl_min_spacing) : HistoryStack()),
          cl_omega(MatSS::Zero(md.s, md.s)),
          cl_cross(what),
          cl_rate(what),
          cl_xdot(e),
          cl_delta(pbe),
          l1_xt(e),
          l1_pbx(pbe),
          l1_eta(pbe),
          l1_uf(pbe),
          l1_col(sigma) {
      w_line = DelayLineOf<SM>(md.tau_steps, md.s * md.m, md.w_hist0.data());
      const Eigen::VectorXd zero_q = Eigen::VectorXd::Zero(md.q);
      d_line = DelayLineOf<Qd>(md.tau_d_steps, md.q, zero_q.data());
      win_line = DelayLine(md.win_steps, static_cast<int>(win_read.size()), win_read.data());
      const double zero = 0.0;
      for (int i = 0; i < md.m; ++i) {
        const int ns = md.act_delay_steps[static_cast<std::size_t>(i)];
        cmd_lines.emplace_back(std::max(ns, 1), 1, &zero);
      }
    }

    static Z make_z(const Model& md, const Problem& p) {
      Z z;
      z.x = p.x0;
      z.xm = p.xm0;
      z.w = MatSM::Zero(md.s, md.m);
      if (md.mrac && p.law.w_hat_history.size()) z.w = p.law.w_hat_history;
      z.act = VecM::Zero(md.m);
      // Empty at dynamic size when unused, so that RK4 skips them (lincomb).
      if constexpr (MatSM::SizeAtCompileTime == D)
        if (!md.mrac) z.w.resize(0, 0);
      if constexpr (VecM::SizeAtCompileTime == D)
        if (!md.has_act) z.act.resize(0);
      z.win = Eigen::VectorXd::Zero(md.win_size());
      if (md.l1) {  // [x_hat; vec theta_hat; sigma_hat; omega_hat; u_f]
        const int n = md.n, s = md.s, m = md.m;
        z.win.segment(0, n) = p.x0;
        z.win.segment(n, s * m) = Eigen::Map<const Eigen::VectorXd>(p.law.l1_theta0.data(), Eigen::Index{s} * m);
        z.win.segment(n + s * m, m) = p.law.l1_sigma0;
        z.win.segment(n + s * m + m, m) = p.law.l1_omega0;
      }
      return z;
    }
  };

  /// Stage values: a local (register) copy for fixed sizes, a reference to the preallocated
  /// member for dynamic ones, so that neither allocates and the fixed path avoids store/load
  /// chains through the State object.
  template <class T>
  using Scratch = std::conditional_t<T::SizeAtCompileTime == Eigen::Dynamic, T&, T>;
  static constexpr bool kFixed = N != D && M != D && S != D && Qd != D;

  /// f(t, z) with the delayed values read at stage fraction c of the current step, for the step
  /// that starts at t0 (the grid evaluation at t_k + h is the first stage of the next step: t0 = t).
  static void eval(const Model& md, State& st, double t, double c, double t0, const Z& z, Z& dz) {
    Scratch<VecN> e = st.e;
    Scratch<VecS> sigma = st.sigma;
    Scratch<VecM> pbe = st.pbe, uad = st.uad, u = st.u;
    Scratch<VecQ> un = st.un;
    Scratch<MatSM> what = st.what;
    signals_at(md, st, t);
    const VecR& r = st.r;
    inputs(md, st, z, r, e, sigma, pbe, un);
    weights(md, st, c, z, e, sigma, pbe, what);
    control(md, st, c, z, e, sigma, un, what, u);
    if (compiled(part::kWindow) && md.has_window) {
      uad.noalias() = md.G.lazyProduct(un);
      uad -= u;
    }
    plant_rates(md, st, t, c, t0, z, sigma, r, u, dz);
    law_rates(md, st, z, r, e, sigma, pbe, uad, u, what, dz);
    if constexpr (kFixed) {  // what record() and push_grid() read
      st.sigma = sigma;
      st.e = e;
      st.u = u;
      st.un = un;
      st.what = what;
    }
  }

  /// r(t), W(t)'s signal and g(t) at t, computed once per distinct time (RK4's second and third
  /// stages share t_k + h/2).
  static void signals_at(const Model& md, State& st, double t) {
    if (t == st.sig_t) return;
    st.sig_t = t;
    if (!(compiled(part::kPlantTerms) && md.external_r))
      for (int i = 0; i < md.rd; ++i) st.r(i) = md.r[static_cast<std::size_t>(i)](t);
    st.w_t = compiled(part::kFeedback) && md.feedback_w ? st.w_hold : md.w_signal(t);
    st.g_t = compiled(part::kPlantTerms) && md.has_unmatched ? md.unmatched_signal(t) : 0.0;
  }

  /// e = x - xm, sigma(x), B'Pe and the nominal control u_n = K1 x + K2 r.
  template <class Rv, class E, class Sg, class Pb, class Un>
  static void inputs(const Model& md, State& st, const Z& z, const Rv& r, E& e, Sg& sigma, Pb& pbe, Un& un) {
    e = z.x - z.xm;
    if constexpr (!compiled(part::kBasis) && S == N)
      sigma = z.x;
    else
      basis_at(md, st, z.x, sigma);
    pbe.noalias() = md.PB.transpose().lazyProduct(e);
    un.noalias() = md.K1.lazyProduct(z.x);
    un.noalias() += md.K2.lazyProduct(r);
  }

  /// sigma(x): the basis's closed form, or an expressions basis through this run's evaluator.
  template <class X, class Sg>
  static void basis_at(const Model& md, State& st, const X& x, Sg& sigma) {
    if (compiled(part::kBasis) && st.sigma_eval)
      st.sigma_eval->eval(x.data(), sigma.data());
    else
      md.basis.eval(x, sigma);
  }

  /// W_hat at this stage: zero without a law, MRAC's ODE state, or DF-MRAC's algebraic law.
  template <class E, class Sg, class Pb, class W>
  static void weights(const Model& md, State& st, double c, const Z& z, const E& e, const Sg& sigma, const Pb& pbe,
                      W& what) {
    if (!compiled(part::kOtherLaws)) return dfmrac_weights(md, st, c, z, e, sigma, pbe, what);
    switch (md.kind) {
      case Kind::kNone:
        what.setZero();
        break;
      case Kind::kMrac:
      case Kind::kClMrac:
        what = z.w;
        break;
      case Kind::kDfmrac:
        dfmrac_weights(md, st, c, z, e, sigma, pbe, what);
        break;
      case Kind::kL1:  // theta_hat, and u_f for control()
        if constexpr (compiled(part::kL1)) {
          what = Eigen::Map<const Eigen::MatrixXd>(z.win.data() + md.n, md.s, md.m);
          st.l1_uf = z.win.segment(md.n + md.s * md.m + 2 * md.m, md.m);
        }
        break;
    }
  }

  /// u = G (I - D_hat) u_n - W_hat' sigma   (56), (67), with D_hat from the input law (58).
  template <class E, class Sg, class Un, class W, class U>
  static void control(const Model& md, State& st, double c, const Z& z, const E& e, const Sg& sigma, const Un& un,
                      const W& what, U& u) {
    if (compiled(part::kPlantTerms) && md.external_u) {  // the sample-and-hold plant: the controller is outside
      u = st.u_ext;
      return;
    }
    if constexpr (compiled(part::kL1)) {
      if (md.l1) {  // u = G K1 x + u_f, on the plant's inputs
        for (int i = 0; i < md.m; ++i) u(i) = md.l1_K1.row(i).dot(z.x) + st.l1_uf(i);
        return;
      }
    }
    const bool input_law = compiled(part::kInputLaw) && md.input_law;
    if (input_law) {
      st.d_line.read(c, st.dd.data());
      st.pbg.noalias() = md.PBG.transpose().lazyProduct(e);
      for (int i = 0; i < md.q; ++i)
        st.dhat(i) = (md.phi_d(i) * st.dd(i) + md.gamma_d(i) * un(i) * st.pbg(i)) / (1.0 + md.gamma_d(i) * md.kappa_d);
      st.v = un - st.dhat.cwiseProduct(un);
    }
    const VecQ& v = input_law ? st.v : un;
    if constexpr (M == Qd) {
      if (md.unit_g)
        u = v;
      else
        u.noalias() = md.G.lazyProduct(v);
    } else {
      u.noalias() = md.G.lazyProduct(v);
    }
    u.noalias() -= what.transpose().lazyProduct(sigma);
  }

  /// The actuators, then xdot = A x + B Lambda (u_act + W(t)' sigma + b) + Br r + d0 + d_u g(t), with
  /// the damaged (A, B, d0) from damage.time_s on, switched at a grid point: every stage of a step
  /// uses the plant of the step's start t0. A Dynamics' f(x, t) replaces A x and its Delta(x, t)
  /// replaces W(t)' sigma + b, both at the stage time t. And xm_dot = Am xm + Bm r.
  template <class Sg, class Rv, class U>
  static void plant_rates(const Model& md, State& st, double t, double c, double t0, const Z& z, const Sg& sigma,
                          const Rv& r, const U& u, Z& dz) {
    if (compiled(part::kPlantTerms) && md.hold_x) {  // the sampled controller: the plant is outside
      dz.x.setZero();
      dz.act.setZero();
      dz.xm.noalias() = md.Am.lazyProduct(z.xm);
      dz.xm.noalias() += md.Bm.lazyProduct(r);
      return;
    }
    Scratch<VecM> zm1 = st.zm1;
    const bool act = compiled(part::kActuators) && md.has_act, terms = compiled(part::kPlantTerms);
    const VecM& u_plant = act ? actuate(md, st, c, z, dz, u) : u;
    if (!act) dz.act.setZero();
    const bool damaged = terms && md.damage && t0 >= md.damage_time - 1e-9 * md.h;
    if (terms && md.has_delta) {
      st.dyn->uncertainty(t, z.x.data(), st.delta.data());
      zm1 = u_plant + st.delta;
    } else {
      zm1.noalias() = md.W0.transpose().lazyProduct(sigma);
      zm1 = u_plant + st.w_t * zm1;
      if (terms && md.has_bias) zm1 += md.bias;
    }
    if (terms && !md.unit_lambda) zm1 = md.lambda.cwiseProduct(zm1);
    if (terms && md.has_drift) {
      st.dyn->drift(t, z.x.data(), st.fx.data());
      dz.x = st.fx;
    } else {
      dz.x.noalias() = (damaged ? md.Ad : md.A).lazyProduct(z.x);
    }
    dz.x.noalias() += (damaged ? md.Bd : md.B).lazyProduct(zm1);
    if (terms && md.has_br) dz.x.noalias() += md.Br.lazyProduct(r);
    if (terms && md.has_d0) dz.x += damaged ? md.d0d : md.d0;
    if (terms && md.has_unmatched) dz.x += st.g_t * md.unmatched;
    dz.xm.noalias() = md.Am.lazyProduct(z.xm);
    dz.xm.noalias() += md.Bm.lazyProduct(r);
  }

  /// MRAC (7) with (10)/(11), Gamma [sigma e'PB - sigma_0 (|e|) W_hat], and for concurrent-learning
  /// MRAC the recorded term Gamma w_c (C - Omega W_hat) (docs/theory.md section 11; the stack's sums
  /// change only at grid points, so every stage of a step uses the same ones); the q and k rows'
  /// window integrands [sigma; e; u_ad; vec W_hat]; the composite row's filters,
  /// v_f' = lambda_f (v - v_f) for v = [x; u; sigma].
  template <class E, class Sg, class Pb, class Ua, class U, class W>
  static void law_rates(const Model& md, State& st, const Z& z, const VecR& r, const E& e, const Sg& sigma,
                        const Pb& pbe, const Ua& uad, const U& u, const W& what, Z& dz) {
    if (compiled(part::kOtherLaws) && md.mrac) {
      const double leak = md.mod == Mod::kSigma ? md.kappa : md.mod == Mod::kE ? md.kappa * e.norm() : 0.0;
      laws::mrac_rate(md.gamma, sigma, pbe, leak, z.w, dz.w);
      if constexpr (compiled(part::kConcurrent)) {
        if (md.concurrent) {
          st.cl_rate = st.cl_cross;
          st.cl_rate.noalias() -= st.cl_omega.lazyProduct(z.w);
          laws::add_recorded_term(md.gamma, md.cl_weight, st.cl_rate, dz.w);
        }
      }
    } else {
      dz.w.setZero();
    }
    if (compiled(part::kWindow) && md.has_window) {
      const int s = md.s, n = md.n, m = md.m;
      dz.win.segment(0, s) = sigma;
      dz.win.segment(s, n) = e;
      dz.win.segment(s + n, m) = uad;
      dz.win.segment(s + n + m, s * m) = Eigen::Map<const VecSM>(what.data(), s * m);
    }
    if constexpr (compiled(part::kL1)) {
      if (md.l1) l1_rates(md, st, z, r, sigma, dz);
    }
    if (compiled(part::kWindow) && md.has_filter) {
      const int s = md.s, n = md.n, m = md.m;
      dz.win.segment(0, n) = md.lambda_f * (z.x - z.win.segment(0, n));
      dz.win.segment(n, m) = md.lambda_f * (u - z.win.segment(n, m));
      dz.win.segment(n + m, s) = md.lambda_f * (sigma - z.win.segment(n + m, s));
      dz.win.segment(n + m + s, md.rd) = md.lambda_f * (r - z.win.segment(n + m + s, md.rd));
    }
  }

  /// L1 adaptive control's rates (docs/theory.md section 12), into dz.win = [x_hat; vec theta_hat;
  /// sigma_hat; omega_hat; u_f]': with x~ = x_hat - x and eta_hat_j = omega_hat_j u_f,j + theta_hat_j' sigma
  /// + sigma_hat_j, the predictor x_hat' = Am x_hat + B eta_hat; theta_hat_j' = Gamma Proj(theta_hat_j,
  /// -sigma (B'P x~)_j), sigma_hat_j' = Gamma Proj(sigma_hat_j, -(B'P x~)_j), omega_hat_j' = Gamma
  /// Proj(omega_hat_j - omega_c, -(B'P x~)_j u_f,j); the filter u_f,j' = -k_j (eta_hat_j - (G K2 r)_j).
  template <class Sg>
  static void l1_rates(const Model& md, State& st, const Z& z, const VecR& r, const Sg& sigma, Z& dz) {
    const int n = md.n, s = md.s, m = md.m, th = n, sg = n + s * m, om = sg + m, uf = om + m;
    st.l1_xt = z.win.segment(0, n) - z.x;
    st.l1_pbx.noalias() = md.PB.transpose().lazyProduct(st.l1_xt);
    for (int j = 0; j < m; ++j) {
      const auto theta = z.win.segment(th + j * s, s);
      st.l1_eta(j) = z.win(om + j) * z.win(uf + j) + theta.dot(sigma) + z.win(sg + j);
      st.l1_col = -st.l1_pbx(j) * sigma;
      laws::project(theta, md.l1_theta_max, md.l1_eps, st.l1_col);
      dz.win.segment(th + j * s, s) = md.l1_gamma * st.l1_col;
      dz.win(sg + j) = md.l1_gamma * laws::project(z.win(sg + j), md.l1_sigma_max, md.l1_eps, -st.l1_pbx(j));
      dz.win(om + j) = md.l1_gamma * laws::project(z.win(om + j) - md.l1_omega_c, md.l1_omega_r, md.l1_eps,
                                                   -st.l1_pbx(j) * z.win(uf + j));
      dz.win(uf + j) = -md.l1_k(j) * (st.l1_eta(j) - md.l1_K2.row(j).dot(r));
    }
    dz.win.segment(0, n).noalias() = md.Am.lazyProduct(z.win.segment(0, n));
    dz.win.segment(0, n).noalias() += md.B.lazyProduct(st.l1_eta);
  }

  /// The plant input for command u; writes the servo rates into dz.act and the saturation flags.
  static const VecM& actuate(const Model& md, State& st, double c, const Z& z, Z& dz, const VecM& u) {
    for (int i = 0; i < md.m; ++i) {
      double cmd = u(i);
      if (md.act_delay_steps[static_cast<std::size_t>(i)] > 0) st.cmd_lines[static_cast<std::size_t>(i)].read(c, &cmd);
      const double target = std::clamp(cmd, md.act_min(i), md.act_max(i));
      // A one-sided surface clamped at 0 is at rest, not on a limit.
      const bool at_rest = target == 0.0 && (md.act_min(i) == 0.0 || md.act_max(i) == 0.0);
      double sat = target != cmd && !at_rest ? 1.0 : 0.0;
      if (md.act_bw(i) > 0.0) {
        const double rate = md.act_bw(i) * (target - z.act(i));
        dz.act(i) = std::clamp(rate, -md.act_rate(i), md.act_rate(i));
        if (dz.act(i) != rate) sat = 1.0;
        st.uact(i) = std::clamp(z.act(i), md.act_min(i), md.act_max(i));
      } else {
        dz.act(i) = 0.0;
        st.uact(i) = target;
      }
      st.saturated(i) = sat;
    }
    return st.uact;
  }

  /// Eq. (19) with the Table 1 row, W_hat = Omega1 W_hat(t - tau) + [sigma e'PB + M] Gamma2, then
  /// Remark 9's projection onto the ball |W_hat|_F <= radius when it is on.
  template <class E, class Sg, class Pb, class W>
  static void dfmrac_weights(const Model& md, State& st, double c, const Z& z, const E& e, const Sg& sigma,
                             const Pb& pbe, W& what) {
    row_solve(md, st, c, z, e, sigma, pbe, what);
    if (compiled(part::kModification) && md.projected) {
      const double norm = what.norm();
      if (norm > md.radius) what *= md.radius / norm;
    }
  }

  template <class E, class Sg, class Pb, class W>
  static void row_solve(const Model& md, State& st, double c, const Z& z, const E& e, const Sg& sigma, const Pb& pbe,
                        W& what) {
    st.w_line.read(c, st.wd.data());
    if (md.scalar_omega1) {
      what = md.omega1(0, 0) * st.wd;
      what.noalias() += sigma * pbe.cwiseProduct(md.gamma2).transpose();  // outer product: `*` (see top)
    } else {
      laws::dfmrac_original(md.omega1, st.wd, sigma, pbe, md.gamma2, what);
    }
    if (!compiled(part::kModification)) return;
    switch (md.mod) {
      case Mod::kNone:
        break;
      case Mod::kSigma:
        laws::solve_scalar_leak(what, md.kappa, md.gamma2);
        break;
      case Mod::kE:
        laws::solve_scalar_leak(what, md.kappa * e.norm(), md.gamma2);
        break;
      case Mod::kAlr:
        md.basis.jacobian_gram_diagonal(sigma, st.q);
        laws::solve_alr(what, st.q, md.kappa, md.gamma2);
        break;
      case Mod::kOptimal:
        optimal_solve(md, st, sigma, what);
        break;
      case Mod::kQ: {
        // q = int_{t-td}^t sigma, c = B^+[e - e(t-td) - Am int e] + int u_ad   (Table 1, Q row)
        const int s = md.s, n = md.n, m = md.m;
        st.win_line.read(c, st.win_read.data());
        st.q = z.win.segment(0, s) - st.win_read.segment(0, s);
        st.vn1 = z.win.segment(s, n) - st.win_read.segment(s, n);  // int e over the window
        st.vn2.noalias() = md.Am.lazyProduct(st.vn1);
        st.vn1 = e - st.win_read.segment(md.win_size(), n) - st.vn2;
        st.c.noalias() = md.Bplus.lazyProduct(st.vn1);
        st.c += z.win.segment(s + n, m) - st.win_read.segment(s + n, m);
        laws::solve_q(what, st.q, st.c, md.kappa, md.gamma2);
        break;
      }
      case Mod::kComposite: {
        // The predictor of the filtered plant x_f' = A x_f + B (u_f + W' sigma_f) + Br r_f, x_f' = lambda_f (x - x_f):
        // c = B^+ [lambda_f (x - x_f) - A x_f - Br r_f] - u_f = W' sigma_f, and M = -k sigma_f (W_hat' sigma_f - c)'
        // (docs/theory.md section 5): the Q row's solve with q = sigma_f.
        const int n = md.n, m = md.m;
        st.vn1 = md.lambda_f * (z.x - z.win.segment(0, n));
        st.vn1.noalias() -= md.A.lazyProduct(z.win.segment(0, n));
        if (md.has_br) st.vn1.noalias() -= md.Br.lazyProduct(z.win.segment(n + m + md.s, md.rd));
        st.c.noalias() = md.Bplus.lazyProduct(st.vn1);
        st.c -= z.win.segment(n, m);
        st.q = z.win.segment(n + m, md.s);
        laws::solve_q(what, st.q, st.c, md.kappa, md.gamma2);
        break;
      }
      case Mod::kK: {
        const int s = md.s, n = md.n, m = md.m;
        st.win_line.read(c, st.win_read.data());
        st.wwin = Eigen::Map<const MatSM>(z.win.data() + s + n + m, s, m) -
                  Eigen::Map<const MatSM>(st.win_read.data() + s + n + m, s, m);
        what -= md.kappa * st.wwin * md.gamma2.asDiagonal();
        break;
      }
    }
  }

  /// The Optimal row's m x m solve. At dynamic size, m = 1 to 4 inputs run on Eigen's fixed-size
  /// LU: the dynamic one costs more than the rest of a VI.B-sized step (bench_step_cost).
  template <class Sg, class W>
  static void optimal_solve(const Model& md, State& st, const Sg& sigma, W& what) {
    if constexpr (M == D) {
      switch (md.m) {
        case 1:
          return optimal_solve_fixed<1>(md, sigma, what);
        case 2:
          return optimal_solve_fixed<2>(md, sigma, what);
        case 3:
          return optimal_solve_fixed<3>(md, sigma, what);
        case 4:
          return optimal_solve_fixed<4>(md, sigma, what);
        default:
          break;
      }
    }
    laws::solve_optimal(what, sigma, md.M0, md.kappa, md.gamma2, st.lu, st.mm, st.zm1, st.zm2);
  }

  template <int K, class Sg, class W>
  static void optimal_solve_fixed(const Model& md, const Sg& sigma, W& what) {
    Eigen::Matrix<double, K, K> mm;
    Eigen::PartialPivLU<Eigen::Matrix<double, K, K>> lu;
    Eigen::Matrix<double, K, 1> z, zt;
    laws::solve_optimal(what, sigma, md.M0, md.kappa, md.gamma2, lu, mm, z, zt);
  }

  /// Stores the grid point's delayed quantities (after eval at that point).
  static void push_grid(const Model& md, State& st) {
    if (!compiled(part::kOtherLaws) || md.dfmrac) st.w_line.push(st.what.data());
    if (compiled(part::kInputLaw) && md.input_law) st.d_line.push(st.dhat.data());
    if (compiled(part::kWindow) && md.has_window) {
      st.win_push.head(md.win_size()) = st.z.win;
      st.win_push.tail(md.n) = st.e;
      st.win_line.push(st.win_push.data());
    }
    if (compiled(part::kActuators) && md.has_act)
      for (int i = 0; i < md.m; ++i)
        if (md.act_delay_steps[static_cast<std::size_t>(i)] > 0)
          st.cmd_lines[static_cast<std::size_t>(i)].push(&st.u(i));
  }

  /// The feedback adversary's W(t) signal from the grid point's state (eval at the point done):
  /// a sgn(f), f of signals.hpp (docs/theory.md section 6); f = 0 keeps the held value.
  static double feedback_weight(const Model& md, State& st) {
    using P = Signal::Policy;
    const P policy = md.w_signal.policy;
    const double a = md.w_signal.amplitude;
    double f = 0.0;
    if (policy != P::kOpposeEstimate) {  // sigma' W0 Lambda B'P e
      basis_at(md, st, st.z.x, st.fb_sigma);
      st.fb_pbe.noalias() = md.PB.transpose().lazyProduct(st.e);
      for (int j = 0; j < md.m; ++j) f += md.lambda(j) * st.fb_pbe(j) * md.W0.col(j).dot(st.fb_sigma);
    }
    for (int j = 0; j < md.m && policy != P::kDriveError; ++j)  // - <W0, W_hat> (per channel / gamma2)
      f -= md.W0.col(j).dot(st.what.col(j)) / (policy == P::kLyapunov ? md.gamma2(j) : 1.0);
    return f > 0.0 ? a : f < 0.0 ? -a : st.w_hold;
  }

  /// The evaluation at grid point k (time t) into st.rk.k1. With a feedback W(t) signal, a
  /// decision point (k a multiple of the hold) whose decision changes W is evaluated again: W(t)
  /// enters only xdot, so the rest of the evaluation is the same.
  static void grid_eval(const Model& md, State& st, double t) {
    eval(md, st, t, 1.0, t, st.z, st.rk.k1);
    if (compiled(part::kFeedback) && md.feedback_w && st.k % md.w_hold_steps == 0) {
      const double w = feedback_weight(md, st);
      if (w != st.w_hold) {
        st.w_hold = w;
        st.sig_t = NAN;
        eval(md, st, t, 1.0, t, st.z, st.rk.k1);
      }
    }
  }

  /// Concurrent-learning MRAC: offers the grid point (time t, eval done) to the stack, with the
  /// model error of the design model Delta = B^+ (xdot - A x - Br r) - u (the state derivative as if measured
  /// exactly: docs/theory.md section 11), and copies the stack's sums when it took the point.
  static void record_point(const Model& md, State& st, double t) {
    st.cl_xdot = st.rk.k1.x;
    st.cl_xdot.noalias() -= md.A.lazyProduct(st.z.x);
    st.cl_xdot.noalias() -= md.Br.lazyProduct(st.r);
    st.cl_delta.noalias() = md.Bplus.lazyProduct(st.cl_xdot);
    st.cl_delta -= st.u;
    if (st.cl.offer(st.sigma, st.cl_delta, t)) {
      st.cl_omega = st.cl.omega();
      st.cl_cross = st.cl.cross();
    }
  }

  /// Grid point 0: W_hat(0) from the initial history; st.rk.k1 becomes the first stage. A feedback
  /// signal starts at +a (as a square wave does) until its first decision.
  static void start(const Model& md, State& st) {
    st.w_hold = md.w_signal.amplitude;
    grid_eval(md, st, 0.0);
    push_grid(md, st);
    if constexpr (compiled(part::kConcurrent)) {
      if (md.concurrent) record_point(md, st, 0.0);
    }
  }

  /// One RK4 step from grid point k to k + 1, then the grid evaluation (reused as the next
  /// first stage) and the history push. Returns false, leaving the history as it was, if the
  /// new point is non-finite or beyond the divergence limit. Allocates nothing.
  static bool step(const Model& md, State& st) {
    if constexpr (kFixed && N <= 4)
      return step_inlined(md, st);
    else
      return step_impl(md, st);
  }

 private:
  // For small fixed sizes every call of a step (stages, signals, delay lines, RK4) is inlined into
  // one function; larger and dynamic sizes keep their calls, where inlining them all is slower
  // (docs/testing.md, "Benchmarks", gives the measurements).
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
  [[gnu::flatten]]
#endif
  static bool
  step_inlined(const Model& md, State& st) {
    return step_impl(md, st);
  }

  static bool step_impl(const Model& md, State& st) {
    const double t = static_cast<double>(st.k) * md.h;
    auto f = [&](double ts, double c, const Z& z, Z& dz) { eval(md, st, ts, c, t, z, dz); };
    rk4_step_from_k1(f, t, md.h, st.z, st.rk);
    ++st.k;
    const double t1 = static_cast<double>(st.k) * md.h;
    grid_eval(md, st, t1);
    if (!finite_and_bounded(md, st)) return false;
    push_grid(md, st);
    if constexpr (compiled(part::kConcurrent)) {
      if (md.concurrent) record_point(md, st, t1);
    }
    return true;
  }

 public:
  /// The sampled controller's step (controller.hpp), with Model::hold_x: the state st.z.x measured at
  /// grid point k and the reference st.r given, evaluates the grid point (u_k, W_hat_k), stores its
  /// delayed quantities, then advances the controller's own states (reference model, MRAC weights,
  /// window integrals, filters) by one RK4 step with x and r held. False if u_k or W_hat_k is
  /// non-finite. The grid point's u, W_hat and D_hat go to the outputs (the stages overwrite the
  /// State's). Allocates nothing.
  static bool controller_step(const Model& md, State& st, VecM& u, MatSM& what, VecQ& dhat) {
    const double t = static_cast<double>(st.k) * md.h;
    st.sig_t = NAN;  // r was set from outside
    grid_eval(md, st, t);
    u = st.u;
    what = st.what;
    dhat = st.dhat;
    const bool ok = u.allFinite() && what.allFinite();
    push_grid(md, st);
    auto f = [&](double ts, double c, const Z& z, Z& dz) { eval(md, st, ts, c, t, z, dz); };
    rk4_step_from_k1(f, t, md.h, st.z, st.rk);
    ++st.k;
    return ok;
  }

  /// The sample-and-hold plant (Model::external_u), at grid point k: the input u held from here over
  /// the step, the grid point evaluated with it (for the recorder: e, sigma, Delta, the actuators),
  /// the sampled controller's W_hat and D_hat put in for the recorder, the delayed quantities (the
  /// actuators' command delays) stored. Then advance_held() takes the step.
  static void hold_input(const Model& md, State& st, const VecM& u, const MatSM& what, const VecQ& dhat) {
    const double t = static_cast<double>(st.k) * md.h;
    st.u_ext = u;
    st.sig_t = NAN;
    grid_eval(md, st, t);
    st.what = what;
    st.dhat = dhat;
    push_grid(md, st);
  }
  /// One RK4 step of the sample-and-hold plant with the held input; false if the new state is
  /// non-finite or beyond the divergence limit.
  static bool advance_held(const Model& md, State& st) {
    const double t = static_cast<double>(st.k) * md.h;
    auto f = [&](double ts, double c, const Z& z, Z& dz) { eval(md, st, ts, c, t, z, dz); };
    rk4_step_from_k1(f, t, md.h, st.z, st.rk);
    ++st.k;
    const double xinf = st.z.x.cwiseAbs().maxCoeff();
    return std::isfinite(xinf) && xinf <= md.div_limit;
  }

  /// The grid point's state, weights and input are finite and ||x||_inf is within the limit.
  static bool finite_and_bounded(const Model& md, const State& st) {
    const double xinf = st.z.x.cwiseAbs().maxCoeff();
    return std::isfinite(xinf) && st.what.allFinite() && st.u.allFinite() && xinf <= md.div_limit;
  }
};

}  // namespace dfmrac::detail
