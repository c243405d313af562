#include "dmu/model/scene_clearance.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cassert>

#include "dmu/model/kinematics.hpp"
#include "dmu/model/scene_collision.hpp"

namespace dmu {

namespace {

bool names(const Body& b, const Body& other) {
  for (const auto& n : b.may_touch)
    if (n == other.name || n == other.actor) return true;
  return false;
}

double box_distance(const Eigen::Vector3d& lo_a, const Eigen::Vector3d& hi_a,
                    const Eigen::Vector3d& lo_b, const Eigen::Vector3d& hi_b) {
  const Eigen::Vector3d gap = (lo_a - hi_b).cwiseMax(lo_b - hi_a).cwiseMax(0.0);
  return gap.norm();
}

}  // namespace

ActorClearance::ActorClearance(const SceneModel& model, std::size_t actor)
    : actors_(model.actors), actor_(actor) {
  assert(actor < model.actors.size());
  std::vector<const Body*> part_bodies, obstacle_bodies;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const Body& body = model.bodies[b];
    if (!body.mesh || body.mesh->triangles.empty()) continue;
    Piece piece;
    if (!body.actor.empty()) {
      piece.actor = model.actor_index(body.actor);
      if (!piece.actor) continue;  // an actor the model does not have: ActorCollision skips it too
      piece.frame = body_frame(model.actors[*piece.actor], body);
    }
    piece.body = static_cast<int>(b);
    // The hierarchy is the one CollisionModel builds (same vertices, same OBBRSS), per body so
    // that a nearest pair can be named.
    CollisionModel built(*body.mesh);
    piece.bvh = built.bvh();
    Eigen::Vector3d lo = body.mesh->vertices.front(), hi = lo;
    for (const auto& v : body.mesh->vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    piece.centre = 0.5 * (lo + hi);
    piece.half = 0.5 * (hi - lo);
    if (piece.actor && *piece.actor == actor) {
      parts_.push_back(std::move(piece));
      part_bodies.push_back(&body);
    } else {
      obstacles_.push_back(std::move(piece));
      obstacle_bodies.push_back(&body);
    }
  }
  allowed_.assign(parts_.size() * obstacles_.size(), 0);
  for (std::size_t o = 0; o < obstacles_.size(); ++o)
    for (std::size_t p = 0; p < parts_.size(); ++p)
      allowed_[o * parts_.size() + p] = names(*part_bodies[p], *obstacle_bodies[o]) ||
                                        names(*obstacle_bodies[o], *part_bodies[p]);
}

std::size_t ActorClearance::pair_count() const {
  return static_cast<std::size_t>(std::count(allowed_.begin(), allowed_.end(), 0));
}

std::optional<std::size_t> ActorClearance::frame_of(int body) const {
  for (const auto& p : parts_)
    if (p.body == body) return p.frame;
  return std::nullopt;
}

void ActorClearance::pose_all(const Configuration& q, std::vector<Posed>& parts,
                              std::vector<Posed>& obstacles) const {
  // Frames per actor, computed once per call for every actor that carries a piece.
  std::vector<std::vector<Eigen::Isometry3d>> frames(actors_.size());
  std::vector<char> done(actors_.size(), 0);
  auto pose_of = [&](const Piece& piece) -> Eigen::Isometry3d {
    if (!piece.actor) return Eigen::Isometry3d::Identity();
    const std::size_t a = *piece.actor;
    if (!done[a]) {
      frame_poses(actors_[a], q[a], frames[a]);
      done[a] = 1;
    }
    return frames[a][piece.frame];
  };
  auto posed = [&](const Piece& piece) {
    Posed p;
    p.pose = pose_of(piece);
    const Eigen::Vector3d c = p.pose * piece.centre;
    const Eigen::Vector3d h = p.pose.linear().cwiseAbs() * piece.half;
    p.lo = c - h;
    p.hi = c + h;
    return p;
  };
  parts.clear();
  obstacles.clear();
  for (const auto& piece : parts_) parts.push_back(posed(piece));
  for (const auto& piece : obstacles_) obstacles.push_back(posed(piece));
}

void ActorClearance::candidates(const std::vector<Posed>& parts,
                                const std::vector<Posed>& obstacles, double cutoff,
                                std::vector<Candidate>& out) const {
  out.clear();
  for (std::size_t o = 0; o < obstacles.size(); ++o)
    for (std::size_t p = 0; p < parts.size(); ++p) {
      if (allowed(p, o)) continue;
      const double bound = box_distance(parts[p].lo, parts[p].hi, obstacles[o].lo, obstacles[o].hi);
      if (bound < cutoff) out.push_back(Candidate{bound, p, o});
    }
  std::sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) {
    return a.bound < b.bound ||
           (a.bound == b.bound &&
            (a.part < b.part || (a.part == b.part && a.obstacle < b.obstacle)));
  });
}

