#pragma once
// An actor's bodies against everything else in the scene (static bodies and the bodies of the
// other actors), and the finite-difference gradient of the collision length with respect to
// the actor's DOFs (paper §III.B, repulsion agent).

#include <optional>
#include <vector>

#include "dmu/core/collision.hpp"
#include "dmu/core/model.hpp"

namespace dmu {

struct CollisionGradient {
  double length = 0.0;              // l at q
  std::size_t crossing_pairs = 0;   // at q
  std::vector<double> gradient;     // ∂l/∂q_j for the requested DOFs, in their order
  std::size_t candidate_pairs = 0;  // pairs within the finite-difference margin
  std::size_t evaluations = 0;      // evaluations of l (1 + 2 per DOF when colliding)
};

// Reused between calls so that a gradient allocates nothing once warm.
struct CollisionWorkspace {
  std::vector<std::vector<TrianglePair>> pairs;  // per obstacle
  std::vector<double> q;
};

class ActorCollision {
 public:
  // Merges the actor's bodies into one model (actor frame) and the static bodies into another
  // (world frame); each other actor with bodies is a moving obstacle.
  ActorCollision(const SceneModel& model, std::size_t actor);

  bool has_geometry() const { return mobile_.has_value(); }
  const CollisionModel& mobile() const { return *mobile_; }
  std::size_t obstacle_triangles() const;

  CollisionResult evaluate(const Configuration& q, bool want_segments = false) const;

  // Central differences: (l(q + h e_j) - l(q - h e_j)) / 2h per DOF j. One traversal of the
  // hierarchies collects every pair within the largest displacement the steps can cause; the
  // 2n perturbed evaluations then test only those pairs. When l(q) = 0 the gradient is zero
  // and nothing else is evaluated.
  CollisionGradient gradient(const Configuration& q, const std::vector<std::size_t>& dofs,
                             const std::vector<double>& steps, CollisionWorkspace& ws) const;

  // Default finite-difference steps: 1/1000 of the mobile's size for translations, the
  // rotation that moves its farthest point by as much for rotations.
  double default_step(std::size_t dof) const;

 private:
  struct Obstacle {
    CollisionModel model;
    std::optional<std::size_t> actor;  // empty: static, world frame
  };
  Eigen::Isometry3d obstacle_pose(const Obstacle& o, const Configuration& q) const;

  std::vector<Actor> actors_;  // a copy: the model this was built from may move
  std::size_t actor_;
  std::optional<CollisionModel> mobile_;
  std::vector<Obstacle> obstacles_;
};

}  // namespace dmu
