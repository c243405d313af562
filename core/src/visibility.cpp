#include "dmu/core/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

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

namespace {

// Where the segment p + t d, t in (0, 1), crosses the triangle (a, b, c), and whether it enters
// (against the triangle's normal). Möller–Trumbore.
std::optional<std::pair<double, bool>> segment_crossing(const Eigen::Vector3d& p,
                                                        const Eigen::Vector3d& d,
                                                        const Eigen::Vector3d& a,
                                                        const Eigen::Vector3d& b,
                                                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return std::nullopt;  // parallel to the triangle's plane
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const Eigen::Vector3d qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = inv * e2.dot(qv);
  if (t <= 0.0 || t >= 1.0) return std::nullopt;
  return std::pair{t, e1.cross(e2).dot(d) < 0.0};
}

}  // namespace

double sightline_inside_length(const CollisionModel& environment, const Eigen::Vector3d& apex,
                               const Eigen::Vector3d& target, double radius, int generators,
                               double fraction) {
  const Mesh cone_mesh = make_view_cone(apex, target, radius, generators, fraction);
  const CollisionModel cone(cone_mesh);
  thread_local std::vector<TrianglePair> pairs;
  pairs.clear();
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  find_candidate_pairs(cone, I, environment, I, 0.0, pairs);
  if (pairs.empty()) return 0.0;
  // Every environment triangle near the cone, once.
  thread_local std::vector<std::uint32_t> near;
  near.clear();
  for (const auto& pr : pairs) near.push_back(pr.second);
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());

  const Mesh& env = environment.mesh();
  thread_local std::vector<std::pair<double, bool>> events;
  double total = 0.0;
  // Vertex 1 of the cone mesh is the base's centre, 2.. its rim.
  for (std::size_t k = 1; k < cone_mesh.vertices.size(); ++k) {
    const Eigen::Vector3d d = cone_mesh.vertices[k] - apex;
    events.clear();
    for (auto tri : near) {
      const auto& t = env.triangles[tri];
      if (auto e =
              segment_crossing(apex, d, env.vertices[t[0]], env.vertices[t[1]], env.vertices[t[2]]))
        events.push_back(*e);
    }
    if (events.empty()) continue;
    std::sort(events.begin(), events.end());
    // A line through an edge or a vertex crosses each triangle there: count the crossing once.
    const double merge = 1e-9;
    int depth = 0;
    double from = 0.0, last_t = -1.0;
    bool last_enter = false;
    for (const auto& [t, enter] : events) {
      if (t - last_t < merge && enter == last_enter) continue;
      last_t = t;
      last_enter = enter;
      if (enter) {
        if (depth++ == 0) from = t;
      } else if (depth > 0) {
        if (--depth == 0) {
          total += (t - from) * d.norm();
          from = t;
        }
      } else {
        total +=
            (t - from) * d.norm();  // the line started inside: from its start (or the last exit)
        from = t;
      }
    }
    if (depth > 0) total += (1.0 - from) * d.norm();  // ends inside (or an open surface)
  }
  return total;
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
      field_of_view_(task.field_of_view),
      max_distance_(task.max_distance),
      reach_(task.reach),
      collision_(model, actor_) {
  const Target& t = model.targets[*model.target_index(task.target)];
  target_ = Eigen::Vector3d(t.x, t.y, t.z);
  for (const auto& b : model.bodies)
    if (b.actor.empty()) bodies_.push_back(Named{b.name, CollisionModel(*b.mesh)});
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
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[actor_], q[actor_], frames);
  const Eigen::Vector3d eye = frames[eye_link_].translation();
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
  const Eigen::Vector3d ys = frames[eye_link_].linear().col(1);
  v.gaze_angle = std::atan2(ys.cross(u).norm(), ys.dot(u));
  v.in_view = v.gaze_angle <= field_of_view_;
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
