// plan_path on small scenes parsed from scenario texts: a U whose straight way is blocked (SE2,
// and its x, y alone as a real vector space), a box through a window (SE3), a closed box, and
// the errors. Every solved path is checked the way the session judges the agents' motion:
// ActorCollision::sweep between consecutive states at the resolution.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dmu/model/scene_collision.hpp"
#include "dmu/planning/planner.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

// The U of tests/scenarios/minimum-planar.yaml: a 0.4 x 0.3 box at (0.15, -2) under a U open
// downwards, its goal (0, 2) behind the U's back wall.
const char* kMaze = R"(
name: maze
angle_unit: deg
delta_pos: 0.02
delta_or: 2
environment:
  - {name: u-back, box: {size: [2.2, 0.2, 0.5]}, pose: {xyz: [0, 0.5, 0]}}
  - {name: u-left, box: {size: [0.2, 1.2, 0.5]}, pose: {xyz: [-1.0, 0.0, 0]}}
  - {name: u-right, box: {size: [0.2, 1.2, 0.5]}, pose: {xyz: [1.0, 0.0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -2.5, upper: 2.5}
      - {name: y, type: translational, lower: -2.5, upper: 2.5}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0.15, y: -0.2, theta: 0}
    geometry:
      - {box: {size: [0.4, 0.3, 0.3]}}
targets:
  - {name: goal, position: [0, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta]}
)";

// The mobile shut in a box of four walls.
const char* kClosed = R"(
name: closed
delta_pos: 0.02
delta_or: 2
environment:
  - {name: north, box: {size: [2.2, 0.2, 0.5]}, pose: {xyz: [0, 1, 0]}}
  - {name: south, box: {size: [2.2, 0.2, 0.5]}, pose: {xyz: [0, -1, 0]}}
  - {name: west, box: {size: [0.2, 2.2, 0.5]}, pose: {xyz: [-1, 0, 0]}}
  - {name: east, box: {size: [0.2, 2.2, 0.5]}, pose: {xyz: [1, 0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -2.5, upper: 2.5}
      - {name: y, type: translational, lower: -2.5, upper: 2.5}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
    geometry:
      - {box: {size: [0.4, 0.3, 0.3]}}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta]}
)";

// A flat plate (0.6 x 0.1 x 0.3) below a floor with a 0.5 x 0.5 window off its axis: it must
// move sideways and turn (the window's diagonal, 0.71, or upright) to pass up through it.
const char* kWindow = R"(
name: window
delta_pos: 0.02
delta_or: 2
environment:
  - {name: floor-a, box: {size: [3, 1.3, 0.1]}, pose: {xyz: [0, 0.9, 0]}}
  - {name: floor-b, box: {size: [3, 1.3, 0.1]}, pose: {xyz: [0, -0.9, 0]}}
  - {name: floor-c, box: {size: [1.3, 0.5, 0.1]}, pose: {xyz: [0.9, 0, 0]}}
  - {name: floor-d, box: {size: [1.3, 0.5, 0.1]}, pose: {xyz: [-0.9, 0, 0]}}
actors:
  - name: plate
    dofs:
      - {name: x, type: translational, lower: -1.5, upper: 1.5}
      - {name: y, type: translational, lower: -1.5, upper: 1.5}
      - {name: z, type: translational, lower: -1, upper: 1}
      - {name: roll, type: rotational, continuous: true}
      - {name: pitch, type: rotational, continuous: true}
      - {name: yaw, type: rotational, continuous: true}
    start: {x: 0.8, y: 0.5, z: -0.6}
    geometry:
      - {box: {size: [0.6, 0.1, 0.3]}}
agents:
  - {id: attraction, kind: attraction, actor: plate, dofs: [x, y, z, roll, pitch, yaw]}
)";

// A wall 1 cm thin across the way, open at one end: a search whose motion checks are farther
// apart than the mobile is deep goes through it.
const char* kThinWall = R"(
name: thin-wall
delta_pos: 0.02
delta_or: 2
environment:
  - {name: thin, box: {size: [3.5, 0.01, 0.5]}, pose: {xyz: [-0.25, 0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -2.5, upper: 2.5}
      - {name: y, type: translational, lower: -2.5, upper: 2.5}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: -0.7, theta: 0}
    geometry:
      - {box: {size: [0.4, 0.3, 0.3]}}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta]}
)";

Scenario scene(const char* text) {
  return parse_scenario(text, "<test>");
}

std::vector<std::size_t> all_root(const Scenario& s) {
  return default_plan_dofs(s.model.actors[0]);
}

PlanOptions alone(const std::string& planner, std::uint32_t seed, double budget = 20.0) {
  PlanOptions o;
  o.planners = {planner};
  o.seed = seed;
  o.time_budget = budget;
  o.resolution = 0.005;
  return o;
}

