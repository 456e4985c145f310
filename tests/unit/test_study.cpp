// Sweep studies: rows equal direct evaluations, domain points flagged, identical bytes for 1 and
// 2 threads, an interrupted run resumes to the same file, bad study files rejected by name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "dfmrac/bounds.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/study_detail.hpp"
#include "support/files.hpp"
#include "support/test_util.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

std::string data(const std::string& name) { return std::string(DFMRAC_SOURCE_DIR) + "/tests/data/" + name; }

using test::slurp;

// Every output of these tests goes into one folder of their own, removed when the program ends
// (a study writes X.csv and X.csv.json beside it).
const test::TempDir g_folder("study_tests");

std::string tmp(const std::string& tag) { return (g_folder.path() / (tag + ".csv")).string(); }

StudyRunOptions quiet(int threads) {
  StudyRunOptions o;
  o.threads = threads;
  o.progress = false;
  return o;
}

TEST(Study, GridOrderAndRowsEqualDirectEvaluation) {
  const StudySpec spec = load_study(data("study_bounds.toml"));
  EXPECT_EQ(spec.points(), 7 * 2 * 9);
  const std::vector<double> pt = spec.point(9 * 2 * 3 + 9 + 4);  // gamma2 index 3, gamma1 = 0.5, frac 0.5
  EXPECT_NEAR(pt[0], 100.0, 1e-9);
  EXPECT_EQ(pt[1], 0.5);
  EXPECT_EQ(pt[2], 0.5);
  const std::vector<std::string> row = evaluate_point(spec, pt);
  const auto& h = spec.header();
  auto col = [&](const std::string& n) {
    const auto i = std::find(h.begin(), h.end(), n) - h.begin() - 1 - static_cast<long>(spec.axes.size());
    return row[static_cast<std::size_t>(i)];
  };
  EXPECT_EQ(row.back(), "ok");
  BoundsDesign d = spec.base;
  d.gamma2 = pt[0];
  const Theorem1Bounds b = theorem1_bounds(d, 0.5, 1.5);
  EXPECT_NEAR(std::stod(col("psi1")), b.psi1, 1e-14 * b.psi1);
  EXPECT_NEAR(std::stod(col("r")), b.r, 1e-14 * b.r);
  // gamma1 = 0.1 <= lambda_max(omega1' omega1) = 0.25 is outside the domain: flagged, not thrown.
  const std::vector<std::string> bad = evaluate_point(spec, spec.point(0));
  EXPECT_NE(bad.back().find("gamma1"), std::string::npos) << bad.back();
}

TEST(Study, OneAndTwoThreadsWriteIdenticalFiles) {
  for (const char* f : {"study_bounds.toml", "study_sim.toml"}) {
    const StudySpec spec = load_study(data(f));
    const std::string a = tmp("t1"), b = tmp("t2");
    run_study(spec, a, quiet(1));
    run_study(spec, b, quiet(2));
    EXPECT_EQ(slurp(a), slurp(b)) << f;
    EXPECT_FALSE(fs::exists(a + ".partial"));
    fs::remove(a);
    fs::remove(b);
  }
}

TEST(Study, InterruptedRunResumesToTheSameFile) {
  const StudySpec spec = load_study(data("study_bounds.toml"));
  const std::string full = tmp("full"), cut = tmp("cut");
  run_study(spec, full, quiet(2));
  const std::string text = slurp(full);
  // An interruption part-way: 40 whole rows and half of the next one in the .partial file.
  std::size_t pos = 0;
  for (int i = 0; i < 41; ++i) pos = text.find('\n', pos) + 1;
  const std::size_t half = pos + (text.find('\n', pos) - pos) / 2;
  // As the stream holds them: the fingerprint line, the header, checked rows, the 41st cut.
  std::string stream = stream_head(study_fingerprint(spec)) + text.substr(0, text.find('\n') + 1);
  for (std::size_t p = text.find('\n') + 1; p < pos; p = text.find('\n', p) + 1)
    stream += checked_row(text.substr(p, text.find('\n', p) - p + 1));
  std::ofstream(cut + ".partial", std::ios::binary) << stream << text.substr(pos, half - pos);
  StudyRunOptions o = quiet(2);
  o.resume = true;
  EXPECT_EQ(run_study(spec, cut, o), spec.points() - 40);
  EXPECT_EQ(slurp(cut), text);
  fs::remove(full);
  fs::remove(cut);
}

TEST(Study, SimulationStudyReportsTheFamilyWorstAndTheBound) {
  const StudySpec spec = load_study(data("study_sim.toml"));
  const std::vector<std::string> row = evaluate_point(spec, spec.point(0));
  EXPECT_EQ(row.back(), "completed");
  const double e = std::stod(row[0]), bound = std::stod(row[2]);
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, bound);
  EXPECT_NEAR(std::stod(row[3]), e / bound, 1e-12);
}

