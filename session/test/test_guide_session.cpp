// The guide agent in a real session (in-process bus, every agent of the scenario on a thread):
// the session asks it at a local minimum or before the others move, holds the tick until it
// answers, and ends honestly when it finds nothing.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "agent_thread.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> event_lines(const fs::path& results, std::string_view kind) {
  std::ifstream in(results / "events.log");
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);)
    if (line.find(std::string("\t") + std::string(kind) + "\t") != std::string::npos)
      out.push_back(line);
  return out;
}

Scenario minimum_planar_guide() {
  return load_scenario(fs::path(DMU_TEST_SCENARIOS) / "minimum-planar-guide.yaml");
}

TEST(GuideSession, AStalledSessionHandsOverToTheGuideAndReachesItsGoal) {
  const Scenario s = minimum_planar_guide();
  ASSERT_EQ(s.guide.when, GuideWhen::OnStall);
  const auto run = test::run_in_process(s, "guide-handover", fs::temp_directory_path());
  EXPECT_EQ(run.result.reason, StopReason::TargetReached) << result_text(run.result);
  EXPECT_TRUE(run.result.path.valid()) << path_text(run.result.path);
  EXPECT_EQ(exit_code(s, run.result), 0);
  // It stalled first (the local agents alone do not get out of the U), then the guide planned.
  EXPECT_EQ(event_lines(run.results, "guide-asked").size(), 1u);
  const auto answered = event_lines(run.results, "guide-answered");
  ASSERT_EQ(answered.size(), 1u);
  EXPECT_NE(answered[0].find("planned a path"), std::string::npos) << answered[0];
  EXPECT_GT(run.result.waypoints_reached, 0u);
  fs::remove_all(run.results);
}

TEST(GuideSession, AtStartPlansBeforeTheOthersMoveAndNeverStalls) {
  Scenario s = minimum_planar_guide();
  s.guide.when = GuideWhen::AtStart;
  const auto run = test::run_in_process(s, "guide-at-start", fs::temp_directory_path());
  EXPECT_EQ(run.result.reason, StopReason::TargetReached) << result_text(run.result);
  EXPECT_TRUE(run.result.path.valid()) << path_text(run.result.path);
  const auto asked = event_lines(run.results, "guide-asked");
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_EQ(asked[0].rfind("0\t", 0), 0u) << asked[0];  // at tick 0
  fs::remove_all(run.results);
}

TEST(GuideSession, AGoalNoPlannerReachesInItsBudgetIsNotReachedWithinItNeverUnreachable) {
  // The goal inside a closed box: no path exists, the planner runs out of its budget.
  std::string text = R"(
name: boxed-goal
delta_pos: 0.02
delta_or: 0.05
angle_unit: rad
stop: {max_ticks: 2000, stall_ticks: 50, stall_epsilon: 0.001}
environment:
  - {name: lid, box: {size: [1.0, 1.0, 0.1]}, pose: {xyz: [0, 2, 0.4]}}
  - {name: floor, box: {size: [1.0, 1.0, 0.1]}, pose: {xyz: [0, 2, -0.4]}}
  - {name: north, box: {size: [1.0, 0.1, 0.9]}, pose: {xyz: [0, 2.45, 0]}}
  - {name: south, box: {size: [1.0, 0.1, 0.9]}, pose: {xyz: [0, 1.55, 0]}}
  - {name: east, box: {size: [0.1, 1.0, 0.9]}, pose: {xyz: [0.45, 2, 0]}}
  - {name: west, box: {size: [0.1, 1.0, 0.9]}, pose: {xyz: [-0.45, 2, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -3, upper: 3}
      - {name: y, type: translational, lower: -3, upper: 4}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0}
    geometry:
      - {box: {size: [0.3, 0.2, 0.2]}}
targets:
  - {name: goal, position: [0, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.05}
guide: {budget: 0.5, planners: [RRTConnect]}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta], params: {target: goal}}
  - {id: repulsion, kind: repulsion, actor: mobile, dofs: [x, y, theta]}
)";
  const Scenario s = parse_scenario(text, "boxed-goal.yaml");
  const auto run = test::run_in_process(s, "guide-budget", fs::temp_directory_path());
  EXPECT_EQ(run.result.reason, StopReason::Stall);
  EXPECT_EQ(exit_code(s, run.result), 2);
  const std::string why = result_text(run.result);
  EXPECT_EQ(why.rfind("not reached within 0.5 s (planner RRTConnect)", 0), 0u) << why;
  EXPECT_EQ(why.find("unreachable"), std::string::npos) << why;
  fs::remove_all(run.results);
}

TEST(GuideSession, WithTheGuideOffALocalMinimumEndsTheSessionAsBefore) {
  const Scenario s = load_scenario(fs::path(DMU_TEST_SCENARIOS) / "minimum-planar.yaml");
  EXPECT_EQ(s.guide.when, GuideWhen::Off);
  for (const auto& a : s.agents) {
    EXPECT_NE(a.kind, "guide");
  }
  const auto run = test::run_in_process(s, "guide-off", fs::temp_directory_path());
  EXPECT_EQ(run.result.reason, StopReason::Stall);
  EXPECT_EQ(result_text(run.result), "local minimum: operator help needed");
  fs::remove_all(run.results);
}

}  // namespace
}  // namespace dmu
