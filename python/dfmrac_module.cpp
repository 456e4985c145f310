// The Python module `dfmrac` (pybind11): the library's scenario -> simulate path for notebooks.
//
//   dfmrac.simulate(scenario, set=None) -> Result
//   dfmrac.bounds(scenario, set=None)   -> dict (the Theorem 1 bound of summary.json's "bounds")
//   dfmrac.study(file, out=None, set=None, threads=0, resume=False) -> dict of pandas DataFrames (rows,
//                                                       stats, ...; without pandas, dicts of numpy arrays)
//   dfmrac.tune(file, out=None, set=None, threads=0, resume=False) -> dict (best and start points, history)
//   dfmrac.margin(file, out=None, set=None, threads=0) -> pandas DataFrame (margins.csv)
//
// study, tune and margin are the program's commands: they write the same files, byte for byte (with
// out = None in a temporary folder that is removed: the results come back as data only), and
// run without the GIL; Ctrl-C stops a study or a tuning run as the program's does (the stream is
// kept and resume=True continues it) and raises KeyboardInterrupt.
//
// `scenario` is a path to a TOML file, TOML text (a string with a newline or an "="), or a dict
// with the same tables; `set` is a dict {key: value} (or a list of "key=value" strings) applied
// like the program's --set. Bad input (an unreadable scenario file among it, as for the program)
// raises ValueError with the program's one-line message; an output error would raise OSError. The
// numbers are those of `dfmrac simulate`: the metrics and the
// bounds are its summary.json, parsed, so a window the run never reached is None, never 0.
#include <pybind11/eigen.h>
#include <pybind11/eval.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <toml++/toml.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/config/input_files.hpp"
#include "dfmrac/controller.hpp"
#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/dynamics.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/loop.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/version.hpp"

namespace py = pybind11;

namespace {

using dfmrac::InputError;

std::string key_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

toml::table to_toml_table(const py::dict& d, const std::string& key, int depth = 0);
toml::array to_toml_array(const py::handle& seq, const std::string& key, int depth = 0);

// How deep a dict or list may nest (a scenario's deepest table is a few levels): deeper input is
// refused with the key, never followed until the stack runs out.
constexpr int kMaxDepth = 64;

std::string shown(const py::handle& v) {
  std::string r = py::str(py::repr(v));
  return r.size() > 80 ? r.substr(0, 77) + "..." : r;
}

// numpy's scalar types (numpy.bool_, numpy.integer, numpy.floating), when numpy is loaded.
bool is_numpy(const py::handle& v, const char* type) {
  const py::dict modules = py::module_::import("sys").attr("modules");
  if (!modules.contains("numpy")) return false;
  return py::isinstance(v, py::module_::import("numpy").attr(type));
}

// An int as a 64-bit TOML integer, or InputError naming the key (Python ints have no size limit).
std::int64_t int64_of(const py::handle& v, const std::string& key) {
  int overflow = 0;
  const long long x = PyLong_AsLongLongAndOverflow(py::int_(py::reinterpret_borrow<py::object>(v)).ptr(), &overflow);
  if (overflow != 0 || (x == -1 && PyErr_Occurred())) {
    PyErr_Clear();
    throw InputError(key + " = " + shown(v) + ": need an integer within 64 bits (-2^63 to 2^63 - 1)");
  }
  return x;
}

// A Python value as a TOML node, handed to `sink`: bool, int, float, str, list/tuple, dict, numpy
// scalars and arrays (as their Python values). Anything else is named in the error.
template <class Sink>
void emit(const py::handle& v, const std::string& key, Sink&& sink, int depth = 0) {
  const std::string name = key.empty() ? std::string("scenario") : key;
  if (depth > kMaxDepth) throw InputError(name + ": nested more than " + std::to_string(kMaxDepth) + " levels deep");
  if (py::isinstance<py::bool_>(v) || is_numpy(v, "bool_"))
    sink(v.cast<bool>());
  else if (py::isinstance<py::int_>(v) || is_numpy(v, "integer"))
    sink(int64_of(v, name));
  else if (py::isinstance<py::float_>(v) || is_numpy(v, "floating"))
    sink(py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>());
  else if (py::isinstance<py::str>(v))
    sink(v.cast<std::string>());
  else if (py::isinstance<py::dict>(v))
    sink(to_toml_table(v.cast<py::dict>(), key, depth + 1));
  else if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v))
    sink(to_toml_array(v, key, depth + 1));
  else if (is_numpy(v, "ndarray"))
    emit(v.attr("tolist")(), key, sink, depth);
  else
    throw InputError(name + " = " + shown(v) +
                     ": allowed values are bool, int, float, str, list, dict and numpy numbers or arrays");
}

