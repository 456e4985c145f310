// The worst-case weights (docs/theory.md section 6): the state-feedback adversaries follow their
// switching functions at every grid point, stay admissible, and never beat the rigorous bound;
// the bang-bang signal switches where it says; a study's searches report the worst they simulate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dfmrac/analysis.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/signals.hpp"
#include "dfmrac/simulator.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/workflows/study_detail.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

std::string feedback(const std::string& policy, double hold_s = 0.0) {
  return "uncertainty.signal={kind=\"feedback\", policy=\"" + policy +
         "\", amplitude=1.0, hold_s=" + std::to_string(hold_s) + "}";
}

// The switching function of signals.hpp from a recorded grid point (row k), computed here from
// the problem's matrices, independently of the kernel.
double switching_function(const Problem& p, const SimulationResult& r, Eigen::Index k) {
  const Eigen::VectorXd x = r.x.row(k).transpose(), e = x - r.xm.row(k).transpose();
  Eigen::VectorXd sigma(p.s());
  p.basis.eval(x, sigma);
  const Eigen::VectorXd what_vec = r.w_hat.row(k).transpose();  // a row of a column-major matrix
  const Eigen::Map<const Eigen::MatrixXd> what(what_vec.data(), p.s(), p.m());
  const Eigen::VectorXd pbe = p.lambda.asDiagonal() * (p.P * p.B).transpose() * e;
  const double drive = sigma.dot(p.W0 * pbe);
  const Eigen::VectorXd per_channel = (p.W0.array() * what.array()).colwise().sum().transpose();
  switch (p.w_signal.policy) {
    case Signal::Policy::kDriveError:
      return drive;
    case Signal::Policy::kOpposeEstimate:
      return -per_channel.sum();
    case Signal::Policy::kLyapunov:
      return drive - per_channel.cwiseQuotient(p.law.gamma2).sum();
  }
  return NAN;
}

struct Followed {
  long checked = 0, switches = 0, negative = 0, not_admissible = 0, wrong = 0, off_decision = 0;
};

// W(t) = W0 w(t) at every grid point: w = +-a, the sign of f at decision points (f = 0: held),
// unchanged between them.
Followed follow(const Problem& p) {
  const SimulationResult r = simulate_every_step(p);
  EXPECT_TRUE(r.completed()) << r.message;
  const long hold = std::max(1L, std::lround(p.w_signal.hold_s / p.run.step_s));
  const Eigen::Map<const Eigen::VectorXd> w0(p.W0.data(), p.W0.size());
  Followed out;
  double prev = p.w_signal.amplitude;  // +a before the first decision
  for (Eigen::Index k = 0; k < r.x.rows(); ++k) {
    const Eigen::VectorXd wt = r.w_true.row(k).transpose();
    const double w = wt.dot(w0) / w0.squaredNorm();
    if ((wt - w * w0).norm() > 1e-12 || std::fabs(std::fabs(w) - 1.0) > 1e-12) ++out.not_admissible;
    if (k % hold != 0) {
      if (w != prev) ++out.off_decision;
    } else {
      const double f = switching_function(p, r, k);
      const double scale = 1e-9 * (1.0 + r.x.row(k).norm() + r.w_hat.row(k).norm());
      if (std::fabs(f) > scale) {  // the sign is unambiguous in floating point
        ++out.checked;
        if (w != (f > 0.0 ? 1.0 : -1.0)) ++out.wrong;
      }
    }
    if (k > 0 && w != prev) ++out.switches;
    if (w < 0.0) ++out.negative;
    prev = w;
  }
  return out;
}

TEST(FeedbackAdversary, FollowsItsSwitchingFunctionAtEveryGridPoint) {
  for (const char* scenario : {"vi_a_square.toml", "vi_b.toml"})
    for (const char* policy : {"oppose_estimate", "lyapunov"}) {
      SCOPED_TRACE(std::string(scenario) + ", " + policy);
      const Problem p = test::load(scenario, {feedback(policy), "run.duration_s=5.0"});
      const Followed f = follow(p);
      EXPECT_EQ(f.not_admissible, 0);
      EXPECT_EQ(f.wrong, 0);
      EXPECT_EQ(f.off_decision, 0);
      EXPECT_GT(f.checked, p.steps() / 2);  // most points decide, so the check is not vacuous
      EXPECT_GT(f.switches, 10);            // these two chatter: the estimate follows W within steps
    }
}

