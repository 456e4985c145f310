#include "dfmrac/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/core/require.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/expressions.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac {

using detail::TableReader;

std::string read_text_file(const std::string& path) { return detail::read_input_file(path, "'" + path + "'"); }

namespace {

Signal read_signal(const toml::node& node, const std::string& key) {
  const toml::table* t = node.as_table();
  if (!t) throw InputError(key + ": need a signal table such as {kind = \"square\", amplitude = 1.0, period_s = 5.0}");
  // The kind decides which fields are allowed.
  std::string kind_name = "constant";
  if (auto k = t->get("kind")) {
    if (!k->is_string()) throw InputError(key + ".kind: need a string");
    kind_name = k->as_string()->get();
  }
  Signal s;
  s.kind = Signal::kind_from_string(kind_name, key);
  TableReader r(*t, key, schema_keys("scenario", "signal: " + kind_name));  // the kind decides the fields
  s.amplitude = r.number("amplitude", s.amplitude);
  s.time_s = r.number("time_s", s.time_s);
  s.period_s = r.number("period_s", s.period_s);
  s.freq_rad_s = r.number("freq_rad_s", s.freq_rad_s);
  s.phase_rad = r.number("phase_rad", s.phase_rad);
  s.f0_rad_s = r.number("f0_rad_s", s.f0_rad_s);
  s.f1_rad_s = r.number("f1_rad_s", s.f1_rad_s);
  s.sweep_s = r.number("sweep_s", s.sweep_s);
  s.hold_s = r.number("hold_s", s.kind == Signal::Kind::kFeedback ? 0.0 : s.hold_s);
  s.policy = Signal::policy_from_string(r.string("policy", "drive_error"), key);
  s.width_s = r.number("width_s", s.width_s);
  const long seed = r.integer("seed", 1);
  if (seed < 0) throw InputError(key + ".seed = " + std::to_string(seed) + ": need an integer >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  const Eigen::VectorXd v = r.vector("values");
  s.values.assign(v.data(), v.data() + v.size());
  const Eigen::VectorXd sw = r.vector("switch_s");
  s.switch_s.assign(sw.data(), sw.data() + sw.size());
  const Eigen::VectorXd ts = r.vector("times_s");
  s.times_s.assign(ts.data(), ts.data() + ts.size());
  return s;
}

LawOptions::Modification read_modification(const TableReader& r, bool dfmrac) {
  using M = LawOptions::Modification;
  const std::string name = r.string("modification", "none");
  if (name == "none") return M::kNone;
  if (name == "sigma") return M::kSigma;
  if (name == "e") return M::kE;
  if (dfmrac) {
    if (name == "alr") return M::kAlr;
    if (name == "optimal") return M::kOptimal;
    if (name == "q") return M::kQ;
    if (name == "composite") return M::kComposite;
    if (name == "k") return M::kK;
  }
  throw InputError(r.key("modification") + " = \"" + name + "\": unknown modification (allowed: " +
                   (dfmrac ? "none, sigma, e, alr, optimal, q, composite, k)" : "none, sigma, e)"));
}

const toml::table& need_table(const toml::table& root, const std::string& k) {
  const toml::node* n = root.get(k);
  if (!n) throw InputError("missing table [" + k + "]");
  if (!n->is_table()) throw InputError(k + ": need a table");
  return *n->as_table();
}

const toml::table kEmpty;

// Integrator states on chosen plant states: x_i' = x_{states[i]} - r_i (Section VII's p, q, r
// command errors): A -> [[A, 0], [C, 0]], B -> [B; 0], Br -> [Br; -I].
void augment_integrators(Eigen::MatrixXd& A, Eigen::MatrixXd& B, const std::vector<int>& states) {
  const Eigen::Index n = A.rows(), k = static_cast<Eigen::Index>(states.size());
  Eigen::MatrixXd Aa = Eigen::MatrixXd::Zero(n + k, n + k), Ba = Eigen::MatrixXd::Zero(n + k, B.cols());
  Aa.topLeftCorner(n, n) = A;
  for (Eigen::Index i = 0; i < k; ++i) Aa(n + i, states[static_cast<std::size_t>(i)]) = 1.0;
  Ba.topRows(n) = B;
  A = Aa;
  B = Ba;
}

Eigen::VectorXd pad(const Eigen::VectorXd& v, Eigen::Index n) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n);
  out.head(v.size()) = v;
  return out;
}

// --- One builder per scenario table; each reads its table into the Problem -------------------

void read_meta(const TableReader& top, Problem& p) {
  if (const toml::table* t = top.table("meta")) {
    TableReader r(*t, "meta", schema_keys("scenario", "meta"));
    p.name = r.string("name", "");
    r.string("description", "");
  }
}

/// [plant]; returns plant.keep_states and plant.integrators (0-based), applied once the
/// reference is known, and the expressions (made into the Problem's Dynamics once n is known).
struct PlantEdits {
  std::vector<int> keep, integrators, design;
  ExpressionSpec expressions;
  std::vector<std::string> functions;  ///< uncertainty.functions (an expressions basis)
  Eigen::VectorXd trim;                ///< plant.trim_state: A is the drift's Jacobian there
};

// An array of one-line strings of `key` (plant.drift, uncertainty.delta); empty if absent.
std::vector<std::string> expression_list(const TableReader& r, const std::string& key) {
  const toml::node* n = r.node(key);
  if (!n) return {};
  const toml::array* a = n->as_array();
  if (!a || a->empty()) throw InputError(r.key(key) + ": need a non-empty array of expression strings");
  std::vector<std::string> v;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const auto* str = (*a)[i].as_string();
    if (!str) throw InputError(element_key(r.key(key), i) + ": need a string (an expression)");
    v.push_back(str->get());
  }
  return v;
}