toml::table to_toml_table(const py::dict& d, const std::string& key, int depth) {
  toml::table t;
  for (const auto& [k, x] : d) {
    const std::string name = py::str(k);
    emit(
        x, key_path(key, name), [&](auto&& node) { t.insert_or_assign(name, std::move(node)); }, depth);
  }
  return t;
}

toml::array to_toml_array(const py::handle& seq, const std::string& key, int depth) {
  toml::array a;
  int i = 0;
  for (const auto& x : seq)
    emit(
        x, dfmrac::element_key(key, i++), [&](auto&& node) { a.push_back(std::move(node)); }, depth);
  return a;
}

// A path argument: str or os.PathLike (pathlib.Path), else InputError naming the argument.
std::string path_arg(const py::handle& v, const std::string& arg) {
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::hasattr(v, "__fspath__")) {
    const py::object p = py::module_::import("os").attr("fspath")(v);
    if (py::isinstance<py::str>(p)) return p.cast<std::string>();
  }
  throw InputError(arg + " = " + shown(v) + ": allowed are a path (str or pathlib.Path)");
}

// A scenario string is a path when a file of that name exists, else TOML text when it has a
// newline or an "=" (so a file name with "=" in it is still a path), else a path.
bool is_toml_text(const std::string& s) {
  if (s.find('\n') == std::string::npos && py::module_::import("os.path").attr("isfile")(s).cast<bool>()) return false;
  return s.find('\n') != std::string::npos || s.find('=') != std::string::npos;
}

// threads = 0 (the default: OMP_NUM_THREADS or every core) or 1 to 1024, as the program's --threads.
int threads_arg(const py::handle& v) {
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::int_>(v) || is_numpy(v, "integer")))
    throw InputError("threads = " + shown(v) + ": need an integer, 0 (the default) or 1 to 1024");
  const std::int64_t t = int64_of(v, "threads");
  if (t < 0 || t > 1024) throw InputError("threads = " + std::to_string(t) + ": need 0 (the default) or 1 to 1024");
  return static_cast<int>(t);
}

// A number argument (a Python or numpy int or float, not a bool), or InputError naming it.
double number_arg(const py::object& v, const char* name) {
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v) ||
                                        PyFloat_Check(v.ptr()) || py::hasattr(v, "__float__")))
    throw InputError(std::string(name) + " = " + shown(v) + ": need a number");
  return py::cast<double>(py::float_(v));
}

// The scenario argument as a parsed scenario and the source name its messages use.
dfmrac::Problem build(const py::object& scenario, const std::vector<std::string>& sets) {
  if (py::isinstance<py::dict>(scenario)) {
    std::ostringstream text;
    text << to_toml_table(scenario.cast<py::dict>(), "");
    return dfmrac::parse_scenario(text.str(), "<dict>", sets);
  }
  if (!py::isinstance<py::str>(scenario)) {
    if (!py::hasattr(scenario, "__fspath__"))
      throw InputError("scenario = " + shown(scenario) +
                       ": allowed are a path (str or pathlib.Path), TOML text or a dict");
    return dfmrac::load_scenario(path_arg(scenario, "scenario"), sets);
  }
  const std::string s = scenario.cast<std::string>();
  if (is_toml_text(s)) return dfmrac::parse_scenario(s, "<string>", sets);
  return dfmrac::load_scenario(s, sets);
}

// Tables inside `n`, at any depth, written inline ({k = v, ...}): a dict given as one --set value.
void make_inline(toml::node& n) {
  if (toml::table* t = n.as_table()) {
    t->is_inline(true);
    for (auto&& [k, v] : *t) make_inline(v);
  } else if (toml::array* a = n.as_array()) {
    for (auto& v : *a) make_inline(v);
  }
}

std::string toml_literal(const py::handle& v, const std::string& key) {
  std::ostringstream out;
  toml::table t;
  emit(v, key, [&](auto&& node) { t.insert_or_assign("v", std::move(node)); });
  make_inline(*t.get("v"));
  out << t;  // "v = <literal>"
  std::string line = out.str();
  // The formatter breaks a long array over lines; a --set value is one line. (A newline inside a
  // string is written escaped, "\\n", so every raw newline here is such a break.)
  std::replace(line.begin(), line.end(), '\n', ' ');
  return line.substr(line.find('=') + 2);
}

std::vector<std::string> overrides(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (py::isinstance<py::dict>(set)) {
    for (const auto& [k, v] : set.cast<py::dict>()) {
      const std::string key = py::str(k);
      std::string lit = toml_literal(v, "set[" + key + "]");  // a dict: an inline table, replacing the table
      while (!lit.empty() && (lit.back() == '\n' || lit.back() == ' ')) lit.pop_back();
      out.push_back(key + "=" + lit);
    }
    return out;
  }
  if (py::isinstance<py::list>(set) || py::isinstance<py::tuple>(set)) {
    for (const auto& x : set) {
      if (!py::isinstance<py::str>(x))
        throw InputError("set: " + std::string(py::str(py::repr(x))) + ": allowed are \"key=value\" strings");
      out.push_back(x.cast<std::string>());
    }
    return out;
  }
  throw InputError("set = " + std::string(py::str(py::repr(set))) + ": allowed are a dict or a list of \"key=value\"");
}