// The control-activity outputs are the worst member's run metrics: TV(u) and int |du/dt|^2 dt
// (the rectangle rule of the recorder), equal to a direct simulate() of that member.
TEST(Study, ControlActivityOutputsEqualTheWorstMembersRun) {
  const std::string text =
      "[study]\nname = \"activity\"\nkind = \"simulation\"\nscenario = \"" + std::string(DFMRAC_SOURCE_DIR) +
      "/studies/scenarios/vi_a_square.toml\"\nset = [\"run.duration_s=4.0\"]\n"
      "outputs = [\"tv_u\", \"udot2\", \"worst_family_member\"]\n"
      "weights = [{ kind = \"constant\", amplitude = 0.5 }, { kind = \"square\", amplitude = 1.0, period_s = 1.0 }]\n"
      "[[axis]]\nname = \"law.dfmrac.omega1\"\nvalues = [0.0, 0.5]\n";
  const StudySpec spec = parse_study(text, tmp("activity"));
  for (std::size_t i = 0; i < 2; ++i) {
    const std::vector<std::string> row = evaluate_point(spec, spec.point(i));
    ASSERT_EQ(row.back(), "completed");
    EXPECT_EQ(row[2], "2");  // the square wave, member 2 (1-based), is the worse one
    const double omega1 = i == 0 ? 0.0 : 0.5;
    const SimulationResult r =
        simulate(test::load("vi_a_square.toml", {"run.duration_s=4.0", "law.dfmrac.omega1=" + std::to_string(omega1),
                                                 "uncertainty.signal={kind=\"square\", amplitude=1.0, period_s=1.0}"}));
    EXPECT_NEAR(std::stod(row[0]), r.metrics.tv_u, 1e-9 * r.metrics.tv_u);
    EXPECT_NEAR(std::stod(row[1]), r.metrics.udot2, 1e-9 * r.metrics.udot2);
    EXPECT_GT(r.metrics.udot2, 0.0);
  }
}

// ise is the integral of |e|^2 over the run, ise_<i> that of e_i^2: together they are the tuning
// cost's tracking term, whichever states the cost names (here state 2 of a 2-state plant).
TEST(Study, TrackingOutputsAreTheTuningCostsTrackingTerm) {
  const std::string scenario = test::scenario_path("cl_step.toml");
  const std::string text =
      "[study]\nname = \"track\"\nkind = \"simulation\"\nscenario = \"" + scenario +
      "\"\nset = [\"run.duration_s=3.0\", \"run.tail_start_s=1.5\"]\noutputs = [\"ise\", \"ise_1\", \"ise_2\"]\n"
      "[[axis]]\nname = \"law.mrac.gamma\"\nvalues = [20.0]\n";
  const StudySpec spec = parse_study(text, tmp("track"));
  const std::vector<std::string> row = evaluate_point(spec, spec.point(0));
  ASSERT_EQ(row.back(), "completed");
  const SimulationResult r =
      simulate(test::load("cl_step.toml", {"run.duration_s=3.0", "run.tail_start_s=1.5", "law.mrac.gamma=20.0"}));
  ASSERT_EQ(r.metrics.ise.size(), 2);
  EXPECT_GT(r.metrics.ise(0), 0.0);
  EXPECT_GT(r.metrics.ise(1), 0.0);
  EXPECT_EQ(std::stod(row[1]), r.metrics.ise(0));  // the shortest text reads back to the same double
  EXPECT_EQ(std::stod(row[2]), r.metrics.ise(1));
  EXPECT_EQ(std::stod(row[0]), r.metrics.ise.sum());
  const TuneSpec tune = parse_tune(
      "[tune]\nevaluations = 2\n[[variable]]\nkey = \"law.mrac.gamma\"\nlower = 1.0\nupper = 100.0\n"
      "[[scenario]]\nfile = \"" +
          scenario +
          "\"\nset = [\"run.duration_s=3.0\", \"run.tail_start_s=1.5\"]\n"
          "[cost]\nstates = [2]\ntv_weight = 0.0\n",
      tmp("track_tune"));
  const TuneEvaluation ev = evaluate_tune(tune, {20.0});
  EXPECT_EQ(ev.scenarios.at(0).track, std::stod(row[2]));
  // A run that never reached T has no integral over [0, T]: empty cells, as the tuner has no cost.
  const StudySpec diverging =
      parse_study(text + "[[axis]]\nname = \"run.divergence_limit\"\nvalues = [0.5]\n", tmp("track_diverged"));
  const std::vector<std::string> cut = evaluate_point(diverging, diverging.point(0));
  ASSERT_EQ(cut.back().rfind("diverged", 0), 0u) << cut.back();
  EXPECT_EQ(cut[0], "");
  EXPECT_EQ(cut[1], "");
  EXPECT_EQ(cut[2], "");
}

