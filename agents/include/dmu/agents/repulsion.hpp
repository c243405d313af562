#pragma once
#include <limits>
#include <optional>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/model/scene_clearance.hpp"
#include "dmu/model/scene_collision.hpp"

namespace dmu {

// Repulsion, in one of two modes.
// - clearance (the default): acts before contact. Within the safety distance d0 of the
//   nearest bodies (ActorClearance) it pushes along -∇U of Khatib's potential
//   U = Σ ½η(1/dᵢ - 1/d0)² over the pairs nearer than d0; ∇dᵢ comes from the pair's nearest
//   points and the motion of the actor's point under each DOF. The blackboard normalises every
//   contribution, so the potential's growth is sent as the contribution's weight instead:
//   η·d0·(1/d - 1/d0) for the nearest pair that pushes (0 at d0, 1 at d0/2 with η = 1, up to
//   max_weight), which outweighs the other agents' steps toward the obstacle before contact.
//   When the actor nevertheless intersects something, it falls back to the line mode's -∇l
//   (at max_weight) so that it still gets out.
// - line (the paper's §III.B, Fig. 11c): contribution -∇l, the gradient of the length of the
//   intersection line between the actor's bodies and everything else, by central differences
//   on the DOFs it may drive, at weight 1. Nothing when the actor collides with nothing.
struct RepulsionParams {
  enum class Mode { Clearance, Line } mode = Mode::Clearance;
  // d0, metres; empty: `safety_factor` times the state's Δpos, at each state.
  std::optional<double> safety_distance;
  double safety_factor = 5.0;
  double gain = 1.0;        // η
  double max_weight = 4.0;  // at most Limits::max_weight
};

// What the clearance mode would send at a configuration.
struct ClearancePush {
  std::vector<double> direction;  // -∇U over the agent's DOFs, in their order; zeros: nothing
  double nearest = std::numeric_limits<double>::infinity();  // of the pairs that push
  bool touching = false;  // a pair at distance 0 (its direction from differences)
  double weight = 0.0;    // the contribution's weight; 0 when nothing pushes
};

class RepulsionAgent final : public AgentAlgorithm {
 public:
  RepulsionAgent(const SessionDescription& d, std::size_t actor, std::vector<std::size_t> dofs,
                 std::vector<std::optional<double>> steps, RepulsionParams params = {});
  void compute(const StateData& state, Contribution& out) override;
  void display(const StateData& state, std::vector<ContactSegment>& lines) const override;
  const ActorCollision& collision() const { return collision_; }
  const ActorClearance& clearance() const { return clearance_; }
  const RepulsionParams& params() const { return params_; }
  double safety_distance(double delta_pos) const {
    return params_.safety_distance.value_or(params_.safety_factor * delta_pos);
  }
  // The clearance mode's push at q with d0 = `safety`; `near` receives every pair nearer than
  // d0. Pairs that touch (distance 0) take their gradient from central differences of the
  // clearance. Pairs that cannot come nearer by these DOFs push nothing: those whose gradient
  // is below 1e-3 m per metre or radian, and those separated by a horizontal plane when the DOFs
  // move the actor's body only horizontally (a foot on a floor panel beside the next one, a
  // planar mobile above a floor).
  ClearancePush clearance_push(const Configuration& q, double safety,
                               std::vector<ClearanceResult>& near) const;

 private:
  void compute_line(const StateData& state, Contribution& out);

  std::size_t actor_;
  std::vector<Actor> actors_;  // frame poses of the actor under each DOF's step
  ActorCollision collision_;
  ActorClearance clearance_;
  RepulsionParams params_;
  std::vector<std::size_t> dofs_;
  std::vector<std::string> names_;
  std::vector<double> steps_;
  CollisionWorkspace workspace_;
  std::vector<ClearanceResult> near_;
};

// The kind's registry entry (kinds.cpp lists it).
struct AgentKind;
AgentKind repulsion_kind();

}  // namespace dmu
