#pragma once
#include <optional>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/model/ik.hpp"

namespace dmu {

// Inverse kinematics (the robot's attraction on its joints, paper §II.E): a damped
// least-squares direction (ik.hpp) that takes a point of a link (the tool tip) to the target,
// with one of the link's axes along a given direction; quiet within its tolerances. It keeps
// the chain in its aspect: a step that, normalised to Δor as the blackboard will apply it,
// would change the sign of det J or come near a singularity is not sent (diagnostic
// aspect_blocked). It waits while the target is beyond the chain's reach (out_of_reach).
struct IkAgentParams {
  std::size_t actor = 0;
  std::vector<std::size_t> dofs;
  IkTarget target;
  std::optional<double> tolerance;     // metres; default Δpos / 2
  double orientation_tolerance = 0.0;  // radians; default Δor
  bool has_orientation_tolerance = false;
  // From the chain's first joint: beyond this the agent waits (default: the sum of the chain's
  // joint offsets, an upper bound of what it reaches).
  std::optional<double> reach;
  // A goal carried by another actor (the hands on a part): its point `on_point`, in that
  // actor's root frame, wherever the actor is at the state (then target.position is unused).
  std::optional<std::size_t> on_actor;
  Eigen::Vector3d on_point = Eigen::Vector3d::Zero();
  IkOptions options;
};

class IkAgent final : public AgentAlgorithm {
 public:
  IkAgent(const SessionDescription& d, IkAgentParams p);
  void compute(const StateData& state, Contribution& out) override;

 private:
  std::vector<Actor> actors_;
  IkAgentParams p_;
  std::vector<std::string> names_;
  std::optional<int> aspect_;  // the aspect of the first state it saw (after the last jump)
  std::uint64_t moves_ = 0;    // the state's move count aspect_ belongs to
  // The chain's reach: from its first joint, the sum of the joint offsets to the tool point.
  // Farther targets wait for the base to come closer (pulling a stretched arm toward them would
  // only drive it into its boundary singularity).
  std::size_t first_joint_ = 0;
  double reach_ = 0.0;
};

// The kind's registry entry (kinds.cpp lists it).
struct AgentKind;
AgentKind ik_kind();

}  // namespace dmu
