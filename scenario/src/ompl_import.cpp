#include "dmu/scenario/ompl_import.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "dmu/model/orientation.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {

namespace {

// The vertices of every mesh under `node`, its transforms applied, as OMPL.app's
// scene::extractVertices collects them.
void collect_vertices(const aiScene* scene, const aiNode* node, aiMatrix4x4 transform,
                      Eigen::Vector3d& sum, std::size_t& count) {
  transform *= node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = transform * mesh->mVertices[v];
      sum += Eigen::Vector3d(p.x, p.y, p.z);
      ++count;
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect_vertices(scene, node->mChildren[c], transform, sum, count);
}

}  // namespace

Eigen::Vector3d ompl_mesh_center(const std::filesystem::path& mesh) {
  Assimp::Importer importer;
  // OMPL.app's RigidBodyGeometry::addRobotMesh flags: they decide which vertices there are
  // (flat normals split a corner into one vertex per face, then only vertices with the same
  // position and normal are joined).
  const aiScene* scene =
      importer.ReadFile(mesh.string(), aiProcess_GenNormals | aiProcess_Triangulate |
                                           aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                                           aiProcess_OptimizeGraph);
  if (!scene || !scene->mRootNode || !scene->HasMeshes())
    throw ScenarioError(mesh.string() +
                        ": cannot read the robot mesh: " + importer.GetErrorString());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  collect_vertices(scene, scene->mRootNode, aiMatrix4x4(), sum, count);
  if (count == 0) throw ScenarioError(mesh.string() + ": the robot mesh has no vertices");
  return sum / static_cast<double>(count);
}

namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

// The [problem] section's key = value pairs.
std::map<std::string, std::string> read_problem(const std::filesystem::path& cfg) {
  std::ifstream in(cfg);
  if (!in) throw ScenarioError(cfg.string() + ": cannot open the OMPL problem file");
  std::map<std::string, std::string> values;
  std::string line, section;
  while (std::getline(in, line)) {
    line = trim(line);
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line.front() == '[') {
      section = trim(line.substr(1, line.find(']') - 1));
      continue;
    }
    const auto eq = line.find('=');
    if (section == "problem" && eq != std::string::npos)
      values[trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
  }
  return values;
}

}  // namespace

namespace {

// An OMPL.app orientation: an angle about an axis (the axis need not be unit; a zero axis with
// a zero angle is no rotation).
Rpy axis_angle_rpy(const std::filesystem::path& cfg, const std::string& which, double angle,
                   Eigen::Vector3d axis) {
  if (axis.norm() == 0.0) {
    if (angle != 0.0)
      throw ScenarioError(cfg.string() + ": " + which + ".axis is zero but " + which +
                          ".theta is not");
    axis = Eigen::Vector3d::UnitX();
  }
  return rpy_of(Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix());
}

std::string pose_text(const Eigen::Vector3d& p, const Rpy& rpy) {
  std::ostringstream os;
  os.precision(6);
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << "; roll/pitch/yaw "
     << rpy[0] * 180 / std::numbers::pi << ", " << rpy[1] * 180 / std::numbers::pi << ", "
     << rpy[2] * 180 / std::numbers::pi << " deg)";
  return os.str();
}

// Throws when the robot at this pose crosses a static body, naming both.
void check_pose(const std::filesystem::path& cfg, const Scenario& s, const std::string& which,
                const Eigen::Vector3d& p, const Rpy& rpy) {
  Configuration q = s.start;
  q[0] = {p.x(), p.y(), p.z(), rpy[0], rpy[1], rpy[2]};
  const ActorCollision collision(s.model, 0);
  const CollisionResult r = collision.evaluate(q);
  if (!r.colliding()) return;
  std::map<std::pair<int, int>, int> pairs;
  for (const auto& segment : collision.contact_lines(q)) ++pairs[{segment.body_a, segment.body_b}];
  std::string bodies;
  for (const auto& [ab, n] : pairs) {
    auto name = [&](int b) {
      return b >= 0 && static_cast<std::size_t>(b) < s.model.bodies.size()
                 ? "'" + s.model.bodies[static_cast<std::size_t>(b)].name + "'"
                 : std::string("?");
    };
    bodies += (bodies.empty() ? "" : ", ") + name(ab.first) + " x " + name(ab.second);
  }
  std::ostringstream os;
  os << cfg.string() << ": the " << which << " " << pose_text(p, rpy)
     << " is in collision: " << bodies << " (" << r.crossing_pairs << " crossing triangle pairs, "
     << r.length
     << " of intersection line), with the robot centred on its vertex centroid as OMPL.app "
     << "places it; move " << which << ".x/y/z or " << which << ".theta/axis out of the obstacle";
  throw ScenarioError(os.str());
}

}  // namespace

