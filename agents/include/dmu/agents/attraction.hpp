#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/model/orientation.hpp"

namespace dmu {

// Attraction (paper §III.B): turns the actor's forward axis y_m (world direction
// (-sin θ, cos θ)) toward the target's floor projection and moves x, y toward it. Acts only
// on the DOFs it may drive among x, y and theta; each part stops once within its dead band
// (default Δpos/2 and Δor/2), where a normalised step would only overshoot.
// An intermediate target in the state (Waypoint, placed by the operator or dmu-ctl) comes first:
// while the actor has one, it is the goal, without stand-off.
// Orientation (the target's or the waypoint's, when it has one): an actor with a roll or pitch
// root DOF turns its driven roll, pitch, yaw along the shortest rotation to it all the way
// (rpy_rates); a planar actor (theta, or yaw alone) heads toward the target as above and, once
// its position is within the dead band, turns to the target's yaw. Quiet within the heading
// dead band.
struct AttractionParams {
  std::size_t actor = 0;
  std::string actor_name;
  std::optional<std::size_t> x, y, z, theta;  // DOF indices the agent drives
  std::string heading = "theta";              // the heading DOF's name: theta or yaw
  double target_x = 0.0, target_y = 0.0, target_z = 0.0;
  std::optional<double> position_deadband;  // metres; default Δpos / 2
  double standoff = 0.0;                    // metres: stop this far from the target
  // Follow another actor instead of a fixed target: its x, y (and z) DOFs at the state.
  std::optional<std::size_t> follow_actor;
  std::optional<std::size_t> follow_x, follow_y, follow_z;
  std::optional<double> heading_deadband;  // radians; default Δor / 2
  // Intermediate targets (the paper's operator help), passed in order before the target:
  // each counts as passed once within via_tolerance (the stand-off is for the target only).
  std::vector<std::array<double, 3>> via;
  double via_tolerance = 0.05;                              // metres
  std::optional<std::array<double, 3>> target_orientation;  // roll, pitch, yaw (radians)
  // The actor's roll, pitch, yaw root DOFs (theta as yaw), whether driven or not, and which of
  // them the agent drives; spatial: the actor has roll or pitch.
  std::array<std::optional<std::size_t>, 3> rpy_dofs;
  std::array<bool, 3> rpy_driven{false, false, false};
  std::array<std::string, 3> rpy_names;  // those DOFs' names
  bool spatial = false;
};

class AttractionAgent final : public AgentAlgorithm {
 public:
  explicit AttractionAgent(AttractionParams p) : p_(std::move(p)) {}
  void compute(const StateData& state, Contribution& out) override;

 private:
  AttractionParams p_;
  std::size_t next_via_ = 0;  // the agent's own progress: a restarted agent starts over
  std::uint64_t resets_ = 0;  // the state's reset count next_via_ belongs to
  Turner turner_;             // toward a goal orientation
  std::uint64_t moves_ = 0;   // the state's move count turner_ belongs to
};

// The kind's registry entry (kinds.cpp lists it).
struct AgentKind;
AgentKind attraction_kind();

}  // namespace dmu
