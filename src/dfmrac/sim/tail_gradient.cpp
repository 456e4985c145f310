#include "dfmrac/sim/tail_gradient.hpp"

#include <cmath>

#include "dfmrac/error.hpp"
#include "dfmrac/problem.hpp"
#include "dfmrac/sim/lanes.hpp"

namespace dfmrac::detail {

namespace {

// Reverse-mode differentiation of one step: each operation on a Var appends a node holding its
// operands and its partial derivatives in them; backward() carries the adjoints from the last node
// to the first.
class Tape {
 public:
  int add(int a, double da, int b, double db) {
    nodes_.push_back({a, b, da, db});
    return static_cast<int>(nodes_.size()) - 1;
  }
  void clear() { nodes_.clear(); }
  std::size_t size() const { return nodes_.size(); }
  void backward(std::vector<double>& adj) const {
    for (std::size_t i = nodes_.size(); i-- > 0;) {
      const Node& n = nodes_[i];
      if (adj[i] == 0.0) continue;
      if (n.a >= 0) adj[static_cast<std::size_t>(n.a)] += n.da * adj[i];
      if (n.b >= 0) adj[static_cast<std::size_t>(n.b)] += n.db * adj[i];
    }
  }

 private:
  struct Node {
    int a, b;
    double da, db;
  };
  std::vector<Node> nodes_;
};

struct Var {
  double v = 0.0;
  int i = -1;  // its node; -1: a constant
  Tape* tape = nullptr;
  Var() = default;
  Var(double value) : v(value) {}  // NOLINT(google-explicit-constructor): constants mix with variables
  Var(double value, int node, Tape* t) : v(value), i(node), tape(t) {}
};

Var combine(const Var& x, const Var& y, double value, double dx, double dy) {
  Tape* t = x.tape ? x.tape : y.tape;
  if (!t) return {value};
  return {value, t->add(x.i, dx, y.i, dy), t};
}
Var operator+(const Var& x, const Var& y) { return combine(x, y, x.v + y.v, 1.0, 1.0); }
Var operator-(const Var& x, const Var& y) { return combine(x, y, x.v - y.v, 1.0, -1.0); }
Var operator*(const Var& x, const Var& y) { return combine(x, y, x.v * y.v, y.v, x.v); }

template <class T>
struct Z3 {
  T x, xm, w;
};
template <class T>
Z3<T> comb(const Z3<T>& a, double s, const Z3<T>& b) {  // lane_kernel.hpp's lincomb
  return {a.x + T(s) * b.x, a.xm + T(s) * b.xm, a.w + T(s) * b.w};
}

// lane_kernel.hpp's eval (kernel.hpp's on this row), in its order: the rates, W_hat, e and u at a
// stage with r, W(t)'s signal value wt and the delay line's W_hat(t - tau).
template <class T>
struct Rates {
  Z3<T> dz;
  T what, e, u;
};
template <class T>
Rates<T> eval(const LaneIn& c, LaneLaw law, const Z3<T>& z, double r, const T& wt, const T& delayed) {
  const T e = z.x - z.xm, sigma = z.x;
  const T pbe = T(c.PB) * e;
  T un = T(c.K1) * z.x;
  un = un + T(c.K2 * r);
  T what(0.0);
  if (law == LaneLaw::kDfmrac) {
    what = T(c.omega1) * delayed;
    what = what + sigma * (pbe * T(c.gamma2));
  } else if (law == LaneLaw::kMrac) {
    what = z.w;
  }
  T u = T(c.G) * un;  // the kernel skips G = 1: the same number
  u = u - what * sigma;
  T zm1 = T(c.W0) * sigma;
  zm1 = u + wt * zm1;
  Rates<T> o;
  o.dz.x = T(c.A) * z.x;
  o.dz.x = o.dz.x + T(c.B) * zm1;
  o.dz.xm = T(c.Am) * z.xm;
  o.dz.xm = o.dz.xm + T(c.Bm * r);
  o.dz.w = law == LaneLaw::kMrac ? T(c.gamma) * (sigma * pbe) : T(0.0);
  o.what = what, o.e = e, o.u = u;
  return o;
}

// One step, k -> k + 1 (integrator.hpp's rk4_step_from_k1), and the grid point k + 1's evaluation. a, b:
// W_hat at the delay line's lags tau and tau - 1 (grid points k - tau and k + 1 - tau); r and w at
// t_k + h/2, t_k + h and (k + 1) h.
template <class T>
struct StepIn {
  Z3<T> z, k1;
  T a, b, w[3];
  double r[3];
};
template <class T>
Rates<T> step(const LaneIn& c, LaneLaw law, double h, const StepIn<T>& in, Z3<T>& z1) {
  const T mid = T(0.5) * in.a + T(0.5) * in.b;
  Z3<T> tmp = comb(in.z, 0.5 * h, in.k1);
  const Rates<T> k2 = eval(c, law, tmp, in.r[0], in.w[0], mid);
  tmp = comb(in.z, 0.5 * h, k2.dz);
  const Rates<T> k3 = eval(c, law, tmp, in.r[0], in.w[0], mid);
  tmp = comb(in.z, h, k3.dz);
  const Rates<T> k4 = eval(c, law, tmp, in.r[1], in.w[1], in.b);
  tmp = comb(in.k1, 2.0, k2.dz);
  const Z3<T> k = comb(tmp, 2.0, k3.dz);
  tmp = comb(k, 1.0, k4.dz);
  z1 = comb(in.z, h / 6.0, tmp);
  return eval(c, law, z1, in.r[2], in.w[2], in.b);
}

}  // namespace

TailGradient::TailGradient(const Problem& p, int pieces, const std::string& key) {
  if (pieces < 1) throw InputError(key + " = " + std::to_string(pieces) + ": need at least one piece");
  if (p.steps() > kMaxSteps)
    throw InputError(key + ": the run has " + std::to_string(p.steps()) + " steps, more than the " +
                     std::to_string(kMaxSteps) + " the gradient search stores (run.duration_s / run.step_s)");
  Problem q = p;  // with the piecewise W(t) (p's may be one the row does not take, a feedback adversary)
  q.w_signal = Signal{};
  q.w_signal.kind = Signal::Kind::kPiecewise;
  q.w_signal.hold_s = p.run.duration_s / pieces;
  q.w_signal.values.assign(static_cast<std::size_t>(pieces), 0.0);
  std::string why;
  if (lane_structure(q, &why).empty())
    throw InputError(key +
                     ": the gradient search runs on the scalar row only (n = m = s = 1; law none, mrac or dfmrac; no "
                     "optional part); here: " +
                     why);
  c_ = lane_constants(q);
  law_ = p.law.kind == LawOptions::Kind::kMrac   ? LaneLaw::kMrac
         : p.law.kind == LawOptions::Kind::kNone ? LaneLaw::kNone
                                                 : LaneLaw::kDfmrac;
  h_ = p.run.step_s;
  steps_ = c_.steps;
  tail_ = static_cast<long>(c_.tail);
  r_ = p.r[0];
  amplitude_ = p.w_signal.bound();
  signal_ = q.w_signal;
  signal_.amplitude = amplitude_;
}

const Signal& TailGradient::signal(const std::vector<double>& v) {
  signal_.values = v;
  return signal_;
}

double TailGradient::operator()(const std::vector<double>& v, std::vector<double>* gradient) {
  if (v.size() != pieces()) throw std::logic_error("TailGradient: a value per piece");
  signal_.values = v;
  const double j = forward();
  if (gradient && !std::isnan(j)) backward(*gradient);
  return j;
}

// The run in doubles, storing every grid point; the tail max |e| (lane_kernel.hpp's metrics).
double TailGradient::forward() {
  const std::size_t points = static_cast<std::size_t>(steps_ + 1);
  z_.assign(3 * points, 0.0), k1_.assign(3 * points, 0.0), what_.assign(points, 0.0), e_.assign(points, 0.0);
  const int tau = c_.tau;
  auto what_at = [&](long j) { return j < 0 ? c_.hist0 : what_[static_cast<std::size_t>(j)]; };
  Z3<double> z{c_.x0, c_.xm0, c_.w0};
  Rates<double> g = eval(c_, law_, z, r_(0.0), signal_(0.0), what_at(-tau));
  double best = 0.0;
  argmax_ = -1;
  auto store = [&](long k) {
    const auto i = static_cast<std::size_t>(k);
    z_[3 * i] = z.x, z_[3 * i + 1] = z.xm, z_[3 * i + 2] = z.w;
    k1_[3 * i] = g.dz.x, k1_[3 * i + 1] = g.dz.xm, k1_[3 * i + 2] = g.dz.w;
    what_[i] = g.what, e_[i] = g.e;
    const double en = std::sqrt(g.e * g.e);
    if (k >= tail_ && best < en) best = en, argmax_ = k;
    if (k >= tail_ && argmax_ < 0) argmax_ = k;
  };
  store(0);
  for (long k = 0; k < steps_; ++k) {
    const double tk = static_cast<double>(k) * h_, t1 = static_cast<double>(k + 1) * h_;
    StepIn<double> in{{z.x, z.xm, z.w},
                      g.dz,
                      what_at(k - tau),
                      what_at(k + 1 - tau),
                      {signal_(tk + 0.5 * h_), signal_(tk + h_), signal_(t1)},
                      {r_(tk + 0.5 * h_), r_(tk + h_), r_(t1)}};
    g = step(c_, law_, h_, in, z);
    const double xa = std::fabs(z.x);
    if (!std::isfinite(xa) || !std::isfinite(g.what) || !std::isfinite(g.u) || !(xa <= c_.limit)) return NAN;
    store(k + 1);
  }
  return best;
}

// The adjoints, from the largest tail |e| back to t = 0: each step recomputed on a tape from its stored
// grid point, its outputs' adjoints carried to its inputs, W_hat's through the delay line.
void TailGradient::backward(std::vector<double>& gradient) const {
  gradient.assign(pieces(), 0.0);
  if (argmax_ <= 0) return;  // e at t = 0 does not depend on W(t)
  const double s = e_[static_cast<std::size_t>(argmax_)] > 0.0   ? 1.0
                   : e_[static_cast<std::size_t>(argmax_)] < 0.0 ? -1.0
                                                                 : 0.0;
  std::vector<double> lw(what_.size(), 0.0), adj;
  Z3<double> lz{0.0, 0.0, 0.0}, lk{0.0, 0.0, 0.0};
  const int tau = c_.tau;
  Tape tape;
  auto in_var = [&tape](double v) { return Var(v, tape.add(-1, 0.0, -1, 0.0), &tape); };
  auto what_at = [&](long j) { return j < 0 ? c_.hist0 : what_[static_cast<std::size_t>(j)]; };
  auto to_piece = [&](double t, double a) { gradient[signal_.piecewise_index(t)] += amplitude_ * a; };
  for (long k = argmax_ - 1; k >= -1; --k) {
    if (k + 1 == argmax_) lz.x += s, lz.xm -= s;
    tape.clear();
    Rates<Var> g;
    Z3<Var> z1;
    double times[3];
    int inputs_w[3];
    Z3<Var> z, k1;
    Var a, b;
    if (k >= 0) {
      const auto i = static_cast<std::size_t>(k);
      z = {in_var(z_[3 * i]), in_var(z_[3 * i + 1]), in_var(z_[3 * i + 2])};
      k1 = {in_var(k1_[3 * i]), in_var(k1_[3 * i + 1]), in_var(k1_[3 * i + 2])};
      a = in_var(what_at(k - tau)), b = in_var(what_at(k + 1 - tau));
      const double tk = static_cast<double>(k) * h_;
      times[0] = tk + 0.5 * h_, times[1] = tk + h_, times[2] = static_cast<double>(k + 1) * h_;
      StepIn<Var> in{z, k1, a, b, {}, {r_(times[0]), r_(times[1]), r_(times[2])}};
      for (int j = 0; j < 3; ++j) in.w[j] = in_var(signal_(times[j])), inputs_w[j] = in.w[j].i;
      g = step(c_, law_, h_, in, z1);
    } else {  // the evaluation at t = 0, from the initial state
      times[0] = 0.0;
      const Var w0 = in_var(signal_(0.0));
      inputs_w[0] = w0.i;
      z1 = {Var(c_.x0), Var(c_.xm0), Var(c_.w0)};
      g = eval(c_, law_, z1, r_(0.0), w0, Var(what_at(-tau)));
    }
    adj.assign(tape.size(), 0.0);
    auto seed = [&adj](const Var& out, double l) {
      if (out.i >= 0) adj[static_cast<std::size_t>(out.i)] += l;
    };
    const auto next = static_cast<std::size_t>(k + 1);
    if (k >= 0) seed(z1.x, lz.x), seed(z1.xm, lz.xm), seed(z1.w, lz.w);
    seed(g.dz.x, lk.x), seed(g.dz.xm, lk.xm), seed(g.dz.w, lk.w);
    if (law_ == LaneLaw::kDfmrac) seed(g.what, lw[next]);
    tape.backward(adj);
    for (int j = 0; j < (k >= 0 ? 3 : 1); ++j) to_piece(times[j], adj[static_cast<std::size_t>(inputs_w[j])]);
    if (k < 0) break;
    auto at = [&adj](const Var& v) { return adj[static_cast<std::size_t>(v.i)]; };
    lz = {at(z.x), at(z.xm), at(z.w)};
    lk = {at(k1.x), at(k1.xm), at(k1.w)};
    if (law_ == LaneLaw::kDfmrac) {
      if (k - tau >= 0) lw[static_cast<std::size_t>(k - tau)] += at(a);
      if (k + 1 - tau >= 0) lw[static_cast<std::size_t>(k + 1 - tau)] += at(b);
    }
  }
}

}  // namespace dfmrac::detail
