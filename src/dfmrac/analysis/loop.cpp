#include "dfmrac/loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac {

Eigen::MatrixXcd StateSpace::response(double omega_rad_s) const {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXcd jw_a =
      std::complex<double>(0.0, omega_rad_s) * Eigen::MatrixXcd::Identity(n, n) - A.cast<std::complex<double>>();
  return C.cast<std::complex<double>>() * jw_a.partialPivLu().solve(B.cast<std::complex<double>>()) +
         D.cast<std::complex<double>>();
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGridRatio = 1.013;  // successive grid frequencies (about 178 per decade)

using Response = std::function<std::complex<double>(double)>;

// The root of g between w0 and w1 (g(w0), g(w1) of opposite signs), by bisection in log w to
// 1e-12 relative.
double bisect(const std::function<double(double)>& g, double w0, double w1) {
  double g0 = g(w0);
  for (int i = 0; i < 80 && w1 / w0 > 1.0 + 1e-12; ++i) {
    const double wm = std::sqrt(w0 * w1), gm = g(wm);
    if ((gm > 0.0) == (g0 > 0.0)) {
      w0 = wm;
      g0 = gm;
    } else {
      w1 = wm;
    }
  }
  return std::sqrt(w0 * w1);
}

// The maximum of f on [w0, w1] near the interior point wm, by golden-section search in log w.
double golden_max(const std::function<double(double)>& f, double w0, double w1) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = std::log(w0), b = std::log(w1);
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(std::exp(c)), fd = f(std::exp(d));
  for (int i = 0; i < 100 && b - a > 1e-13; ++i) {
    if (fc > fd) {
      b = d, d = c, fd = fc;
      c = b - r * (b - a), fc = f(std::exp(c));
    } else {
      a = c, c = d, fc = fd;
      d = a + r * (b - a), fd = f(std::exp(d));
    }
  }
  return std::exp(0.5 * (a + b));
}

// k >= 2 frequencies from w0 to w1, equally spaced in log w.
std::vector<double> log_grid(double w0, double w1, int k) {
  std::vector<double> w(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) w[static_cast<std::size_t>(i)] = w0 * std::pow(w1 / w0, i / double(k - 1));
  return w;
}

// The crossovers of the loop L on the grid: gain (|L| = 1) and phase (L real and negative).
void crossovers(const Response& L, const std::vector<double>& w, SisoMargins& m) {
  auto lg = [&](double x) { return std::log(std::abs(L(x))); };
  auto im = [&](double x) { return L(x).imag(); };
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    const std::complex<double> a = L(w[i]), b = L(w[i + 1]);
    if ((std::abs(a) > 1.0) != (std::abs(b) > 1.0)) {
      const double wc = bisect(lg, w[i], w[i + 1]);
      double pm = 180.0 + std::arg(L(wc)) * 180.0 / kPi;
      if (pm > 180.0) pm -= 360.0;
      double dm = pm * kPi / 180.0 / wc;
      if (dm < 0.0) dm += 2.0 * kPi / wc;
      m.gain_crossover_rad_s.push_back(wc);
      m.phase_margins_deg.push_back(pm);
      m.delay_margins_s.push_back(dm);
    }
    if ((a.imag() > 0.0) != (b.imag() > 0.0)) {
      const double wp = bisect(im, w[i], w[i + 1]);
      const std::complex<double> l = L(wp);
      if (l.real() < 0.0) {
        m.phase_crossover_rad_s.push_back(wp);
        m.gain_margins.push_back(1.0 / std::abs(l));
      }
    }
  }
}

// The summary values of the lists (SisoMargins' comment).
void summarise(SisoMargins& m) {
  for (std::size_t i = 0; i < m.gain_margins.size(); ++i)
    if (std::abs(std::log(m.gain_margins[i])) < std::abs(std::log(m.gain_margin))) {
      m.gain_margin = m.gain_margins[i];
      m.gain_margin_rad_s = m.phase_crossover_rad_s[i];
    }
  for (std::size_t i = 0; i < m.phase_margins_deg.size(); ++i) {
    if (std::abs(m.phase_margins_deg[i]) < std::abs(m.phase_margin_deg)) {
      m.phase_margin_deg = m.phase_margins_deg[i];
      m.phase_margin_rad_s = m.gain_crossover_rad_s[i];
    }
    if (m.delay_margins_s[i] < m.delay_margin_s) {
      m.delay_margin_s = m.delay_margins_s[i];
      m.delay_margin_rad_s = m.gain_crossover_rad_s[i];
    }
  }
}