std::string source_name(const py::object& scenario) {
  if (py::isinstance<py::dict>(scenario)) return "<dict>";
  if (!py::isinstance<py::str>(scenario)) return path_arg(scenario, "scenario");
  const std::string s = py::str(scenario);
  return is_toml_text(s) ? "<string>" : s;
}

template <class F>
void run_interruptible(F&& work);

// A Python callable f(t, x) -> n (or m) numbers as a Dynamics function. The kernel runs on a worker
// thread without the GIL, so each call takes the GIL; a Python exception or a wrong result becomes
// an InputError naming the argument (nothing of Python crosses the kernel).
dfmrac::FunctionDynamics::Fn py_function(const py::object& fn, const char* name, int n, int count) {
  if (fn.is_none()) return nullptr;
  if (!PyCallable_Check(fn.ptr()))
    throw InputError(std::string(name) + " = " + shown(fn) + ": need a callable f(t, x)");
  auto held = std::make_shared<py::object>(fn);
  return [held, name, n, count](double t, const double* x, double* out) {
    py::gil_scoped_acquire gil;
    try {
      const py::array_t<double> xa(n, x);
      const py::object r = (*held)(t, xa);
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
      if (!a || a.ndim() > 1 || a.size() != count)
        throw InputError(std::string(name) + "(t, x) returned " + shown(r) + ": need " + std::to_string(count) +
                         " numbers");
      std::copy(a.data(), a.data() + count, out);
    } catch (py::error_already_set& e) {
      throw InputError(std::string(name) + "(t, x) at t = " + dfmrac::format_number(t) + " raised " + e.what());
    }
  };
}

// simulate(..., dynamics=f, uncertainty=delta): the truth's f(x, t) replacing A x and Delta(x, t)
// replacing W(t)' sigma(x) + b (dynamics.hpp), as Python callables f(t, x).
std::shared_ptr<const dfmrac::Dynamics> callables(const py::object& dynamics, const py::object& uncertainty, int n,
                                                  int m) {
  if (dynamics.is_none() && uncertainty.is_none()) return nullptr;
  auto f = py_function(dynamics, "dynamics", n, n);
  auto d = py_function(uncertainty, "uncertainty", n, m);
  return std::make_shared<dfmrac::FunctionDynamics>(n, m, std::move(f), std::move(d), "Python callables");
}

void attach_callables(dfmrac::Problem& p, const py::object& dynamics, const py::object& uncertainty) {
  dfmrac::attach_dynamics(p, callables(dynamics, uncertainty, p.n(), p.m()));
}

// The same callables for every Problem a study or tuning builds from `parsed` (sizes from its first
// build). A resume cannot check that the callables are the same, so it is refused with them.
std::shared_ptr<const dfmrac::ParsedScenario> with_callables(
    const std::shared_ptr<const dfmrac::ParsedScenario>& parsed, const py::object& dynamics,
    const py::object& uncertainty, bool resume) {
  if (dynamics.is_none() && uncertainty.is_none()) return parsed;
  if (resume)
    throw InputError(
        "resume: with Python callables (dynamics, uncertainty) a resume cannot show that it continues the same "
        "work; rerun without resume");
  const dfmrac::Problem p = parsed->build();
  auto copy = std::make_shared<dfmrac::ParsedScenario>(*parsed);
  copy->set_dynamics(callables(dynamics, uncertainty, p.n(), p.m()));
  return copy;
}

py::object result_dict(const py::object& scenario, const std::vector<std::string>& sets, const dfmrac::Problem& p,
                       const dfmrac::SimulationResult& res);

// r = (t, values) as the override of reference.signals: one table signal (kind = "table") per
// reference channel, as python-control's forced_response(sys, T, U) takes its input. values has shape
// (N,), (N, rdim) or (rdim, N) for N times.
std::string reference_override(const py::object& r) {
  if (!py::isinstance<py::tuple>(r) && !py::isinstance<py::list>(r))
    throw InputError("r = " + shown(r) + ": need (t, values), two arrays");
  const py::sequence pair = r.cast<py::sequence>();
  if (pair.size() != 2) throw InputError("r: need (t, values), two arrays");
  const py::module_ np = py::module_::import("numpy");
  const py::array t = np.attr("asarray")(pair[0], py::arg("dtype") = "float64");
  py::array v = np.attr("asarray")(pair[1], py::arg("dtype") = "float64");
  if (t.ndim() != 1 || t.shape(0) < 1) throw InputError("r: t must be a non-empty 1-D array of times");
  const py::ssize_t n = t.shape(0);
  if (v.ndim() == 1 && v.shape(0) == n) v = v.attr("reshape")(n, 1);
  if (v.ndim() != 2 || (v.shape(0) != n && v.shape(1) != n))
    throw InputError("r: values has shape " + shown(py::cast<py::object>(v).attr("shape")) +
                     ": need (N,), (N, rdim) or (rdim, N) for the N = " + std::to_string(n) + " times");
  if (v.shape(0) != n) v = v.attr("T");
  py::list signals;
  const py::object columns = v.attr("T").attr("tolist")();
  for (const py::handle column : columns) {
    py::dict s;
    s["kind"] = "table";
    s["times_s"] = t.attr("tolist")();
    s["values"] = column;
    signals.append(s);
  }
  return "reference.signals=" + toml_literal(signals, "r");
}

