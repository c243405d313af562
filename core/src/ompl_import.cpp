#include "dmu/core/ompl_import.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "dmu/core/scenario.hpp"

namespace dmu {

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
  Eigen::Vector3d axis(number("start.axis.x", 1, false), number("start.axis.y", 0, false),
                       number("start.axis.z", 0, false));
  const double angle = number("start.theta", 0, false);
  if (axis.norm() == 0) axis = Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  // R = Rz(yaw) Ry(pitch) Rx(roll)
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const double dpos = (hi - lo).norm() / 1000.0;

  std::ostringstream y;
  y.precision(12);
  y << "# Generated from " << std::filesystem::absolute(cfg).string() << " (OMPL.app benchmark)\n"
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
    << ", roll: " << roll << ", pitch: " << pitch << ", yaw: " << yaw << "}\n"
    << "    geometry:\n      - {name: robot-mesh, mesh: {file: \"" << (dir / text("robot")).string()
    << "\"}, allow_non_manifold: true}\n"
    << "targets:\n  - {name: goal, position: [" << goal.x() << ", " << goal.y() << ", " << goal.z()
    << "]}\n"
    << "goal: {actor: robot, target: goal, tolerance: " << 5 * dpos << "}\n"
    << "agents:\n"
    << "  - {id: attraction, kind: attraction, actor: robot, dofs: [x, y, z], rate: 2}\n"
    << "  - {id: repulsion, kind: repulsion, actor: robot, dofs: [x, y, z, roll, pitch, yaw]}\n";
  return y.str();
}

}  // namespace dmu