// The balanced disk margin (skew 0): alpha = 1 / max |S - T| / 2, S - T over 2 = (1 - L) / (2 (1 + L)).
void disk_margin(const Response& L, const std::vector<double>& w, SisoMargins& m) {
  auto d = [&](double x) {
    const std::complex<double> l = L(x);
    return std::abs((1.0 - l) / (2.0 * (1.0 + l)));
  };
  std::size_t best = 0;
  std::vector<double> v(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    v[i] = d(w[i]);
    if (v[i] > v[best]) best = i;
  }
  double wd = w[best], peak = v[best];
  if (best > 0 && best + 1 < w.size()) {
    wd = golden_max(d, w[best - 1], w[best + 1]);
    peak = std::max(peak, d(wd));
  }
  m.disk_rad_s = wd;
  m.disk_alpha = std::isfinite(peak) ? 1.0 / peak : 0.0;
  // alpha = 2 (|S - T| / 2 = 1/2 at every frequency: a first-order loop) comes out 2 (1 - 1e-16):
  // the disk is then the whole half plane, gains [0, inf), not [1e-16, 9e15].
  double h = 0.5 * m.disk_alpha;
  if (std::abs(h - 1.0) < 1e-12) h = 1.0, m.disk_alpha = 2.0;
  m.disk_gain_low = (1.0 - h) / (1.0 + h);
  m.disk_gain_high = h < 1.0 ? (1.0 + h) / (1.0 - h) : INFINITY;
  m.disk_phase_deg = 2.0 * std::atan(h) * 180.0 / kPi;
}

}  // namespace

SisoMargins siso_margins(const StateSpace& L, double omega_min, double omega_max) {
  if (!(omega_min > 0.0) || !(omega_max > omega_min) || !std::isfinite(omega_max))
    throw InputError("frequency range [" + format_number(omega_min) + ", " + format_number(omega_max) +
                     "] rad/s: need 0 < omega_min < omega_max, finite");
  if (L.C.rows() != 1 || L.B.cols() != 1) throw InputError("siso_margins: the loop must have one input and one output");
  const Response f = [&](double x) { return L.response(x)(0, 0); };
  const int k = static_cast<int>(std::ceil(std::log(omega_max / omega_min) / std::log(kGridRatio))) + 1;
  const std::vector<double> w = log_grid(omega_min, omega_max, std::max(k, 2));
  SisoMargins m;
  crossovers(f, w, m);
  summarise(m);
  disk_margin(f, w, m);
  return m;
}

std::string loop_not_covered(const Problem& p) {
  if (p.has_drift()) return "plant.drift: a nonlinear plant of one's own is not linearised here";
  if (p.has_delta()) return "uncertainty.delta: an uncertainty of one's own is not linearised here";
  if (p.run.sample_hold) return "run.sample_hold: the sampled loop is not a continuous-time one";
  if (p.law.kind == LawOptions::Kind::kL1) return "law.kind = \"l1\": its control is a filter state, not a weight";
  if (p.w_signal.kind == Signal::Kind::kFeedback) return "uncertainty.signal: the feedback adversary is not linear";
  if (p.basis.kind == Basis::Kind::kExpressions) return "uncertainty.basis = \"expressions\": no Jacobian here";
  for (std::size_t j = 0; j < p.actuators.size(); ++j)
    if (p.actuators[j].delay_s > 0.0)
      return "actuators channel " + std::to_string(j + 1) + ": delay_s = " + format_number(p.actuators[j].delay_s) +
             " (a pure delay has no state-space form here; its margin is the delay margin less the delay)";
  return "";
}