bool ActorClearance::pair_distance(std::size_t p, const Posed& pp, std::size_t o, const Posed& op,
                                   double limit, ClearanceResult& r) const {
  fcl::DistanceRequestd request;
  request.enable_nearest_points = true;
  // FCL keeps a result's smaller distances only: starting it at the limit prunes every
  // subtree farther than that. (fcl::distance does not clear the result.)
  fcl::DistanceResultd result;
  result.min_distance = limit;
  fcl::distance(parts_[p].bvh.get(), pp.pose, obstacles_[o].bvh.get(), op.pose, request, result);
  if (!(result.min_distance < limit) || result.o1 == nullptr) return false;
  r = ClearanceResult{};
  r.distance = std::max(result.min_distance, 0.0);
  r.body_a = parts_[p].body;
  r.body_b = obstacles_[o].body;
  r.point_a = result.nearest_points[0];
  r.point_b = result.nearest_points[1];
  r.box_a = Eigen::AlignedBox3d(pp.lo, pp.hi);
  r.box_b = Eigen::AlignedBox3d(op.lo, op.hi);
  return true;
}

bool ActorClearance::pair_collides(std::size_t p, const Posed& pp, std::size_t o, const Posed& op,
                                   ClearanceResult& r) const {
  fcl::CollisionRequestd request(1, /*enable_contact=*/true);
  fcl::CollisionResultd result;
  const Bvh& a = *parts_[p].bvh;
  const Bvh& b = *obstacles_[o].bvh;
  fcl::collide(&a, pp.pose, &b, op.pose, request, result);
  if (!result.isCollision()) return false;
  r = ClearanceResult{};
  r.distance = 0.0;
  r.colliding = true;
  r.body_a = parts_[p].body;
  r.body_b = obstacles_[o].body;
  r.box_a = Eigen::AlignedBox3d(pp.lo, pp.hi);
  r.box_b = Eigen::AlignedBox3d(op.lo, op.hi);
  // FCL's contact position is a vertex of one of the two triangles, often outside the other
  // body; the middle of the triangles' own intersection segment lies on both surfaces.
  const fcl::Contactd& contact = result.getContact(0);
  r.point_a = r.point_b = contact.pos;
  const fcl::Triangle& ta = a.tri_indices[contact.b1];
  const fcl::Triangle& tb = b.tri_indices[contact.b2];
  const auto hit = intersect_triangles(pp.pose * a.vertices[ta[0]], pp.pose * a.vertices[ta[1]],
                                       pp.pose * a.vertices[ta[2]], op.pose * b.vertices[tb[0]],
                                       op.pose * b.vertices[tb[1]], op.pose * b.vertices[tb[2]]);
  if (hit.kind == ContactKind::Crossing) r.point_a = r.point_b = 0.5 * (hit.a + hit.b);
  return true;
}

ClearanceResult ActorClearance::evaluate(const Configuration& q, double cutoff) const {
  ClearanceResult r;
  if (parts_.empty()) return r;
  thread_local std::vector<Posed> parts, obstacles;
  thread_local std::vector<Candidate> cands;
  pose_all(q, parts, obstacles);
  candidates(parts, obstacles, cutoff, cands);
  double best = cutoff;
  for (const auto& c : cands) {
    const Posed& pp = parts[c.part];
    const Posed& op = obstacles[c.obstacle];
    if (best > 0.0) {
      // Sorted by the bound: no later pair can come nearer.
      if (c.bound >= best) break;
      ClearanceResult pair;
      if (!pair_distance(c.part, pp, c.obstacle, op, best, pair)) continue;
      r = pair;
      best = pair.distance;
      if (best == 0.0 && pair_collides(c.part, pp, c.obstacle, op, r)) return r;
    } else {
      // Something touches: an intersecting pair, if any, is among those whose boxes overlap.
      if (c.bound > 0.0) break;
      ClearanceResult hit;
      if (pair_collides(c.part, pp, c.obstacle, op, hit)) return hit;
    }
  }
  return r;
}

void ActorClearance::near_pairs(const Configuration& q, double cutoff,
                                std::vector<ClearanceResult>& out) const {
  out.clear();
  if (parts_.empty()) return;
  thread_local std::vector<Posed> parts, obstacles;
  thread_local std::vector<Candidate> cands;
  pose_all(q, parts, obstacles);
  candidates(parts, obstacles, cutoff, cands);
  for (const auto& c : cands) {
    const Posed& pp = parts[c.part];
    const Posed& op = obstacles[c.obstacle];
    ClearanceResult pair;
    if (!pair_distance(c.part, pp, c.obstacle, op, cutoff, pair)) continue;
    if (pair.distance == 0.0) pair_collides(c.part, pp, c.obstacle, op, pair);
    out.push_back(pair);
  }
}

}  // namespace dmu
