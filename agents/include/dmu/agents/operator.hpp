#pragma once
// The human operator as one more agent (paper §III.B, "Operator agent"): the deflection of a
// 6-axis device, mapped onto the leading body's DOFs (the manikin's trunk x_op, y_op, θ_op, a
// robot's base, all six of a carried part), sent as a contribution the blackboard normalises
// like any other; buttons place intermediate targets. The device is behind InputSource: the
// SpaceMouse bridge, the keyboard and a replayed recording all feed the same agent.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <iosfwd>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/operator_input.hpp"

namespace dmu {

// One device axis onto one DOF: with v = sensitivity * value, delta(dof) += weight * (the part
// of v beyond the dead zone).
struct AxisBinding {
  int axis = 0;  // 0..5: tx ty tz rx ry rz
  std::string dof;
  double weight = 1.0;  // sign and relative weight
};

struct OperatorMapping {
  std::vector<AxisBinding> axes;
  // Device units, after sensitivity: smaller deflections count as none (a SpaceMouse at rest
  // reads a few units off zero).
  double dead_zone = 20.0;
  // Scales the device's values before the dead zone: a higher sensitivity needs a lighter
  // touch. It gives no speed: the blackboard normalises the contribution to Δpos/Δor.
  double sensitivity = 1.0;
  // A group (translation or rotation) whose strongest deflection is below this fraction of the
  // other group's is dropped: the device's crosstalk, not the operator's intent. 0: keep all.
  double crosstalk = 0.3;
  std::optional<int> place_button = 0;  // places an intermediate target where the actor is
  std::optional<int> next_button = 1;   // places the next intermediate target of the list
};

// The axis names, for --map and messages: tx ty tz rx ry rz.
const std::array<std::string, 6>& axis_names();

// The natural mapping for the DOFs an operator agent may drive. spacenavd's frame is x right,
// y up, z toward the user; the world's is x right, y forward (away from the user), z up:
// tx -> x, -tz -> y, ty -> z, rx -> roll, -rz -> pitch, ry -> yaw (or theta).
std::vector<AxisBinding> default_bindings(const std::vector<std::string>& dofs);

// Parses "tx:x,-tz:y,ry:theta" (an optional sign or weight before the axis: "-0.5ry:theta").
// Throws std::invalid_argument naming what is wrong.
std::vector<AxisBinding> parse_bindings(const std::string& text);

// Where the operator's events come from. take() hands over the events the agent should apply
// at `tick`: live sources what arrived since the last call, a replay what its file gives up to
// that tick (or that time).
class InputSource {
 public:
  virtual ~InputSource() = default;
  virtual void take(std::uint64_t tick, std::vector<InputEvent>& out) = 0;
  // The source's news for the blackboard's log ("spacenavd lost: input zeroed"); empty: none.
  virtual std::string status() const { return {}; }
  // A replay that has given every event; live sources never are.
  virtual bool finished() const { return false; }
};

// Filled by a device thread, emptied by the agent. Thread-safe.
class LiveInput final : public InputSource {
 public:
  void push(const InputEvent& e);
  // The device is gone: a zero motion goes in (the deadman), and `why` becomes the status.
  void lost(const std::string& why);
  void set_status(const std::string& status);
  void take(std::uint64_t tick, std::vector<InputEvent>& out) override;
  std::string status() const override;

 private:
  static constexpr std::size_t kMaxQueued = 256;
  mutable std::mutex mutex_;
  std::deque<InputEvent> queue_;
  std::string status_;
};

// A recording played back by tick (deterministic: the same file, the same contributions at the
// same ticks, so a lockstep run repeats exactly) or by wall time since the first take().
class ReplayInput final : public InputSource {
 public:
  enum class Clock { Ticks, Time };
  ReplayInput(std::vector<RecordedEvent> events, Clock clock);
  void take(std::uint64_t tick, std::vector<InputEvent>& out) override;
  bool finished() const override { return next_ == events_.size(); }

 private:
  std::vector<RecordedEvent> events_;
  Clock clock_;
  std::size_t next_ = 0;
  std::optional<std::chrono::steady_clock::time_point> start_;
};

// The operator agent: applies its source's events, then contributes the held deflection.
// With `record`, every event it applies is written there with the tick it was applied at.
struct OperatorParams {
  std::size_t actor = 0;
  OperatorMapping mapping;
  // The list the next-button walks through: positions (x, y, z) with their names.
  std::vector<std::pair<std::string, std::array<double, 3>>> targets;
  // Their orientations (roll, pitch, yaw), in the same order: an intermediate target taken
  // from a scenario target keeps the target's orientation.
  std::vector<std::optional<std::array<double, 3>>> target_orientations;
  double tolerance = 0.05;  // of the intermediate targets it places, metres
  // The place button also records the actor's root orientation (roll, pitch, yaw), so that
  // the actor must come back turned as it was (a part's pose the operator found).
  bool place_orientation = false;
  double orientation_tolerance = kDefaultOrientationTolerance;  // radians
};

class OperatorAgent final : public AgentAlgorithm {
 public:
  // Throws AgentConfigError when a binding names a DOF the agent may not drive.
  OperatorAgent(const SessionDescription& d, std::size_t agent, OperatorParams p,
                InputSource& source, std::ostream* record = nullptr);
  void compute(const StateData& state, Contribution& out) override;
  std::string status_message() const override;

  const std::array<double, 6>& axes() const { return axes_; }

 private:
  const Actor& actor_;
  std::string actor_name_;
  OperatorParams p_;
  InputSource& source_;
  std::ostream* record_;
  std::optional<std::chrono::steady_clock::time_point> record_start_;
  std::array<double, 6> axes_{};
  std::size_t next_target_ = 0;
  std::uint64_t resets_ = 0;        // the state's reset count next_target_ belongs to
  std::vector<InputEvent> events_;  // scratch
  std::vector<std::optional<std::size_t>> dof_of_binding_;
};

// The operator agent's parameters from its scenario params ({map: "tx:x,...", dead_zone: N,
// sensitivity: S, place_button: N, next_button: N, targets: [names], tolerance: m}); the
// bridge's command line may change them after. Throws AgentConfigError.
OperatorParams operator_params(const SessionDescription& d, std::size_t agent);

}  // namespace dmu
