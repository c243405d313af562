#include "view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>

namespace dmu::verify {

namespace {

enum class RayState { Clear, Marginal, Blocked };

Eigen::Vector3d any_orthogonal(const Eigen::Vector3d& w) {
  return (std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
      .cross(w)
      .normalized();
}

// Whether the segment from `from` of length `length` along `dir` (unit) crosses the body.
bool blocked(const SceneBody& body, const Eigen::Isometry3d& inverse, const Eigen::Vector3d& from,
             const Eigen::Vector3d& dir, double length) {
  const SegmentHit h = body.rays().cast(inverse * from, inverse.linear() * (length * dir));
  return h.first.has_value();
}

// One sight line against one body: blocked for certain, clear for certain, or within the
// margin (a sideways move of the line, or of where it ends, changes the answer).
// `before`: where the line first meets the body, as a distance before its end point.
RayState cast_ray(const SceneBody& body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& eye,
                  const Eigen::Vector3d& end, const Options& opt, double* before = nullptr) {
  const Eigen::Vector3d v = end - eye;
  const double length = v.norm();
  const double cut = length - opt.target_gap;
  if (!(cut > 0.0)) return RayState::Clear;
  const Eigen::Vector3d dir = v / length;
  const Eigen::Isometry3d inverse = pose.inverse();
  const double reach = cut + opt.sight_margin;
  const SegmentHit h =
      body.rays().cast(inverse * eye, inverse.linear() * (reach * dir), opt.sight_margin);
  const bool base = h.first && *h.first * reach <= cut;
  const bool near_end = h.first && std::abs(*h.first * reach - cut) <= opt.sight_margin;
  if (before && h.first) *before = length - *h.first * reach;
  if (!h.near_edge && !near_end) return base ? RayState::Blocked : RayState::Clear;
  // The variants: the line moved sideways by the margin four ways, and ended a margin sooner
  // or later.
  const Eigen::Vector3d a = any_orthogonal(dir), b = dir.cross(a);
  const Eigen::Vector3d shifts[4] = {a, -a, b, -b};
  bool all = base, any = base;
  for (const auto& s : shifts) {
    const bool x = blocked(body, inverse, eye + opt.sight_margin * s, dir, cut);
    all = all && x;
    any = any || x;
  }
  for (double c : {cut - opt.sight_margin, cut + opt.sight_margin}) {
    const bool x = c > 0.0 && blocked(body, inverse, eye, dir, c);
    all = all && x;
    any = any || x;
  }
  return all ? RayState::Blocked : any ? RayState::Marginal : RayState::Clear;
}

// Whether the body meets the solid cone from `eye` to the disc of `radius` around `target`,
// grown by the margin and ending target_gap before the disc: a vertex inside it or the
// surfaces crossing. What the sampled rays could have passed by.
bool meets_cone(const SceneBody& body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& eye,
                const Eigen::Vector3d& target, double radius, const Options& opt) {
  const Eigen::Vector3d v = target - eye;
  const double length = v.norm();
  const double h = length - opt.target_gap + opt.sight_margin;
  if (!(h > 0.0)) return false;
  const Eigen::Vector3d u = v / length;
  const double rim = radius * h / length + opt.sight_margin;
  for (const auto& p : body.mesh->vertices) {
    const Eigen::Vector3d w = pose * p - eye;
    const double s = w.dot(u);
    if (s < 0.0 || s > h) continue;
    if ((w - s * u).norm() <= rim * s / h) return true;
  }
  // The cone as a closed mesh around the true one (its base polygon circumscribes the circle).
  constexpr int n = 48;
  const double r = rim / std::cos(std::numbers::pi / n);
  const Eigen::Vector3d a = any_orthogonal(u), b = u.cross(a);
  auto cone = std::make_shared<Mesh>();
  cone->vertices.push_back(eye);
  cone->vertices.push_back(eye + h * u);
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * std::numbers::pi * k / n;
    cone->vertices.push_back(eye + h * u + r * (std::cos(t) * a + std::sin(t) * b));
  }
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(n); ++k) {
    const std::uint32_t p = 2 + k, q = 2 + (k + 1) % n;
    cone->triangles.push_back({0, p, q});
    cone->triangles.push_back({1, q, p});
  }
  SceneBody shape;
  shape.mesh = cone;
  return bodies_collide(shape, Eigen::Isometry3d::Identity(), body, pose);
}

std::string fixed_mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", metres * 1000.0);
  return buf;
}

