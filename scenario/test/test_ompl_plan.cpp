// A path OMPL plans for an OMPL.app problem, with a validity checker written here the way
// OMPL.app's is (FCL on the meshes as assimp reads them with OMPL.app's flags, the robot's
// triangles shifted by its vertex centroid), judged by the project's import: every state of
// the path is collision-free for the scenario --from-ompl makes, and the placement the import
// used to make (the mesh file's origin at the state) does not see the same problem.

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcl/narrowphase/collision.h>
#include <gtest/gtest.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <assimp/Importer.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "dmu/model/orientation.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/ompl_import.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;
namespace ob = ompl::base;
namespace og = ompl::geometric;

std::map<std::string, std::string> read_cfg(const fs::path& cfg) {
  std::map<std::string, std::string> v;
  std::ifstream in(cfg);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find('=');
    if (section != "problem" || eq == std::string::npos) continue;
    auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t\r"));
      s.erase(s.find_last_not_of(" \t\r") + 1);
      return s;
    };
    v[trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
  }
  return v;
}

// A mesh file as OMPL.app's RigidBodyGeometry reads it: assimp with its flags, node transforms
// applied (scene::extractTriangles, scene::extractVertices).
struct OmplMesh {
  std::vector<fcl::Vector3d> triangle_points;  // three per triangle
  Eigen::Vector3d vertex_average = Eigen::Vector3d::Zero();
};

void walk(const aiScene* scene, const aiNode* node, aiMatrix4x4 t, OmplMesh& out,
          std::size_t& vertices) {
  t *= node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[i]];
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = t * m->mVertices[v];
      out.vertex_average += Eigen::Vector3d(p.x, p.y, p.z);
      ++vertices;
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      if (m->mFaces[f].mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) {
        const aiVector3D p = t * m->mVertices[m->mFaces[f].mIndices[k]];
        out.triangle_points.emplace_back(p.x, p.y, p.z);
      }
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    walk(scene, node->mChildren[c], t, out, vertices);
}

OmplMesh read_as_ompl_app(const fs::path& file) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(file.string(), aiProcess_GenNormals | aiProcess_Triangulate |
                                           aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                                           aiProcess_OptimizeGraph);
  EXPECT_TRUE(scene) << file;
  OmplMesh out;
  if (!scene) return out;
  std::size_t vertices = 0;
  walk(scene, scene->mRootNode, aiMatrix4x4(), out, vertices);
  out.vertex_average /= static_cast<double>(vertices);
  return out;
}

std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> bvh(const std::vector<fcl::Vector3d>& points,
                                                 const Eigen::Vector3d& shift) {
  auto m = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> p;
  std::vector<fcl::Triangle> t;
  for (std::size_t i = 0; i < points.size(); ++i) p.push_back(points[i] - shift);
  for (std::size_t i = 0; i + 2 < points.size(); i += 3) t.emplace_back(i, i + 1, i + 2);
  m->beginModel();
  m->addSubModel(p, t);
  m->endModel();
  return m;
}

struct Plan {
  std::vector<Configuration> states;  // the robot's x y z roll pitch yaw along the path
  double seconds = 0.0;
};

