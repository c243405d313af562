// The two tasks behind the Task interface, as the session loop uses them: judged once per
// tick (a sample per judgement), achieved only where their criterion holds, progress falling
// as they come closer, the verdict at the end and its summary lines.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "dmu/model/orientation.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/tasks/goal_reaching.hpp"
#include "dmu/tasks/target_visibility.hpp"

namespace dmu {
namespace {

// A box to drive to a target at (2, 0), a plate through the target when `walled`.
Scenario box_scenario(bool walled) {
  return parse_scenario(
      R"(name: box
delta_pos: 0.02
delta_or: 0.02
environment:
)" +
          std::string(
              walled ? "  - {name: wall, box: {size: [0.05, 2, 1]}, pose: {xyz: [2, 0, 0]}}\n"
                     : "  - {name: wall, box: {size: [0.05, 2, 1]}, pose: {xyz: [2, 3, 0]}}\n") +
          R"(actors:
  - name: box
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
    geometry:
      - {name: box-body, box: {size: [0.2, 0.2, 0.2]}}
targets:
  - {name: far, position: [2, 0]}
goal: {actor: box, target: far, tolerance: 0.03}
agents:
  - {id: pull, kind: attraction, actor: box, dofs: [x, y]}
)",
      "box.yaml");
}

Configuration at(double x, double y) {
  return Configuration{{x, y}};
}

TEST(GoalReaching, AchievedOnlyWithinTheToleranceAndClearOfTheScene) {
  for (const bool walled : {false, true}) {
    const Scenario s = box_scenario(walled);
    const ActorCollision collision(s.model, 0);
    std::unique_ptr<Task> task = std::make_unique<GoalReaching>(s.model, *s.goal, &collision);
    EXPECT_EQ(task->actor(), "box");
    TaskResult record;
    EXPECT_FALSE(task->judge(0, at(0, 0), record).achieved);
    EXPECT_FALSE(task->judge(1, at(1.9, 0), record).achieved);            // 10 cm short
    EXPECT_EQ(task->judge(2, at(1.98, 0.01), record).achieved, !walled);  // across the plate
    ASSERT_EQ(record.goal_samples.size(), 3u);
    EXPECT_EQ(record.goal_samples[1].tick, 1u);
    EXPECT_DOUBLE_EQ(record.goal_samples[1].x, 1.9);
    EXPECT_NEAR(record.goal_samples[1].distance, 0.1, 1e-12);
    ASSERT_TRUE(record.goal_samples[2].collision_length);
    EXPECT_EQ(*record.goal_samples[2].collision_length > 0.0, walled);
  }
}

TEST(GoalReaching, ProgressFallsAsTheActorComesCloser) {
  const Scenario s = box_scenario(false);
  GoalReaching task(s.model, *s.goal, nullptr);  // no collision: only the distance counts
  TaskResult record;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(-4.0, 4.0);
  for (int i = 0; i < 200; ++i) {
    const Configuration a = at(coordinate(rng), coordinate(rng));
    const Configuration b = at(coordinate(rng), coordinate(rng));
    const double da = goal_distance(s.model, a, *s.goal), db = goal_distance(s.model, b, *s.goal);
    const double pa = task.judge(0, a, record).progress, pb = task.judge(0, b, record).progress;
    EXPECT_EQ(da < db, pa < pb) << da << " " << db;
    EXPECT_TRUE(std::isfinite(pa));
  }
}

TEST(GoalReaching, TheVerdictAndItsSummaryLines) {
  const Scenario s = box_scenario(false);
  GoalReaching task(s.model, *s.goal, nullptr);
  TaskResult result;
  task.conclude(at(1.5, 0), result);
  ASSERT_TRUE(result.goal_distance);
  EXPECT_NEAR(*result.goal_distance, 0.5, 1e-12);
  EXPECT_FALSE(result.goal_orientation_error);  // the target has no orientation
  EXPECT_FALSE(result.visibility);
  std::ostringstream summary, progress;
  task.write_summary(summary, result);
  EXPECT_EQ(summary.str(), "goal_distance: 0.5\n");
  task.judge(3, at(1.5, 0), result);
  task.write_progress(progress);
  EXPECT_EQ(progress.str(), ", distance to target 0.5 m");
}

TEST(TargetVisibility, JudgesAsTheCheckAndRecordsTheAgentsConeRadius) {
  const Scenario s = builtin_scenario("trap-visibility");
  ASSERT_TRUE(s.visibility);
  const VisibilityCheck check(s.model, *s.visibility);
  std::unique_ptr<Task> task = std::make_unique<TargetVisibility>(s.model, *s.visibility);
  EXPECT_EQ(task->actor(), s.visibility->actor);
  TaskResult record;
  const TaskJudgement first = task->judge(0, s.start, record);
  const VisibilityVerdict v = check.evaluate(s.start);
  EXPECT_EQ(first.achieved, v.success());
  EXPECT_FALSE(first.achieved);  // the default scenario starts with the target hidden
  EXPECT_GT(first.progress, 0.0);
  ASSERT_EQ(record.view_samples.size(), 1u);
  EXPECT_EQ(record.view_samples[0].cone_length, v.cone_length);
  EXPECT_FALSE(record.view_samples[0].cone_radius);

  Contribution c;
  c.diagnostics = {{"gradient_norm", 3.0}, {std::string(diagnostic_keys::cone_radius), 0.042}};
  task->observe(c);
  c.diagnostics = {{"gradient_norm", 1.0}};  // another agent's: the radius stays
  task->observe(c);
  task->judge(1, s.start, record);
  ASSERT_TRUE(record.view_samples[1].cone_radius);
  EXPECT_EQ(*record.view_samples[1].cone_radius, 0.042);
  EXPECT_EQ(task->kept_report(), std::optional<double>(0.042));

  // A resumed session's task records what the journal kept.
  TargetVisibility resumed(s.model, *s.visibility);
  resumed.restore_kept_report(0.05);
  TaskResult again;
  resumed.judge(7, s.start, again);
  EXPECT_EQ(again.view_samples[0].cone_radius, std::optional<double>(0.05));
  EXPECT_EQ(again.view_samples[0].tick, 7u);
}

TEST(TargetVisibility, TheVerdictAndItsSummaryLines) {
  const Scenario s = builtin_scenario("trap-visibility");
  TargetVisibility task(s.model, *s.visibility);
  TaskResult result;
  task.conclude(s.start, result);
  ASSERT_TRUE(result.visibility);
  EXPECT_FALSE(result.goal_distance);
  std::ostringstream out;
  task.write_summary(out, result);
  const std::string text = out.str();
  EXPECT_EQ(text.rfind("visible: false\n", 0), 0u) << text;
  for (const char* key : {"segment_free: ", "cone_free: ", "in_view: ", "within_reach: ",
                          "gaze_angle_deg: ", "eye_distance: ", "cone_length: ", "blocked_by: ["})
    EXPECT_NE(text.find(key), std::string::npos) << key;
  EXPECT_EQ(text.find("reached: "), std::string::npos);  // no reach task
}

}  // namespace
}  // namespace dmu