// drive_error on VI.A (sigma = x, B'P = 0.5) has f = 0.5 W0 x e: from x(0) = e(0) = 1 its first
// decision is w = sgn(W0), and the W(t) = W0 w = +1 that follows pushes e along x, so f keeps
// that sign: w follows the sign of W0 (a policy stuck at +a, or a flipped sign, fails one case).
TEST(FeedbackAdversary, DriveErrorFollowsItsSwitchingFunctionForEitherSignOfW0) {
  for (const char* w0 : {"1.0", "-1.0"}) {
    SCOPED_TRACE(std::string("W0 = ") + w0);
    const Problem p = test::load("vi_a_square.toml", {feedback("drive_error"), "run.duration_s=5.0", "plant.x0=1.0",
                                                      std::string("uncertainty.weights=") + w0});
    const Followed f = follow(p);
    EXPECT_EQ(f.not_admissible, 0);
    EXPECT_EQ(f.wrong, 0);
    EXPECT_GT(f.checked, p.steps() / 2);
    if (p.W0(0, 0) > 0.0)
      EXPECT_LT(f.negative, f.checked / 10);
    else
      EXPECT_GT(f.negative, f.checked * 9 / 10);
  }
  const Problem p = test::load("vi_b.toml", {feedback("drive_error"), "run.duration_s=5.0"});
  const Followed f = follow(p);
  EXPECT_EQ(f.wrong, 0);
  EXPECT_GT(f.checked, p.steps() / 2);
}

TEST(FeedbackAdversary, DecidesOnlyEveryHoldAndThenFollowsTheSign) {
  const Problem p = test::load("vi_a_square.toml", {feedback("lyapunov", 0.05), "run.duration_s=5.0"});
  const Followed f = follow(p);
  EXPECT_EQ(f.off_decision, 0);
  EXPECT_EQ(f.wrong, 0);
  EXPECT_GT(f.checked, 50);
  EXPECT_GT(f.switches, 5);
}

// Theorem 1 covers any measurable |W(t)| <= w*, a state feedback included: its rigorous bound on
// limsup |e| holds against every adversary, at the paper's design and at a low and a high gain.
TEST(FeedbackAdversary, NeverBeatsTheRigorousBoundOnViA) {
  double largest = 0.0;  // the largest tail error over the bound: the strongest adversary is not weak
  for (const char* gamma2 : {"20.0", "200.0", "1000.0"})
    for (const char* policy : {"drive_error", "oppose_estimate", "lyapunov"})
      for (double hold : {0.0, 0.01, 0.1, 1.0}) {
        SCOPED_TRACE(std::string(policy) + ", gamma2 " + gamma2 + ", hold " + std::to_string(hold));
        const Problem p =
            test::load("vi_a_square.toml",
                       {feedback(policy, hold), std::string("law.dfmrac.gamma2=") + gamma2, "run.tail_start_s=10.0"});
        const BoundReport b = bound_report(p);
        ASSERT_TRUE(b.applicable) << b.reason;
        const SimulationResult r = simulate(p);
        ASSERT_TRUE(r.completed());
        EXPECT_LT(r.metrics.max_e_tail, b.rigorous_e_bound);
        largest = std::max(largest, r.metrics.max_e_tail / b.rigorous_e_bound);
      }
  EXPECT_GT(largest, 0.2);
}

// At the paper's design the error-driving feedback beats the 5 s square wave of Section VI.A.
TEST(FeedbackAdversary, DriveErrorIsWorseThanThePapersSquareWave) {
  const std::string tail = "run.tail_start_s=10.0";
  const double square = simulate(test::load("vi_a_square.toml", {tail})).metrics.max_e_tail;
  const double drive = simulate(test::load("vi_a_square.toml", {feedback("drive_error"), tail})).metrics.max_e_tail;
  EXPECT_GT(drive, 1.1 * square);  // 0.01941 against 0.01655
}