// Every motion of the path swept at the resolution, as the session judges the agents' path.
void expect_motions_clear(const Scenario& s, const PlanResult& r, double resolution) {
  const ActorCollision collision(s.model, 0);
  ASSERT_GE(r.path.size(), 2u);
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    Configuration a = s.start, b = s.start;
    for (std::size_t k = 0; k < r.dofs.size(); ++k) {
      a[0][r.dofs[k]] = r.path[i][k];
      b[0][r.dofs[k]] = r.path[i + 1][k];
    }
    EXPECT_FALSE(collision.evaluate(a).colliding()) << "state " << i;
    EXPECT_FALSE(collision.sweep(a, b, resolution).colliding) << "motion " << i << " -> " << i + 1;
  }
}

TEST(PlanSpace, ChosenFromTheDofs) {
  const Scenario maze = scene(kMaze), window = scene(kWindow);
  EXPECT_EQ(plan_space(maze.model.actors[0], {0, 1, 2}), PlanSpaceKind::SE2);
  EXPECT_EQ(plan_space(maze.model.actors[0], {0, 1}), PlanSpaceKind::RealVector);
  EXPECT_EQ(plan_space(window.model.actors[0], all_root(window)), PlanSpaceKind::SE3);
  EXPECT_EQ(plan_space(window.model.actors[0], {0, 1, 5}), PlanSpaceKind::SE2);
  EXPECT_EQ(all_root(window).size(), 6u);
  EXPECT_THROW(plan_space(maze.model.actors[0], {0, 7}), PlanError);
}

TEST(PlanPath, SolvesTheMazeAndEveryMotionSweepsClear) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  // The maze is one: the straight motion to the goal collides.
  {
    const ActorCollision collision(s.model, 0);
    Configuration end = s.start;
    end[0] = *goal.state;
    ASSERT_TRUE(collision.sweep(s.start, end, 0.005).colliding);
  }
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConnect", 7));
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_EQ(r.space, PlanSpaceKind::SE2);
  EXPECT_EQ(r.planner, "RRTConnect");
  EXPECT_EQ(r.path.front(), s.start[0]);
  EXPECT_EQ(r.path.back(), *goal.state);
  expect_motions_clear(s, r, 0.005);
  EXPECT_GT(r.seconds, 0.0);
}

TEST(PlanPath, MotionsTheCoarseSearchPassedAreMendedAtTheResolution) {
  const Scenario s = scene(kThinWall);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 1.3, 0.0};
  PlanOptions o = alone("RRTConnect", 4);
  o.search_resolution = 1.5;  // the straight motion is checked at y = 0.3 and 1.3 only
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, o);
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_GT(r.repairs, 0u);
  expect_motions_clear(s, r, 0.005);
}

TEST(PlanPath, OnePlannerRepeatsItsPlanForASeed) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  PlanOptions o = alone("RRTConnect", 11);
  o.simplify = false;
  o.clearance = false;
  const PlanResult a = plan_path(s.model, 0, all_root(s), s.start, goal, o);
  const PlanResult b = plan_path(s.model, 0, all_root(s), s.start, goal, o);
  ASSERT_TRUE(a.solved && b.solved);
  EXPECT_EQ(a.raw_path, b.raw_path);
}

TEST(PlanPath, RealVectorOfXAndY) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0};
  const PlanResult r = plan_path(s.model, 0, {0, 1}, s.start, goal, alone("RRTConnect", 3));
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_EQ(r.space, PlanSpaceKind::RealVector);
  for (const auto& v : r.path) ASSERT_EQ(v.size(), 2u);
  expect_motions_clear(s, r, 0.005);
}

TEST(PlanPath, RegionGoalEndsInsideItFacingThePoint) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.point = Eigen::Vector3d(0.0, 2.0, 0.0);
  goal.radius = 0.5;
  goal.face = true;
  goal.face_tolerance = 0.2;
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConnect", 5));
  ASSERT_TRUE(r.solved) << r.message;
  const auto& end = r.path.back();
  EXPECT_LE(std::hypot(end[0] - 0.0, end[1] - 2.0), 0.5 + 1e-9);
  const double heading = std::atan2(2.0 - end[1], 0.0 - end[0]);
  EXPECT_LE(std::abs(wrap_angle(end[2] - heading)), 0.2 + 1e-9);
  expect_motions_clear(s, r, 0.005);
}

TEST(PlanPath, SE3PlateThroughTheWindow) {
  const Scenario s = scene(kWindow);
  PlanGoal goal;
  goal.state = std::vector<double>{-0.6, -0.5, 0.6, 0.0, 0.0, 0.0};
  {
    const ActorCollision collision(s.model, 0);
    Configuration end = s.start;
    end[0] = *goal.state;
    ASSERT_TRUE(collision.sweep(s.start, end, 0.005).colliding) << "the straight way is open";
  }
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConnect", 2));
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_EQ(r.space, PlanSpaceKind::SE3);
  expect_motions_clear(s, r, 0.005);
}

