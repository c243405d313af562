// The head ("Cone") agent on the project's manikin: analytic cases and a closed loop through
// the real arbitration (normalisation to Δor, clamping to the joint limits).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "contributions.hpp"
#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/head.hpp"
#include "dmu/blackboard/blackboard.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/scenario/scenario.hpp"
#include "manikin.hpp"

namespace dmu {
namespace {

using test::delta;
using test::diagnostic;

constexpr double kDeg = std::numbers::pi / 180;

Scenario scene(const std::string& target, const std::string& start = "{}") {
  return parse_scenario("name: head\ndelta_pos: 0.01\ndelta_or: 1\nactors:\n" +
                            test::manikin_actor(start) + R"(targets:
  - {name: thing, position: )" +
                            target + R"(}
agents:
  - {id: cone, kind: head, actor: manikin, dofs: [head_flexion, head_rotation],
     params: {target: thing, comfort: {head_flexion: [0, 25], head_rotation: [-45, 45]}}}
)",
                        "head.yaml");
}

// Runs the head agent through the blackboard for `ticks` ticks; returns the last contribution.
Contribution run(const Scenario& s, int ticks, Configuration* final_q = nullptr) {
  const auto d = describe(s, "s");
  auto agent = make_agent(d, 0);
  Blackboard bb(s.model, s.start, s.agents, BlackboardParams{"s", s.delta_pos, s.delta_or, {}, {}});
  bb.set_alive(0, true);
  Contribution last;
  for (int k = 0; k < ticks; ++k) {
    StateData st{"s", bb.tick(), bb.configuration(), {0}, bb.delta_pos(), bb.delta_or(), true, {}};
    Contribution c{"cone", "s", bb.tick(), "manikin", {}, {}, "", {}};
    agent->compute(st, c);
    EXPECT_TRUE(bb.submit(c).accepted());
    bb.step();
    last = c;
  }
  if (final_q) *final_q = bb.configuration();
  return last;
}

TEST(HeadAgent, TargetStraightAheadNeedsNothing) {
  const auto s = scene("[0, 3, 1.64268]");
  const auto d = describe(s, "s");
  auto agent = make_agent(d, 0);
  StateData st{"s", 0, s.start, {0}, s.delta_pos, s.delta_or, true, {}};
  Contribution c;
  agent->compute(st, c);
  EXPECT_TRUE(c.deltas.empty());
  EXPECT_LT(diagnostic(c, diagnostic_keys::gaze_error), 1e-3);
}

TEST(HeadAgent, TurnsUpAndLeftTowardATargetUpAndLeft) {
  const auto s = scene("[-1.5, 3, 2.4]");
  const auto d = describe(s, "s");
  auto agent = make_agent(d, 0);
  StateData st{"s", 0, s.start, {0}, s.delta_pos, s.delta_or, true, {}};
  Contribution c;
  agent->compute(st, c);
  EXPECT_LT(delta(c, "head_flexion"), 0.0);   // extension: look up
  EXPECT_GT(delta(c, "head_rotation"), 0.0);  // about +z: turn to the left (-x)
}

TEST(HeadAgent, ConvergesOnAReachableTarget) {
  const auto s = scene("[1.2, 2.5, 0.9]");  // down and to the right
  Configuration q;
  const auto last = run(s, 200, &q);
  EXPECT_LT(diagnostic(last, diagnostic_keys::gaze_error), 1 * kDeg);
  const Actor& m = s.model.actors[0];
  EXPECT_GT(q[0][*m.dof_index("head_flexion")], 0.0);   // looking down
  EXPECT_LT(q[0][*m.dof_index("head_rotation")], 0.0);  // to the right
}

// Behind the manikin: the head turns to its axial limit and stays there; the agent does not
// push past it, and the remaining error is reported.
TEST(HeadAgent, TargetBehindALimitStopsAtTheLimit) {
  const auto s = scene("[-0.3, -3, 1.6]");
  Configuration q;
  const auto last = run(s, 300, &q);
  const Actor& m = s.model.actors[0];
  const double rotation = q[0][*m.dof_index("head_rotation")];
  EXPECT_EQ(rotation, m.dofs[*m.dof_index("head_rotation")].upper);  // 80° as the URDF keeps it
  EXPECT_EQ(delta(last, "head_rotation"), 0.0);
  EXPECT_GT(diagnostic(last, diagnostic_keys::gaze_error), 60 * kDeg);
}

TEST(HeadAgent, AtALimitTheBlockedJointGetsNothing) {
  auto s = scene("[-3, 0.5, 1.6]");
  const Actor& m = s.model.actors[0];
  const auto rotation = *m.dof_index("head_rotation");
  s.start[0][rotation] = m.dofs[rotation].upper;
  const auto d = describe(s, "s");
  auto agent = make_agent(d, 0);
  StateData st{"s", 0, s.start, {0}, s.delta_pos, s.delta_or, true, {}};
  Contribution c;
  agent->compute(st, c);
  EXPECT_EQ(delta(c, "head_rotation"), 0.0);
}

TEST(HeadAgent, NeedsAKinematicActorAndHeadJoints) {
  auto s = scene("[0, 3, 1.6]");
  auto d = describe(s, "s");
  d.agents[0].dofs = {"x"};
  EXPECT_THROW(make_agent(d, 0), AgentConfigError);
  d = describe(s, "s");
  d.agents[0].params = "{target: thing, eye: nose}";
  EXPECT_THROW(make_agent(d, 0), AgentConfigError);
}

}  // namespace
}  // namespace dmu