// RRTConnect on the problem, validity as OMPL.app's FCL checker has it (the robot centred on
// its vertex centroid), the path interpolated to `states` states.
std::optional<Plan> plan(const fs::path& cfg, const Scenario& scenario, unsigned states) {
  const auto v = read_cfg(cfg);
  auto num = [&](const std::string& k, double fallback = 0.0) {
    return v.count(k) ? std::stod(v.at(k)) : fallback;
  };
  const OmplMesh robot = read_as_ompl_app(cfg.parent_path() / v.at("robot"));
  const OmplMesh world = read_as_ompl_app(cfg.parent_path() / v.at("world"));
  const auto robot_model = bvh(robot.triangle_points, robot.vertex_average);
  const auto world_model = bvh(world.triangle_points, Eigen::Vector3d::Zero());

  auto space = std::make_shared<ob::SE3StateSpace>();
  ob::RealVectorBounds bounds(3);
  for (int k = 0; k < 3; ++k) {
    const char* axis[3] = {"x", "y", "z"};
    bounds.setLow(k, num(std::string("volume.min.") + axis[k]));
    bounds.setHigh(k, num(std::string("volume.max.") + axis[k]));
  }
  space->setBounds(bounds);
  og::SimpleSetup setup(space);
  setup.setStateValidityChecker([&](const ob::State* s) {
    const auto* se3 = s->as<ob::SE3StateSpace::StateType>();
    if (!setup.getSpaceInformation()->satisfiesBounds(s)) return false;
    const auto& r = se3->rotation();
    fcl::Transform3d pose = fcl::Transform3d::Identity();
    pose.translation() = fcl::Vector3d(se3->getX(), se3->getY(), se3->getZ());
    pose.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(robot_model.get(), pose, world_model.get(), fcl::Transform3d::Identity(), request,
                 result);
    return !result.isCollision();
  });
  auto pose_state = [&](const std::string& which) {
    ob::ScopedState<ob::SE3StateSpace> s(space);
    s->setXYZ(num(which + ".x"), num(which + ".y"), num(which + ".z"));
    Eigen::Vector3d axis(num(which + ".axis.x", 1), num(which + ".axis.y"), num(which + ".axis.z"));
    if (axis.norm() == 0) axis = Eigen::Vector3d::UnitX();
    s->rotation().setAxisAngle(axis.x(), axis.y(), axis.z(), num(which + ".theta"));
    return s;
  };
  setup.setStartAndGoalStates(pose_state("start"), pose_state("goal"));
  setup.setPlanner(std::make_shared<og::RRTConnect>(setup.getSpaceInformation()));
  setup.getSpaceInformation()->setStateValidityCheckingResolution(0.005);
  setup.setup();
  const ob::PlannerStatus status = setup.solve(60.0);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) return std::nullopt;
  Plan out;
  out.seconds = setup.getLastPlanComputationTime();
  og::PathGeometric path = setup.getSolutionPath();
  path.interpolate(states);
  EXPECT_TRUE(path.check()) << "OMPL's own validity of the interpolated path";
  for (std::size_t i = 0; i < path.getStateCount(); ++i) {
    const auto* s = path.getState(i)->as<ob::SE3StateSpace::StateType>();
    const auto& r = s->rotation();
    const Rpy rpy = rpy_of(Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix());
    Configuration q = scenario.start;
    q[0] = {s->getX(), s->getY(), s->getZ(), rpy[0], rpy[1], rpy[2]};
    out.states.push_back(q);
  }
  return out;
}

// The scenario --from-ompl made before the robot was centred: the same without the pose.
Scenario uncentred(const std::string& text, const fs::path& cfg) {
  std::string old = text;
  const auto at = old.find("pose: {xyz: [");
  EXPECT_NE(at, std::string::npos);
  old.erase(at, old.find("]}, ", at) + 4 - at);
  return parse_scenario(old, cfg.string());
}

class OmplPlan : public ::testing::TestWithParam<std::string> {};

TEST_P(OmplPlan, EveryStateOfAPlannedPathIsCollisionFreeForTheImport) {
  const fs::path dir = DMU_OMPL_DIR;
  if (!fs::exists(dir))
    GTEST_SKIP() << "no OMPL.app benchmark scenes at " << dir.string()
                 << " (the repository's ../shared/bench/ompl)";
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  // The same paths every run (the seed takes only before the first draw: once per process).
  static const bool seeded = (ompl::RNG::setSeed(20240614), true);
  EXPECT_TRUE(seeded);
  const fs::path cfg = dir / (GetParam() + ".cfg");
  const std::string text = scenario_from_ompl_cfg(cfg);
  const Scenario s = parse_scenario(text, cfg.string());
  const auto p = plan(cfg, s, 2000);
  ASSERT_TRUE(p) << "RRTConnect found no path within 60 s";
  const ActorCollision centred(s.model, 0);
  std::size_t colliding = 0;
  for (const auto& q : p->states) colliding += centred.evaluate(q).colliding();
  EXPECT_EQ(colliding, 0u) << "of " << p->states.size() << " states";

  const Scenario old = uncentred(text, cfg);
  const ActorCollision off(old.model, 0);
  std::size_t old_colliding = 0;
  for (const auto& q : p->states) old_colliding += off.evaluate(q).colliding();
  // Where the uncentred robot really is: the mesh's vertex centroid at the state plus the
  // centroid itself, rotated.
  std::size_t outside = 0;
  const Eigen::Vector3d c = ompl_mesh_center(cfg.parent_path() / read_cfg(cfg).at("robot"));
  const Actor& actor = old.model.actors[0];
  for (const auto& q : p->states) {
    const Eigen::Vector3d at = root_pose(actor, q[0]) * c;
    bool in = true;
    for (int k = 0; k < 3; ++k)
      in = in && at[k] >= actor.dofs[static_cast<std::size_t>(k)].lower &&
           at[k] <= actor.dofs[static_cast<std::size_t>(k)].upper;
    outside += !in;
  }
  std::cout << GetParam() << ": RRTConnect in " << p->seconds << " s, " << p->states.size()
            << " states; centred: " << colliding << " colliding; uncentred: " << old_colliding
            << " colliding, " << outside << " with the robot outside the volume\n";
  // The old placement judged another problem: the path collides for it, or the robot is not
  // even in the volume along it.
  EXPECT_GT(old_colliding + outside, 0u);
}

INSTANTIATE_TEST_SUITE_P(Benchmark, OmplPlan, ::testing::Values("Easy", "cubicles"));

}  // namespace
}  // namespace dmu
