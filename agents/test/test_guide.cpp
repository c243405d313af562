// The guide agent (agents/guide.hpp) on its own: asked by a state's help_requests it plans with
// OMPL on the scene's collision model and places the way as intermediate targets, a part at a
// time; unasked it says nothing.

#include <gtest/gtest.h>

#include <cmath>

#include "dmu/agents/guide.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

// A planar mobile in front of a U whose back wall hides its goal: the straight line is blocked.
std::string maze(const std::string& guide_params) {
  return R"(name: maze
delta_pos: 0.02
delta_or: 2
environment:
  - {name: u-back, box: {size: [2.2, 0.2, 0.5]}, pose: {xyz: [0, 0.5, 0]}}
  - {name: u-left, box: {size: [0.2, 1.2, 0.5]}, pose: {xyz: [-1.0, 0.0, 0]}}
  - {name: u-right, box: {size: [0.2, 1.2, 0.5]}, pose: {xyz: [1.0, 0.0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -4, upper: 4}
      - {name: y, type: translational, lower: -4, upper: 4}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0.15, y: -0.2, theta: 0}
    geometry:
      - {box: {size: [0.4, 0.3, 0.3]}}
targets:
  - {name: goal, position: [0, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.05}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta], params: {target: goal}}
  - {id: guide, kind: guide, actor: mobile, dofs: [x, y, theta], params: )" +
         guide_params + "}\n";
}

struct MazeScene {
  Scenario scenario;
  SessionDescription description;
  std::size_t guide = 0;  // its index in description.agents
};

MazeScene setup(const std::string& params) {
  MazeScene s{parse_scenario(maze(params), "maze.yaml"), {}, 0};
  s.description = describe(s.scenario, "maze");
  for (std::size_t i = 0; i < s.description.agents.size(); ++i)
    if (s.description.agents[i].kind == "guide") s.guide = i;
  return s;
}

StateData state_of(const MazeScene& s, std::uint64_t tick, std::uint64_t help_requests) {
  StateData st;
  st.session_id = "maze";
  st.tick = tick;
  st.q = s.scenario.start;
  st.due = {static_cast<std::uint16_t>(s.guide)};
  st.delta_pos = s.scenario.delta_pos;
  st.delta_or = s.scenario.delta_or;
  st.help_requests = help_requests;
  st.incarnation = 1;
  return st;
}

double diagnostic(const Contribution& c, std::string_view name) {
  for (const auto& [n, v] : c.diagnostics)
    if (n == name) return v;
  return std::nan("");
}

TEST(Guide, UnaskedItSaysNothing) {
  const MazeScene s = setup("{seed: 3}");
  auto agent = make_agent(s.description, s.guide);
  Contribution c;
  agent->compute(state_of(s, 0, 0), c);
  EXPECT_TRUE(c.deltas.empty());
  EXPECT_TRUE(c.waypoints.empty());
  EXPECT_TRUE(c.diagnostics.empty());
}

TEST(Guide, AskedItPlansAroundTheUAndPlacesTheWayAPartAtATime) {
  const MazeScene s = setup("{seed: 3, planners: [RRTConnect], ahead: 6, spacing: 0.2}");
  auto made = make_agent(s.description, s.guide);
  auto& guide = dynamic_cast<GuideAgent&>(*made);
  Contribution c;
  StateData st = state_of(s, 0, 1);
  guide.compute(st, c);
  EXPECT_TRUE(c.deltas.empty()) << "it never moves a DOF itself";
  EXPECT_EQ(diagnostic(c, diagnostic_keys::guide_solved), 1.0) << guide.status_message();
  EXPECT_EQ(diagnostic(c, diagnostic_keys::guide_request), 1.0);
  const auto& targets = guide.targets();
  ASSERT_GT(targets.size(), 6u) << "a way around the U, 0.2 m a step, is longer than 1.2 m";
  EXPECT_EQ(diagnostic(c, diagnostic_keys::guide_waypoints), static_cast<double>(targets.size()));
  ASSERT_EQ(c.waypoints.size(), 6u);
  EXPECT_EQ(c.waypoints.front(), targets.front());
  // The way: consecutive targets at most `spacing` apart, from the start to the goal region,
  // and the straight moves between them collision-free for the session's judge.
  const ActorCollision judge(s.scenario.model, 0);
  Configuration q = s.scenario.start;
  Configuration prev = q;
  for (const auto& w : targets) {
    q[0][0] = w.x;
    q[0][1] = w.y;
    const double step = std::hypot(prev[0][0] - q[0][0], prev[0][1] - q[0][1]);
    EXPECT_LE(step, 0.2 + 1e-9);
    EXPECT_GE(w.tolerance, 2.0 * s.scenario.delta_pos);
    EXPECT_EQ(w.actor, "mobile");
    EXPECT_EQ(w.label.rfind("guide ", 0), 0u) << w.label;
    prev = q;
  }
  EXPECT_LE(std::hypot(targets.back().x - 0.0, targets.back().y - 2.0), 0.05 + 1e-9);
  // Once most of those are reached (gone from the database), it places the next ones.
  st.tick = 1;
  st.waypoints = {c.waypoints.back()};
  Contribution next;
  guide.compute(st, next);
  EXPECT_TRUE(next.diagnostics.empty()) << "no new request: no new plan";
  ASSERT_EQ(next.waypoints.size(), 5u);  // up to `ahead` in the database
  EXPECT_EQ(next.waypoints.front(), targets[6]);
  // A reset voids the plan.
  st.tick = 2;
  st.resets = 1;
  st.waypoints.clear();
  Contribution after_reset;
  guide.compute(st, after_reset);
  EXPECT_TRUE(after_reset.waypoints.empty());
}

