#pragma once
// An actor's bodies against everything else in the scene (static bodies and the bodies of the
// other actors), and the finite-difference gradient of the collision length with respect to
// the actor's DOFs (paper §III.B, repulsion agent).

#include <optional>
#include <vector>

#include "dmu/geometry/collision.hpp"
#include "dmu/model/model.hpp"

namespace dmu {

// The frame a body hangs from: 0 for a rigid actor's root, else its link's index in the actor's
// kinematic model (a GeometryError for a link the model does not have).
std::size_t body_frame(const Actor& actor, const Body& body);

struct CollisionGradient {
  double length = 0.0;              // l at q
  std::size_t crossing_pairs = 0;   // at q
  std::vector<double> gradient;     // ∂l/∂q_j for the requested DOFs, in their order
  std::size_t candidate_pairs = 0;  // pairs within the finite-difference margin
  std::size_t evaluations = 0;      // evaluations of l (1 + 2 per DOF when colliding)
};

// A piece of an intersection line, for display: world frame, with the bodies whose surfaces
// cross there (indices into SceneModel::bodies; -1 for a surface that is no body, such as a
// view cone).
struct ContactSegment {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  int body_a = -1, body_b = -1;
};

// Which body a triangle of a merged mesh came from: the meshes of several bodies appended in
// order, each starting at a first triangle.
class BodyRanges {
 public:
  void add(std::uint32_t first_triangle, int body) { ranges_.emplace_back(first_triangle, body); }
  int body_of(std::uint32_t triangle) const;  // -1 when empty

 private:
  std::vector<std::pair<std::uint32_t, int>> ranges_;  // ascending first triangles
};

// What a sweep found along a straight motion (ActorCollision::sweep).
struct SweepResult {
  // Whether the actor's surfaces cross anything at some evaluated configuration in (q0, q1].
  bool colliding = false;
  double first = 1.0;           // the interpolation parameter of the first crossing
  std::size_t evaluations = 0;  // configurations evaluated, q1 included
  double bound = 0.0;           // how far a point of the actor's bodies can move, metres
  // At the evaluated configuration that crossed deepest: the depth estimate (depth()) and the
  // two bodies (indices into SceneModel::bodies).
  double depth = 0.0;
  int body_a = -1, body_b = -1;
};

// Reused between calls so that a gradient allocates nothing once warm.
struct CollisionWorkspace {
  std::vector<std::vector<TrianglePair>> pairs;  // per obstacle
  std::vector<double> q;
};

class ActorCollision {
 public:
  // The actor's bodies, one collision model per frame they hang from (the root, or each link
  // of an articulated actor), against the static bodies merged into one model and the bodies
  // of every other actor, as moving obstacles.
  ActorCollision(const SceneModel& model, std::size_t actor);

  bool has_geometry() const { return !parts_.empty(); }
  // The first part (a rigid actor's only one).
  const CollisionModel& mobile() const { return parts_.front().model; }
  std::size_t part_count() const { return parts_.size(); }
  std::size_t obstacle_triangles() const;

  CollisionResult evaluate(const Configuration& q, bool want_segments = false) const;
  // The intersection line at q, segment by segment, with the bodies on both sides.
  std::vector<ContactSegment> contact_lines(const Configuration& q) const;

  // Central differences: (l(q + h e_j) - l(q - h e_j)) / 2h per DOF j. One traversal of the
  // hierarchies collects every pair within the largest displacement the steps can cause; the
  // 2n perturbed evaluations then test only those pairs. When l(q) = 0 the gradient is zero
  // and nothing else is evaluated.
  CollisionGradient gradient(const Configuration& q, const std::vector<std::size_t>& dofs,
                             const std::vector<double>& steps, CollisionWorkspace& ws) const;

  // The straight motion from q0 to q1 in joint space (every actor's DOFs, continuous angles the
  // short way, as the blackboard moves them), evaluated so that no point of any body moves more
  // than `resolution` between two evaluated configurations: ceil(bound / resolution) of them,
  // q1 last. One traversal per part and obstacle collects every triangle pair the whole motion
  // can bring together (the margin is the motion bound of both sides); the sub-steps test only
  // those. Stops at the first crossing unless `all` (then the deepest crossing is kept).
  SweepResult sweep(const Configuration& q0, const Configuration& q1, double resolution,
                    bool all = false) const;

  // An upper bound of how far any point of the actor's bodies moves along the straight motion
  // from q0 to q1 (translations, plus each rotation's angle times the lever arm it turns).
  double motion_bound(const std::vector<double>& q0, const std::vector<double>& q1) const;

  // How deep the surfaces cross at q: over the crossing triangle pairs, the larger depth of one
  // triangle's vertices behind the other's plane (the smaller of the two sides, each vertex
  // measured as its distance to the other triangle). An estimate in metres, 0 when nothing
  // crosses; the bodies of the deepest pair.
  double depth(const Configuration& q, int* body_a = nullptr, int* body_b = nullptr) const;

  // Default finite-difference steps: 1/1000 of the actor's size for translations, the
  // rotation that moves its farthest point by as much for rotations.
  double default_step(std::size_t dof) const;

 private:
  struct Part {
    CollisionModel model;
    std::size_t frame;  // index into frame_poses() of the actor
    BodyRanges bodies;
  };
  struct Obstacle {
    CollisionModel model;
    std::optional<std::size_t> actor;  // empty: static, world frame
    std::size_t frame = 0;
    BodyRanges bodies;
  };
  // Whether part p and obstacle i may touch (Body::may_touch): their pair is not evaluated.
  bool allowed(std::size_t p, std::size_t i) const { return allowed_[i * parts_.size() + p]; }
  std::vector<char> allowed_;  // obstacles x parts
  Eigen::Isometry3d obstacle_pose(const Obstacle& o, const Configuration& q) const;
  // visit(part, its pose, obstacle, its pose, their collision_length) for every pair evaluated
  // at q, obstacles outer, parts inner (the order the sums depend on).
  template <class Visit>
  void for_each_pair(const Configuration& q, bool want_segments, Visit&& visit) const;
  // Largest distance of a point of the actor from its root origin, at q.
  double reach(const std::vector<Eigen::Isometry3d>& frames) const;
  // Motion bound of any actor's frame-hung part (per actor, computed from the model).
  struct Levers {
    // Per DOF of the actor: the most a point of any of its bodies can move per unit of that DOF
    // (1 for a translation; the lever arm for a rotation).
    std::vector<double> per_dof;
  };
  static Levers levers_of(const Actor& actor, const std::vector<const Mesh*>& meshes,
                          const std::vector<std::size_t>& frames);
  std::vector<Levers> levers_;  // per actor of the model (empty for actors without bodies)
  static double bound(const Actor& actor, const Levers& levers, const std::vector<double>& q0,
                      const std::vector<double>& q1);

  std::vector<Actor> actors_;  // a copy: the model this was built from may move
  std::size_t actor_;
  std::vector<Part> parts_;
  std::vector<Obstacle> obstacles_;
  double size_ = 1.0;  // the actor's extent at its neutral configuration
};

}  // namespace dmu
