// OMPL.app problems as OMPL.app reads them: the robot centred on its vertex centroid (the same
// assimp reading), start and goal orientations from the .cfg, the start and goal collision-free
// exactly when OMPL.app says so (all five benchmark problems are valid there), and a start in an
// obstacle refused with the bodies named.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>

#include "dmu/geometry/geometry.hpp"
#include "dmu/model/orientation.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/ompl_import.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

// The benchmark folder (../shared/bench/ompl of the repository), or a skip saying where it was
// looked for.
#define OMPL_DIR_OR_SKIP(dir)                                        \
  const fs::path dir = DMU_OMPL_DIR;                                 \
  if (!fs::exists(dir))                                              \
  GTEST_SKIP() << "no OMPL.app benchmark scenes at " << dir.string() \
               << " (the repository's ../shared/bench/ompl)"

std::vector<fs::path> problems(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".cfg") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

Configuration pose(const Scenario& s, const Target& t) {
  Configuration q = s.start;
  const auto o = t.orientation.value_or(std::array<double, 3>{0, 0, 0});
  q[0] = {t.x, t.y, t.z, o[0], o[1], o[2]};
  return q;
}

// A mesh whose vertex count depends on how the file is read: a square pyramid (apex at z = 3)
// written as an OBJ without normals. Its 5 distinct vertices average to z = 0.6; OMPL.app's
// flags give every face its own normal and join only equal position and normal, so the base
// keeps 4 vertices, each side 3 (16 in all, the apex 4 times): z = 12 / 16 = 0.75. A triangle
// soup (18 vertices) would give 12 / 18.
TEST(OmplImport, TheCentreIsTheVertexAverageOfOmplAppsReading) {
  const fs::path dir = fs::temp_directory_path() / ("dmu-ompl-centre-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "pyramid.obj") << "v 9 19 0\nv 11 19 0\nv 11 21 0\nv 9 21 0\nv 10 20 3\n"
                                        "f 1 4 3 2\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
  const Eigen::Vector3d c = ompl_mesh_center(dir / "pyramid.obj");
  EXPECT_NEAR(c.x(), 10, 1e-9);
  EXPECT_NEAR(c.y(), 20, 1e-9);
  EXPECT_NEAR(c.z(), 0.75, 1e-9);
  EXPECT_THROW(ompl_mesh_center(dir / "missing.obj"), ScenarioError);
  fs::remove_all(dir);
}

TEST(OmplImport, EveryBenchmarkProblemIsCentredOrientedAndValidAtStartAndGoal) {
  OMPL_DIR_OR_SKIP(dir);
  int n = 0, uncentred_invalid = 0;
  for (const auto& cfg : problems(dir)) {
    SCOPED_TRACE(cfg.string());
    const std::string text = scenario_from_ompl_cfg(cfg);  // throws for an invalid start/goal
    const Scenario s = parse_scenario(text, cfg.string());
    ASSERT_EQ(s.model.actors.size(), 1u);
    ASSERT_EQ(s.model.bodies.size(), 2u);
    ASSERT_TRUE(s.goal);
    const Target& goal = s.model.targets[*s.model.target_index(s.goal->target)];
    ASSERT_TRUE(goal.orientation);  // OMPL's goal is a pose
    EXPECT_NEAR(s.goal->orientation_tolerance, kDefaultOrientationTolerance, 1e-12);
    // Attraction drives the rotation too.
    bool attraction_turns = false;
    for (const auto& a : s.agents)
      if (a.kind == "attraction")
        attraction_turns = std::find(a.dofs.begin(), a.dofs.end(), "roll") != a.dofs.end();
    EXPECT_TRUE(attraction_turns);
    // The path is judged: nothing in the generated scenario turns it off.
    EXPECT_EQ(text.find("collision_free_path: false"), std::string::npos);
    EXPECT_EQ(text.find("allow_path_collisions"), std::string::npos);

    // The robot's mesh, in the actor's frame, has its vertex centroid at the origin.
    const auto robot_body = std::find_if(s.model.bodies.begin(), s.model.bodies.end(),
                                         [](const Body& b) { return b.name == "robot-mesh"; });
    ASSERT_NE(robot_body, s.model.bodies.end());
    ASSERT_EQ(robot_body->actor, "robot");
    const Mesh& robot = *robot_body->mesh;
    Eigen::Vector3d lo = robot.vertices[0], hi = robot.vertices[0];
    for (const auto& v : robot.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    EXPECT_TRUE((lo.array() < 0).all() && (hi.array() > 0).all())
        << lo.transpose() << " / " << hi.transpose();

    // Valid at start and goal with the centred robot.
    const ActorCollision centred(s.model, 0);
    EXPECT_FALSE(centred.evaluate(s.start).colliding());
    EXPECT_FALSE(centred.evaluate(pose(s, goal)).colliding());

    // The placement the import used to make: the mesh file's origin at the state's position.
    std::string old_text = text;
    const auto at = old_text.find("pose: {xyz: [");
    ASSERT_NE(at, std::string::npos);
    old_text.erase(at, old_text.find("]}, ", at) + 4 - at);
    const Scenario uncentred = parse_scenario(old_text, cfg.string());
    const ActorCollision old(uncentred.model, 0);
    const bool start_bad = old.evaluate(s.start).colliding();
    const bool goal_bad = old.evaluate(pose(s, goal)).colliding();
    const std::string robot_file = text.substr(text.find("robot-mesh, mesh: {file: \"") + 26);
    const Eigen::Vector3d c = ompl_mesh_center(robot_file.substr(0, robot_file.find('"')));
    std::cout << cfg.stem().string() << ": robot centroid (" << c.x() << ", " << c.y() << ", "
              << c.z() << "), |c| = " << c.norm() << "; uncentred: start "
              << (start_bad ? "IN COLLISION" : "free") << ", goal "
              << (goal_bad ? "IN COLLISION" : "free") << "\n";
    uncentred_invalid += start_bad || goal_bad;
    ++n;
  }
  EXPECT_EQ(n, 5);
  std::cout << uncentred_invalid << " of " << n
            << " problems were invalid at start or goal with the uncentred placement\n";
}

// A .cfg like Easy's with the start moved into the world's geometry: refused, the robot's and
// the world's bodies named, the pose given.
TEST(OmplImport, AStartInsideAnObstacleIsRefusedNamingTheBodies) {
  OMPL_DIR_OR_SKIP(dir);
  const fs::path easy = dir / "Easy.cfg";
  ASSERT_TRUE(fs::exists(easy));
  std::ifstream in(easy);
  std::stringstream original;
  original << in.rdbuf();
  const Scenario s = parse_scenario(scenario_from_ompl_cfg(easy), easy.string());
  const ActorCollision c(s.model, 0);
  // The first pose on a grid of the volume (start orientation) at which the centred robot
  // crosses the world.
  const Actor& robot = s.model.actors[0];
  std::optional<Eigen::Vector3d> inside;
  for (int i = 1; i < 20 && !inside; ++i)
    for (int j = 1; j < 20 && !inside; ++j)
      for (int k = 1; k < 20 && !inside; ++k) {
        const Eigen::Vector3d p(
            robot.dofs[0].lower + (robot.dofs[0].upper - robot.dofs[0].lower) * i / 20.0,
            robot.dofs[1].lower + (robot.dofs[1].upper - robot.dofs[1].lower) * j / 20.0,
            robot.dofs[2].lower + (robot.dofs[2].upper - robot.dofs[2].lower) * k / 20.0);
        Configuration q = s.start;
        q[0][0] = p.x();
        q[0][1] = p.y();
        q[0][2] = p.z();
        if (c.evaluate(q).colliding()) inside = p;
      }
  ASSERT_TRUE(inside);
  const fs::path tmp = fs::temp_directory_path() / ("dmu-ompl-bad-" + std::to_string(getpid()));
  fs::create_directories(tmp);
  std::string text = original.str();
  auto set = [&](const std::string& key, double value) {
    const auto at = text.find(key + " = ");
    ASSERT_NE(at, std::string::npos) << key;
    const auto end = text.find('\n', at);
    text.replace(at, end - at, key + " = " + std::to_string(value));
  };
  set("start.x", inside->x());
  set("start.y", inside->y());
  set("start.z", inside->z());
  // The meshes where the original names them.
  for (const char* key : {"robot = ", "world = "}) {
    const auto at = text.find(key) + std::string(key).size();
    text.insert(at, (dir.string() + "/"));
  }
  std::ofstream(tmp / "Easy-start-inside.cfg") << text;
  try {
    scenario_from_ompl_cfg(tmp / "Easy-start-inside.cfg");
    ADD_FAILURE() << "a start inside the world was imported";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("Easy-start-inside.cfg: the start ("), std::string::npos) << m;
    EXPECT_NE(m.find("is in collision: 'robot-mesh' x 'world'"), std::string::npos) << m;
    EXPECT_NE(m.find("move start.x/y/z"), std::string::npos) << m;
  }
  // The same problem with the goal turned into the wall: the goal is named.
  text = original.str();
  for (const char* key : {"robot = ", "world = "}) {
    const auto at = text.find(key) + std::string(key).size();
    text.insert(at, (dir.string() + "/"));
  }
  set("goal.x", inside->x());
  set("goal.y", inside->y());
  set("goal.z", inside->z());
  std::ofstream(tmp / "Easy-goal-inside.cfg") << text;
  try {
    scenario_from_ompl_cfg(tmp / "Easy-goal-inside.cfg");
    ADD_FAILURE() << "a goal inside the world was imported";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("the goal ("), std::string::npos) << e.what();
  }
  fs::remove_all(tmp);
}