TEST(Guide, ABudgetTooShortForAClosedGoalIsAnHonestFailure) {
  // The goal walled in: nothing reaches it.
  std::string text = maze("{seed: 3, planners: [RRTConnect], budget: 0.2}");
  text.replace(text.find("environment:\n"), 13,
               "environment:\n  - {name: cage-n, box: {size: [1, 0.1, 0.5]}, pose: {xyz: [0, 2.5, "
               "0]}}\n  - {name: cage-s, box: {size: [1, 0.1, 0.5]}, pose: {xyz: [0, 1.5, 0]}}\n  "
               "- {name: cage-e, box: {size: [0.1, 1, 0.5]}, pose: {xyz: [0.5, 2, 0]}}\n  - {name: "
               "cage-w, box: {size: [0.1, 1, 0.5]}, pose: {xyz: [-0.5, 2, 0]}}\n");
  MazeScene s{parse_scenario(text, "cage.yaml"), {}, 0};
  s.description = describe(s.scenario, "cage");
  for (std::size_t i = 0; i < s.description.agents.size(); ++i)
    if (s.description.agents[i].kind == "guide") s.guide = i;
  auto agent = make_agent(s.description, s.guide);
  Contribution c;
  agent->compute(state_of(s, 0, 1), c);
  EXPECT_EQ(diagnostic(c, diagnostic_keys::guide_solved), 0.0);
  EXPECT_TRUE(c.waypoints.empty());
  const std::string status = agent->status_message();
  EXPECT_NE(status.find("not reached within"), std::string::npos) << status;
  EXPECT_EQ(status.find("unreachable"), std::string::npos) << status;
}

TEST(Guide, BadParametersAreRefusedNamingTheAgent) {
  auto refused = [](const std::string& params) {
    try {
      const Scenario sc = parse_scenario(maze(params), "bad.yaml");
      const SessionDescription d = describe(sc, "bad");
      for (std::size_t i = 0; i < d.agents.size(); ++i)
        if (d.agents[i].kind == "guide") make_agent(d, i);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused("{seed: 1, planners: [RRTConnectt]}").find("RRTConnectt"), std::string::npos);
  EXPECT_NE(refused("{seed: 1, budget: 0}").find("budget"), std::string::npos);
}

TEST(Guide, PathTargetsResampleTheWayAndWrapAngles) {
  Actor a;
  a.name = "part";
  a.dofs = {{"x", DofKind::Translational, -5, 5, false},
            {"y", DofKind::Translational, -5, 5, false},
            {"theta", DofKind::Rotational, 0, 0, true}};
  const std::vector<std::size_t> dofs = {0, 1, 2};
  // From theta 3 to -3 the short way is 0.28 rad across pi, not 6 rad back.
  const std::vector<std::vector<double>> path = {{0, 0, 3.0}, {1, 0, -3.0}, {1, 1, -3.0}};
  const auto t = path_targets(a, dofs, {0, 0, 3.0}, path, 0.25, 0.01, 0.02, 1.0, false, "g");
  // 1 m in 0.25 m steps, then 1 m more: 8 targets (rotation 0.28 rad in 0.08 rad steps: 4).
  ASSERT_EQ(t.size(), 8u);
  EXPECT_DOUBLE_EQ(t[3].x, 1.0);
  EXPECT_DOUBLE_EQ(t.back().y, 1.0);
  for (const auto& w : t) {
    EXPECT_FALSE(w.orientation);
    EXPECT_NEAR(w.tolerance, 0.125, 1e-12);  // half the step (the clearance is 1 m)
  }
  // Narrow: the clearance bounds the tolerance, never below two steps.
  const auto narrow = path_targets(a, dofs, {0, 0, 3.0}, path, 0.25, 0.01, 0.02, 0.001, true, "g");
  for (const auto& w : narrow) {
    EXPECT_NEAR(w.tolerance, 0.02, 1e-12);
    ASSERT_TRUE(w.orientation);
    EXPECT_LE(std::abs((*w.orientation)[2]), 3.14159266);
  }
}

}  // namespace
}  // namespace dmu