double angle_between(const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
  return std::atan2(x.cross(y).norm(), x.dot(y));
}

}  // namespace

ViewFindings check_view(const Scene& scene, const Configuration& q, std::uint64_t final_tick,
                        const VisibilityTask& task, const PathRun& path, const Options& opt) {
  const SceneModel& model = scene.scenario().model;
  ViewFindings f;
  f.actor = task.actor;
  f.eye = task.eye;
  f.target = task.target;
  const auto ai = model.actor_index(task.actor);
  const auto ti = model.target_index(task.target);
  if (!ai || !ti) throw InputError("the scenario's task names an actor or target it does not have");
  const ActorFrames& frames = scene.frames()[*ai];
  const auto eye_frame = frames.frame(task.eye);
  if (!eye_frame)
    throw InputError("the task's eye link '" + task.eye + "' is no link of actor '" + task.actor +
                     "'");
  std::vector<Eigen::Isometry3d> frame_poses;
  frames.pose(q[*ai], frame_poses);
  std::vector<Eigen::Isometry3d> poses;
  scene.pose(q, poses);
  const Eigen::Vector3d eye = frame_poses[*eye_frame].translation();
  const Target& tg = model.targets[*ti];
  const Eigen::Vector3d target(tg.x, tg.y, tg.z);
  f.eye_position = {eye.x(), eye.y(), eye.z()};
  f.target_position = {target.x(), target.y(), target.z()};

  // What does not block: the body the eye is mounted on (its link's, else the nearest
  // ancestor's that has one) and the target's own.
  const auto& bodies = scene.bodies();
  std::vector<char> excluded(bodies.size(), 0);
  for (std::optional<std::size_t> g = eye_frame; g; g = frames.parent(*g)) {
    bool found = false;
    for (std::size_t b = 0; b < bodies.size(); ++b)
      if (bodies[b].actor == static_cast<int>(*ai) && bodies[b].frame == *g) {
        excluded[b] = 1;
        found = true;
      }
    if (found) break;
  }
  const std::string own = target_body(tg);
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    if (!own.empty() && bodies[b].name == own) excluded[b] = 1;
    if (excluded[b]) f.excluded.push_back(bodies[b].name);
  }

  // The rays: the segment, the rim, the inside of the disc (a sunflower: even cover).
  const Eigen::Vector3d axis = target - eye;
  std::vector<Eigen::Vector3d> ends{target};
  if (axis.norm() > 0.0) {
    const Eigen::Vector3d u = axis.normalized();
    const Eigen::Vector3d a = any_orthogonal(u), b = u.cross(a);
    const double r = task.cone_min;
    for (int k = 0; k < opt.rim_rays; ++k) {
      const double t = 2.0 * std::numbers::pi * k / opt.rim_rays;
      ends.push_back(target + r * (std::cos(t) * a + std::sin(t) * b));
    }
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int k = 0; k < opt.interior_rays; ++k) {
      const double rho = r * std::sqrt((k + 0.5) / opt.interior_rays);
      const double t = golden * k;
      ends.push_back(target + rho * (std::cos(t) * a + std::sin(t) * b));
    }
  }
  f.rays = static_cast<int>(ends.size());
  // Bodies that can meet a ray at all: their boxes against the box of the rays.
  Eigen::AlignedBox3d reach_box(eye);
  for (const auto& e : ends) reach_box.extend(e);
  reach_box.min().array() -= opt.sight_margin;
  reach_box.max().array() += opt.sight_margin;
  std::vector<std::size_t> near;
  for (std::size_t b = 0; b < bodies.size(); ++b)
    if (!excluded[b] && world_box(bodies[b], poses[b]).intersects(reach_box)) near.push_back(b);
  std::set<std::string> blocked_by, maybe;
  for (std::size_t k = 0; k < ends.size(); ++k) {
    RayState ray = RayState::Clear;
    for (std::size_t b : near) {
      double before = 0.0;
      const RayState s = cast_ray(bodies[b], poses[b], eye, ends[k], opt, &before);
      if (s == RayState::Blocked) {
        blocked_by.insert(bodies[b].name);
        ++f.rays_blocked_by[bodies[b].name];
      }
      if (k == 0 && s != RayState::Clear)
        f.segment_blocked_by.push_back(bodies[b].name + " " + fixed_mm(before) +
                                       " before the target" +
                                       (s == RayState::Marginal ? " (within the margin)" : ""));
      if (s == RayState::Marginal) maybe.insert(bodies[b].name);
      ray = std::max(ray, s);
    }
    if (ray == RayState::Blocked) ++f.blocked_rays;
    if (ray == RayState::Marginal) ++f.marginal_rays;
    if (k == 0) {
      f.segment_free = ray != RayState::Blocked;
      f.segment_marginal = ray == RayState::Marginal;
    }
  }
  f.cone_free = f.blocked_rays == 0;
  f.cone_marginal = f.cone_free && f.marginal_rays > 0;
  // Between the rays: a body the solid cone meets that no ray found is "maybe".
  for (std::size_t b : near)
    if (!blocked_by.count(bodies[b].name) && !maybe.count(bodies[b].name) &&
        meets_cone(bodies[b], poses[b], eye, target, task.cone_min, opt))
      maybe.insert(bodies[b].name);
  for (const auto& n : maybe)
    if (!blocked_by.count(n)) f.maybe_blocked_by.push_back(n);
  f.blocked_by.assign(blocked_by.begin(), blocked_by.end());

  // The field of view: the eye link's y axis, the vision axis.
  const Eigen::Vector3d ys = frame_poses[*eye_frame].linear().col(1);
  f.gaze_angle_deg = axis.norm() > 0 ? angle_between(ys, axis) * 180.0 / std::numbers::pi : 0.0;
  f.in_view = axis.norm() > 0 && f.gaze_angle_deg * std::numbers::pi / 180.0 <= task.field_of_view;
  f.eye_distance = axis.head<2>().norm();
  if (task.max_distance) f.within_reach = f.eye_distance <= *task.max_distance;

  // The actor at the final row, from the path's findings.
  for (const auto& e : path.events) {
    if (e.tick != final_tick || e.t != 0.0) continue;
    const BodyPair& p = scene.pairs()[e.pair];
    if (bodies[p.a].actor != static_cast<int>(*ai) && bodies[p.b].actor != static_cast<int>(*ai))
      continue;
    if (e.definite)
      f.collision_free = false;
    else
      f.collision_contact = true;
  }

  if (task.reach) {
    const ReachTask& r = *task.reach;
    const auto lf = frames.frame(r.link);
    const auto rt = model.target_index(r.target);
    if (!lf || !rt)
      throw InputError("the task's reach names a link or target the scenario does not have");
    const Eigen::Vector3d point =
        frame_poses[*lf] * Eigen::Vector3d(r.point[0], r.point[1], r.point[2]);
    const Target& t = model.targets[*rt];
    f.reach_position_error = (Eigen::Vector3d(t.x, t.y, t.z) - point).norm();
    double orientation = 0.0;
    if (r.axis) {
      const Eigen::Vector3d axis_world =
          frame_poses[*lf].linear() *
          Eigen::Vector3d((*r.axis)[0], (*r.axis)[1], (*r.axis)[2]).normalized();
      orientation = angle_between(
          axis_world, Eigen::Vector3d(r.direction[0], r.direction[1], r.direction[2]).normalized());
    }
    f.reach_orientation_error_deg = orientation * 180.0 / std::numbers::pi;
    f.reached = *f.reach_position_error <= r.tolerance && orientation <= r.orientation_tolerance;
  }
  return f;
}

}  // namespace dmu::verify