py::object run(const py::object& scenario, const py::object& set, const py::object& dynamics,
               const py::object& uncertainty, const py::object& r) {
  const dfmrac::InputScope inputs;
  std::vector<std::string> sets = overrides(set);
  if (!r.is_none()) sets.push_back(reference_override(r));
  dfmrac::Problem p = build(scenario, sets);
  attach_callables(p, dynamics, uncertainty);
  dfmrac::SimulationResult res;
  run_interruptible([&] {
    const dfmrac::AbortableRun abortable;  // Ctrl-C stops the run within a few thousand steps
    res = dfmrac::simulate(p);
  });
  return result_dict(scenario, sets, p, res);
}

// simulate() of each member (the scenario with each override dict), through simulate_all: members of
// VI.A's row run together in the CPU's SIMD lanes, with the same results as one by one.
py::list run_many(const py::object& scenario, const py::list& members) {
  const dfmrac::InputScope inputs;
  std::vector<std::vector<std::string>> sets;
  std::vector<dfmrac::Problem> ps;
  for (const py::handle& m : members) {
    sets.push_back(overrides(py::reinterpret_borrow<py::object>(m)));
    ps.push_back(build(scenario, sets.back()));
  }
  std::vector<dfmrac::SimulationResult> rs;
  run_interruptible([&] {
    const dfmrac::AbortableRun abortable;
    rs = dfmrac::simulate_all(ps);
  });
  py::list out;
  for (std::size_t i = 0; i < ps.size(); ++i) out.append(result_dict(scenario, sets[i], ps[i], rs[i]));
  return out;
}

py::object result_dict(const py::object& scenario, const std::vector<std::string>& sets, const dfmrac::Problem& p,
                       const dfmrac::SimulationResult& res) {
  const py::object summary =
      py::module_::import("json").attr("loads")(dfmrac::summary_json(p, res, source_name(scenario), sets));
  py::dict out;
  out["status"] = dfmrac::SimulationResult::status_name(res.status);
  out["message"] = res.message;
  out["t"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(res.t.data(), static_cast<Eigen::Index>(res.t.size())));
  out["r"] = res.r;
  out["x"] = res.x;
  out["xm"] = res.xm;
  out["e"] = Eigen::MatrixXd(res.x - res.xm);
  out["u"] = res.u;
  out["w_hat"] = res.w_hat;
  out["w_true"] = res.w_true;
  if (p.law.input_law) out["d_hat"] = res.d_hat;
  if (res.act.size()) out["act"] = res.act;
  out["metrics"] = summary["metrics"];
  out["bounds"] = summary["bounds"];
  py::dict design;
  design["A"] = p.A;
  design["B"] = p.B;
  design["Am"] = p.Am;
  design["Bm"] = p.Bm;
  design["K1"] = p.K1;
  design["K2"] = p.K2;
  design["P"] = p.P;
  design["closed_loop_poles"] = Eigen::VectorXcd(Eigen::EigenSolver<Eigen::MatrixXd>(p.Am, false).eigenvalues());
  out["design"] = design;
  out["summary"] = summary;
  py::object result = py::module_::import("dfmrac").attr("Result")(out);
  result.attr("basis_size") = p.s();
  result.attr("has_w_true") = !p.has_delta();
  return result;
}

// Runs `work` on a worker thread without the GIL while this thread polls Python's signals every
// 50 ms: a Ctrl-C asks the work to stop (dfmrac::request_interrupt), waits for it, and raises
// KeyboardInterrupt; an exception of the work is rethrown here (InputError -> ValueError, ...).
template <class F>
void run_interruptible(F&& work) {
  dfmrac::clear_interrupt();
  std::exception_ptr error;
  bool done = false;  // under `mutex`; the worker signals `finished` (a run shorter than the poll returns at once)
  std::mutex mutex;
  std::condition_variable finished;
  bool keyboard = false;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      done = true;
      finished.notify_one();
    });
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (finished.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) break;
      }
      if (keyboard) continue;
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {  // KeyboardInterrupt is now pending on this thread
        keyboard = true;
        dfmrac::request_interrupt();
      }
    }
    worker.join();
  }
  dfmrac::clear_interrupt();
  if (keyboard) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
}