TEST(FeedbackAdversary, BadKeysAreNamed) {
  auto error_of = [](const std::vector<std::string>& sets) {
    try {
      test::load("vi_a_square.toml", sets);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of({"reference.signals={kind=\"feedback\"}"}).find("reference.signals[1].kind = \"feedback\""),
            std::string::npos);
  EXPECT_NE(error_of({feedback("drive_error", 0.0015)}).find("uncertainty.signal.hold_s = 0.0015"), std::string::npos);
  EXPECT_NE(error_of({feedback("drive_error", -1.0)}).find("uncertainty.signal.hold_s = -1"), std::string::npos);
  EXPECT_NE(error_of({feedback("greedy")})
                .find("uncertainty.signal.policy = \"greedy\": unknown policy (allowed: "
                      "drive_error, oppose_estimate, lyapunov)"),
            std::string::npos);
  EXPECT_NE(error_of({feedback("lyapunov"), "law.kind=\"mrac\""}).find("needs law.kind = \"dfmrac\""),
            std::string::npos);
}

TEST(BangBang, StartsPositiveAndFlipsAtEachTime) {
  Signal s;
  s.kind = Signal::Kind::kBangBang;
  s.amplitude = 2.0;
  s.switch_s = {1.0, 2.5, 2.5, 4.0};  // a repeated time flips twice: no change
  EXPECT_EQ(s(0.0), 2.0);
  EXPECT_EQ(s(0.999), 2.0);
  EXPECT_EQ(s(1.0), -2.0);
  EXPECT_EQ(s(2.49), -2.0);
  EXPECT_EQ(s(2.5), -2.0);
  EXPECT_EQ(s(3.9), -2.0);
  EXPECT_EQ(s(4.0), 2.0);
  EXPECT_EQ(s(100.0), 2.0);
  EXPECT_EQ(s.bound(), 2.0);
  s.switch_s = {1.0, 0.5};
  EXPECT_THROW(s.validate("w"), InputError);
}

std::string study_text(const std::string& worst) {
  return "[study]\nkind = \"simulation\"\nscenario = \"" + test::scenario_path("vi_a_square.toml") +
         "\"\nset = [\"run.tail_start_s=10.0\", \"run.record_every_s=0.0\"]\n"
         "outputs = [\"max_e_tail\", \"member_max_e_tail_1\", \"member_max_e_tail_2\", \"worst_max_e_tail\", "
         "\"bang_bang_max_e_tail\", \"adversary_max_e_tail\", \"rigorous_e_bound\", \"adversary_ratio_rigorous\"]\n"
         "weights = [{kind = \"square\", amplitude = 1.0, period_s = 5.0}, {kind = \"feedback\", policy = "
         "\"drive_error\"}]\n"
         "[[axis]]\nname = \"gamma2\"\nvalues = [200.0]\n" +
         worst;
}

// The bang-bang search's first start is the square wave of period 2T/(K+1); its result is at least
// that run's, the adversary column is the largest of all, and the member columns are the members'.
TEST(WorstCaseStudy, ReportsTheWorstOfTheFamilyAndTheSearches) {
  const StudySpec spec = parse_study(
      study_text("[worst_case]\nsegments = 0\nswitches = 3\nstarts = 2\nswitch_evaluations = 20\n"), "s.toml");
  const std::vector<std::string> row = evaluate_point(spec, spec.point(0));
  ASSERT_EQ(row.size(), 9u);
  EXPECT_EQ(row.back(), "completed");
  const std::string tail = "run.tail_start_s=10.0";
  const double square = simulate(test::load("vi_a_square.toml", {tail})).metrics.max_e_tail;
  const double drive = simulate(test::load("vi_a_square.toml", {feedback("drive_error"), tail})).metrics.max_e_tail;
  const double start0 =
      simulate(test::load("vi_a_square.toml", {tail, "uncertainty.signal={kind=\"square\", period_s=10.0}"}))
          .metrics.max_e_tail;
  EXPECT_DOUBLE_EQ(std::stod(row[1]), square);
  EXPECT_DOUBLE_EQ(std::stod(row[2]), drive);
  EXPECT_DOUBLE_EQ(std::stod(row[0]), std::max(square, drive));
  EXPECT_EQ(row[3], "");  // no piecewise search: an empty cell, not 0
  const double bang = std::stod(row[4]), adversary = std::stod(row[5]), bound = std::stod(row[6]);
  EXPECT_GE(bang, start0);
  EXPECT_DOUBLE_EQ(adversary, std::max({square, drive, bang}));
  EXPECT_DOUBLE_EQ(std::stod(row[7]), adversary / bound);
  EXPECT_LT(adversary, bound);
}

// Each search reports the largest objective it saw, not the optimiser's last or final point: on
// functions with a known maximum, over a budget too small to end on it, the result is the largest
// value the function returned, reaches the maximum where the budget allows, and is NaN (unknown)
// once any evaluation diverged.
TEST(WorstCaseSearch, ReportsTheLargestObjectiveItSaw) {
  std::vector<double> seen;
  // Piecewise: f = 5 - |v - 0.3|^2 over the values, the maximum 5 at v = 0.3 (amplitude and hold as given).
  const detail::SignalObjective bowl = [&](const Signal& s) {
    EXPECT_EQ(s.kind, Signal::Kind::kPiecewise);
    EXPECT_EQ(s.amplitude, 2.0);
    EXPECT_DOUBLE_EQ(s.hold_s, 10.0 / 3.0);
    double f = 5.0;
    for (double v : s.values) f -= (v - 0.3) * (v - 0.3);
    seen.push_back(f);
    return f;
  };
  for (int evaluations : {7, 11, 19, 200}) {
    seen.clear();
    const double got = detail::search_piecewise(bowl, 2.0, 10.0, 3, evaluations);
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(got, *std::max_element(seen.begin(), seen.end())) << evaluations << " evaluations";
    if (evaluations == 200) {
      EXPECT_NEAR(got, 5.0, 1e-6);
    }
  }
  // Bang-bang: f peaks when the first switch is at 4 s.
  const detail::SignalObjective peak = [&](const Signal& s) {
    EXPECT_EQ(s.kind, Signal::Kind::kBangBang);
    EXPECT_TRUE(std::is_sorted(s.switch_s.begin(), s.switch_s.end()));
    const double f = 1.0 / (1.0 + (s.switch_s[0] - 4.0) * (s.switch_s[0] - 4.0));
    seen.push_back(f);
    return f;
  };
  for (int per_start : {4, 9, 60}) {
    seen.clear();
    const double got = detail::search_bang_bang(peak, 1.0, 10.0, 2, 3, per_start);
    EXPECT_EQ(got, *std::max_element(seen.begin(), seen.end())) << per_start << " per start";
    if (per_start == 60) {
      EXPECT_NEAR(got, 1.0, 1e-6);
    }
  }
  // One diverged evaluation (NaN) makes the result unknown, wherever it came.
  int calls = 0;
  const detail::SignalObjective diverges_once = [&](const Signal&) { return ++calls == 3 ? NAN : 1.0; };
  EXPECT_TRUE(std::isnan(detail::search_piecewise(diverges_once, 1.0, 1.0, 2, 20)));
}

// The gradient search at the paper's design: its column is at least the greedy drive_error member's
// (its start) and climbs above it (a descent, or a gradient of the wrong sign, would not), the adversary is
// the largest of all, and a study outside the scalar row is refused at load, naming the key.
TEST(WorstCaseStudy, TheGradientSearchClimbsFromTheGreedyPolicy) {
  std::string text = study_text("[worst_case]\nsegments = 0\ngradient_segments = 2000\ngradient_evaluations = 30\n");
  text.replace(text.find("\"bang_bang_max_e_tail\""), 22, "\"gradient_max_e_tail\"");
  text.replace(text.find("values = [200.0]"), 16, "values = [200.0]\n[[axis]]\nname = \"tau_s\"\nvalues = [0.01]");
  const StudySpec spec = parse_study(text, "s.toml");
  const std::vector<std::string> row = evaluate_point(spec, spec.point(0));
  ASSERT_EQ(row.size(), 9u);
  EXPECT_EQ(row.back(), "completed");
  const double drive = std::stod(row[2]), gradient = std::stod(row[4]), adversary = std::stod(row[5]);
  EXPECT_GT(gradient, drive * 1.002) << "the ascent did not climb above its greedy start";
  EXPECT_EQ(adversary, std::max(std::stod(row[0]), gradient));
  EXPECT_LT(adversary, std::stod(row[6]));  // below the rigorous bound
  std::string outside = text;
  outside.replace(outside.find("set = ["), 7,
                  "set = [\"law.dfmrac.modification=\\\"sigma\\\"\", \"law.dfmrac.kappa=0.1\", ");
  try {
    parse_study(outside, "s.toml");
    ADD_FAILURE() << "a study outside the scalar row was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml: worst_case.gradient_segments: the gradient search runs on the "
                                         "scalar row only"),
              std::string::npos)
        << e.what();
  }
}

TEST(WorstCaseStudy, BadTablesAndOutputsAreNamed) {
  auto error_of = [](const std::string& text) {
    try {
      parse_study(text, "s.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(study_text("[worst_case]\nsegments = 0\n")).find("need at least one search"), std::string::npos);
  EXPECT_NE(error_of(study_text("[worst_case]\nswitches = 201\n")).find("worst_case.switches = 201"),
            std::string::npos);
  std::string three = study_text("");
  three.replace(three.find("\"member_max_e_tail_2\""), 21, "\"member_max_e_tail_3\"");
  EXPECT_NE(error_of(three).find("'member_max_e_tail_3': study.weights has 2 members (1..2)"), std::string::npos);
}

}  // namespace
}  // namespace dfmrac