// [parameters]: name = number, each usable in every expression by name.
void read_parameters(const TableReader& top, ExpressionSpec& spec) {
  const toml::table* t = top.table("parameters");
  if (!t) return;
  for (const auto& [k, v] : *t) {
    const std::string name(k.str());
    check_parameter_name(name);
    double value = 0.0;
    if (v.is_integer())
      value = static_cast<double>(v.as_integer()->get());
    else if (v.is_floating_point())
      value = v.as_floating_point()->get();
    else
      throw InputError("parameters." + name + ": need a number");
    if (!std::isfinite(value))
      throw InputError("parameters." + name + " = " + format_number(value) + ": need a finite number");
    spec.parameters.emplace_back(name, value);
  }
}

/// plant.trim_state: A = d f / d x at (x*, t = 0) by central differences, steps 1e-6 max(1, |x*_j|)
/// (error of order 1e-10 relative for a smooth drift); a non-finite entry is refused.
Eigen::MatrixXd drift_jacobian(const Dynamics& d, const Eigen::VectorXd& trim) {
  const Eigen::Index n = trim.size();
  if (!trim.allFinite()) throw InputError("plant.trim_state: need finite entries");
  const std::unique_ptr<Dynamics::Evaluator> ev = d.evaluator();
  Eigen::MatrixXd A(n, n);
  Eigen::VectorXd xp = trim, xm = trim, fp(n), fm(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(1.0, std::fabs(trim(j)));
    xp(j) = trim(j) + h;
    xm(j) = trim(j) - h;
    ev->drift(0.0, xp.data(), fp.data());
    ev->drift(0.0, xm.data(), fm.data());
    A.col(j) = (fp - fm) / (xp(j) - xm(j));
    xp(j) = xm(j) = trim(j);
  }
  if (!A.allFinite())
    throw InputError("plant.trim_state = " + format_matrix(trim.transpose()) +
                     ": the drift's Jacobian there is not finite");
  return A;
}

/// The Problem's Dynamics from the expressions, for the plant as simulated (after keep_states and
/// the integrators, so x1 .. xn are its states).
void make_dynamics(const PlantEdits& e, Problem& p) {
  if (e.expressions.empty()) return;  // [parameters] alone do nothing (and are still checked)
  if (!e.expressions.drift.empty() && (!e.keep.empty() || !e.integrators.empty()))
    throw InputError(std::string("plant.drift with plant.") + (e.keep.empty() ? "integrators" : "keep_states") +
                     ": write the drift of the states you simulate (and their integrators) yourself");
  p.dynamics = make_expression_dynamics(e.expressions, static_cast<int>(p.A.rows()), static_cast<int>(p.B.cols()));
  if (e.trim.size()) p.A = drift_jacobian(*p.dynamics, e.trim);
}

// A label list of `key`: each a non-empty one-line text (units may be empty), `count` of them.
std::vector<std::string> labels(const TableReader& r, const std::string& key, long count, bool may_be_empty) {
  std::vector<std::string> v = r.strings(key);
  if (v.empty()) return v;
  if (static_cast<long>(v.size()) != count)
    throw InputError(r.key(key) + ": " + std::to_string(v.size()) + " entries: need " + std::to_string(count) +
                     " (one per " + (key == "input_names" ? "input" : "state of plant.A") + ")");
  for (const std::string& s : v) {
    if (s.empty() && !may_be_empty) throw InputError(r.key(key) + ": an empty name: give every entry a name");
    if (std::any_of(s.begin(), s.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }))
      throw InputError(r.key(key) + " = \"" + one_line(s) + "\": a name holds a control character");
    if (s.size() > 64)
      throw InputError(r.key(key) + ": \"" + one_line(s.substr(0, 64)) + "...\": at most 64 characters");
  }
  return v;
}
PlantEdits read_plant(const toml::table& root, const std::string& base, Problem& p) {
  TableReader r(need_table(root, "plant"), "plant", schema_keys("scenario", "plant"));
  r.with_base(base);
  PlantEdits e;
  e.expressions.drift = expression_list(r, "drift");
  e.trim = r.vector("trim_state");
  if (r.has("trim_state")) {
    if (e.expressions.drift.empty())
      throw InputError("plant.trim_state: needs plant.drift (A is the drift's Jacobian there)");
    if (r.has("A"))
      throw InputError("plant.trim_state: A is the drift's Jacobian at the trim state; give one of A and trim_state");
    if (static_cast<std::size_t>(e.trim.size()) != e.expressions.drift.size())
      throw InputError("plant.trim_state: " + std::to_string(e.trim.size()) + " entries: need one per state (" +
                       std::to_string(e.expressions.drift.size()) + ", as plant.drift)");
    const auto n = static_cast<Eigen::Index>(e.expressions.drift.size());
    p.A = Eigen::MatrixXd::Zero(n, n);  // the Jacobian, once the expressions are parsed (make_dynamics)
  } else {
    r.require("A", "an n x n matrix (or plant.trim_state with plant.drift)");
    p.A = r.matrix("A");
  }
  r.require("B", "an n x m matrix");
  p.B = r.matrix("B");
  p.Br = r.matrix("Br");
  p.lambda = r.vector("lambda");
  p.x0 = r.vector("x0");
  p.d0 = r.vector("d0");
  e.keep = r.indices("keep_states", static_cast<long>(p.A.rows()), "state index");
  e.design =
      r.indices("design_states", e.keep.empty() ? static_cast<long>(p.A.rows()) : static_cast<long>(e.keep.size()),
                "state index (after plant.keep_states)");
  e.integrators =
      r.indices("integrators", e.keep.empty() ? static_cast<long>(p.A.rows()) : static_cast<long>(e.keep.size()),
                "state index (after plant.keep_states)");
  p.state_names = labels(r, "state_names", static_cast<long>(p.A.rows()), false);
  p.state_units = labels(r, "state_units", static_cast<long>(p.A.rows()), true);
  p.input_names = labels(r, "input_names", static_cast<long>(p.B.cols()), false);
  return e;
}

