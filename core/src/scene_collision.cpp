#include "dmu/core/scene_collision.hpp"

#include <algorithm>
#include <cassert>
#include <map>

#include "dmu/core/kinematics.hpp"

namespace dmu {

namespace {

// The frame a body hangs from: 0 for a rigid actor's root, else its link's index.
std::size_t frame_of(const Actor& actor, const Body& body) {
  if (!actor.kinematics || body.link.empty()) return 0;
  const auto link = actor.kinematics->link_index(body.link);
  if (!link)
    throw GeometryError("body '" + body.name + "' hangs from unknown link '" + body.link +
                        "' of actor '" + actor.name + "'");
  return *link;
}

}  // namespace

int BodyRanges::body_of(std::uint32_t triangle) const {
  auto it = std::upper_bound(ranges_.begin(), ranges_.end(), triangle,
                             [](std::uint32_t t, const auto& r) { return t < r.first; });
  return it == ranges_.begin() ? -1 : std::prev(it)->second;
}

ActorCollision::ActorCollision(const SceneModel& model, std::size_t actor)
    : actors_(model.actors), actor_(actor) {
  assert(actor < model.actors.size());
  struct Merged {
    Mesh mesh;
    std::vector<const Body*> bodies;
    BodyRanges ranges;
    void add(const Body& body, int index) {
      ranges.add(static_cast<std::uint32_t>(mesh.triangles.size()), index);
      append(mesh, *body.mesh);
      bodies.push_back(&body);
    }
  };
  Merged statics;
  // (actor, frame) -> its bodies merged
  std::map<std::pair<std::size_t, std::size_t>, Merged> by_frame;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const Body& body = model.bodies[b];
    if (body.actor.empty())
      statics.add(body, static_cast<int>(b));
    else if (const auto a = model.actor_index(body.actor))
      by_frame[{*a, frame_of(model.actors[*a], body)}].add(body, static_cast<int>(b));
  }
  std::vector<std::vector<const Body*>> part_bodies, obstacle_bodies;  // during construction
  for (auto& [key, entry] : by_frame) {
    if (key.first == actor) {
      parts_.push_back(Part{CollisionModel(std::move(entry.mesh)), key.second, entry.ranges});
      part_bodies.push_back(entry.bodies);
    } else {
      obstacles_.push_back(
          Obstacle{CollisionModel(std::move(entry.mesh)), key.first, key.second, entry.ranges});
      obstacle_bodies.push_back(entry.bodies);
    }
  }
  if (!statics.mesh.triangles.empty()) {
    obstacles_.push_back(Obstacle{CollisionModel(std::move(statics.mesh)), {}, 0, statics.ranges});
    obstacle_bodies.push_back(statics.bodies);
  }
  // A part and an obstacle may touch when every body of one may touch every body of the other.
  auto names = [](const Body* b, const Body* other) {
    for (const auto& n : b->may_touch)
      if (n == other->name || n == other->actor) return true;
    return false;
  };
  allowed_.assign(parts_.size() * obstacles_.size(), 0);
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      bool all = !part_bodies[p].empty() && !obstacle_bodies[i].empty();
      for (const Body* a : part_bodies[p])
        for (const Body* b : obstacle_bodies[i]) all = all && (names(a, b) || names(b, a));
      allowed_[i * parts_.size() + p] = all;
    }
  if (!parts_.empty()) {
    std::vector<double> neutral(actors_[actor].dofs.size(), 0.0);
    std::vector<Eigen::Isometry3d> frames;
    frame_poses(actors_[actor], neutral, frames);
    size_ = std::max(2.0 * reach(frames), 1e-9);
  }
}

std::size_t ActorCollision::obstacle_triangles() const {
  std::size_t n = 0;
  for (const auto& o : obstacles_) n += o.model.mesh().triangle_count();
  return n;
}

Eigen::Isometry3d ActorCollision::obstacle_pose(const Obstacle& o, const Configuration& q) const {
  if (!o.actor) return Eigen::Isometry3d::Identity();
  thread_local std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[*o.actor], q[*o.actor], frames);
  return frames[o.frame];
}

double ActorCollision::reach(const std::vector<Eigen::Isometry3d>& frames) const {
  const Eigen::Vector3d origin = frames[0].translation();
  double r = 0.0;
  for (const auto& p : parts_)
    r = std::max(r, (frames[p.frame].translation() - origin).norm() + p.model.radius());
  return r;
}

