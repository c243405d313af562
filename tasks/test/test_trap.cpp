// The paper's visibility check under an aircraft trap (§IV), end to end in process: the
// session loop and the four agents (attraction, repulsion, head "Cone", visibility "Visual") on
// threads over the in-process bus, from several start poses and trap sizes; a closed trap ends
// as a reported local minimum, never as a success.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "agent_thread.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/report/report.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

struct TrapRun {
  SessionResult result;
  fs::path results;
};

// Runs the scenario with every agent it names on a thread of its own.
TrapRun run(const Scenario& s, const std::string& name) {
  auto r = test::run_in_process(s, "trap-" + name, ::testing::TempDir());
  return {std::move(r.result), std::move(r.results)};
}

// The built-in one lives in scenarios/, its variants (tests/scenarios/generate-traps.sh) here.
Scenario trap(const std::string& file) {
  if (file == "trap-visibility.yaml") return load_scenario(fs::path(DMU_SCENARIOS_DIR) / file);
  return load_scenario(fs::path(DMU_TEST_SCENARIOS) / file);
}

// Success means all of it: visible, in view, near enough, nothing collides, every joint within
// its limits.
void expect_success(const Scenario& s, const TrapRun& r) {
  ASSERT_EQ(r.result.reason, StopReason::TargetReached) << s.name;
  ASSERT_TRUE(r.result.visibility);
  const auto& v = *r.result.visibility;
  EXPECT_TRUE(v.visible());
  EXPECT_TRUE(v.segment_free && v.cone_free && v.collision_free && v.in_view && v.within_reach);
  EXPECT_TRUE(v.blockers.empty());
  EXPECT_LE(v.gaze_angle, s.visibility->field_of_view);
  EXPECT_LE(v.eye_distance, *s.visibility->max_distance);
  // The verdict is checked again here, independently of the session's own.
  const VisibilityCheck check(s.model, *s.visibility);
  EXPECT_TRUE(check.evaluate(r.result.final_configuration).visible());
  const Actor& manikin = s.model.actors[0];
  for (std::size_t d = 0; d < manikin.dofs.size(); ++d) {
    const auto& dof = manikin.dofs[d];
    if (dof.continuous) continue;
    EXPECT_GE(r.result.final_configuration[0][d], dof.lower) << dof.name;
    EXPECT_LE(r.result.final_configuration[0][d], dof.upper) << dof.name;
  }
  EXPECT_TRUE(fs::exists(r.results / "report.html"));
  EXPECT_TRUE(fs::exists(r.results / "report.json"));
  EXPECT_TRUE(fs::exists(r.results / "view.csv"));
}

class FromStart : public ::testing::TestWithParam<std::pair<double, double>> {};

// From behind the far edge of the floor panel (the view blocked at first), from the aft, the
// front and both sides.
TEST_P(FromStart, TheManikinGetsToAViewOfTheTarget) {
  Scenario s = trap("trap-visibility.yaml");
  const auto [x, y] = GetParam();
  const Actor& a = s.model.actors[0];
  s.start[0][*a.dof_index("x")] = x;
  s.start[0][*a.dof_index("y")] = y;
  const VisibilityCheck check(s.model, *s.visibility);
  EXPECT_FALSE(check.evaluate(s.start).visible()) << "a start that already sees proves nothing";
  const TrapRun r = run(s, "start");
  expect_success(s, r);
  EXPECT_GT(r.result.ticks, 10u);
}

INSTANTIATE_TEST_SUITE_P(Trap, FromStart,
                         ::testing::Values(std::pair{-1.2, -0.9}, std::pair{1.2, -0.8},
                                           std::pair{1.2, 2.0}, std::pair{0.3, 2.0},
                                           std::pair{-1.4, 0.9}, std::pair{1.4, 0.9}));

TEST(Trap, SmallAndLargeTrapsAreSeenThrough) {
  for (const char* file : {"trap-small.yaml", "trap-large.yaml"}) {
    const Scenario s = trap(file);
    expect_success(s, run(s, s.name));
  }
}