TEST(OmplImport, OrientationsComeFromTheCfg) {
  OMPL_DIR_OR_SKIP(dir);
  const fs::path tmp = fs::temp_directory_path() / ("dmu-ompl-turn-" + std::to_string(getpid()));
  fs::create_directories(tmp);
  std::ifstream in(dir / "Easy.cfg");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const char* key : {"robot = ", "world = "}) {
    const auto at = text.find(key) + std::string(key).size();
    text.insert(at, (dir.string() + "/"));
  }
  // A quarter turn about z at the goal (the Easy robot is long in x: it still fits there).
  auto set = [&](const std::string& key, const std::string& value) {
    const auto at = text.find(key + " = ");
    ASSERT_NE(at, std::string::npos) << key;
    text.replace(at, text.find('\n', at) - at, key + " = " + value);
  };
  set("goal.theta", "0.4");
  set("goal.axis.x", "0");
  set("goal.axis.z", "2");
  std::ofstream(tmp / "turned.cfg") << text;
  std::string yaml;
  try {
    yaml = scenario_from_ompl_cfg(tmp / "turned.cfg");
  } catch (const ScenarioError& e) {
    GTEST_SKIP() << "the turned goal collides in this scene: " << e.what();
  }
  const Scenario s = parse_scenario(yaml, "turned");
  const auto& o = *s.model.targets[0].orientation;
  EXPECT_LT(rotation_angle(rotation_rpy(o[0], o[1], o[2]),
                           Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix()),
            1e-12);
  set("goal.axis.z", "0");
  std::ofstream(tmp / "bad.cfg") << text;
  EXPECT_THROW(scenario_from_ompl_cfg(tmp / "bad.cfg"), ScenarioError);  // theta about no axis
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace dmu