// The estimation outputs are the run's RMS of W - W_hat over the tail and its ratio to the RMS of
// W; with W = 0 over the tail the ratio is undefined: an empty cell, not 0 or inf.
TEST(Study, RelativeWeightErrorIsTheRatioOfTheTailRms) {
  const std::string text =
      "[study]\nname = \"estimation\"\nkind = \"simulation\"\nscenario = \"" + std::string(DFMRAC_SOURCE_DIR) +
      "/studies/scenarios/vi_a_square.toml\"\nset = [\"run.duration_s=4.0\", \"run.tail_start_s=2.0\"]\n"
      "outputs = [\"rms_w_tilde_tail\", \"rel_rms_w_tilde_tail\"]\n"
      "[[axis]]\nname = \"uncertainty.signal.amplitude\"\nvalues = [0.0, 1.0]\n";
  const StudySpec spec = parse_study(text, tmp("estimation"));
  const std::vector<std::string> zero = evaluate_point(spec, spec.point(0));
  ASSERT_EQ(zero.back(), "completed");
  EXPECT_EQ(zero[1], "");
  const std::vector<std::string> row = evaluate_point(spec, spec.point(1));
  ASSERT_EQ(row.back(), "completed");
  const SimulationResult r = simulate(test::load("vi_a_square.toml", {"run.duration_s=4.0", "run.tail_start_s=2.0"}));
  ASSERT_GT(r.metrics.rms_w_tail, 0.0);
  EXPECT_NEAR(std::stod(row[0]), r.metrics.rms_w_tilde_tail, 1e-12 * r.metrics.rms_w_tilde_tail);
  EXPECT_NEAR(std::stod(row[1]), r.metrics.rms_w_tilde_tail / r.metrics.rms_w_tail, 1e-12);
  EXPECT_GT(std::stod(row[1]), 0.0);
  EXPECT_LT(std::stod(row[1]), 1.0);  // W_hat tracks W: better than W_hat = 0
}

std::string study_error(const std::string& body) {
  const std::string path = tmp("bad");
  std::ofstream(path) << body;
  try {
    load_study(path);
  } catch (const InputError& e) {
    fs::remove(path);
    return e.what();
  }
  fs::remove(path);
  return "";
}