std::string scenario_from_ompl_cfg(const std::filesystem::path& cfg) {
  const auto v = read_problem(cfg);
  auto text = [&](const std::string& key) {
    const auto it = v.find(key);
    if (it == v.end() || it->second.empty())
      throw ScenarioError(cfg.string() + ": [problem] has no '" + key + "'");
    return it->second;
  };
  auto number = [&](const std::string& key, double fallback, bool required) {
    const auto it = v.find(key);
    if (it == v.end()) {
      if (required) throw ScenarioError(cfg.string() + ": [problem] has no '" + key + "'");
      return fallback;
    }
    char* end = nullptr;
    const double x = std::strtod(it->second.c_str(), &end);
    if (end == it->second.c_str() || *end != '\0' || !std::isfinite(x))
      throw ScenarioError(cfg.string() + ": '" + key + "' is not a number: " + it->second);
    return x;
  };
  const auto dir = std::filesystem::absolute(cfg).parent_path();
  const std::string name = v.count("name") ? text("name") : cfg.stem().string();
  Eigen::Vector3d lo(number("volume.min.x", 0, true), number("volume.min.y", 0, true),
                     number("volume.min.z", 0, true));
  Eigen::Vector3d hi(number("volume.max.x", 0, true), number("volume.max.y", 0, true),
                     number("volume.max.z", 0, true));
  if (!(lo.array() < hi.array()).all())
    throw ScenarioError(cfg.string() + ": volume.min must be below volume.max on every axis");
  const Eigen::Vector3d start(number("start.x", 0, true), number("start.y", 0, true),
                              number("start.z", 0, false));
  const Eigen::Vector3d goal(number("goal.x", 0, true), number("goal.y", 0, true),
                             number("goal.z", 0, false));
  auto orientation = [&](const std::string& which) {
    return axis_angle_rpy(
        cfg, which, number(which + ".theta", 0, false),
        Eigen::Vector3d(number(which + ".axis.x", 1, false), number(which + ".axis.y", 0, false),
                        number(which + ".axis.z", 0, false)));
  };
  const Rpy start_rpy = orientation("start");
  const Rpy goal_rpy = orientation("goal");
  for (const auto& [which, p] : {std::pair{"start", start}, std::pair{"goal", goal}})
    if (!((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()))
      throw ScenarioError(cfg.string() + ": the " + which + " position lies outside the volume");
  const double dpos = (hi - lo).norm() / 1000.0;
  const std::filesystem::path robot = dir / text("robot");
  // OMPL.app's state is the pose of the robot mesh's vertex centroid (RigidBodyGeometry's
  // robotShift, subtracted from the mesh before collision checking): the mesh is posed at
  // minus that point in the actor's frame, so the actor's x, y, z and rotation are OMPL's.
  const Eigen::Vector3d center = ompl_mesh_center(robot);

  std::ostringstream y;
  y.precision(12);
  y << "# Generated from " << std::filesystem::absolute(cfg).string() << " (OMPL.app benchmark)\n"
    << "# The robot mesh is centred on its vertex centroid, as OMPL.app reads it.\n"
    << "name: ompl-" << name << "\n"
    << "mode: lockstep\nangle_unit: rad\n"
    << "delta_pos: " << dpos << "\ndelta_or: 0.01\n"
    << "stop: {max_ticks: 20000, stall_ticks: 500}\n"
    << "environment:\n"
    << "  - {name: world, mesh: {file: \"" << (dir / text("world")).string()
    << "\"}, allow_non_manifold: true}\n"
    << "actors:\n  - name: robot\n    dofs:\n";
  const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    y << "      - {name: " << axes[k] << ", type: translational, lower: " << lo[k]
      << ", upper: " << hi[k] << "}\n";
  for (const char* r : {"roll", "pitch", "yaw"})
    y << "      - {name: " << r << ", type: rotational, continuous: true}\n";
  y << "    start: {x: " << start.x() << ", y: " << start.y() << ", z: " << start.z()
    << ", roll: " << start_rpy[0] << ", pitch: " << start_rpy[1] << ", yaw: " << start_rpy[2]
    << "}\n"
    << "    geometry:\n      - {name: robot-mesh, mesh: {file: \"" << robot.string()
    << "\"}, pose: {xyz: [" << -center.x() << ", " << -center.y() << ", " << -center.z()
    << "]}, allow_non_manifold: true}\n"
    << "targets:\n  - {name: goal, position: [" << goal.x() << ", " << goal.y() << ", " << goal.z()
    << "], orientation: [" << goal_rpy[0] << ", " << goal_rpy[1] << ", " << goal_rpy[2] << "]}\n"
    << "goal: {actor: robot, target: goal, tolerance: " << 5 * dpos
    << ", orientation_tolerance: " << kDefaultOrientationTolerance << "}\n"
    << "agents:\n"
    << "  - {id: attraction, kind: attraction, actor: robot, dofs: [x, y, z, roll, pitch, yaw], "
       "rate: 2}\n"
    << "  - {id: repulsion, kind: repulsion, actor: robot, dofs: [x, y, z, roll, pitch, yaw]}\n";

  // OMPL.app refuses a problem whose start or goal is invalid; so does the import, saying what
  // collides where.
  const Scenario s = parse_scenario(y.str(), cfg.string());
  check_pose(cfg, s, "start", start, start_rpy);
  check_pose(cfg, s, "goal", goal, goal_rpy);
  return y.str();
}

}  // namespace dmu