namespace {

// The open loop with every channel broken at its command (LoopAnalysis::open_loop).
StateSpace open_loop(const Problem& p, const LoopPoint& pt, LoopQuery::Weights weights) {
  const int n = p.n(), m = p.m();
  const bool damaged = p.damage.on && pt.t_s >= p.damage.time_s;
  const Eigen::MatrixXd& A = damaged ? p.damage.A : p.A;
  const Eigen::MatrixXd BL = (damaged ? p.damage.B : p.B) * p.lambda.asDiagonal();
  Eigen::MatrixXd J(p.s(), n);
  p.basis.jacobian(pt.x, J);
  const Eigen::MatrixXd Ap = A + BL * (p.W0 * p.w_signal(pt.t_s)).transpose() * J;
  Eigen::MatrixXd K = p.G * p.K1;  // u = K_c x
  if (weights == LoopQuery::Weights::kAdaptive) {
    const Eigen::VectorXd keep = Eigen::VectorXd::Ones(p.q()) - pt.d_hat;
    K = p.G * keep.asDiagonal() * p.K1 - pt.w_hat.transpose() * J;
  }
  std::vector<int> servo;
  for (int j = 0; j < static_cast<int>(p.actuators.size()); ++j)
    if (p.actuators[static_cast<std::size_t>(j)].bandwidth_rad_s > 0.0) servo.push_back(j);
  const int ns = static_cast<int>(servo.size());
  StateSpace L;
  L.A = Eigen::MatrixXd::Zero(n + ns, n + ns);
  L.B = Eigen::MatrixXd::Zero(n + ns, m);
  L.A.topLeftCorner(n, n) = Ap;
  L.B.topRows(n) = BL;
  for (int k = 0; k < ns; ++k) {  // delta' = b (v - delta); the plant sees delta
    const int j = servo[static_cast<std::size_t>(k)];
    const double b = p.actuators[static_cast<std::size_t>(j)].bandwidth_rad_s;
    L.A.block(0, n + k, n, 1) = BL.col(j);
    L.B.col(j).head(n).setZero();
    L.A(n + k, n + k) = -b;
    L.B(n + k, j) = b;
  }
  L.C = Eigen::MatrixXd::Zero(m, n + ns);
  L.C.leftCols(n) = -K;
  L.D = Eigen::MatrixXd::Zero(m, m);
  return L;
}

// The loop broken at channel j alone: the other channels closed (v_i = -y_i).
StateSpace channel_loop(const StateSpace& open, int j) {
  StateSpace L;
  L.A = open.A;
  for (int i = 0; i < open.B.cols(); ++i)
    if (i != j) L.A -= open.B.col(i) * open.C.row(i);
  L.B = open.B.col(j);
  L.C = open.C.row(j);
  L.D = Eigen::MatrixXd::Zero(1, 1);
  return L;
}

// The range from the loop's eigenvalues: two decades below the slowest non-zero one and two above
// the fastest.
void frequency_range(const StateSpace& open, const Eigen::VectorXcd& closed, double& w0, double& w1) {
  double lo = INFINITY, hi = 0.0;
  const Eigen::VectorXcd ev = open.A.eigenvalues();
  for (const Eigen::VectorXcd* v : {&ev, &closed})
    for (Eigen::Index i = 0; i < v->size(); ++i) {
      const double a = std::abs((*v)(i));
      if (a > 1e-9) lo = std::min(lo, a), hi = std::max(hi, a);
    }
  if (!(hi > 0.0)) lo = hi = 1.0;
  w0 = 1e-2 * lo;
  w1 = 1e2 * hi;
}

void check_query(const Problem& p, const LoopQuery& q) {
  if (!std::isnan(q.at_s)) {
    if (!(q.at_s > 0.0) || q.at_s > p.run.duration_s + 0.5 * p.run.step_s)
      throw InputError("at_s = " + format_number(q.at_s) +
                       ": need a time in (0, run.duration_s = " + format_number(p.run.duration_s) + "]");
    whole_steps(q.at_s, p.run.step_s, "at_s");
  }
  const bool given = q.omega_min != 0.0 || q.omega_max != 0.0;
  if (given && !(q.omega_min > 0.0 && q.omega_max > q.omega_min && std::isfinite(q.omega_max)))
    throw InputError("omega = [" + format_number(q.omega_min) + ", " + format_number(q.omega_max) +
                     "] rad/s: need 0 < omega_min < omega_max, finite (or neither, for the range from the loop)");
  if (q.points < 2 || q.points > 100000)
    throw InputError("points = " + std::to_string(q.points) + ": need 2 to 100000 frequency-response points");
}

}  // namespace

