#include "dmu/model/model.hpp"

#include <cassert>
#include <cmath>
#include <numbers>

#include "dmu/model/kinematics.hpp"

namespace dmu {

std::optional<std::size_t> Actor::dof_index(std::string_view dof) const {
  for (std::size_t i = 0; i < dofs.size(); ++i)
    if (dofs[i].name == dof) return i;
  return std::nullopt;
}

std::size_t Actor::root_dof_count() const {
  return kinematics ? dofs.size() - kinematics->dof_count() : dofs.size();
}

std::optional<std::size_t> SceneModel::actor_index(std::string_view actor) const {
  for (std::size_t i = 0; i < actors.size(); ++i)
    if (actors[i].name == actor) return i;
  return std::nullopt;
}

std::optional<std::size_t> SceneModel::target_index(std::string_view target) const {
  for (std::size_t i = 0; i < targets.size(); ++i)
    if (targets[i].name == target) return i;
  return std::nullopt;
}

std::size_t SceneModel::dof_count() const {
  std::size_t n = 0;
  for (const auto& a : actors) n += a.dofs.size();
  return n;
}

Eigen::Isometry3d root_pose(const Actor& actor, const std::vector<double>& q) {
  double v[6] = {0, 0, 0, 0, 0, 0};  // x y z roll pitch yaw
  static const char* names[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (std::size_t d = 0; d < actor.root_dof_count(); ++d) {
    const std::string& n = actor.dofs[d].name;
    for (int k = 0; k < 6; ++k)
      if (n == names[k]) v[k] = q[d];
    if (n == "theta") v[5] = q[d];
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  pose.linear() = (Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(v[4], Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(v[3], Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  return pose;
}

void frame_poses(const Actor& actor, const std::vector<double>& q,
                 std::vector<Eigen::Isometry3d>& out) {
  const Eigen::Isometry3d root = root_pose(actor, q);
  if (!actor.kinematics) {
    out.assign(1, root);
    return;
  }
  thread_local KinematicData data;
  thread_local std::vector<double> joints;
  joints.assign(q.begin() + static_cast<std::ptrdiff_t>(actor.root_dof_count()), q.end());
  forward_kinematics(*actor.kinematics, root, joints, data);
  out = data.link_pose;
}

double wrap_angle(double radians) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double r = std::remainder(radians, two_pi);  // in [-pi, pi]
  if (r <= -std::numbers::pi) r += two_pi;
  return r;
}

double goal_distance(const SceneModel& model, const Configuration& q, const Goal& goal) {
  const auto ai = model.actor_index(goal.actor);
  const auto ti = model.target_index(goal.target);
  assert(ai && ti && "goal validated when the scenario was loaded");
  const Actor& actor = model.actors[*ai];
  const Target& target = model.targets[*ti];
  const double goal_xyz[3] = {target.x, target.y, target.z};
  const char* names[3] = {"x", "y", "z"};
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (const auto di = actor.dof_index(names[k])) {
      const double d = q[*ai][*di] - goal_xyz[k];
      sum += d * d;
    }
  }
  return std::sqrt(sum);
}

}  // namespace dmu