TEST(Study, BadStudyFilesNameTheProblem) {
  const std::string head = "[study]\nkind = \"bounds\"\nscenario = \"" + std::string(DFMRAC_SOURCE_DIR) +
                           "/studies/scenarios/vi_a_square.toml\"\n";
  // An absolute scenario path is joined as given (fs::path / absolute = absolute).
  EXPECT_NE(study_error(head + "[[axis]]\nname = \"gama2\"\nvalues = [1.0]\n").find("gama2"), std::string::npos);
  EXPECT_NE(study_error(head + "[[axis]]\nname = \"gamma2\"\nfrom = -1.0\nto = 10.0\ncount = 3\nscale = \"log\"\n")
                .find("log scale"),
            std::string::npos);
  EXPECT_NE(study_error(head + "[[axis]]\nname = \"gamma2\"\nfrom = 1.0\nto = 10.0\ncount = 0\n").find("count"),
            std::string::npos);
  EXPECT_NE(study_error(head + "outputs = [\"psi9\"]\n[[axis]]\nname = \"gamma2\"\nvalues = [1.0]\n").find("psi9"),
            std::string::npos);
  EXPECT_NE(study_error("[study]\nkind = \"sweep\"\nscenario = \"x\"\n").find("study.kind"), std::string::npos);
  EXPECT_NE(study_error(head).find("axis"), std::string::npos);
  EXPECT_NE(study_error(head + "[[axis]]\nname = \"alpha\"\nvalues = [1.2]\n[[axis]]\nname = \"mu\"\nvalues = [0.1]\n")
                .find("at most one"),
            std::string::npos);
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {
TEST(Study, AxisValuesAndPointOrderAgainstHandValues) {
  // log: 1, 10, 100 (from 1 to 100, 3 points); linear: 0, 0.25, 0.5; the first axis is slowest.
  const std::string text = "[study]\nkind = \"bounds\"\nscenario = \"" + std::string(DFMRAC_SOURCE_DIR) +
                           "/studies/scenarios/vi_a_square.toml\"\n"
                           "[[axis]]\nname = \"gamma2\"\nfrom = 1.0\nto = 100.0\ncount = 3\nscale = \"log\"\n"
                           "[[axis]]\nname = \"omega1\"\nfrom = 0.0\nto = 0.5\ncount = 3\n";
  const StudySpec s = parse_study(text, "s.toml");
  ASSERT_EQ(s.axes.size(), 2u);
  const std::vector<double> g = {1.0, 10.0, 100.0}, o = {0.0, 0.25, 0.5};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.axes[0].values[static_cast<std::size_t>(i)], g[static_cast<std::size_t>(i)],
                1e-12 * g[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(s.axes[1].values[static_cast<std::size_t>(i)], o[static_cast<std::size_t>(i)], 1e-15);
  }
  EXPECT_EQ(s.points(), 9);
  const std::vector<double> p5 = s.point(5);  // (gamma2 index 1, omega1 index 2)
  EXPECT_NEAR(p5[0], 10.0, 1e-12);
  EXPECT_NEAR(p5[1], 0.5, 1e-15);
}
// `study --set` (issue 31): scenario keys after the study's own study.set, part of the study's rows.
TEST(Study, CommandLineOverridesJoinTheStudysOwn) {
  const std::string path = std::string(DFMRAC_SOURCE_DIR) + "/studies/robustness/vi_a_designs.toml";
  const StudySpec a = load_study(path), b = load_study(path, {"run.duration_s=5.0", "run.tail_start_s=2.5"});
  ASSERT_EQ(b.overrides.size(), a.overrides.size() + 2);
  EXPECT_EQ(b.overrides[a.overrides.size()], "run.duration_s=5.0");
  // tv_u (the last output) sums over the run: a quarter of the duration gives another total.
  const std::vector<std::string> ra = evaluate_point(a, a.point(0)), rb = evaluate_point(b, b.point(0));
  EXPECT_NE(ra[5], rb[5]);
  EXPECT_EQ(rb.back(), "completed");
  try {
    (void)load_study(path, {"run.duraton_s=5.0"});
    ADD_FAILURE() << "an unknown key was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("duraton_s"), std::string::npos) << e.what();
  }
}

// The default figure's data (issue 31): a grid's curves are its rows against the first axis, one per
// value of the second thinned to 8 with the first and last kept, the further axes at their first
// values (named in the title); a point without a value breaks its curve (an empty line), never
// joining its neighbours; a sampled study's histogram counts every finite sample once.
TEST(Study, DefaultFigureDrawsTheRowsItClaims) {
  const std::string text = "[study]\nname = \"fig\"\nkind = \"bounds\"\nscenario = \"" +
                           std::string(DFMRAC_SOURCE_DIR) +
                           "/studies/scenarios/vi_a_square.toml\"\noutputs = [\"psi1\", \"r\"]\n"
                           "[[axis]]\nname = \"gamma2\"\nvalues = [10.0, 100.0, 1000.0]\n"
                           "[[axis]]\nname = \"gamma1\"\nvalues = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n"
                           "[[axis]]\nname = \"alpha_frac\"\nvalues = [0.25, 0.75]\n";
  const StudySpec spec = parse_study(text, tmp("fig"));
  // Rows in grid order; output psi1 = 1000 * index, r empty at index 6 (gamma2 = 10, gamma1 #4, af #1).
  std::string csv = "index,gamma2,gamma1,alpha_frac,psi1,r,status\n";
  for (long i = 0; i < spec.points(); ++i) {
    const std::vector<double> p = spec.point(i);
    csv += std::to_string(i) + "," + format_number(p[0]) + "," + format_number(p[1]) + "," + format_number(p[2]) + "," +
           std::to_string(1000 * i) + "," + (i == 6 ? "" : "1.5") + ",ok\n";
  }
  int rows = 0;
  const std::string body = detail::study_figure(spec, csv, rows);
  EXPECT_EQ(rows, 1);
  EXPECT_NE(body.find("psi1; alpha_frac = 0.25 (8 of 10 curves)"), std::string::npos) << body;
  EXPECT_NE(body.find("title 'gamma1 = 0.1'"), std::string::npos);
  EXPECT_NE(body.find("title 'gamma1 = 1'"), std::string::npos);
  // Curve 0 of psi1 (gamma1 = 0.1, alpha_frac = 0.25): rows 0, 20, 40.
  EXPECT_NE(body.find("$d0_0 << EOD\n10 0\n100 20000\n1000 40000\nEOD\n"), std::string::npos) << body;
  // Curve 3 of r is gamma1 index 3 (3 * 9 / 7): row 6 at gamma2 = 10 has no value, an empty line.
  EXPECT_NE(body.find("$d1_3 << EOD\n\n100 1.5\n1000 1.5\nEOD\n"), std::string::npos) << body;
  EXPECT_EQ(body.find("alpha_frac = 0.75"), std::string::npos);
  // A study none of whose outputs has a value has no figure.
  std::string empty = "index,gamma2,gamma1,alpha_frac,psi1,r,status\n";
  for (long i = 0; i < spec.points(); ++i) empty += std::to_string(i) + ",1,1,1,,,failed\n";
  EXPECT_EQ(detail::study_figure(spec, empty, rows), "");
}

}  // namespace
}  // namespace dfmrac