void read_damage(const TableReader& top, const std::string& base, Problem& p) {
  const toml::table* t = top.table("damage");
  if (!t) return;
  TableReader r(*t, "damage", schema_keys("scenario", "damage"));
  r.with_base(base);
  r.require("time_s", "the time the damaged model takes over");
  r.require("A", "the damaged n x n matrix");
  r.require("B", "the damaged n x m matrix");
  p.damage.on = true;
  p.damage.time_s = r.number("time_s", 0.0);
  p.damage.A = r.matrix("A");
  p.damage.B = r.matrix("B");
  p.damage.d0 = r.vector("d0");
  // severity s scales the damage's increments: (A, B, d0) + s (damaged - nominal).
  const double s = r.number("severity", 1.0);
  if (!(s >= 0.0 && s <= 10.0))
    throw InputError("damage.severity = " + format_number(s) + ": need 0 <= severity <= 10 (1: the data's damage)");
  if (s != 1.0) {
    if (p.damage.A.rows() != p.A.rows() || p.damage.A.cols() != p.A.cols() || p.damage.B.rows() != p.B.rows() ||
        p.damage.B.cols() != p.B.cols())
      throw InputError("damage.A, damage.B: need the plant's sizes (damage.severity scales their difference)");
    p.damage.A = p.A + s * (p.damage.A - p.A);
    p.damage.B = p.B + s * (p.damage.B - p.B);
    const Eigen::Index n = p.A.rows();
    const Eigen::VectorXd d0 = p.d0.size() ? p.d0 : Eigen::VectorXd::Zero(n);
    if (p.damage.d0.size() || p.d0.size()) {
      const Eigen::VectorXd dd = p.damage.d0.size() ? p.damage.d0 : Eigen::VectorXd::Zero(n);
      if (dd.size() != n || d0.size() != n) throw InputError("damage.d0, plant.d0: need n entries");
      p.damage.d0 = d0 + s * (dd - d0);
    }
  }
}

void read_allocation(const TableReader& top, const std::string& base, Problem& p) {
  const toml::table* t = top.table("allocation");
  if (!t) return;
  TableReader r(*t, "allocation", schema_keys("scenario", "allocation"));
  r.with_base(base);
  r.require("G", "the m x q control allocation matrix");
  p.G = r.matrix("G");
}

void read_actuators(const TableReader& top, Problem& p) {
  const toml::table* t = top.table("actuators");
  if (!t) return;
  TableReader r(*t, "actuators", schema_keys("scenario", "actuators"));
  r.require("channels", "an array of channel tables, one per input");
  const toml::array* a = r.node("channels")->as_array();
  if (!a) throw InputError("actuators.channels: need an array of tables");
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string key = element_key("actuators.channels", i);
    if (!(*a)[i].is_table()) throw InputError(key + ": need a table");
    TableReader c(*(*a)[i].as_table(), key, schema_keys("scenario", "actuators.channels[]"));
    Actuator act;
    c.string("name", "");
    act.bandwidth_rad_s = c.number("bandwidth_rad_s", act.bandwidth_rad_s);
    act.rate_limit = c.number("rate_limit", act.rate_limit);
    act.min = c.number("min", act.min);
    act.max = c.number("max", act.max);
    act.delay_s = c.number("delay_s", act.delay_s);
    p.actuators.push_back(act);
  }
}

// A matrix of whole numbers in [lo, hi] (polynomial exponents).
Eigen::MatrixXi whole_matrix(const TableReader& r, const std::string& key, int lo, int hi) {
  const Eigen::MatrixXd m = r.matrix(key);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (!(m.data()[i] == std::floor(m.data()[i]) && m.data()[i] >= lo && m.data()[i] <= hi))
      throw InputError(r.key(key) + ": " + format_number(m.data()[i]) + ": need whole numbers " + std::to_string(lo) +
                       " .. " + std::to_string(hi));
  return m.cast<int>();
}

// Every monomial of total degree lo .. hi in k variables, by degree, then the first variable's
// power highest (x1^2, x1 x2, x2^2).
Eigen::MatrixXi monomials(int k, int lo, int hi) {
  std::vector<std::vector<int>> rows;
  std::vector<int> e(static_cast<std::size_t>(k), 0);
  for (int d = lo; d <= hi; ++d) {
    auto fill = [&](auto& self, int j, int left) -> void {
      if (j == k - 1) {
        e[static_cast<std::size_t>(j)] = left;
        rows.push_back(e);
        return;
      }
      for (int a = left; a >= 0; --a) {
        e[static_cast<std::size_t>(j)] = a;
        self(self, j + 1, left - a);
      }
    };
    if (k > 0) fill(fill, 0, d);
    if (rows.size() > static_cast<std::size_t>(Problem::kMaxBasis))
      throw InputError("uncertainty.polynomial.degree = " + std::to_string(hi) + ": more than " +
                       std::to_string(Problem::kMaxBasis) + " monomials in " + std::to_string(k) + " states");
  }
  Eigen::MatrixXi out(static_cast<Eigen::Index>(rows.size()), k);
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (int j = 0; j < k; ++j) out(static_cast<Eigen::Index>(i), j) = rows[i][static_cast<std::size_t>(j)];
  return out;
}