// A CSV the commands wrote, as a pandas DataFrame; without pandas, a dict {column: numpy array of
// floats (NaN for an empty cell)} or, for a column that is not numeric, {column: list of str}.
py::object read_csv(const std::string& path) {
  try {
    return py::module_::import("pandas").attr("read_csv")(path);
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
  }
  py::object fh = py::module_::import("builtins").attr("open")(path, "r", py::arg("newline") = "");
  const py::list rows(py::module_::import("csv").attr("reader")(fh));
  fh.attr("close")();
  py::dict out;
  if (rows.empty()) return std::move(out);
  const py::list header = rows[0];
  for (std::size_t j = 0; j < header.size(); ++j) {
    Eigen::VectorXd numbers(static_cast<Eigen::Index>(rows.size() - 1));
    py::list text;
    bool numeric = true;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const std::string cell = py::str(py::list(rows[i])[j]);
      text.append(cell);
      char* end = nullptr;
      const double v = cell.empty() ? NAN : std::strtod(cell.c_str(), &end);
      if (!cell.empty() && end != cell.c_str() + cell.size()) numeric = false;
      numbers(static_cast<Eigen::Index>(i - 1)) = v;
    }
    out[header[j]] = numeric ? py::cast(numbers) : py::object(text);
  }
  return std::move(out);
}

// A study, tuning or margin file argument: a path (str or os.PathLike), read as the program reads it,
// or TOML text or a dict, whose relative paths start from the working folder ("<string>" and "<dict>"
// name them in messages).
struct FileArg {
  std::string path, text;
  bool from_text = false;
};
FileArg file_of(const py::object& v) {
  FileArg f;
  if (py::isinstance<py::dict>(v)) {
    std::ostringstream os;
    os << to_toml_table(v.cast<py::dict>(), "");
    return {"<dict>", os.str(), true};
  }
  if (py::isinstance<py::str>(v) && is_toml_text(v.cast<std::string>()))
    return {"<string>", v.cast<std::string>(), true};
  if (!py::isinstance<py::str>(v) && !py::hasattr(v, "__fspath__"))
    throw InputError("file = " + shown(v) + ": allowed are a path (str or pathlib.Path), TOML text or a dict");
  f.path = path_arg(v, "file");
  return f;
}

// Where a command writes: `out`, or with out = None a new temporary folder (its `leaf` inside), removed
// with everything in it when this ends, so that nothing is left on disk and the results come back as
// data only.
class OutArg {
 public:
  OutArg(const py::object& out, const char* leaf, bool resume) {
    if (!out.is_none()) {
      path = path_arg(out, "out");
      return;
    }
    if (resume) throw InputError("resume = True: needs out, the output of the run to continue");
    dir_ = py::module_::import("tempfile").attr("mkdtemp")(py::arg("prefix") = "dfmrac_python_").cast<std::string>();
    path = dir_ + "/" + leaf;
  }
  ~OutArg() {
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }
  OutArg(const OutArg&) = delete;
  OutArg& operator=(const OutArg&) = delete;
  bool temporary() const { return !dir_.empty(); }
  std::string path;

 private:
  std::string dir_;
};

py::dict study(const py::object& file_arg, const py::object& out_arg, const py::object& set, const py::object& threads,
               bool resume, const py::object& dynamics, const py::object& uncertainty) {
  const dfmrac::InputScope inputs;
  const FileArg file = file_of(file_arg);
  const OutArg out_dir(out_arg, "study.csv", resume);
  const std::string& out = out_dir.path;
  dfmrac::StudyRunOptions o;
  o.threads = threads_arg(threads);
  dfmrac::StudySpec spec = file.from_text ? dfmrac::parse_study(file.text, file.path, overrides(set))
                                          : dfmrac::load_study(file.path, overrides(set));
  if (!(dynamics.is_none() && uncertainty.is_none())) {
    if (spec.kind == "bounds") throw InputError("dynamics, uncertainty: a bounds study simulates nothing");
    spec.scenario = with_callables(spec.scenario, dynamics, uncertainty, resume);
  }
  o.resume = resume;
  o.progress = false;
  long evaluated = 0;
  run_interruptible([&] { evaluated = dfmrac::run_study(spec, out, o); });
  py::dict r;
  r["rows"] = read_csv(out);
  if (spec.sampling) {
    r["stats"] = read_csv(dfmrac::sample_stats_path(out));
    r["probabilities"] = read_csv(dfmrac::sample_probabilities_path(out));
  }
  r["points"] = spec.points();
  r["evaluated"] = evaluated;
  return r;
}

