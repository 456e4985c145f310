#include "dfmrac/workflows/check.hpp"

#include <algorithm>

#include "dfmrac/analysis.hpp"
#include "dfmrac/batch.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/study_detail.hpp"

namespace dfmrac {

namespace {

std::string plural(std::size_t n, const std::string& what) {
  if (n == 1) return "1 " + what;
  return std::to_string(n) + " " + (what == "axis" ? std::string("axes") : what + "s");
}

CheckReport check_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  const Problem p = load_scenario(path, overrides);
  const BoundReport b = bound_report(p);
  std::string s = plural(static_cast<std::size_t>(p.A.rows()), "state") + ", " +
                  plural(static_cast<std::size_t>(p.B.cols()), "input") + ", law " + LawOptions::kind_name(p.law.kind);
  if (p.law.kind == LawOptions::Kind::kDfmrac)  // "(none)" read as "no law" (issue 31): name the row
    s += p.law.modification == LawOptions::Modification::kNone
             ? std::string(", original row")
             : std::string(", ") + LawOptions::modification_name(p.law.modification) + " row";
  s += ", " + plural(static_cast<std::size_t>(p.steps()), "step") + "; ";
  s += b.applicable ? b.theorem.substr(0, b.theorem.find(',')) + " covers it" : "no bound applies: " + b.reason;
  return {"scenario", s};
}

// A simulation study's points build where its rows would fail (issue 31): point 0, and each value of
// each grid axis (a sampled variable: its smallest and largest sample) with the others at point 0's,
// for every W(t) family member.
void check_study_points(const StudySpec& s) {
  if (s.kind != "simulation" || s.points() == 0) return;
  const std::vector<double> first = s.point(0);
  const int members = s.weights.empty() ? 1 : static_cast<int>(s.weights.size());
  auto build = [&](const std::vector<double>& pt, const std::string& where) {
    for (int w = 0; w < members; ++w) {
      try {
        (void)detail::study_point_problem(s, pt, s.weights.empty() ? -1 : w);
      } catch (const InputError& e) {
        throw InputError("study " + s.name + ": " + where +
                         (s.weights.empty() ? "" : " with uncertainty.signal " + std::to_string(w + 1)) +
                         " cannot be built: " + e.what());
      }
    }
  };
  build(first, "point 0");
  for (std::size_t i = 0; i < s.axes.size(); ++i) {
    const std::vector<double>& v = s.axes[i].values;
    const std::vector<double> extremes = {*std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end())};
    for (double x : s.sampling ? extremes : v) {
      std::vector<double> pt = first;
      pt[i] = x;
      build(pt, "the point with " + s.axes[i].name + " = " + format_number(x));
    }
  }
}

}  // namespace

CheckReport check_file(const std::string& path, const std::vector<std::string>& overrides) {
  const toml::table root = detail::parse_toml(read_text_file(path), path);
  const toml::node* run = root.get("run");
  // --set means what it means to the file's command: a scenario key of a study's scenario, of every run
  // of a batch or margin study; a key of the tuning file.
  if (root.contains("study")) {
    const StudySpec s = load_study(path, overrides);
    check_study_points(s);
    const std::string design = s.sampling ? plural(static_cast<std::size_t>(s.points()), "sample") + " (" +
                                                SamplingDesign::method_name(s.sampling->method) + ") of " +
                                                plural(s.axes.size(), "variable")
                                          : "a grid of " + plural(static_cast<std::size_t>(s.points()), "point") +
                                                " over " + plural(s.axes.size(), "axis");
    return {"study", "a " + s.kind + " study, " + design + ", " + plural(s.outputs.size(), "output")};
  }
  if (root.contains("tune")) {
    const TuneSpec t = load_tune(path, overrides);
    return {"tune", t.algorithm + ", " + plural(static_cast<std::size_t>(t.evaluations), "evaluation") + ", " +
                        plural(t.variables.size(), "variable") + ", " + plural(t.scenarios.size(), "scenario") + ", " +
                        plural(t.constraints.size(), "constraint")};
  }
  if (root.contains("margin")) {
    const MarginStudy m = load_margin_study(path, overrides);
    for (const auto& r : m.runs) (void)load_scenario(r.scenario, r.overrides);
    return {"margin", plural(m.runs.size(), "run") + " x " + plural(m.channels.size(), "channel") + ", delays up to " +
                          format_number(m.max_delay_s) + " s"};
  }
  if (root.contains("batch") || (run && run->is_array())) {
    const BatchFile b = load_batch(path);
    for (const auto& r : b.runs) {
      std::vector<std::string> o = r.overrides;
      o.insert(o.end(), overrides.begin(), overrides.end());
      (void)load_scenario(r.scenario, o);
    }
    return {"batch", plural(b.runs.size(), "run") + (b.plot_script.empty() ? "" : ", a plot step")};
  }
  return check_scenario(path, overrides);
}

}  // namespace dfmrac