// [uncertainty.rbf]: centres listed, or on a grid over a box (per basis state: min, max, points).
void read_rbf(const TableReader& u, Basis& b) {
  const toml::table* t = u.table("rbf");
  if (!t)
    throw InputError(
        "uncertainty.basis = \"rbf\": needs [uncertainty.rbf] (centres or grid_min/grid_max/grid_points, width)");
  TableReader r(*t, "uncertainty.rbf", schema_keys("scenario", "uncertainty.rbf"));
  r.require("width", "the Gaussians' width w > 0");
  b.width = r.number("width", 1.0);
  b.bias = r.boolean("bias", false);
  b.normalized = r.boolean("normalized", false);
  const bool grid = r.has("grid_min") || r.has("grid_max") || r.has("grid_points");
  if (grid == r.has("centres"))
    throw InputError("uncertainty.rbf: give centres, or grid_min, grid_max and grid_points");
  if (!grid) {
    b.centres = r.matrix("centres");  // a flat array is a column: one centre per entry of a one-state basis
    return;
  }
  r.require("grid_min", "the box's lower corner, one entry per basis state");
  r.require("grid_max", "the box's upper corner");
  r.require("grid_points", "the centres per state (whole numbers >= 1)");
  const Eigen::VectorXd lo = r.vector("grid_min"), hi = r.vector("grid_max");
  const Eigen::MatrixXi pts = whole_matrix(r, "grid_points", 1, Problem::kMaxBasis);
  const Eigen::Index k = lo.size();
  if (hi.size() != k || pts.size() != k)
    throw InputError("uncertainty.rbf: grid_min, grid_max and grid_points need the same length (one per basis state)");
  double total = 1.0;
  for (Eigen::Index j = 0; j < k; ++j) {
    if (!(lo(j) <= hi(j)) || !std::isfinite(lo(j)) || !std::isfinite(hi(j)))
      throw InputError(element_key("uncertainty.rbf.grid_min", j) + " = " + format_number(lo(j)) +
                       ", grid_max = " + format_number(hi(j)) + ": need finite min <= max");
    if (pts.data()[j] == 1 && lo(j) != hi(j))
      throw InputError(element_key("uncertainty.rbf.grid_points", j) + " = 1: needs grid_min = grid_max there");
    total *= pts.data()[j];
  }
  if (total > Problem::kMaxBasis)
    throw InputError("uncertainty.rbf.grid_points: " + format_number(total) + " centres: at most " +
                     std::to_string(Problem::kMaxBasis));
  b.centres.resize(static_cast<Eigen::Index>(total), k);
  for (Eigen::Index i = 0; i < b.centres.rows(); ++i) {
    Eigen::Index rest = i;  // the last state varies fastest
    for (Eigen::Index j = k - 1; j >= 0; --j) {
      const int np = pts.data()[j];
      const Eigen::Index a = rest % np;
      rest /= np;
      b.centres(i, j) = np == 1 ? lo(j) : lo(j) + (hi(j) - lo(j)) * static_cast<double>(a) / (np - 1);
    }
  }
}

void read_polynomial(const TableReader& u, Basis& b) {
  const toml::table* t = u.table("polynomial");
  if (!t) throw InputError("uncertainty.basis = \"polynomial\": needs [uncertainty.polynomial] (degree or exponents)");
  TableReader r(*t, "uncertainty.polynomial", schema_keys("scenario", "uncertainty.polynomial"));
  if (r.has("degree") == r.has("exponents")) throw InputError("uncertainty.polynomial: give degree or exponents");
  if (r.has("exponents")) {
    if (r.has("constant"))
      throw InputError("uncertainty.polynomial.constant: with exponents, write the constant as a row of zeros");
    b.exponents = whole_matrix(r, "exponents", 0, Problem::kMaxDegree);
    return;
  }
  const long degree = r.integer_in("degree", 1, 1, Problem::kMaxDegree);
  const bool constant = r.boolean("constant", true);
  b.exponents = monomials(static_cast<int>(b.states.size()), constant ? 0 : 1, static_cast<int>(degree));
}

void read_uncertainty(const TableReader& top, Problem& p, PlantEdits& e) {
  const toml::table* t = top.table("uncertainty");
  TableReader r(t ? *t : kEmpty, "uncertainty", schema_keys("scenario", "uncertainty"));
  p.basis.kind = Basis::kind_from_string(r.string("basis", "linear"), "uncertainty.basis");
  // The plant's size is checked in validate(); here only what fits an int.
  p.basis.states = r.indices("states", 1L << 30, "state index");
  e.expressions.uncertainty = expression_list(r, "delta");
  e.functions = expression_list(r, "functions");
  if (!e.functions.empty() != (p.basis.kind == Basis::Kind::kExpressions))
    throw InputError(e.functions.empty()
                         ? "uncertainty.basis = \"expressions\": needs uncertainty.functions (one expression per "
                           "basis function)"
                         : "uncertainty.functions: needs uncertainty.basis = \"expressions\"");
  if (!e.functions.empty() && !p.basis.states.empty())
    throw InputError("uncertainty.states: an expressions basis names its states in uncertainty.functions");
  for (const char* k : {"rbf", "polynomial"})
    if (r.has(k) && Basis::kind_name(p.basis.kind) != std::string(k))
      throw InputError(std::string("uncertainty.") + k + ": needs uncertainty.basis = \"" + k + "\"");
  p.W0 = r.matrix("weights");
  if (const toml::node* n = r.node("signal")) p.w_signal = read_signal(*n, "uncertainty.signal");
  p.bias = r.vector("bias");
  p.unmatched = r.vector("unmatched");
  if (const toml::node* n = r.node("unmatched_signal"))
    p.unmatched_signal = read_signal(*n, "uncertainty.unmatched_signal");
}

// The rbf and polynomial bases need the basis states, which default to all of the plant's.
void finish_basis(const TableReader& top, const PlantEdits& e, Problem& p) {
  if (p.basis.kind == Basis::Kind::kExpressions)
    p.basis.functions =
        std::make_shared<ExpressionBasis>(e.functions, e.expressions.parameters, static_cast<int>(p.A.rows()));
  if (p.basis.kind != Basis::Kind::kRbf && p.basis.kind != Basis::Kind::kPolynomial) return;
  const toml::table* t = top.table("uncertainty");
  TableReader r(t ? *t : kEmpty, "uncertainty", schema_keys("scenario", "uncertainty"));
  if (p.basis.states.empty())
    for (int i = 0; i < p.A.rows(); ++i) p.basis.states.push_back(i);
  if (p.basis.kind == Basis::Kind::kRbf)
    read_rbf(r, p.basis);
  else
    read_polynomial(r, p.basis);
}