// The lid over the opening: the agents stall, the run says so and names the lid.
TEST(Trap, AClosedTrapIsALocalMinimumThatNamesTheLid) {
  const Scenario s = trap("trap-closed.yaml");
  const TrapRun r = run(s, "closed");
  EXPECT_EQ(r.result.reason, StopReason::Stall);
  EXPECT_EQ(exit_code(s, r.result), 2);
  ASSERT_TRUE(r.result.visibility);
  EXPECT_FALSE(r.result.visibility->visible());
  EXPECT_FALSE(r.result.visibility->segment_free);
  EXPECT_EQ(r.result.visibility->blockers, std::vector<std::string>{"lid"});
  std::ifstream json(r.results / "report.json");
  std::stringstream text;
  text << json.rdbuf();
  EXPECT_NE(text.str().find("\"lid\""), std::string::npos);
}

// Random variants with a small cube just over the element (tests/scenarios/generate-traps.sh:
// 2-20 mm, 1-10 mm above it): never a success, and the verdict names the cube. Without the
// cube the same variant succeeds, so the cube is what hides the element.
TEST(Trap, ASmallOccluderJustOverTheTargetHidesIt) {
  int variants = 0;
  for (int k = 0;; ++k) {
    const fs::path file =
        fs::path(DMU_TEST_SCENARIOS) / ("trap-occluded-" + std::to_string(k) + ".yaml");
    if (!fs::exists(file)) break;
    ++variants;
    const Scenario s = load_scenario(file);
    const TrapRun r = run(s, s.name);
    EXPECT_NE(r.result.reason, StopReason::TargetReached) << s.name;
    EXPECT_NE(exit_code(s, r.result), 0) << s.name;
    ASSERT_TRUE(r.result.visibility) << s.name;
    const auto& v = *r.result.visibility;
    EXPECT_FALSE(v.visible()) << s.name;
    EXPECT_FALSE(v.cone_free) << s.name;
    EXPECT_NE(std::find(v.blockers.begin(), v.blockers.end(), "occluder"), v.blockers.end())
        << s.name;
    Scenario open = s;
    std::erase_if(open.model.bodies, [](const Body& b) { return b.name == "occluder"; });
    ASSERT_EQ(open.model.bodies.size() + 1, s.model.bodies.size());
    expect_success(open, run(open, s.name + "-open"));
  }
  EXPECT_GE(variants, 4);
}

// An intermediate target (the paper's operator help) is passed before the target.
TEST(Trap, TheAttractionPassesItsIntermediateTargetFirst) {
  const Scenario s = trap("trap-far-side-via.yaml");
  const TrapRun r = run(s, "via");
  expect_success(s, r);
  const Target& via = s.model.targets[*s.model.target_index("via-0")];
  std::ifstream csv(r.results / "trajectory.csv");
  std::string line;
  std::getline(csv, line);  // header: tick,manikin.x,manikin.y,...
  double closest = 1e9;
  while (std::getline(csv, line)) {
    std::stringstream row(line);
    std::string tick, x, y;
    std::getline(row, tick, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    closest = std::min(closest, std::hypot(std::stod(x) - via.x, std::stod(y) - via.y));
  }
  EXPECT_LE(closest, 0.05);
}

// The built-in default is this scenario, with its URDF compiled in.
TEST(Trap, IsTheBuiltInDefault) {
  const Scenario builtin = builtin_scenario();
  const Scenario file = trap("trap-visibility.yaml");
  EXPECT_EQ(builtin.name, "trap-visibility");
  EXPECT_EQ(builtin.model.bodies.size(), file.model.bodies.size());
  EXPECT_EQ(builtin.model.dof_count(), file.model.dof_count());
  EXPECT_EQ(builtin.start, file.start);
  EXPECT_THROW(builtin_scenario("no-such"), ScenarioError);
}

}  // namespace
}  // namespace dmu