LoopAnalysis loop_analysis(const Problem& p, const LoopPoint& point, const LoopQuery& query) {
  check_query(p, query);
  LoopAnalysis a;
  a.weights = query.weights;
  a.point = point;
  a.reason = loop_not_covered(p);
  if (!a.reason.empty()) return a;
  a.open_loop = open_loop(p, point, query.weights);
  const StateSpace& o = a.open_loop;
  a.closed_poles = (o.A - o.B * o.C).eigenvalues();
  a.spectral_abscissa = a.closed_poles.real().maxCoeff();
  a.closed_loop_stable = a.spectral_abscissa < 0.0;
  if (!a.closed_loop_stable) {
    a.reason = "the closed loop at these weights is unstable (max Re lambda = " + format_number(a.spectral_abscissa) +
               "): its margins are not stability margins";
    return a;
  }
  a.omega_min = query.omega_min, a.omega_max = query.omega_max;
  if (a.omega_min == 0.0) frequency_range(o, a.closed_poles, a.omega_min, a.omega_max);
  a.omega = log_grid(a.omega_min, a.omega_max, query.points);
  for (int j = 0; j < p.m(); ++j) {
    LoopChannel c;
    c.channel = j;
    c.loop = channel_loop(o, j);
    c.margins = siso_margins(c.loop, a.omega_min, a.omega_max);
    for (double w : a.omega) c.response.push_back(c.loop.response(w)(0, 0));
    a.channels.push_back(std::move(c));
  }
  a.applicable = true;
  return a;
}

std::string not_a_freeze_point(const SimulationResult& r) {
  if (!r.completed()) return "the run diverged at t = " + format_number(r.t_end) + " s";
  if (r.step_check && !r.step_check->converged)
    return "the run is " + r.step_check->summary() + ": its weights are not a result";
  return "";
}

LoopPoint last_point(const Problem& p, const SimulationResult& r) {
  const Eigen::Index last = r.x.rows() - 1;
  LoopPoint pt;
  pt.t_s = r.t_end;
  pt.x = r.x.row(last).transpose();
  pt.w_hat = Eigen::MatrixXd::Zero(p.s(), p.m());
  if (r.w_hat.cols() == p.s() * p.m()) {
    const Eigen::VectorXd w = r.w_hat.row(last).transpose();
    pt.w_hat = Eigen::Map<const Eigen::MatrixXd>(w.data(), p.s(), p.m());
  }
  pt.d_hat = r.d_hat.cols() == p.q() ? Eigen::VectorXd(r.d_hat.row(last).transpose()) : Eigen::VectorXd::Zero(p.q());
  return pt;
}

LoopAnalysis loop_analysis(const Problem& p, const LoopQuery& query) {
  check_query(p, query);
  Problem run = p;
  const double at = std::isnan(query.at_s) ? p.run.duration_s : query.at_s;
  run.run.duration_s = at;
  run.run.record_every_s = at;  // t = 0 and t = at only
  LoopPoint pt;
  pt.t_s = at;
  if (loop_not_covered(p).empty()) {
    const SimulationResult r = simulate(run);
    if (const std::string why = not_a_freeze_point(r); !why.empty()) {
      LoopAnalysis a;
      a.weights = query.weights;
      a.reason = why + " (the freeze time is " + format_number(at) + " s)";
      return a;
    }
    pt = last_point(p, r);
  }
  LoopQuery q = query;
  q.at_s = NAN;
  return loop_analysis(p, pt, q);
}

namespace {

nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json numbers(const std::vector<double>& v) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (double x : v) out.push_back(number(x));
  return out;
}

nlohmann::ordered_json matrix(const Eigen::MatrixXd& m) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    out.push_back(row);
  }
  return out;
}

nlohmann::ordered_json state_space(const StateSpace& s) {
  return {{"A", matrix(s.A)}, {"B", matrix(s.B)}, {"C", matrix(s.C)}, {"D", matrix(s.D)}};
}

