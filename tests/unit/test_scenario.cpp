// Scenario validation: each invalid field is rejected with its key named, one test per field
// family; overrides reach every key.
#include <gtest/gtest.h>

#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace dfmrac {
namespace {

// The error message for the VI.A scenario with these overrides (empty if accepted).
std::string error_for(const std::vector<std::string>& sets, const std::string& file = "vi_a_square.toml") {
  try {
    test::load(file, sets);
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << "message is not one line: " << m;
    return m;
  }
  return "";
}

void expect_rejected(const std::vector<std::string>& sets, const std::string& needle,
                     const std::string& file = "vi_a_square.toml") {
  const std::string m = error_for(sets, file);
  EXPECT_NE(m, "") << "accepted: " << sets.back();
  EXPECT_NE(m.find(needle), std::string::npos) << "message '" << m << "' does not name '" << needle << "'";
}

TEST(Scenario, ShippedFilesLoad) {
  for (const char* f : {"vi_a_square.toml", "vi_a_chirp.toml", "vi_a_noise.toml", "vi_b.toml", "vi_c.toml"})
    EXPECT_EQ(error_for({}, f), "") << f;
  const Problem p = test::load("vi_b.toml");
  EXPECT_NEAR(p.K1(0, 0), -1.5, 1e-12);
  EXPECT_NEAR(p.K1(0, 1), 3.0, 1e-12);
  EXPECT_NEAR(p.K2(0, 0), 0.0, 1e-12);
}

TEST(Scenario, PrintedVIBIsRejected) {
  try {
    load_scenario(test::scenario_path("vi_b_printed.toml"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not Hurwitz"), std::string::npos);
  }
}

TEST(Scenario, UnknownKeysAnywhere) {
  expect_rejected({"law.dfmrac.gama2=300"}, "law.dfmrac.gama2");
  expect_rejected({"plant.C=[[1.0]]"}, "plant.C");
  expect_rejected({"runn.step_s=0.001"}, "runn");
  expect_rejected({"uncertainty.signal.periodd_s=3.0"}, "uncertainty.signal.periodd_s");
  expect_rejected({"uncertainty.signal.freq_rad_s=3.0"}, "freq_rad_s");  // not a square-wave field
}

TEST(Scenario, PlantFamily) {
  expect_rejected({"plant.A=[[1.0, 2.0]]"}, "plant.A");
  expect_rejected({"plant.B=[[1.0], [2.0]]"}, "plant.B");
  expect_rejected({"plant.lambda=[-0.5]"}, "plant.lambda");
  expect_rejected({"plant.A=[[nan]]"}, "plant.A");
  expect_rejected({"plant.A=\"minus one\""}, "plant.A");
}

TEST(Scenario, StateAndInputNames) {
  const Problem p = test::load("vi_b.toml", {"plant.state_names=[\"theta\", \"omega\"]",
                                             "plant.state_units=[\"rad\", \"\"]", "plant.input_names=[\"torque\"]"});
  EXPECT_EQ(p.state_names, (std::vector<std::string>{"theta", "omega"}));
  EXPECT_EQ(p.state_units, (std::vector<std::string>{"rad", ""}));
  EXPECT_EQ(p.input_names, (std::vector<std::string>{"torque"}));
  EXPECT_TRUE(test::load("vi_b.toml").state_names.empty());
  expect_rejected({"plant.state_names=[\"theta\"]"}, "plant.state_names: 1 entries: need 2", "vi_b.toml");
  expect_rejected({"plant.input_names=[\"a\", \"b\"]"}, "plant.input_names: 2 entries: need 1", "vi_b.toml");
  expect_rejected({"plant.state_names=[\"theta\", \"\"]"}, "plant.state_names: an empty name", "vi_b.toml");
  expect_rejected({"plant.state_names=[\"theta\", \"a\\nb\"]"}, "control character", "vi_b.toml");
}

TEST(Scenario, NamesFollowKeptStatesAndIntegrators) {
  // The GTM: 8 states, keep 1-6, integrators on p, q, r (the 4th to 6th kept states).
  const Problem p = load_scenario(
      std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml",
      {"plant.state_names=[\"u\", \"v\", \"w\", \"p\", \"q\", \"r\", \"phi\", \"theta\"]",
       "plant.state_units=[\"ft/s\", \"ft/s\", \"ft/s\", \"rad/s\", \"rad/s\", \"rad/s\", \"rad\", \"rad\"]"});
  ASSERT_EQ(p.n(), 9);
  EXPECT_EQ(p.state_names, (std::vector<std::string>{"u", "v", "w", "p", "q", "r", "int p", "int q", "int r"}));
  EXPECT_EQ(p.state_units,
            (std::vector<std::string>{"ft/s", "ft/s", "ft/s", "rad/s", "rad/s", "rad/s", "rad", "rad", "rad"}));
}

TEST(Scenario, UncertaintyFamily) {
  expect_rejected({"uncertainty.basis=\"cubic\""}, "uncertainty.basis");
  expect_rejected({"uncertainty.weights=[[1.0, 2.0]]"}, "uncertainty.weights");
  expect_rejected({"uncertainty.states=[3]"}, "uncertainty.states");
  expect_rejected({"uncertainty.signal.kind=\"sawtooth\""}, "uncertainty.signal.kind");
  expect_rejected({"uncertainty.signal.period_s=-5.0"}, "uncertainty.signal.period_s");
}

TEST(Scenario, ReferenceFamily) {
  expect_rejected({"reference.Am=[[2.0]]"}, "reference.Am");
  expect_rejected({"reference.Bm=[[2.0, 1.0]]"}, "reference.Bm");
  expect_rejected({"reference.signals.kind=\"step\"", "reference.signals.time_s=inf"}, "reference.signals");
}

TEST(Scenario, NominalFamily) {
  expect_rejected({"nominal.K1=[[-1.0]]"}, "nominal");                           // K2 missing
  expect_rejected({"nominal.K1=[[-3.0]]", "nominal.K2=[[2.0]]"}, "nominal.K1");  // violates (12)
}

TEST(Scenario, LawFamily) {
  expect_rejected({"law.kind=\"lqr\""}, "law.kind");
  expect_rejected({"law.Q=[[-2.0]]"}, "law.Q");
  expect_rejected({"law.dfmrac.omega1=1.2"}, "law.dfmrac.omega1");
  expect_rejected({"law.dfmrac.omega1=-1.0"}, "law.dfmrac.omega1");
  expect_rejected({"law.dfmrac.gamma2=-200.0"}, "law.dfmrac.gamma2");
  expect_rejected({"law.dfmrac.tau_s=0.0105"}, "law.dfmrac.tau_s");
  expect_rejected({"law.dfmrac.tau_s=0.0"}, "law.dfmrac.tau_s");
  expect_rejected({"law.dfmrac.modification=\"x\""}, "law.dfmrac.modification");
  expect_rejected({"law.dfmrac.modification=\"k\""}, "law.dfmrac.window_s");
  expect_rejected({"law.dfmrac.modification=\"composite\""}, "law.dfmrac.filter_rad_s");
  expect_rejected({"law.dfmrac.modification=\"composite\"", "law.dfmrac.filter_rad_s=-1.0"}, "law.dfmrac.filter_rad_s");
  expect_rejected({"law.dfmrac.projection_radius=0.0"}, "law.dfmrac.projection_radius");
  expect_rejected({"law.dfmrac.projection_radius=nan"}, "law.dfmrac.projection_radius");
  expect_rejected({"law.dfmrac.kappa=-1.0"}, "law.dfmrac.kappa");
  expect_rejected({"law.kind=mrac", "law.mrac.gamma=0.0"}, "law.mrac.gamma");
  expect_rejected({"law.kind=mrac", "law.mrac.modification=\"alr\""}, "law.mrac.modification");
  // omega1 = I is Theorem 2 mode and allowed.
  EXPECT_EQ(error_for({"law.dfmrac.omega1=1.0"}), "");
}

TEST(Scenario, InputLawFamily) {
  expect_rejected({"law.input.phi=1.5"}, "law.input.phi", "vi_c.toml");
  expect_rejected({"law.input.gamma=-1.0"}, "law.input.gamma", "vi_c.toml");
  expect_rejected({"law.input.tau_s=0.0013"}, "law.input.tau_s", "vi_c.toml");
  expect_rejected({"law.input.enabled=1"}, "law.input.enabled", "vi_c.toml");
}

TEST(Scenario, RunFamily) {
  expect_rejected({"run.step_s=0.0"}, "run.step_s");
  expect_rejected({"run.duration_s=20.0005"}, "run.duration_s");
  expect_rejected({"run.record_every_s=0.0015"}, "run.record_every_s");
  expect_rejected({"run.divergence_limit=-1.0"}, "run.divergence_limit");
  // tau = 0.01 s is not a whole number of steps of 3e-3 s.
  expect_rejected({"run.step_s=0.003", "run.duration_s=19.2", "run.record_every_s=0.0"}, "law.dfmrac.tau_s");
}

TEST(Scenario, OverrideSyntax) {
  expect_rejected({"law.dfmrac.gamma2"}, "--set");
  expect_rejected({"=3"}, "--set");
  expect_rejected({"reference.signals[1].period_s=3.0"}, "not an array");
  const Problem p = test::load("vi_a_square.toml", {"law.dfmrac.gamma2=300", "law.kind=mrac"});
  EXPECT_EQ(p.law.kind, LawOptions::Kind::kMrac);
}

// Every index is 1-based, as in the files (issue 31): element k of a --set path is the k-th entry,
// an element of an element is a matrix entry, and 0 or an index past the end is refused by name.
TEST(Scenario, ElementPathsAreOneBasedAsInTheFiles) {
  const Problem base = test::load("vi_b.toml");
  const Problem p = test::load("vi_b.toml", {"uncertainty.weights[2][1]=1.5"});
  ASSERT_EQ(p.W0.rows(), 3);
  EXPECT_EQ(p.W0(1, 0), 1.5);  // row 2, column 1
  EXPECT_EQ(p.W0(0, 0), base.W0(0, 0));
  EXPECT_EQ(p.W0(2, 0), base.W0(2, 0));
  const Problem q = test::load("vi_b.toml", {"uncertainty.weights[3]=[2.5]"});
  EXPECT_EQ(q.W0(2, 0), 2.5);
  EXPECT_EQ(q.W0(1, 0), base.W0(1, 0));
  const std::string gtm = std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml";
  const Problem g0 = load_scenario(gtm, {});
  const Problem g = load_scenario(gtm, {"actuators.channels[3].delay_s=0.01"});
  ASSERT_EQ(g.actuators.size(), g0.actuators.size());
  for (std::size_t i = 0; i < g.actuators.size(); ++i)
    EXPECT_EQ(g.actuators[i].delay_s, i == 2 ? 0.01 : g0.actuators[i].delay_s) << "channel " << i + 1;
  expect_rejected({"uncertainty.weights[0][1]=1.5"}, "index '0' in 'weights[0][1]': need a whole number >= 1 (1-based",
                  "vi_b.toml");
  expect_rejected({"uncertainty.weights[4]=[1.0]"}, "index 4 outside 'weights' (size 3", "vi_b.toml");
  expect_rejected({"uncertainty.weights[1][2]=1.0"}, "index 2 outside 'weights[1]' (size 1", "vi_b.toml");
  expect_rejected({"uncertainty.weights[1]x=1.0"}, "bad index in 'weights[1]x'", "vi_b.toml");
  // Messages name elements the same way: the first reference signal is reference.signals[1].
  expect_rejected({"reference.signals={kind=\"table\", times_s=[0.0, 1.0, 0.5], values=[0.0, 1.0, 2.0]}"},
                  "reference.signals[1].times_s[3] = 0.5");
}

// Found by fuzzing and review (issue 6): sizes the nominal design and keep_states rely on, limits
// on run length and delays, CSV cells read whole, messages kept on one line.
TEST(Scenario, SizesAndLimitsCheckedBeforeUse) {
  const std::string gtm = std::string(DFMRAC_SOURCE_DIR) + "/studies/gtm/gtm_left_wingtip.toml";
  auto gtm_error = [&](const std::vector<std::string>& sets) {
    try {
      load_scenario(gtm, sets);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(gtm_error({"allocation.G=[[1.0,0.0,0.0],[0.0,1.0,0.0]]"}).find("allocation.G is 2 x 3"), std::string::npos);
  EXPECT_NE(gtm_error({"damage.A=[[1.0]]"}).find("damage.A, damage.B: need 8 x 8"), std::string::npos);
  EXPECT_NE(gtm_error({"damage.d0=[1.0, 2.0]"}).find("damage.d0: need 8 entries"), std::string::npos);
  expect_rejected({"law.dfmrac.tau_s=30.0"}, "need 0 < tau_s <= run.duration_s = 20");
  expect_rejected({"run.duration_s=1e13"}, "need at most 1e9");
  expect_rejected({"run.duration_s=2e4", "run.record_every_s=0.0"}, "1 GB");
  // A newline inside a TOML string reaches the message escaped, not as a line break.
  const std::string m = error_for({"uncertainty.signal.kind=\"saw\\ntooth\""});
  EXPECT_NE(m.find("saw\\ntooth"), std::string::npos) << m;
  try {
    detail::parse_matrix_csv("name,a\nr1,1.5x\n", "m.csv", "plant.A");
    ADD_FAILURE() << "1.5x accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'1.5x', need a finite number"), std::string::npos) << e.what();
  }
  const Eigen::MatrixXd M = detail::parse_matrix_csv("name,a,b\r\nr1, 1.5 ,-2\r\n", "m.csv", "plant.A");
  EXPECT_EQ(M(0, 0), 1.5);  // blanks around a number and CRLF line ends are fine
  EXPECT_EQ(M(0, 1), -2.0);
}

TEST(Scenario, SyntaxErrorsGiveTheLine) {
  try {
    parse_scenario("[plant]\nA = [[1.0]\n", "bad.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {
// A known feed-through in the range of B changes the matching gain: K2 = B^+ (Bm - Br), so that
// Bm = B K2 + Br (eq. 13 with VI.B's Br). In the paper's examples B^+ Br = 0, where K2 = B^+ Bm too.
TEST(Scenario, MatchingGainWithAFeedThroughInTheRangeOfB) {
  const Problem p = test::load("vi_a_square.toml", {"plant.Br=[[0.5]]"});
  EXPECT_NEAR(p.K2(0, 0), 1.5, 1e-14);  // (2 - 0.5) / 1
  EXPECT_NEAR((p.B * p.K2 + p.Br - p.Bm).norm(), 0.0, 1e-14);
  EXPECT_NEAR(p.K1(0, 0), -1.0, 1e-14);
}
}  // namespace
}  // namespace dfmrac

namespace dfmrac {
namespace {

// damage.severity scales the damage's increments: 0 is the nominal plant (the run is the run
// without damage, bit for bit), 0.5 the midpoint of (A, B, d0), above 10 refused.
TEST(Scenario, DamageSeverityScalesTheIncrements) {
  const std::string sc = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";
  const std::string damage = "damage={time_s=1.0, A=[[-3.0]], B=[[2.0]], d0=[0.4]}";
  const Problem half = load_scenario(sc, {damage, "damage.severity=0.5"});
  EXPECT_EQ(half.damage.A(0, 0), -2.0);
  EXPECT_EQ(half.damage.B(0, 0), 1.5);
  EXPECT_EQ(half.damage.d0(0), 0.2);
  const Problem full = load_scenario(sc, {damage});
  EXPECT_EQ(full.damage.A(0, 0), -3.0);
  const std::vector<std::string> short_run = {"run.duration_s=3.0"};
  std::vector<std::string> none = short_run, zero = short_run;
  zero.push_back(damage);
  zero.push_back("damage.severity=0.0");
  const SimulationResult a = simulate(load_scenario(sc, none)), b = simulate(load_scenario(sc, zero));
  ASSERT_EQ(a.x.rows(), b.x.rows());
  EXPECT_EQ(a.x, b.x);
  EXPECT_NE(simulate(load_scenario(sc, {damage, "run.duration_s=3.0"})).x, a.x);
  try {
    load_scenario(sc, {damage, "damage.severity=11"});
    ADD_FAILURE() << "severity 11 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("damage.severity = 11: need 0 <= severity <= 10"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dfmrac

// Issue 31: an LQR nominal with a closed-loop reference and no integrators has K2 = 0, so Bm = 0
// and the reference model would never move while r does: refused, with what to do.
TEST(Scenario, AClosedLoopReferenceThatCannotMoveIsRefused) {
  const std::string text = R"([plant]
A = [[0.0, 1.0], [-2.0, -0.5]]
B = [[0.0], [1.0]]
[nominal]
lqr = { Q = [1.0, 1.0], R = [1.0] }
[reference]
closed_loop = true
signals = { kind = "square", amplitude = 1.0, period_s = 4.0 }
[law]
kind = "dfmrac"
Q = [[1.0, 0.0], [0.0, 1.0]]
[law.dfmrac]
omega1 = 0.5
gamma2 = 10.0
tau_s = 0.01
)";
  try {
    (void)dfmrac::parse_scenario(text, "frozen.toml");
    ADD_FAILURE() << "accepted";
  } catch (const dfmrac::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x_m would never follow r"), std::string::npos) << e.what();
  }
  // With an integrator the same design moves (Br = [0; 0; -1]).
  std::string with_integrator = text;
  with_integrator.replace(with_integrator.find("B = [[0.0], [1.0]]"), 18, "B = [[0.0], [1.0]]\nintegrators = [1]");
  with_integrator.replace(with_integrator.find("Q = [1.0, 1.0]"), 14, "Q = [1.0, 1.0, 1.0]");
  with_integrator.replace(with_integrator.find("Q = [[1.0, 0.0], [0.0, 1.0]]"), 28, "Q = [1.0, 1.0, 1.0]");
  const dfmrac::Problem p = dfmrac::parse_scenario(with_integrator, "moving.toml");
  EXPECT_GT(p.Bm.cwiseAbs().maxCoeff(), 0.5);
}

// Issue 31: --set key=[] unsets a list of indices (it was refused as "need a non-empty array").
void expect_message(const std::string& path, const std::string& set, const std::string& needle) {
  try {
    (void)dfmrac::load_scenario(path, {set});
    ADD_FAILURE() << "accepted: " << set;
  } catch (const dfmrac::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Scenario, AnEmptyIndexListIsTheKeyLeftOut) {
  const std::string pitch = std::string(DFMRAC_SOURCE_DIR) + "/examples/pitch_lqr.toml";
  EXPECT_EQ(dfmrac::load_scenario(pitch).n(), 3);  // 2 states and an integrator
  // Without the integrator the plant has 2 states, so the 3-state LQR weight no longer fits.
  expect_message(pitch, "plant.integrators=[]", "nominal.lqr.Q: need 2 x 2");
  // uncertainty.states = [] is its default, every state: the 2-row weights no longer fit 3 states.
  expect_message(pitch, "uncertainty.states=[]", "uncertainty.weights is 2 x 1: need 3 x 1");
}