/// [reference]; returns reference.closed_loop (Am, Bm computed after the nominal design).
bool read_reference(const toml::table& root, const std::string& base, Problem& p) {
  TableReader r(need_table(root, "reference"), "reference", schema_keys("scenario", "reference"));
  r.with_base(base);
  const bool closed_loop = r.boolean("closed_loop", false);
  if (!closed_loop) {
    r.require("Am", "an n x n Hurwitz matrix (or closed_loop = true)");
    r.require("Bm", "an n x rdim matrix (or closed_loop = true)");
  } else if (r.has("Am") || r.has("Bm")) {
    throw InputError("reference: closed_loop = true computes Am and Bm; give neither");
  }
  r.require("signals", "a signal table, or an array of them (one per reference input)");
  p.Am = r.matrix("Am");
  p.Bm = r.matrix("Bm");
  const toml::node* sig = r.node("signals");
  if (const toml::array* a = sig->as_array()) {
    for (std::size_t i = 0; i < a->size(); ++i)
      p.r.push_back(read_signal((*a)[i], element_key("reference.signals", i)));
  } else {
    p.r.push_back(read_signal(*sig, "reference.signals"));
  }
  p.xm0 = r.vector("xm0");
  return closed_loop;
}

/// plant.keep_states: the model restricted to those states (rows and columns of A, rows of B, d0).
void keep_states(const std::vector<int>& keep, Problem& p) {
  if (keep.empty()) return;
  const Eigen::Index nk = static_cast<Eigen::Index>(keep.size()), n0 = p.A.rows();
  auto restrict_model = [&](Eigen::MatrixXd& A, Eigen::MatrixXd& B, Eigen::VectorXd& d0, const std::string& what) {
    if (A.rows() != n0 || A.cols() != n0 || B.rows() != n0)
      throw InputError(what + ".A, " + what + ".B: need " + std::to_string(n0) + " x " + std::to_string(n0) + " and " +
                       std::to_string(n0) + " rows (the full model, before plant.keep_states)");
    if (d0.size() != 0 && d0.size() != n0)
      throw InputError(what + ".d0: need " + std::to_string(n0) +
                       " entries (the full model, before plant.keep_states)");
    Eigen::MatrixXd Ak(nk, nk), Bk(nk, B.cols());
    Eigen::VectorXd dk(d0.size() ? nk : 0);
    for (Eigen::Index i = 0; i < nk; ++i) {
      const int ki = keep[static_cast<std::size_t>(i)];
      Bk.row(i) = B.row(ki);
      if (d0.size()) dk(i) = d0(ki);
      for (Eigen::Index j = 0; j < nk; ++j) Ak(i, j) = A(ki, keep[static_cast<std::size_t>(j)]);
    }
    A = Ak;
    B = Bk;
    d0 = dk;
  };
  restrict_model(p.A, p.B, p.d0, "plant");
  if (p.damage.on) restrict_model(p.damage.A, p.damage.B, p.damage.d0, "damage");
  for (auto* names : {&p.state_names, &p.state_units}) {
    if (names->empty()) continue;
    std::vector<std::string> kept;
    kept.reserve(keep.size());
    for (int k : keep) kept.push_back((*names)[static_cast<std::size_t>(k)]);
    *names = kept;
  }
  if (p.x0.size() > nk) throw InputError("plant.x0: give it for the kept states");
}

/// plant.integrators (they need the reference dimension, so after [reference]).
void add_integrators(const std::vector<int>& integrators, Problem& p) {
  if (integrators.empty()) return;
  const Eigen::Index n = p.A.rows(), k = static_cast<Eigen::Index>(integrators.size()), rd = p.rdim();
  if (rd < k)
    throw InputError("plant.integrators: " + std::to_string(k) +
                     " integrators need at least as many reference signals (have " + std::to_string(rd) + ")");
  if (p.B.rows() != n) throw InputError("plant.B: need as many rows as plant.A");
  Eigen::MatrixXd Br = Eigen::MatrixXd::Zero(n + k, rd);
  if (p.Br.size()) {
    if (p.Br.rows() != n || p.Br.cols() != rd) throw InputError("plant.Br: need n x rdim before the integrators");
    Br.topRows(n) = p.Br;
  }
  for (Eigen::Index i = 0; i < k; ++i) Br(n + i, i) = -1.0;
  p.Br = Br;
  augment_integrators(p.A, p.B, integrators);
  if (p.damage.on) {
    if (p.damage.A.rows() != n || p.damage.A.cols() != n || p.damage.B.rows() != n || p.damage.B.cols() != p.B.cols())
      throw InputError("damage.A, damage.B: need the plant's sizes before the integrators");
    augment_integrators(p.damage.A, p.damage.B, integrators);
    if (p.damage.d0.size()) p.damage.d0 = pad(p.damage.d0, n + k);
  }
  if (p.x0.size() == n) p.x0 = pad(p.x0, n + k);
  if (p.d0.size() == n) p.d0 = pad(p.d0, n + k);
  // An integrator of state i is named after it; its unit is the state's unit times seconds
  // ("rad/s" -> "rad").
  for (int i : integrators) {
    if (!p.state_names.empty()) p.state_names.push_back("int " + p.state_names[static_cast<std::size_t>(i)]);
    if (!p.state_units.empty()) {
      const std::string& u = p.state_units[static_cast<std::size_t>(i)];
      const bool per_second = u.size() > 2 && u.compare(u.size() - 2, 2, "/s") == 0;
      p.state_units.push_back(per_second ? u.substr(0, u.size() - 2) : u.empty() ? "s" : u + " s");
    }
  }
}