py::dict tune(const py::object& file_arg, const py::object& out_arg, const py::object& set, const py::object& threads,
              bool resume, const py::object& dynamics, const py::object& uncertainty) {
  const dfmrac::InputScope inputs;
  const FileArg file = file_of(file_arg);
  const OutArg out_dir(out_arg, "tune", resume);
  const std::string& out = out_dir.path;
  dfmrac::TuneRunOptions o;
  o.threads = threads_arg(threads);
  dfmrac::TuneSpec spec = file.from_text ? dfmrac::parse_tune(file.text, file.path, overrides(set))
                                         : dfmrac::load_tune(file.path, overrides(set));
  for (auto& sc : spec.scenarios) sc.parsed = with_callables(sc.parsed, dynamics, uncertainty, resume);
  o.resume = resume;
  o.progress = false;
  dfmrac::TuneResult res;
  run_interruptible([&] { res = dfmrac::run_tune(spec, out, o); });
  py::dict best, start;
  for (std::size_t i = 0; i < spec.variables.size(); ++i) {
    best[py::str(spec.variables[i].key)] = res.best_x[i];
    start[py::str(spec.variables[i].key)] = res.start_x[i];
  }
  py::dict r;
  r["best"] = best;
  r["start"] = start;
  r["best_cost"] = res.best.cost;
  r["start_cost"] = res.start.cost;
  r["evaluations"] = res.evaluations;
  r["stop_reason"] = dfmrac::stop_name(res.stop);
  r["history"] = read_csv(out + "/history.csv");
  r["best_toml_text"] = dfmrac::read_text_file(out + "/best.toml");
  r["report_text"] = dfmrac::read_text_file(out + "/report.md");
  r["best_toml"] = out_dir.temporary() ? py::object(py::none()) : py::object(py::str(out + "/best.toml"));
  r["report"] = out_dir.temporary() ? py::object(py::none()) : py::object(py::str(out + "/report.md"));
  return r;
}

py::object margin(const py::object& file_arg, const py::object& out_arg, const py::object& set,
                  const py::object& threads_obj) {
  const dfmrac::InputScope inputs;
  const FileArg file = file_of(file_arg);
  const OutArg out_dir(out_arg, "margin", false);
  const std::string& out = out_dir.path;
  const int threads = threads_arg(threads_obj);
  const dfmrac::MarginStudy ms = file.from_text ? dfmrac::parse_margin_study(file.text, file.path, overrides(set))
                                                : dfmrac::load_margin_study(file.path, overrides(set));
  run_interruptible([&] { dfmrac::run_margin_study(ms, out, threads); });
  return read_csv(out + "/margins.csv");
}

}  // namespace

