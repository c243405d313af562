// The robot-to-wall task (scenarios/robot-wall.yaml) in process, checked independently of the
// agents: the path is collision-free at a finer step than the ticks, the arm never leaves its
// aspect, every joint stays within its limits. And the pieces: the ik agent and the
// blackboard's aspect guard.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "agent_thread.hpp"
#include "contributions.hpp"
#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/ik.hpp"
#include "dmu/model/ik.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

Scenario robot_wall() {
  return load_scenario(fs::path(DMU_SCENARIOS_DIR) / "robot-wall.yaml");
}

// The rows of trajectory.csv: tick, then every DOF of every actor.
std::vector<std::vector<double>> read_trajectory(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::vector<double> values;
    std::getline(row, cell, ',');  // tick
    while (std::getline(row, cell, ',')) {
      if (cell.empty() || !(std::isdigit(static_cast<unsigned char>(cell[0])) || cell[0] == '-'))
        break;  // the contributors column
      values.push_back(std::stod(cell));
    }
    rows.push_back(values);
  }
  return rows;
}

TEST(RobotWall, TheToolReachesTheSpotInItsAspectWithoutCollision) {
  const Scenario s = robot_wall();
  const auto run = test::run_in_process(s, "robot-wall", ::testing::TempDir());
  const SessionResult& r = run.result;
  ASSERT_EQ(r.reason, StopReason::TargetReached);
  ASSERT_TRUE(r.visibility);
  EXPECT_TRUE(r.visibility->success());
  EXPECT_TRUE(r.visibility->reached);
  EXPECT_LE(r.visibility->reach_position_error, s.visibility->reach->tolerance);

  // Independently of the agents, on the recorded path.
  const auto rows = read_trajectory(run.results / "trajectory.csv");
  ASSERT_GT(rows.size(), 100u);
  const Actor& robot = s.model.actors[0];
  const AspectGuard& guard = s.aspect_guards.at(0);
  const int aspect = chain_aspect(robot, s.start[0], guard.dofs, guard.chain);
  ASSERT_NE(aspect, 0);
  const ActorCollision collision(s.model, 0);
  for (std::size_t t = 0; t < rows.size(); ++t) {
    ASSERT_EQ(rows[t].size(), robot.dofs.size());
    EXPECT_EQ(chain_aspect(robot, rows[t], guard.dofs, guard.chain), aspect) << "tick " << t;
    for (std::size_t d = 0; d < robot.dofs.size(); ++d)
      if (!robot.dofs[d].continuous) {
        EXPECT_GE(rows[t][d], robot.dofs[d].lower);
        EXPECT_LE(rows[t][d], robot.dofs[d].upper);
      }
    // Four sub-steps between ticks.
    if (t + 1 == rows.size()) continue;
    for (int k = 0; k < 4; ++k) {
      std::vector<double> q(robot.dofs.size());
      for (std::size_t d = 0; d < q.size(); ++d)
        q[d] = rows[t][d] + (rows[t + 1][d] - rows[t][d]) * k / 4.0;
      EXPECT_FALSE(collision.evaluate(Configuration{q}).colliding()) << "tick " << t << "+" << k;
    }
  }
}

// The ik agent: quiet at the goal, waits while the goal is out of reach, and otherwise sends
// a direction that reduces the error.
TEST(IkAgent, ActsOnlyWithinReachAndUntilTheGoal) {
  Scenario s = robot_wall();
  const auto d = describe(s, "s");
  std::size_t arm = 0;
  while (d.agents[arm].kind != "ik") ++arm;
  auto agent = make_agent(d, arm);
  StateData st{"s", 0, s.start, {0}, s.delta_pos, s.delta_or, true, {}};
  Contribution far;
  agent->compute(st, far);  // the cart at its start, 2.6 m from the wall
  EXPECT_EQ(test::diagnostic(far, diagnostic_keys::out_of_reach), 1.0);
  EXPECT_TRUE(far.deltas.empty());
  // At the wall, in front of the spot.
  const Actor& robot = s.model.actors[0];
  st.q[0][*robot.dof_index("y")] = 1.2;
  st.q[0][*robot.dof_index("x")] = 0.0;
  st.q[0][*robot.dof_index("theta")] = 0.0;
  Contribution near;
  agent->compute(st, near);
  ASSERT_EQ(near.deltas.size(), 6u);
  // Applying its normalised steps converges (the blackboard's Δor normalisation).
  for (int tick = 0; tick < 2000; ++tick) {
    Contribution c;
    agent->compute(st, c);
    if (c.deltas.empty()) break;
    double n = 0;
    for (const auto& [name, v] : c.deltas) n += v * v;
    n = std::sqrt(n);
    for (const auto& [name, v] : c.deltas) st.q[0][*robot.dof_index(name)] += s.delta_or * v / n;
  }
  Contribution done;
  agent->compute(st, done);
  EXPECT_TRUE(done.deltas.empty());
  EXPECT_LE(test::diagnostic(done, diagnostic_keys::position_error), 0.006);
}

// Whatever the agents sum to, the blackboard keeps a guarded chain out of its singularities: an
// agent that pushes the elbow on and on leaves the arm at the border of its aspect.
TEST(AspectGuard, TheBlackboardHoldsTheChainAtItsAspectsBorder) {
  Scenario s = robot_wall();
  const Actor& robot = s.model.actors[0];
  AgentSpec push;
  push.id = "push";
  push.kind = "constant";
  push.actor = "robot";
  push.dofs = {"elbow"};
  Blackboard bb(s.model, s.start, {push},
                BlackboardParams{"s", s.delta_pos, s.delta_or, {}, s.aspect_guards});
  bb.set_alive(0, true);
  const std::size_t elbow = *robot.dof_index("elbow");
  ASSERT_LT(bb.configuration()[0][elbow], 0.0);
  std::size_t held = 0;
  for (int tick = 0; tick < 400; ++tick) {
    Contribution c{"push", "s", bb.tick(), "robot", {{"elbow", 1.0}}, {}, "", {}};
    const auto r = bb.submit(c);
    ASSERT_TRUE(r.accepted()) << r.detail;
    held += bb.step().aspect_held.size();
  }
  const AspectGuard& guard = s.aspect_guards.at(0);
  const int aspect = chain_aspect(robot, s.start[0], guard.dofs, guard.chain);
  EXPECT_LT(bb.configuration()[0][elbow], 0.0);
  EXPECT_EQ(chain_aspect(robot, bb.configuration()[0], guard.dofs, guard.chain), aspect);
  EXPECT_GT(held, 0u);
  // It went as far as it could: one more step leaves the aspect (the border of a singularity).
  auto next = bb.configuration()[0];
  next[elbow] += s.delta_or;
  EXPECT_NE(chain_aspect(robot, next, guard.dofs, guard.chain), aspect);
}

}  // namespace
}  // namespace dmu
