#include "dmu/core/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dmu/core/kinematics.hpp"

namespace dmu {

Mesh make_view_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& target, double radius,
                    int segments, double fraction) {
  const Eigen::Vector3d axis = target - apex;
  if (!(axis.norm() > 0.0) || !(radius > 0.0) || segments < 3)
    throw GeometryError("view cone: the eye is on the target, or the radius is not positive");
  const Eigen::Vector3d w = axis.normalized();
  // Any unit vector orthogonal to the axis, then the third one.
  const Eigen::Vector3d a =
      (std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
          .cross(w)
          .normalized();
  const Eigen::Vector3d b = w.cross(a);
  const Eigen::Vector3d centre = apex + fraction * axis;
  const double r = fraction * radius;
  Mesh m;
  m.vertices.push_back(apex);
  m.vertices.push_back(centre);
  for (int k = 0; k < segments; ++k) {
    const double t = 2.0 * std::numbers::pi * k / segments;
    m.vertices.push_back(centre + r * (std::cos(t) * a + std::sin(t) * b));
  }
  const auto n = static_cast<std::uint32_t>(segments);
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t p = 2 + k, q = 2 + (k + 1) % n;
    m.triangles.push_back({0, p, q});  // side
    m.triangles.push_back({1, q, p});  // base
  }
  return m;
}

bool axis_inside_cone(const Eigen::Vector3d& ys, const Eigen::Vector3d& apex,
                      const Eigen::Vector3d& target, double radius) {
  const Eigen::Vector3d u = target - apex;
  const double half_angle = std::atan2(radius, u.norm());
  const double angle =
      std::atan2(ys.normalized().cross(u.normalized()).norm(), ys.normalized().dot(u.normalized()));
  return angle <= half_angle;
}

VisibilityCheck::VisibilityCheck(const SceneModel& model, const VisibilityTask& task)
    : actors_(model.actors),
      actor_(*model.actor_index(task.actor)),
      eye_link_(*model.actors[actor_].kinematics->link_index(task.eye)),
      cone_min_(task.cone_min),
      collision_(model, actor_) {
  const Target& t = model.targets[*model.target_index(task.target)];
  target_ = Eigen::Vector3d(t.x, t.y, t.z);
  for (const auto& b : model.bodies)
    if (b.actor.empty()) bodies_.push_back(Named{b.name, CollisionModel(*b.mesh)});
}

VisibilityVerdict VisibilityCheck::evaluate(const Configuration& q) const {
  VisibilityVerdict v;
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[actor_], q[actor_], frames);
  const Eigen::Vector3d eye = frames[eye_link_].translation();
  const auto c = collision_.evaluate(q);
  v.collision_length = c.length;
  v.collision_free = !c.colliding();
  if ((target_ - eye).norm() == 0.0) return v;
  const CollisionModel cone(make_view_cone(eye, target_, cone_min_));
  const CollisionModel needle(make_view_cone(eye, target_, 1e-4 * (target_ - eye).norm(), 3));
  v.segment_free = v.cone_free = true;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  for (const auto& b : bodies_) {
    const auto rc = collision_length(cone, I, b.model, I);
    const bool needle_hit = collision_length(needle, I, b.model, I).colliding();
    v.cone_length += rc.length;
    if (rc.colliding()) v.cone_free = false;
    if (needle_hit) v.segment_free = false;
    if (rc.colliding() || needle_hit) v.blockers.push_back(b.name);
  }
  return v;
}

double adapt_cone_radius(double radius, bool axis_inside, double minimum, double maximum,
                         double factor) {
  return std::clamp(axis_inside ? radius * factor : radius / factor, minimum, maximum);
}

}  // namespace dmu