/// plant.design_states (after the integrators, which the design always keeps): the design model's
/// states. It needs the design's own gains and reference: nominal.lqr and reference.closed_loop.
void set_design_states(const std::vector<int>& design, const std::vector<int>& integrators, const TableReader& top,
                       bool closed_loop, Problem& p) {
  if (design.empty()) return;
  const toml::table* nominal = top.table("nominal");
  if (!closed_loop || !nominal || !nominal->contains("lqr"))
    throw InputError(
        "plant.design_states: needs nominal.lqr and reference.closed_loop = true (the design model's gains and "
        "reference model)");
  if (const toml::table* l = (*nominal)["lqr"].as_table(); l && l->contains("states"))
    throw InputError("nominal.lqr.states: plant.design_states sets the LQR's states; give one");
  p.design_states = design;
  const int n0 = static_cast<int>(p.A.rows()) - static_cast<int>(integrators.size());
  for (int i = 0; i < static_cast<int>(integrators.size()); ++i) p.design_states.push_back(n0 + i);
}

/// nominal.lqr: K1 from the CARE on the listed states of (A, B G), K2 = 0.
void lqr_gains(const toml::table& l, Problem& p) {
  TableReader lq(l, "nominal.lqr", schema_keys("scenario", "nominal.lqr"));
  lq.require("Q", "the state weight (a matrix, or the diagonal as a flat array)");
  lq.require("R", "the control weight (a matrix, or the diagonal as a flat array)");
  const Eigen::Index n = p.A.rows();
  std::vector<int> states = lq.indices("states", static_cast<long>(n), "state index");
  if (states.empty()) states = p.design_states;
  if (states.empty())
    for (int i = 0; i < n; ++i) states.push_back(i);
  const Eigen::Index nd = static_cast<Eigen::Index>(states.size());
  auto weight = [&](const char* key, Eigen::Index size) {
    Eigen::MatrixXd W = lq.matrix(key);
    if (W.cols() == 1 && W.rows() == size && size > 1) W = Eigen::MatrixXd(W.col(0).asDiagonal());
    if (W.rows() != size || W.cols() != size)
      throw InputError(lq.key(key) + ": need " + std::to_string(size) + " x " + std::to_string(size) +
                       " (or its diagonal)");
    return W;
  };
  if (p.G.size() == 0) p.G = Eigen::MatrixXd::Identity(p.B.cols(), p.B.cols());
  const Eigen::MatrixXd BG = p.B * p.G;
  const RiccatiSolution care =
      solve_care(p.A(states, states), BG(states, Eigen::all), weight("Q", nd), weight("R", BG.cols()), "nominal.lqr");
  p.K1 = Eigen::MatrixXd::Zero(BG.cols(), n);
  p.K1(Eigen::all, states) = -care.K;
  p.K2 = Eigen::MatrixXd::Zero(BG.cols(), p.rdim());
}

void read_nominal(const TableReader& top, Problem& p) {
  const toml::table* t = top.table("nominal");
  if (!t) return;
  TableReader r(*t, "nominal", schema_keys("scenario", "nominal"));
  if (r.has("K1") != r.has("K2"))
    throw InputError("nominal: give both K1 and K2, or neither (then they come from the matching conditions 12-13)");
  p.K1 = r.matrix("K1");
  p.K2 = r.matrix("K2");
  if (const toml::table* l = r.table("lqr")) {
    if (r.has("K1")) throw InputError("nominal: give K1/K2 or lqr, not both");
    lqr_gains(*l, p);
  }
}

/// reference.closed_loop = true: Am = A + B G K1, Bm = Br + B G K2.
void close_reference_loop(Problem& p) {
  if (p.K1.size() == 0)
    throw InputError("reference.closed_loop = true: needs nominal gains (nominal.K1/K2 or nominal.lqr)");
  if (p.G.size() == 0) p.G = Eigen::MatrixXd::Identity(p.B.cols(), p.B.cols());
  if (p.K1.rows() != p.G.cols() || p.K1.cols() != p.A.rows())
    throw InputError("nominal.K1: need q x n for reference.closed_loop");
  p.Am = p.A + p.B * p.G * p.K1;
  p.Bm = (p.Br.size() ? p.Br : Eigen::MatrixXd::Zero(p.A.rows(), p.rdim())) + p.B * p.G * p.K2;
  // nominal.lqr gives K2 = 0: without integrators (Br) the reference model would never move (issue 31).
  if (p.Bm.size() && p.Bm.cwiseAbs().maxCoeff() == 0.0)
    throw InputError(
        "reference.closed_loop = true: Bm = Br + B G K2 is zero (nominal.lqr gives K2 = 0 and there are no "
        "plant.integrators), so x_m would never follow r; add plant.integrators, give nominal.K2, or give "
        "reference.Am and Bm");
  if (p.design_states.empty()) return;
  // The design model's closed loop on its states; a state it leaves out has x_m' = -x_m (x_m = 0
  // from x_m(0) = 0) and no coupling, so that the reference model is the design's.
  std::vector<bool> in(static_cast<std::size_t>(p.A.rows()), false);
  for (int i : p.design_states) in[static_cast<std::size_t>(i)] = true;
  for (Eigen::Index i = 0; i < p.A.rows(); ++i)
    if (!in[static_cast<std::size_t>(i)]) {
      p.Am.row(i).setZero();
      p.Am.col(i).setZero();
      p.Am(i, i) = -1.0;
      p.Bm.row(i).setZero();
    }
}

// Every law sub-table present is read and checked; the kind picks which one is used, so one file
// can carry both laws and be switched with --set law.kind=...
void read_mrac(const TableReader& r, Problem& p) {
  const bool used = p.law.integrating();
  const toml::table* t = r.table("mrac");
  if (!t) {
    if (used)
      throw InputError(std::string("missing table [law.mrac]: law.kind = \"") + LawOptions::kind_name(p.law.kind) +
                       "\" needs at least law.mrac.gamma");
    return;
  }
  TableReader m(*t, "law.mrac", schema_keys("scenario", "law.mrac"));
  const Eigen::VectorXd gamma = m.vector("gamma");
  const auto mod = read_modification(m, false);
  const double kappa = m.number("kappa", 0.0);
  const Eigen::MatrixXd w0 = m.matrix("w_hat0");
  if (!used) return;
  p.law.gamma = gamma;
  p.law.modification = mod;
  p.law.kappa = kappa;
  p.law.w_hat_history = w0;
}

