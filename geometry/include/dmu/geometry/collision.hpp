#pragma once
// The paper's collision criterion (Fig. 11c): l = Σ lᵢ, the total length of the intersection
// line between two triangulated surfaces. FCL's OBBRSS hierarchy finds the candidate triangle
// pairs; each pair's segment comes from an exact triangle–triangle intersection.

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>

#include <Eigen/Geometry>
#include <memory>
#include <utility>
#include <vector>

#include "dmu/geometry/geometry.hpp"

namespace dmu {

enum class ContactKind { None, Crossing, Touching, Coplanar };

struct TriangleIntersection {
  ContactKind kind = ContactKind::None;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();  // the segment
  // The pair's triangles in their meshes (set by evaluate_pairs; 0 from intersect_triangles).
  std::uint32_t triangle_a = 0, triangle_b = 0;
  double length() const { return kind == ContactKind::Crossing ? (b - a).norm() : 0.0; }
};

// Exact up to rounding for any pair. Only surfaces that cross give a segment: each triangle
// must have vertices strictly on both sides of the other's plane. Touching (a vertex or an
// edge lying in the other surface) and coplanar pairs are reported without length;
// degenerate (zero-area) triangles never intersect.
TriangleIntersection intersect_triangles(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                         const Eigen::Vector3d& p2, const Eigen::Vector3d& q0,
                                         const Eigen::Vector3d& q1, const Eigen::Vector3d& q2);

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

// A mesh and its bounding-volume hierarchy, in the mesh's own frame. Immutable; shared by
// every query on that body.
class CollisionModel {
 public:
  explicit CollisionModel(Mesh mesh);
  const Mesh& mesh() const { return mesh_; }
  const std::shared_ptr<Bvh>& bvh() const { return bvh_; }
  double radius() const { return radius_; }

 private:
  Mesh mesh_;
  std::shared_ptr<Bvh> bvh_;
  double radius_ = 0.0;
};

using TrianglePair = std::pair<std::uint32_t, std::uint32_t>;

struct CollisionResult {
  double length = 0.0;                         // l = Σ lᵢ
  std::size_t crossing_pairs = 0;              // triangle pairs whose surfaces cross (lᵢ > 0)
  std::size_t touching_pairs = 0;              // pairs that only touch or lie on each other
  std::vector<TriangleIntersection> segments;  // filled on request
  bool colliding() const { return crossing_pairs > 0; }
};

// How far the points of `a` may move, in a's own frame, for the candidates to stay a
// superset: a uniform margin, plus rigid motions (translation dt; rotation by an angle θ about a
// unit axis w, with reach = θ times the largest distance of a's points from its origin). A box
// axis u of `a` grows by margin + max over the motions of |u·dt| + reach·|u × w| — the most a
// point can move along u — so motions that are, say, horizontal grow nothing vertically.
struct MotionBound {
  double margin = 0.0;
  struct Motion {
    Eigen::Vector3d dt = Eigen::Vector3d::Zero();
    double reach = 0.0;
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  };
  std::vector<Motion> motions;
};

// Candidate pairs of triangles of `a` (at pose_a) and `b` (at pose_b) whose bounding volumes
// come within `margin` of each other. With margin = 0, a superset of the intersecting pairs;
// with margin δ, a superset of the pairs that can intersect after `a` moves by up to δ.
void find_candidate_pairs(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                          const CollisionModel& b, const Eigen::Isometry3d& pose_b, double margin,
                          std::vector<TrianglePair>& out);
// The same with a bound per box axis: a superset of the pairs that can intersect after any
// of the motions.
void find_candidate_pairs(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                          const CollisionModel& b, const Eigen::Isometry3d& pose_b,
                          const MotionBound& bound, std::vector<TrianglePair>& out);

// l over the given candidate pairs only.
CollisionResult evaluate_pairs(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                               const CollisionModel& b, const Eigen::Isometry3d& pose_b,
                               const std::vector<TrianglePair>& pairs, bool want_segments = false);

// l(pose_a · A, pose_b · B).
CollisionResult collision_length(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                                 const CollisionModel& b, const Eigen::Isometry3d& pose_b,
                                 bool want_segments = false);

}  // namespace dmu