PYBIND11_MODULE(dfmrac, m) {
  m.doc() = "Derivative-free model reference adaptive control (Yucelen & Calise 2011): scenarios, simulation, bounds";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<dfmrac::IoError>(m, "IoError", PyExc_OSError);
  py::register_exception<dfmrac::Interrupted>(m, "Interrupted", PyExc_KeyboardInterrupt);
  m.attr("__version__") = dfmrac::kVersion;
  // simulate()'s result: still a dict, with to_pandas() as python-control's TimeResponseData has.
  py::exec(R"py(
class Result(dict):
    """simulate()'s result: a dict of its arrays (t, r, x, xm, e, u, w_hat, w_true, ...), metrics,
    bounds and design; to_pandas() gives the trajectory as a pandas DataFrame."""
    basis_size = 1
    has_w_true = True

    def to_pandas(self):
        """The trajectory with trajectory.csv's columns (t, r_i, x_i, xm_i, e_i, u_i, act_i,
        what_i_j, w_i_j, dhat_i) and values, one row per recorded sample."""
        import numpy
        import pandas
        t = numpy.asarray(self["t"])
        cols = {"t": t}

        def add(name, key, pairs=False):
            a = numpy.asarray(self[key]).reshape(len(t), -1)
            for k in range(a.shape[1]):
                s = self.basis_size
                cols[f"{name}_{k % s + 1}_{k // s + 1}" if pairs else f"{name}_{k + 1}"] = a[:, k]

        for name in ("r", "x", "xm", "e", "u"):
            add(name, name)
        if "act" in self:
            add("act", "act")
        add("what", "w_hat", True)
        if self.has_w_true:
            add("w", "w_true", True)
        if "d_hat" in self:
            add("dhat", "d_hat")
        return pandas.DataFrame(cols)
)py",
           m.attr("__dict__"));
  m.attr("Result").attr("__module__") = "dfmrac";
  m.def("simulate", &run, py::arg("scenario"), py::arg("set") = py::none(), py::arg("dynamics") = py::none(),
        py::arg("uncertainty") = py::none(), py::arg("r") = py::none(),
        "Runs a scenario (path, TOML text or dict) with optional overrides; dynamics = f(t, x) -> n numbers\n"
        "replaces the plant's A x and uncertainty = delta(t, x) -> m numbers its W(t)' sigma(x) + b (the\n"
        "truth; the scenario's basis stays the estimator's, and no bound is reported). Returns a dict with the\n"
        "numpy arrays t, r, x, xm, e, u, w_hat, w_true (d_hat with the input law, act with actuators),\n"
        "status, message, metrics and bounds (as summary.json), and the design (A, B, Am, Bm, K1, K2,\n"
        "P, closed_loop_poles = eig(Am)). r = (t, values): the reference input as arrays, as python-control's\n"
        "forced_response(sys, T, U) takes it (values of shape (N,), (N, rdim) or (rdim, N); linear between\n"
        "the points, held after the last; the run's length stays run.duration_s).");
  m.def("simulate_many", &run_many, py::arg("scenario"), py::arg("members"),
        "simulate(scenario, set=m) of each override dict m of `members`, as a list, with the same results:\n"
        "members of VI.A's row (one state, input and basis function; none, MRAC or DF-MRAC's original row)\n"
        "run together in the SIMD lanes of the CPU (docs/testing.md, 'Lanes'), 4 or 8 at a time.");
  m.def(
      "bounds",
      [](const py::object& scenario, const py::object& set) {
        const dfmrac::InputScope inputs;
        const std::vector<std::string> sets = overrides(set);
        const dfmrac::Problem p = build(scenario, sets);
        const dfmrac::BoundReport b = dfmrac::bound_report(p);
        py::dict out;
        out["theorem"] = b.theorem;
        out["law_row"] = b.applicable ? py::object(py::str(b.law_row)) : py::object(py::none());
        out["applicable"] = b.applicable;
        if (!b.applicable) {
          out["reason"] = b.reason;
          return out;
        }
        out["w_star"] = b.w_star;
        out["delta_star"] = b.delta_star;
        if (b.delta_d_star.size() > 0)
          out["delta_d_star"] =
              std::vector<double>(b.delta_d_star.data(), b.delta_d_star.data() + b.delta_d_star.size());
        out["psi1_inf"] = b.psi1_inf;
        out["rigorous_lambda"] = b.rigorous_lambda;
        out["rigorous_e_bound"] = b.rigorous_e_bound;
        return out;
      },
      py::arg("scenario"), py::arg("set") = py::none(),
      "The Theorem 1 bound of a scenario where the theorem covers it (else applicable = False and the\n"
      "reason); the same numbers as summary.json's \"bounds\".");
  m.def(
      "bounds_analysis",
      [](const py::object& scenario, const py::object& set, const py::object& gamma1, const py::object& alpha,
         const py::object& r_star) {
        const dfmrac::InputScope inputs;
        dfmrac::BoundsQuery q;
        if (gamma1.is_none() != alpha.is_none()) throw InputError("gamma1 and alpha: give both or neither");
        if (!gamma1.is_none()) {
          q.given_point = true;
          q.gamma1 = number_arg(gamma1, "gamma1");
          q.alpha = number_arg(alpha, "alpha");
        }
        if (!r_star.is_none()) {
          q.given_r_star = true;
          q.r_star = number_arg(r_star, "r_star");
        }
        const dfmrac::BoundsAnalysis a =
            dfmrac::bounds_analysis(build(scenario, overrides(set)), source_name(scenario), q);
        return py::module_::import("json").attr("loads")(a.json);
      },
      py::arg("scenario"), py::arg("set") = py::none(), py::arg("gamma1") = py::none(), py::arg("alpha") = py::none(),
      py::arg("r_star") = py::none(),
      "What `dfmrac bounds --json` prints, as a dict: every constant of Theorem 1 and Corollaries 1-2 (or\n"
      "Theorem 4 with the input law) at (gamma1, alpha), else at the point that minimises r; Remark 5's\n"
      "conditions when r_star is given. ValueError where no theorem covers the scenario, with the reason.");
  m.def(
      "loop_analysis",
      [](const py::object& scenario, const py::object& set, const py::object& at, const std::string& weights,
         const py::object& omega, int points) {
        const dfmrac::InputScope inputs;
        dfmrac::LoopQuery q;
        if (weights != "adaptive" && weights != "zero")
          throw InputError("weights = \"" + weights + "\": need \"adaptive\" or \"zero\"");
        q.weights = weights == "zero" ? dfmrac::LoopQuery::Weights::kZero : dfmrac::LoopQuery::Weights::kAdaptive;
        if (!at.is_none()) {
          q.at_s = number_arg(at, "at");
          if (std::isnan(q.at_s)) throw InputError("at = nan: need a time in (0, run.duration_s]");
        }
        if (!omega.is_none()) {
          const auto range = omega.cast<std::vector<double>>();
          if (range.size() != 2) throw InputError("omega: need [min, max] in rad/s");
          q.omega_min = range[0], q.omega_max = range[1];
        }
        q.points = points;
        const dfmrac::LoopAnalysis a = dfmrac::loop_analysis(build(scenario, overrides(set)), q);
        return py::module_::import("json").attr("loads")(dfmrac::loop_json(a, true, true));
      },
      py::arg("scenario"), py::arg("set") = py::none(), py::arg("at") = py::none(), py::arg("weights") = "adaptive",
      py::arg("omega") = py::none(), py::arg("points") = 200,
      "What `dfmrac loop --json` prints, as a dict: the loop with the weights frozen at `at` (default: the\n"
      "run's end) or at zero, broken at each input channel's command: gain, phase, delay and disk\n"
      "margins, the arrays A, B, C, D of each loop (control.ss(A, B, C, D) in python-control) and the\n"
      "frequency response. applicable = False, with the reason, where the analysis does not cover it.");
  py::class_<dfmrac::Controller>(
      m, "Controller",
      "The scenario's adaptive law as a sampled controller (docs/embedding.md): reset(), then\n"
      "u = step(t, x, r) at t = 0, T, 2T, ...; hold u over each sample.")
      .def(py::init([](const py::object& scenario, const py::object& set, const py::object& sample_time) {
             const dfmrac::InputScope inputs;
             const dfmrac::Problem p = build(scenario, overrides(set));
             if (sample_time.is_none()) return std::make_unique<dfmrac::Controller>(p);
             return std::make_unique<dfmrac::Controller>(p, number_arg(sample_time, "sample_time"));
           }),
           py::arg("scenario"), py::arg("set") = py::none(), py::arg("sample_time") = py::none())
      .def("reset", &dfmrac::Controller::reset, "Back to t = 0.")
      .def(
          "step",
          [](dfmrac::Controller& c, double t, const Eigen::VectorXd& x, const Eigen::VectorXd& r) {
            return Eigen::VectorXd(c.step(t, x, r));
          },
          py::arg("t"), py::arg("x"), py::arg("r"), "u(t) for the measured x(t) and reference r(t), t the next k T.")
      .def_property_readonly("sample_time", &dfmrac::Controller::sample_time)
      .def_property_readonly("samples", &dfmrac::Controller::samples)
      .def_property_readonly("weights", &dfmrac::Controller::weights, "W_hat at the last step (s x m)")
      .def_property_readonly("reference_state", &dfmrac::Controller::reference_state,
                             "the reference model's state at the next sample")
      .def_property_readonly("input_estimate", &dfmrac::Controller::input_estimate);
  m.def("study", &study, py::arg("file"), py::arg("out") = py::none(), py::arg("set") = py::none(),
        py::arg("threads") = py::int_(0), py::arg("resume") = false, py::arg("dynamics") = py::none(),
        py::arg("uncertainty") = py::none(),
        "Runs a study (a file path, TOML text or a dict) as `dfmrac study FILE --out OUT [--set ...]` does,\n"
        "writing the same files; with out = None it writes nothing that stays (a temporary folder, removed).\n"
        "set: scenario overrides, as study --set. dynamics and uncertainty, callables f(t, x) as for simulate,\n"
        "are the truth of every point (no resume then); returns {rows, points, evaluated} and, for a sampled\n"
        "study, stats and probabilities (pandas DataFrames of OUT, OUT.stats.csv, OUT.probabilities.csv;\n"
        "without pandas, dicts of numpy arrays). Empty cells are NaN.");
  m.def("tune", &tune, py::arg("file"), py::arg("out") = py::none(), py::arg("set") = py::none(),
        py::arg("threads") = py::int_(0), py::arg("resume") = false, py::arg("dynamics") = py::none(),
        py::arg("uncertainty") = py::none(),
        "Runs a tuning (a file path, TOML text or a dict) as `dfmrac tune FILE --out OUT [--set ...]` does\n"
        "(set: overrides of the tuning file's own keys, e.g. {\"tune.evaluations\": 300}); with out = None\n"
        "nothing stays on disk. Returns the best and start points ({key: value}), their costs, the\n"
        "evaluation count, the stop reason, the history (DataFrame), best.toml and report.md as text\n"
        "(best_toml_text, report_text) and their paths (best_toml, report; None with out = None).");
  m.def("margin", &margin, py::arg("file"), py::arg("out") = py::none(), py::arg("set") = py::none(),
        py::arg("threads") = py::int_(0),
        "Runs a margin study (a file path, TOML text or a dict) as `dfmrac margin FILE --out OUT [--set ...]`\n"
        "does (set: scenario overrides of every run); returns margins.csv as a DataFrame; with out = None\n"
        "nothing stays on disk.");
}