// [law.cl], concurrent-learning MRAC's stack: read and range-checked whenever present.
void read_cl(const TableReader& r, Problem& p) {
  const toml::table* t = r.table("cl");
  if (!t) return;
  TableReader c(*t, "law.cl", schema_keys("scenario", "law.cl"));
  const long long points = c.integer("points", p.law.cl_points);
  if (points < 1 || points > LawOptions::kMaxClPoints)
    throw InputError("law.cl.points = " + std::to_string(points) + ": need 1 to " +
                     std::to_string(LawOptions::kMaxClPoints));
  p.law.cl_points = static_cast<int>(points);
  p.law.cl_min_spacing = c.number("min_spacing", p.law.cl_min_spacing);
  p.law.cl_weight = c.number("weight", p.law.cl_weight);
}

// [law.l1], L1 adaptive control (docs/theory.md section 12): read and checked whenever present.
void read_l1(const TableReader& r, Problem& p) {
  const bool used = p.law.kind == LawOptions::Kind::kL1;
  const toml::table* t = r.table("l1");
  if (!t) {
    if (used) throw InputError("missing table [law.l1]: law.kind = \"l1\" needs gamma, k, theta_max and omega");
    return;
  }
  // Present, the table is complete and valid whatever law.kind is (a wrong value never waits unseen).
  TableReader l(*t, "law.l1", schema_keys("scenario", "law.l1"));
  l.require("gamma", "the adaptation gain, >= 0");
  l.require("k", "the filter gain, a scalar or m entries > 0");
  l.require("theta_max", "the bound of the projection set of theta, > 0");
  l.require("omega", "[omega_min, omega_max], the range of the input gain");
  const Eigen::VectorXd omega = l.vector("omega");
  if (l.has("omega") && omega.size() != 2)
    throw InputError("law.l1.omega: " + std::to_string(omega.size()) + " entries: need [omega_min, omega_max]");
  p.law.l1_gamma = l.number("gamma", 0.0);
  p.law.l1_k = l.vector("k");
  p.law.l1_theta_max = l.number("theta_max", 0.0);
  p.law.l1_sigma_max = l.number("sigma_max", 0.0);
  p.law.l1_epsilon = l.number("epsilon", p.law.l1_epsilon);
  p.law.l1_theta0 = l.matrix("theta0");
  p.law.l1_sigma0 = l.vector("sigma0");
  p.law.l1_omega0 = l.vector("omega0");
  if (omega.size() == 2) {
    p.law.l1_omega_min = omega(0);
    p.law.l1_omega_max = omega(1);
  }
  p.law.check_l1_settings();
}

void read_dfmrac(const TableReader& r, Problem& p) {
  const bool used = p.law.kind == LawOptions::Kind::kDfmrac;
  const toml::table* t = r.table("dfmrac");
  if (!t) {
    if (used) throw InputError("missing table [law.dfmrac]: law.kind = \"dfmrac\" needs omega1, gamma2 and tau_s");
    return;
  }
  TableReader d(*t, "law.dfmrac", schema_keys("scenario", "law.dfmrac"));
  if (used) {
    d.require("omega1", "a scalar or s x s matrix with ||omega1|| < 1 (eq. 20)");
    d.require("gamma2", "a scalar or m entries > 0 (eq. 21)");
    d.require("tau_s", "a delay > 0 that is a whole number of steps (eq. 19)");
  }
  const Eigen::MatrixXd omega1 = d.matrix("omega1");
  const Eigen::VectorXd gamma2 = d.vector("gamma2");
  const double tau = d.number("tau_s", 0.0);
  const auto mod = read_modification(d, true);
  const double kappa = d.number("kappa", 0.0), window = d.number("window_s", 0.0);
  const double filter = d.number("filter_rad_s", 0.0), radius = d.number("projection_radius", INFINITY);
  const Eigen::MatrixXd hist = d.matrix("w_hat_history");
  if (!used) return;
  p.law.omega1 = omega1;
  p.law.gamma2 = gamma2;
  p.law.tau_s = tau;
  p.law.modification = mod;
  p.law.kappa = kappa;
  p.law.window_s = window;
  p.law.filter_rad_s = filter;
  p.law.projection_radius = radius;
  p.law.w_hat_history = hist;
}

void read_input_law(const TableReader& r, Problem& p) {
  const toml::table* t = r.table("input");
  if (!t) return;
  TableReader in(*t, "law.input", schema_keys("scenario", "law.input"));
  const bool enabled = in.boolean("enabled", true);
  if (enabled) {
    in.require("phi", "a scalar or m entries with |phi| < 1 (eq. 58)");
    in.require("gamma", "a scalar or m entries > 0 (eq. 59)");
    in.require("tau_s", "a delay > 0 that is a whole number of steps (eq. 58)");
  }
  p.law.input_law = enabled && p.law.kind == LawOptions::Kind::kDfmrac;
  if (enabled && (p.law.integrating() || p.law.kind == LawOptions::Kind::kL1))
    throw InputError(
        "law.input: the input-uncertainty law (58) needs law.kind = \"dfmrac\" (or law.input.enabled = false)");
  p.law.phi_d = in.vector("phi");
  p.law.gamma_d = in.vector("gamma");
  p.law.tau_d_s = in.number("tau_s", 0.0);
  p.law.kappa_d = in.number("kappa", 0.0);
}