nlohmann::ordered_json margins_json(const SisoMargins& m) {
  return {{"gain_margin", number(m.gain_margin)},
          {"gain_margin_rad_s", number(m.gain_margin_rad_s)},
          {"phase_margin_deg", number(m.phase_margin_deg)},
          {"phase_margin_rad_s", number(m.phase_margin_rad_s)},
          {"delay_margin_s", number(m.delay_margin_s)},
          {"delay_margin_rad_s", number(m.delay_margin_rad_s)},
          {"gain_margins", numbers(m.gain_margins)},
          {"phase_crossover_rad_s", numbers(m.phase_crossover_rad_s)},
          {"phase_margins_deg", numbers(m.phase_margins_deg)},
          {"delay_margins_s", numbers(m.delay_margins_s)},
          {"gain_crossover_rad_s", numbers(m.gain_crossover_rad_s)},
          {"disk",
           {{"alpha", number(m.disk_alpha)},
            {"rad_s", number(m.disk_rad_s)},
            {"gain_low", number(m.disk_gain_low)},
            {"gain_high", number(m.disk_gain_high)},
            {"phase_deg", number(m.disk_phase_deg)}}}};
}

}  // namespace

std::string loop_json(const LoopAnalysis& a, bool arrays, bool response) {
  nlohmann::ordered_json j;
  j["applicable"] = a.applicable;
  if (!a.applicable) j["reason"] = a.reason;
  j["weights"] = a.weights == LoopQuery::Weights::kZero ? "zero" : "adaptive";
  j["at_s"] = number(a.point.t_s);
  j["convention"] = "L_j(s) = C (sI - A)^-1 B + D, broken at the command of channel j, negative feedback";
  j["see"] = "docs/theory.md section 13";
  j["null_margin"] = "no crossover between omega_range_rad_s[0] and omega_range_rad_s[1]";
  if (a.closed_poles.size()) j["spectral_abscissa"] = number(a.spectral_abscissa);
  if (a.applicable) {
    j["omega_range_rad_s"] = {a.omega_min, a.omega_max};
    if (arrays) j["open_loop"] = state_space(a.open_loop);
    nlohmann::ordered_json channels = nlohmann::ordered_json::array();
    for (const LoopChannel& c : a.channels) {
      nlohmann::ordered_json cj = margins_json(c.margins);
      cj["channel"] = c.channel + 1;
      if (arrays) cj["loop"] = state_space(c.loop);
      if (response) {
        nlohmann::ordered_json mag = nlohmann::ordered_json::array(), ph = nlohmann::ordered_json::array();
        for (const auto& l : c.response) {
          mag.push_back(std::abs(l));
          ph.push_back(std::arg(l) * 180.0 / kPi);
        }
        cj["response"] = {{"omega_rad_s", a.omega}, {"magnitude", mag}, {"phase_deg", ph}};
      }
      channels.push_back(cj);
    }
    j["channels"] = channels;
  }
  return j.dump(2) + "\n";
}

namespace {
// Five significant digits in the table (the JSON has every digit).
std::string cell(double v, const char* none) {
  if (!std::isfinite(v)) return none;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5g", v);
  return buf;
}
}  // namespace

std::string loop_text(const LoopAnalysis& a, const std::string& scenario) {
  std::ostringstream os;
  os << "loop analysis of " << scenario << " (docs/theory.md section 13), weights "
     << (a.weights == LoopQuery::Weights::kZero ? "zero" : "frozen") << " at t = " << format_number(a.point.t_s)
     << " s\n";
  if (!a.applicable) {
    os << "not covered: " << a.reason << "\n";
    return os.str();
  }
  os << "closed loop stable (max Re lambda = " << cell(a.spectral_abscissa, "-") << "); frequencies "
     << cell(a.omega_min, "-") << " to " << cell(a.omega_max, "-") << " rad/s; none: no crossover in that range\n";
  os << "| channel | gain margin | at rad/s | phase margin deg | at rad/s | delay margin s | at rad/s | disk alpha "
        "| disk gain | disk phase deg |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const LoopChannel& c : a.channels) {
    const SisoMargins& m = c.margins;
    os << "| " << c.channel + 1 << " | " << cell(m.gain_margin, "none") << " | " << cell(m.gain_margin_rad_s, "-")
       << " | " << cell(m.phase_margin_deg, "none") << " | " << cell(m.phase_margin_rad_s, "-") << " | "
       << cell(m.delay_margin_s, "none") << " | " << cell(m.delay_margin_rad_s, "-") << " | " << cell(m.disk_alpha, "-")
       << " | [" << cell(m.disk_gain_low, "-") << ", " << cell(m.disk_gain_high, "inf") << "] | "
       << cell(m.disk_phase_deg, "-") << " |\n";
  }
  return os.str();
}

}  // namespace dfmrac