TEST(PlanPath, APortfolioTakesTheFirstSolution) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  PlanOptions o = alone("RRTConnect", 9);
  o.planners = {"RRTConnect", "KPIECE1", "PRM:bridge", "PRM:retract"};
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, o);
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_TRUE(r.planner == "RRTConnect" || r.planner == "KPIECE1" || r.planner == "PRM:bridge" ||
              r.planner == "PRM:retract")
      << r.planner;
  expect_motions_clear(s, r, 0.005);
}

// The retraction sampler alone (PRM draws its roadmap from it): the maze solved, the path valid.
TEST(PlanPath, PrmOnRetractedSamples) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, alone("PRM:retract", 6));
  ASSERT_TRUE(r.solved) << r.message;
  expect_motions_clear(s, r, 0.005);
}

// Property: the clearance push never ends nearer the obstacles than the planner's own path,
// and the figure it reports is the one measured independently.
TEST(PlanPath, ClearancePushKeepsAtLeastTheRawClearance) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  for (std::uint32_t seed : {21u, 22u, 23u}) {
    const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRT", seed));
    ASSERT_TRUE(r.solved) << r.message;
    EXPECT_GE(r.min_clearance, r.raw_min_clearance) << "seed " << seed;
    EXPECT_GT(r.min_clearance, 0.0);
    const double spacing = 0.005;
    EXPECT_NEAR(path_min_clearance(s.model, 0, r.dofs, s.start, r.path, spacing), r.min_clearance,
                0.02)
        << "seed " << seed;
    expect_motions_clear(s, r, 0.005);
  }
}

TEST(PlanPath, ABudgetTooShortEndsUnsolvedWithTheHonestMessage) {
  const Scenario s = scene(kClosed);
  PlanGoal goal;
  goal.state = std::vector<double>{2.0, 2.0, 0.0};
  PlanOptions o = alone("RRTConnect", 1, 0.3);
  int calls = 0;
  double last = 0.0;
  o.progress = [&](double seconds) {
    ++calls;
    EXPECT_GE(seconds, last);
    last = seconds;
  };
  const PlanResult r = plan_path(s.model, 0, all_root(s), s.start, goal, o);
  EXPECT_FALSE(r.solved);
  EXPECT_GE(calls, 1);  // about every 0.1 s of the 0.3 s
  EXPECT_GE(r.seconds, 0.3);
  EXPECT_NE(r.message.find("not reached within 0.3 s (planner RRTConnect)"), std::string::npos)
      << r.message;
  EXPECT_TRUE(r.path.empty());
}

TEST(PlanPath, UnknownPlannerListsTheKnownOnes) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  try {
    plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConect", 1));
    FAIL() << "no PlanError";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("RRTConect"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("RRTConnect"), std::string::npos) << e.what();
  }
  EXPECT_THROW(check_planners({"PRM:nope"}), PlanError);
  EXPECT_THROW(check_planners({"RRTConnect:rang=2"}), PlanError);
  EXPECT_NO_THROW(check_planners({"RRTConnect:range=2", "PRM:bridge:max_nearest_neighbors=5"}));
  EXPECT_NO_THROW(check_planners(default_planners()));
}

TEST(PlanPath, AStartThatCollidesNamesTheBodies) {
  Scenario s = scene(kMaze);
  s.start[0] = {1.0, 0.0, 0.0};  // across u-right
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0, 0.0};
  try {
    plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConnect", 1));
    FAIL() << "no PlanError";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("u-right"), std::string::npos) << e.what();
  }
}

TEST(PlanPath, BadInputIsRefused) {
  const Scenario s = scene(kMaze);
  PlanGoal goal;
  goal.state = std::vector<double>{0.0, 2.0};  // two values for three DOFs
  EXPECT_THROW(plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConnect", 1)),
               PlanError);
  goal.state = std::vector<double>{0.0, 9.0, 0.0};  // y beyond its limits
  EXPECT_THROW(plan_path(s.model, 0, all_root(s), s.start, goal, alone("RRTConnect", 1)),
               PlanError);
  EXPECT_THROW(plan_path(s.model, 0, {}, s.start, goal, alone("RRTConnect", 1)), PlanError);
  EXPECT_THROW(plan_path(s.model, 0, {0, 0, 1}, s.start, goal, alone("RRTConnect", 1)), PlanError);
  PlanGoal region;  // radius 0
  EXPECT_THROW(plan_path(s.model, 0, all_root(s), s.start, region, alone("RRTConnect", 1)),
               PlanError);
}

}  // namespace
}  // namespace dmu