void read_law(const toml::table& root, Problem& p) {
  TableReader r(need_table(root, "law"), "law", schema_keys("scenario", "law"));
  r.require("kind", "\"none\", \"mrac\", \"dfmrac\", \"cl_mrac\" or \"l1\"");
  const std::string kind = r.string("kind", "none");
  if (kind == "none")
    p.law.kind = LawOptions::Kind::kNone;
  else if (kind == "mrac")
    p.law.kind = LawOptions::Kind::kMrac;
  else if (kind == "dfmrac")
    p.law.kind = LawOptions::Kind::kDfmrac;
  else if (kind == "cl_mrac")
    p.law.kind = LawOptions::Kind::kClMrac;
  else if (kind == "l1")
    p.law.kind = LawOptions::Kind::kL1;
  else
    throw InputError("law.kind = \"" + kind + "\": unknown law (allowed: none, mrac, dfmrac, cl_mrac, l1)");
  if (p.law.kind != LawOptions::Kind::kNone) r.require("Q", "a symmetric positive definite n x n matrix (eq. 9)");
  p.law.Q = r.matrix("Q");
  if (p.law.Q.cols() == 1 && p.law.Q.rows() > 1) p.law.Q = Eigen::MatrixXd(p.law.Q.col(0).asDiagonal());  // a diagonal
  read_mrac(r, p);
  read_cl(r, p);
  read_l1(r, p);
  read_dfmrac(r, p);
  read_input_law(r, p);
}

void read_run(const TableReader& top, Problem& p) {
  const toml::table* t = top.table("run");
  if (!t) return;
  TableReader r(*t, "run", schema_keys("scenario", "run"));
  p.run.duration_s = r.number("duration_s", p.run.duration_s);
  p.run.step_s = r.number("step_s", p.run.step_s);
  p.run.divergence_limit = r.number("divergence_limit", p.run.divergence_limit);
  p.run.record_every_s = r.number("record_every_s", p.run.record_every_s);
  p.run.tail_start_s = r.number("tail_start_s", p.run.tail_start_s);
  if (r.has("tail_start_s")) detail::require_finite_nonnegative(p.run.tail_start_s, "run.tail_start_s");
  p.run.settle_band = r.vector("settle_band");  // a number: the same band for every state
  p.run.step_band = r.number("step_band", p.run.step_band);
  p.run.step_check = r.boolean("step_check", p.run.step_check);
  p.run.sample_hold = r.boolean("sample_hold", p.run.sample_hold);
  p.run.step_tolerance = r.number("step_tolerance", p.run.step_tolerance);
}

/// The tables in the order their dependencies need: the plant and reference before the state edits,
/// the plant's shapes before the nominal design, the nominal gains before a closed-loop reference.
Problem build_problem(const toml::table& root, const std::string& base) {
  TableReader top(root, "", schema_keys("scenario", ""));
  Problem p;
  read_meta(top, p);
  PlantEdits edits = read_plant(root, base, p);
  read_parameters(top, edits.expressions);
  read_damage(top, base, p);
  read_allocation(top, base, p);
  read_actuators(top, p);
  read_uncertainty(top, p, edits);
  const bool closed_loop = read_reference(root, base, p);
  keep_states(edits.keep, p);
  add_integrators(edits.integrators, p);
  finish_basis(top, edits, p);
  make_dynamics(edits, p);
  set_design_states(edits.design, edits.integrators, top, closed_loop, p);
  p.validate_plant_shapes();
  read_nominal(top, p);
  if (closed_loop) close_reference_loop(p);
  read_law(root, p);
  read_run(top, p);
  p.validate();
  return p;
}

}  // namespace

struct ParsedScenario::Table {
  toml::table root;
};

ParsedScenario::ParsedScenario(const std::string& text, const std::string& source)
    : table_(std::make_shared<const Table>(Table{detail::parse_toml(text, source)})), source_(source) {}

Problem ParsedScenario::build(const std::vector<std::string>& overrides) const {
  toml::table root = table_->root;  // the candidate's overrides go to a copy
  for (const auto& o : overrides) detail::apply_override(root, o);
  const std::string base = std::filesystem::path(source_).parent_path().string();
  Problem p;
  try {
    p = build_problem(root, base);
  } catch (const InputError& e) {
    throw InputError(source_ + ": " + e.what());
  }
  // With an adaptive law, the other adaptive law's table is checked too (built once more with it),
  // so that a value the chosen law ignores is never wrong unseen. With law.kind = "none" the
  // nominal gains need not meet the matching conditions, so the tables are checked only once a
  // law is chosen.
  const toml::table* law = root["law"].as_table();
  for (const char* other : {"mrac", "dfmrac"}) {
    if (!law || !law->contains(other) || p.law.kind == LawOptions::Kind::kNone ||
        LawOptions::kind_name(p.law.kind) == std::string(other))
      continue;
    toml::table alt = root;
    alt["law"].as_table()->insert_or_assign("kind", other);
    if (std::string(other) == "mrac") {
      alt["law"].as_table()->erase("input");  // the input law is DF-MRAC's (58)
      // and so is the lyapunov adversary's gamma2 (signals.hpp): MRAC's table is checked with another policy
      if (toml::table* sig = alt["uncertainty"]["signal"].as_table(); sig && sig->contains("policy"))
        sig->insert_or_assign("policy", "drive_error");
    }
    try {
      (void)build_problem(alt, base);
    } catch (const InputError& e) {
      throw InputError(source_ + ": " + e.what() + " (checked with law.kind = \"" + other +
                       "\", although law.kind = \"" + LawOptions::kind_name(p.law.kind) + "\")");
    }
  }
  attach_dynamics(p, dynamics_);
  return p;
}

void attach_dynamics(Problem& p, std::shared_ptr<const Dynamics> d) {
  if (!d) return;
  if (p.dynamics)
    throw InputError("dynamics (" + d->description() +
                     "): the scenario already gives plant.drift or uncertainty.delta");
  if (d->has_uncertainty()) {
    p.W0.setZero();
    p.bias.setZero();
    p.w_signal = Signal{};
  }
  p.dynamics = std::move(d);
  p.validate();
}

Signal parse_signal_table(const std::string& inline_table, const std::string& key) {
  const toml::table root = detail::parse_toml("v = " + inline_table, key);
  Signal s = read_signal(*root.get("v"), key);
  s.validate(key);
  return s;
}

Problem parse_scenario(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  return ParsedScenario(text, source).build(overrides);
}

Problem load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_scenario(read_text_file(path), path, overrides);
}

}  // namespace dfmrac
