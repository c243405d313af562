#pragma once
// Elementary agents (paper §III.B): each is a small algorithm over the immutable session
// description plus its own workspace. The agent runtime calls compute() on every state at
// which the agent is due.

#include <array>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dmu/core/ik.hpp"
#include "dmu/core/messages.hpp"
#include "dmu/core/orientation.hpp"
#include "dmu/core/scene_clearance.hpp"
#include "dmu/core/scene_collision.hpp"
#include "dmu/core/visibility.hpp"

namespace dmu {

class AgentAlgorithm {
 public:
  virtual ~AgentAlgorithm() = default;
  // Fills out.deltas (a direction; the blackboard normalises it) and out.diagnostics.
  // Leaving deltas empty means "nothing to do" — still an answer in lockstep.
  virtual void compute(const StateData& state, Contribution& out) = 0;
  // What the agent wants the blackboard to log about itself (its status message); the runtime
  // announces a change after compute().
  virtual std::string status_message() const { return {}; }
  // What a viewer draws of the agent's work at `state`, after compute() at the same state: the
  // intersection lines it found. Called only while a viewer watches, so it may cost an extra
  // evaluation; it must not change later contributions (lockstep runs stay identical).
  virtual void display(const StateData& state, std::vector<ContactSegment>& lines) const {
    (void)state;
    (void)lines;
  }
};

// Bad agent parameters in a scenario, or an agent that does not fit its actor.
class AgentConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct HeadParams;
struct VisibilityParams;
// The parameters of a head or visibility agent of the description, as make_agent() reads
// them (the viewer draws comfort bands and cones from them). Throw AgentConfigError.
HeadParams head_params(const SessionDescription& description, std::size_t agent);
VisibilityParams visibility_params(const SessionDescription& description, std::size_t agent);

// The kinds this build knows, for --help and error messages.
const std::vector<std::string>& agent_kinds();

// Builds the algorithm for description.agents[agent]. Throws AgentConfigError.
std::unique_ptr<AgentAlgorithm> make_agent(const SessionDescription& description,
                                           std::size_t agent);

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

// Head orientation ("Cone", paper §III.B): turns the head joints so that the vision axis y_s
// (the y axis of the eye link) becomes collinear with u, the eye→target direction: a damped
// least-squares step on the eye's angular Jacobian, without the DOFs that sit at a limit in the
// direction they would move. With a third head DOF the spare motion pulls toward the middle of
// the comfort range. Quiet once the gaze error is below Δor/2.
struct HeadParams {
  std::size_t actor = 0;
  std::size_t eye_link = 0;
  std::vector<std::size_t> dofs;                   // actor DOF indices of the head joints driven
  std::vector<std::pair<double, double>> comfort;  // per driven DOF, radians
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
};

class HeadAgent final : public AgentAlgorithm {
 public:
  HeadAgent(const SessionDescription& d, HeadParams p);
  void compute(const StateData& state, Contribution& out) override;

 private:
  const Actor* actor_;  // points into actors_
  std::vector<Actor> actors_;
  HeadParams p_;
  std::vector<std::string> names_;
};

// Visibility ("Visual", paper §III.B): the cone from the eye to a disc of radius ε_c around
// the target, and the segment to it, must meet no static body — all the way to the target, or
// to the face of the target's body (visibility.hpp). Contribution, while they meet one: the
// negative gradient, over the DOFs it may drive (the trunk's root DOFs, and head joints where
// turning helps), by central differences, of the length of the cone's sight lines inside
// matter (sightline_inside_length; docs/architecture.md says why not the surface's
// intersection line), or of the surface's line when no sight line is inside; nothing when the
// view is free. ε_c adapts each time it computes (visibility.hpp) between cone_min and
// cone_max. Its own and other actors' bodies are the verdict's to judge: moving the trunk moves
// the hands with it.
struct VisibilityParams {
  std::size_t actor = 0;
  std::size_t eye_link = 0;
  std::vector<std::size_t> dofs;
  std::vector<double> steps;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  std::string target_body;                  // the static body the target lies on, or empty
  double cone_min = 0.02, cone_max = 0.10;  // metres, radius of the disc at the target
};

class VisibilityAgent final : public AgentAlgorithm {
 public:
  VisibilityAgent(const SessionDescription& d, VisibilityParams p);
  void compute(const StateData& state, Contribution& out) override;
  // The cone's intersection line with the environment at the current ε_c, in front of the
  // target's face.
  void display(const StateData& state, std::vector<ContactSegment>& lines) const override;
  double cone_radius() const { return radius_; }
  bool has_environment() const { return environment_.has_value(); }

 private:
  Eigen::Isometry3d eye_pose(const std::vector<double>& q) const;
  double cone_length(const SightRegion& region) const;
  // What the gradient descends: the sight lines' length inside matter, or the cone surface's
  // intersection-line length.
  double criterion(const Eigen::Vector3d& apex, bool surface) const;

  std::vector<Actor> actors_;
  VisibilityParams p_;
  std::vector<std::string> names_;
  std::optional<CollisionModel> environment_;
  BodyRanges environment_bodies_;
  TargetSurface surface_;
  double radius_;
};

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

// A constant push on some DOFs — a disturbance in demonstrations, and the "trivial agent"
// of the benchmarks.
class ConstantAgent final : public AgentAlgorithm {
 public:
  explicit ConstantAgent(std::vector<std::pair<std::string, double>> delta)
      : delta_(std::move(delta)) {}
  void compute(const StateData& state, Contribution& out) override;

 private:
  std::vector<std::pair<std::string, double>> delta_;
};

}  // namespace dmu
