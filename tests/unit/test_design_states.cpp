// plant.design_states (issue 14): the design model (LQR, reference model, law.Q, P) on some states,
// the simulated plant on all. Where the left-out states do not feed back into the designed ones,
// the designed states evolve exactly as on the reduced plant; where they do, the run differs, and
// no theorem is claimed for it.
#include <gtest/gtest.h>

#include <string>

#include "dfmrac/analysis.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac {
namespace {

// x1' = x2, x2' = -2 x1 - 0.5 x2 + u + W' [x1, x2], x3' = x1 - x3 + c x3-into-x1 (x3 left out of the
// design); an LQR with integral action on x1, DF-MRAC with a constant matched uncertainty.
std::string scenario(double coupling, const std::string& plant_edit) {
  return "[plant]\nA = [[0.0, 1.0, " + std::to_string(coupling) +
         "], [-2.0, -0.5, 0.0], [1.0, 0.0, -1.0]]\nB = [[0.0], [1.0], [0.0]]\nintegrators = [1]\n" + plant_edit +
         "\n[uncertainty]\nbasis = \"linear\"\nstates = [1, 2]\nweights = [[0.8], [-0.4]]\n"
         "[reference]\nclosed_loop = true\nsignals = [{kind = \"square\", amplitude = 1.0, period_s = 8.0}]\n"
         "[nominal]\nlqr = { Q = [10.0, 1.0, 5.0], R = [1.0] }\n"
         "[law]\nkind = \"dfmrac\"\nQ = [1.0, 1.0, 1.0]\n[law.dfmrac]\nomega1 = 0.5\ngamma2 = 5.0\ntau_s = 0.01\n"
         "[run]\nduration_s = 12.0\nstep_s = 1e-3\n";
}

TEST(DesignStates, UncoupledLeftOutStatesLeaveTheDesignedOnesAsOnTheReducedPlant) {
  const Problem reduced = parse_scenario(scenario(0.0, "keep_states = [1, 2]"), "reduced.toml");
  const Problem full = parse_scenario(scenario(0.0, "design_states = [1, 2]"), "full.toml");
  ASSERT_EQ(reduced.n(), 3);  // x1, x2, int x1
  ASSERT_EQ(full.n(), 4);     // x1, x2, x3, int x1
  EXPECT_EQ(full.design_states, (std::vector<int>{0, 1, 3}));
  // The design is the reduced plant's: the same gains on the designed states, P zero on x3.
  EXPECT_NEAR((full.K1.col(0) - reduced.K1.col(0)).norm() + (full.K1.col(3) - reduced.K1.col(2)).norm(), 0.0, 1e-12);
  EXPECT_EQ(full.K1(0, 2), 0.0);
  EXPECT_EQ(full.P.row(2).norm() + full.P.col(2).norm(), 0.0);
  EXPECT_NEAR(full.P(3, 3), reduced.P(2, 2), 1e-12);
  const SimulationResult a = simulate(reduced), b = simulate(full);
  ASSERT_TRUE(a.completed() && b.completed());
  const Eigen::Index rows = a.x.rows();
  ASSERT_EQ(b.x.rows(), rows);
  double gap = 0.0, scale = 0.0;
  for (auto [ia, ib] : {std::pair{0, 0}, std::pair{1, 1}, std::pair{2, 3}}) {
    gap = std::max(gap, (a.x.col(ia) - b.x.col(ib)).cwiseAbs().maxCoeff());
    scale = std::max(scale, a.x.col(ia).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(gap, 1e-12 * scale);
  EXPECT_LE((a.u - b.u).cwiseAbs().maxCoeff(), 1e-12 * a.u.cwiseAbs().maxCoeff());
  // x3 is simulated (x3' = x1 - x3), and its reference stays at 0.
  EXPECT_GT(b.x.col(2).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_EQ(b.xm.col(2).cwiseAbs().maxCoeff(), 0.0);
}

TEST(DesignStates, ACoupledLeftOutStateChangesTheRunAndNoTheoremIsClaimed) {
  const SimulationResult a = simulate(parse_scenario(scenario(0.0, "design_states = [1, 2]"), "a.toml"));
  const Problem coupled = parse_scenario(scenario(0.5, "design_states = [1, 2]"), "b.toml");
  const SimulationResult b = simulate(coupled);
  EXPECT_GT((a.x.col(0) - b.x.col(0)).cwiseAbs().maxCoeff(), 1e-3);
  const BoundReport br = bound_report(coupled);
  EXPECT_FALSE(br.applicable);
  EXPECT_NE(br.reason.find("plant.design_states"), std::string::npos) << br.reason;
}

TEST(DesignStates, NeedsTheDesignsOwnGainsAndReference) {
  auto message = [](const std::string& text) {
    try {
      parse_scenario(text, "s.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string t = scenario(0.0, "design_states = [1, 2]");
  EXPECT_NE(message(t.replace(t.find("lqr = { Q = [10.0, 1.0, 5.0], R = [1.0] }"), 41,
                              "lqr = { Q = [10.0, 1.0, 5.0], R = [1.0], states = [1, 2, 4] }"))
                .find("nominal.lqr.states: plant.design_states sets the LQR's states"),
            std::string::npos);
  t = scenario(0.0, "design_states = [1, 2, 4]");
  EXPECT_NE(message(t).find("plant.design_states"), std::string::npos) << message(t);
  t = scenario(0.0, "design_states = [1, 2]");
  EXPECT_NE(message(t.replace(t.find("Q = [1.0, 1.0, 1.0]"), 19, "Q = [1.0, 1.0, 1.0, 1.0]"))
                .find("law.Q (on plant.design_states"),
            std::string::npos);
}

}  // namespace
}  // namespace dfmrac
