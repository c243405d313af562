#include "dmu/tasks/visibility_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "dmu/model/kinematics.hpp"

namespace dmu {

VisibilityCheck::VisibilityCheck(const SceneModel& model, const VisibilityTask& task)
    : actors_(model.actors),
      actor_(*model.actor_index(task.actor)),
      eye_link_(*model.actors[actor_].kinematics->link_index(task.eye)),
      cone_min_(task.cone_min),
      field_of_view_(task.field_of_view),
      max_distance_(task.max_distance),
      reach_(task.reach),
      collision_(model, actor_) {
  const Target& t = model.targets[*model.target_index(task.target)];
  target_ = Eigen::Vector3d(t.x, t.y, t.z);
  if (!t.body.empty()) {
    for (const auto& b : model.bodies)
      if (b.actor.empty() && b.name == t.body) {
        surface_ = TargetSurface(*b.mesh, target_);
        target_body_ = b.name;
      }
    if (target_body_.empty())
      throw GeometryError("target '" + t.name + "' lies on '" + t.body +
                          "', which is no static body of the scene");
  }
  // The eye's mount: the first link, from the eye's up to the root, that has bodies.
  const Actor& viewer = model.actors[actor_];
  const KinematicModel& kin = *viewer.kinematics;
  std::optional<std::size_t> mount;
  for (std::optional<std::size_t> link = eye_link_; link && !mount;) {
    for (const auto& b : model.bodies)
      if (b.actor == viewer.name && body_frame(viewer, b) == *link) mount = link;
    const auto joint = kin.links()[*link].parent_joint;
    link = joint ? std::optional(kin.joints()[*joint].parent_link) : std::nullopt;
  }
  if (mount) mount_link_ = kin.links()[*mount].name;
  for (const auto& b : model.bodies) {
    if (b.actor.empty()) {
      occluders_.push_back(Occluder{b.name, CollisionModel(*b.mesh), std::nullopt, 0});
      continue;
    }
    const auto a = model.actor_index(b.actor);
    if (!a) continue;
    const std::size_t frame = body_frame(model.actors[*a], b);
    if (*a == actor_ && mount && frame == *mount) continue;
    occluders_.push_back(Occluder{b.name, CollisionModel(*b.mesh), *a, frame});
  }
  if (reach_) {
    reach_target_.link = *model.actors[actor_].kinematics->link_index(reach_->link);
    reach_target_.point = Eigen::Vector3d(reach_->point[0], reach_->point[1], reach_->point[2]);
    const Target& rt = model.targets[*model.target_index(reach_->target)];
    reach_target_.position = Eigen::Vector3d(rt.x, rt.y, rt.z);
    if (reach_->axis) {
      reach_target_.link_axis =
          Eigen::Vector3d((*reach_->axis)[0], (*reach_->axis)[1], (*reach_->axis)[2]).normalized();
      reach_target_.direction =
          Eigen::Vector3d(reach_->direction[0], reach_->direction[1], reach_->direction[2])
              .normalized();
    }
  }
}

VisibilityVerdict VisibilityCheck::evaluate(const Configuration& q) const {
  VisibilityVerdict v;
  // Every actor's frames: the view is judged against all of them.
  thread_local std::vector<std::vector<Eigen::Isometry3d>> frames;
  frames.resize(actors_.size());
  for (std::size_t a = 0; a < actors_.size(); ++a) frame_poses(actors_[a], q[a], frames[a]);
  const Eigen::Isometry3d& eye_frame = frames[actor_][eye_link_];
  const Eigen::Vector3d eye = eye_frame.translation();
  const auto c = collision_.evaluate(q);
  v.collision_length = c.length;
  v.collision_free = !c.colliding();
  if (reach_) {
    const IkError e = ik_error(actors_[actor_], q[actor_], reach_target_);
    v.reach_position_error = e.position;
    v.reach_orientation_error = e.orientation;
    v.reached = e.position <= reach_->tolerance && e.orientation <= reach_->orientation_tolerance;
  }
  const Eigen::Vector3d u = target_ - eye;
  v.eye_distance = u.head<2>().norm();
  v.within_reach = !max_distance_ || v.eye_distance <= *max_distance_;
  if (u.norm() == 0.0) return v;
  const Eigen::Vector3d ys = eye_frame.linear().col(1);
  v.gaze_angle = std::atan2(ys.cross(u).norm(), ys.dot(u));
  v.in_view = v.gaze_angle <= field_of_view_;
  const SightRegion cone = surface_.region(eye, target_, cone_min_);
  if (cone.empty()) {
    // Edge-on or from behind the face the target is on (or within the tolerance of the target):
    // its own body hides it.
    if (!target_body_.empty()) v.blockers.push_back(target_body_);
    return v;
  }
  SightRegion segment = cone;
  segment.radius = 0.0;
  const CollisionModel surface(make_view_cone(eye, target_, cone_min_));
  v.segment_free = v.cone_free = true;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  for (const auto& o : occluders_) {
    const Eigen::Isometry3d& pose = o.actor ? frames[*o.actor][o.frame] : I;
    const bool segment_hit = region_meets(segment, o.model, pose);
    const bool cone_hit = segment_hit || region_meets(cone, o.model, pose);
    if (cone_hit)
      v.cone_length +=
          length_in_front(cone, collision_length(surface, I, o.model, pose, true).segments);
    if (segment_hit) v.segment_free = false;
    if (cone_hit) v.cone_free = false;
    if (cone_hit) v.blockers.push_back(o.name);
  }
  return v;
}

}  // namespace dmu