CollisionResult ActorCollision::evaluate(const Configuration& q, bool want_segments) const {
  CollisionResult total;
  if (parts_.empty()) return total;
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[actor_], q[actor_], frames);
  for (const auto& o : obstacles_) {
    const Eigen::Isometry3d opose = obstacle_pose(o, q);
    const std::size_t i = static_cast<std::size_t>(&o - obstacles_.data());
    for (const auto& p : parts_) {
      if (allowed(static_cast<std::size_t>(&p - parts_.data()), i)) continue;
      auto r = collision_length(p.model, frames[p.frame], o.model, opose, want_segments);
      total.length += r.length;
      total.crossing_pairs += r.crossing_pairs;
      total.touching_pairs += r.touching_pairs;
      for (auto& s : r.segments) total.segments.push_back(s);
    }
  }
  return total;
}

std::vector<ContactSegment> ActorCollision::contact_lines(const Configuration& q) const {
  std::vector<ContactSegment> lines;
  if (parts_.empty()) return lines;
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[actor_], q[actor_], frames);
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    const Eigen::Isometry3d opose = obstacle_pose(o, q);
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (allowed(p, i)) continue;
      const auto r = collision_length(parts_[p].model, frames[parts_[p].frame], o.model, opose,
                                      /*want_segments=*/true);
      for (const auto& s : r.segments)
        lines.push_back(ContactSegment{s.a, s.b, parts_[p].bodies.body_of(s.triangle_a),
                                       o.bodies.body_of(s.triangle_b)});
    }
  }
  return lines;
}

double ActorCollision::default_step(std::size_t dof) const {
  const double h = 1e-3 * size_;
  if (actors_[actor_].dofs[dof].kind == DofKind::Translational) return h;
  return h / (0.5 * size_);
}

CollisionGradient ActorCollision::gradient(const Configuration& q,
                                           const std::vector<std::size_t>& dofs,
                                           const std::vector<double>& steps,
                                           CollisionWorkspace& ws) const {
  assert(dofs.size() == steps.size());
  CollisionGradient g;
  g.gradient.assign(dofs.size(), 0.0);
  if (parts_.empty()) return g;
  const Actor& actor = actors_[actor_];
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actor, q[actor_], frames);
  // How each part moves, in its own frame, under each perturbation: the bound that lets one
  // traversal serve every perturbed pose (exact for any rigid or articulated motion).
  std::vector<std::vector<Eigen::Isometry3d>> perturbed(2 * dofs.size());
  ws.q = q[actor_];
  for (std::size_t k = 0; k < dofs.size(); ++k)
    for (int sign : {1, -1}) {
      const double q0 = ws.q[dofs[k]];
      ws.q[dofs[k]] = q0 + sign * steps[k];
      frame_poses(actor, ws.q, perturbed[2 * k + (sign < 0)]);
      ws.q[dofs[k]] = q0;
    }
  std::vector<MotionBound> bounds(parts_.size());
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    double largest = 0.0;
    for (const auto& f : perturbed) {
      const Eigen::Isometry3d m = frames[parts_[p].frame].inverse() * f[parts_[p].frame];
      const Eigen::AngleAxisd turn(m.linear());
      MotionBound::Motion motion{m.translation(), std::abs(turn.angle()) * parts_[p].model.radius(),
                                 turn.axis()};
      largest = std::max(largest, motion.dt.norm() + motion.reach);
      bounds[p].motions.push_back(motion);
    }
    bounds[p].margin = 1e-9 * largest + 1e-12;  // rounding
  }
  const std::size_t n = parts_.size() * obstacles_.size();
  ws.pairs.resize(n);
  std::vector<Eigen::Isometry3d> opose(obstacles_.size());
  for (std::size_t i = 0; i < obstacles_.size(); ++i) opose[i] = obstacle_pose(obstacles_[i], q);
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      auto& pairs = ws.pairs[i * parts_.size() + p];
      pairs.clear();
      if (allowed(p, i)) continue;
      find_candidate_pairs(parts_[p].model, frames[parts_[p].frame], obstacles_[i].model, opose[i],
                           bounds[p], pairs);
      g.candidate_pairs += pairs.size();
    }
  auto length_at = [&](const std::vector<Eigen::Isometry3d>& f, std::size_t* crossing) {
    double l = 0.0;
    for (std::size_t i = 0; i < obstacles_.size(); ++i)
      for (std::size_t p = 0; p < parts_.size(); ++p) {
        const auto& pairs = ws.pairs[i * parts_.size() + p];
        if (pairs.empty()) continue;
        const auto res = evaluate_pairs(parts_[p].model, f[parts_[p].frame], obstacles_[i].model,
                                        opose[i], pairs);
        l += res.length;
        if (crossing) *crossing += res.crossing_pairs;
      }
    ++g.evaluations;
    return l;
  };
  g.length = length_at(frames, &g.crossing_pairs);
  if (g.length == 0.0) return g;
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    const double plus = length_at(perturbed[2 * k], nullptr);
    const double minus = length_at(perturbed[2 * k + 1], nullptr);
    g.gradient[k] = (plus - minus) / (2.0 * steps[k]);
  }
  return g;
}

}  // namespace dmu
