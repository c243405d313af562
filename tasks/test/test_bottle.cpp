// The oxygen bottle through the trap (scenarios/bottle-trap.yaml) in process, checked
// independently of the agents on the recorded path: neither the bottle nor the manikin collides
// at four sub-steps between ticks, every joint stays within its limits, and once the hands hold
// the bottle they stay on it to the end.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "agent_thread.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

// trajectory.csv as configurations (every actor's DOFs in order).
std::vector<Configuration> read_path(const fs::path& file, const SceneModel& model) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<Configuration> path;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::getline(row, cell, ',');  // tick
    Configuration q;
    for (const auto& actor : model.actors) {
      q.emplace_back();
      for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
        std::getline(row, cell, ',');
        q.back().push_back(std::stod(cell));
      }
    }
    path.push_back(std::move(q));
  }
  return path;
}

TEST(BottleTrap, TheBottleGoesThroughTheTrapInTheHandsWithoutCollision) {
  const Scenario s = load_scenario(fs::path(DMU_SCENARIOS_DIR) / "bottle-trap.yaml");
  EXPECT_GE(s.model.dof_count(), 23u);
  const auto run = test::run_in_process(s, "bottle", ::testing::TempDir());
  const SessionResult& r = run.result;
  ASSERT_EQ(r.reason, StopReason::TargetReached);
  ASSERT_TRUE(r.goal_distance);
  EXPECT_LE(*r.goal_distance, s.goal->tolerance);

  const auto path = read_path(run.results / "trajectory.csv", s.model);
  ASSERT_GT(path.size(), 100u);
  const std::size_t manikin = *s.model.actor_index("manikin");
  const std::size_t bottle = *s.model.actor_index("bottle");
  const ActorCollision manikin_collision(s.model, manikin), bottle_collision(s.model, bottle);
  const Actor& m = s.model.actors[manikin];
  const std::size_t left = *m.kinematics->link_index("left_palm");
  const std::size_t right = *m.kinematics->link_index("right_palm");
  const Eigen::Vector3d left_grasp(-0.115, 0, 0.45), right_grasp(0.115, 0, 0.45);
  bool holding = false;
  double worst_hold = 0.0;
  std::vector<Eigen::Isometry3d> frames;
  for (std::size_t t = 0; t < path.size(); ++t) {
    for (std::size_t a = 0; a < s.model.actors.size(); ++a)
      for (std::size_t d = 0; d < s.model.actors[a].dofs.size(); ++d) {
        const Dof& dof = s.model.actors[a].dofs[d];
        if (dof.continuous) continue;
        EXPECT_GE(path[t][a][d], dof.lower) << dof.name << " at tick " << t;
        EXPECT_LE(path[t][a][d], dof.upper) << dof.name << " at tick " << t;
      }
    // The hands on the bottle's neck.
    frame_poses(m, path[t][manikin], frames);
    const Eigen::Isometry3d b = root_pose(s.model.actors[bottle], path[t][bottle]);
    const double off = std::max((frames[left].translation() - b * left_grasp).norm(),
                                (frames[right].translation() - b * right_grasp).norm());
    if (!holding && off < 0.015) holding = true;
    if (holding) worst_hold = std::max(worst_hold, off);
    if (t + 1 == path.size()) continue;
    for (int k = 0; k < 4; ++k) {
      Configuration q = path[t];
      for (std::size_t a = 0; a < q.size(); ++a)
        for (std::size_t d = 0; d < q[a].size(); ++d)
          q[a][d] += (path[t + 1][a][d] - path[t][a][d]) * k / 4.0;
      EXPECT_FALSE(bottle_collision.evaluate(q).colliding()) << "bottle, tick " << t << "+" << k;
      EXPECT_FALSE(manikin_collision.evaluate(q).colliding()) << "manikin, tick " << t << "+" << k;
    }
  }
  EXPECT_TRUE(holding) << "the hands never reached the bottle";
  EXPECT_LT(worst_hold, 0.03) << "a hand left the bottle";
  // The bottle went down through the opening: below the floor at the end.
  EXPECT_LT(path.back()[bottle][*s.model.actors[bottle].dof_index("z")] - 0.5, 0.0);
}

// A grasp is a contact, not a collision: a body that may touch another (by name or by actor)
// is not counted against it, from either side; anything else still is.
TEST(MayTouch, AContactAllowedFromEitherSideIsNoCollision) {
  auto scene = [](const std::string& may_touch) {
    return parse_scenario(R"(name: touch
delta_pos: 0.01
delta_or: 1
actors:
  - name: part
    dofs: [{name: x, type: translational, lower: -5, upper: 5}]
    geometry:
      - {name: part-body, box: {size: [1, 1, 1]})" +
                              may_touch + R"(}
  - name: hand
    dofs: [{name: x, type: translational, lower: -5, upper: 5}]
    start: {x: 0.5}
    geometry:
      - {name: palm, box: {size: [0.6, 0.6, 0.6]}}
agents:
  - {id: none, kind: constant, actor: part, dofs: [x], params: {delta: {x: 0}}}
)",
                          "touch.yaml");
  };
  for (const std::string allowed : {", may_touch: [palm]", ", may_touch: [hand]"}) {
    const Scenario s = scene(allowed);
    EXPECT_FALSE(ActorCollision(s.model, 0).evaluate(s.start).colliding()) << allowed;
    EXPECT_FALSE(ActorCollision(s.model, 1).evaluate(s.start).colliding()) << allowed;
  }
  for (const std::string other : {"", ", may_touch: [elsewhere]"}) {
    const Scenario s = scene(other);
    EXPECT_TRUE(ActorCollision(s.model, 0).evaluate(s.start).colliding()) << other;
    EXPECT_TRUE(ActorCollision(s.model, 1).evaluate(s.start).colliding()) << other;
  }
}

}  // namespace
}  // namespace dmu
