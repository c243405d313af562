#pragma once
// Clearance: how far an actor's bodies are from everything else in the scene (static bodies and
// the bodies of the other actors), per pair of bodies, from FCL distance queries on each body's
// own OBBRSS hierarchy. What the repulsion agent's clearance mode pushes with before contact,
// and what a report's minimum clearance along a path is measured with.
//
// FCL's mesh–mesh distance measures between surfaces: intersecting triangles give 0 (never a
// negative depth; the nearest points it returns then are meaningless and are replaced by a
// contact point of fcl::collide), and a body wholly inside another, no surfaces crossing, gives
// the positive distance between the surfaces and no collision, as ActorCollision does.
// fcl::collide counts triangles that only touch (a box standing on another) as intersecting,
// where the collision line (ActorCollision) sees a touch without length.

#include <Eigen/Geometry>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "dmu/geometry/collision.hpp"
#include "dmu/model/model.hpp"

namespace dmu {

struct ClearanceResult {
  // Smallest distance between the actor's bodies and anything else (static bodies, other
  // actors' bodies); 0 when touching or intersecting.
  double distance = std::numeric_limits<double>::infinity();
  bool colliding = false;  // some pair intersects (fcl::collide)
  // Indices into SceneModel::bodies: the actor's body and the other one of the nearest (or an
  // intersecting) pair; -1 when no pair was within the cutoff.
  int body_a = -1, body_b = -1;
  // Nearest points, world frame; a contact point (both the same) for an intersecting pair.
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero(), point_b = Eigen::Vector3d::Zero();
  // The two bodies' world boxes (bounds of their vertices, not always tight): what a caller needs
  // to tell, say, a body standing above another.
  Eigen::AlignedBox3d box_a, box_b;
};

class ActorClearance {
 public:
  // The same pairs ActorCollision considers: the actor's bodies (per body, posed by
  // frame_poses) against every static body and every other actor's body, minus Body::may_touch
  // pairs; the actor's own bodies are not checked against each other.
  ActorClearance(const SceneModel& model, std::size_t actor);

  bool has_geometry() const { return !parts_.empty(); }
  std::size_t pair_count() const;  // pairs considered (may_touch ones left out)

  // Pairs whose bounding volumes are farther than `cutoff` apart may be skipped: then the
  // result is >= cutoff (distance = inf when nothing is within cutoff).
  ClearanceResult evaluate(const Configuration& q,
                           double cutoff = std::numeric_limits<double>::infinity()) const;
  // Every pair within `cutoff` (distance < cutoff), for a potential that sums over near
  // obstacles; `out` is cleared first. Intersecting pairs come with distance 0, colliding.
  void near_pairs(const Configuration& q, double cutoff, std::vector<ClearanceResult>& out) const;

  // The frame (index into frame_poses() of the actor) the actor's body `body` (an index into
  // SceneModel::bodies) hangs from; empty for a body that is not one of the actor's.
  std::optional<std::size_t> frame_of(int body) const;

 private:
  // One body with its hierarchy and its axis-aligned box in its own frame.
  struct Piece {
    std::shared_ptr<const Bvh> bvh;
    std::optional<std::size_t> actor;  // empty: static, world frame
    std::size_t frame = 0;
    int body = -1;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero(), half = Eigen::Vector3d::Zero();
  };
  struct Posed {
    Eigen::Isometry3d pose;
    Eigen::Vector3d lo, hi;  // world box
  };
  struct Candidate {
    double bound;  // lower bound on the pair's distance (their world boxes' distance)
    std::size_t part, obstacle;
  };
  void pose_all(const Configuration& q, std::vector<Posed>& parts,
                std::vector<Posed>& obstacles) const;
  void candidates(const std::vector<Posed>& parts, const std::vector<Posed>& obstacles,
                  double cutoff, std::vector<Candidate>& out) const;
  // Distance of one pair if below `limit` (result untouched otherwise); true when set.
  bool pair_distance(std::size_t p, const Posed& pp, std::size_t o, const Posed& op, double limit,
                     ClearanceResult& r) const;
  // Whether the pair intersects (fcl::collide); sets r to it when it does.
  bool pair_collides(std::size_t p, const Posed& pp, std::size_t o, const Posed& op,
                     ClearanceResult& r) const;
  bool allowed(std::size_t p, std::size_t o) const { return allowed_[o * parts_.size() + p]; }

  std::vector<Actor> actors_;  // a copy: the model this was built from may move
  std::size_t actor_;
  std::vector<Piece> parts_, obstacles_;
  std::vector<char> allowed_;  // obstacles x parts: may touch, not considered
};

}  // namespace dmu
