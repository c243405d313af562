#pragma once
// The blackboard's arbitration (paper §II.D): agent registry, activity rates, validation,
// normalisation of each contribution to Δpos / Δor, the sum in agent-id order, clamping.
// No I/O and no clock: the session loop decides when a tick ends.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dmu/model/ik.hpp"
#include "dmu/model/model.hpp"
#include "dmu/protocol/messages.hpp"

namespace dmu {

enum class Refusal : std::uint8_t {
  NonFinite,     // a delta or diagnostic is NaN or infinite
  UnknownAgent,  // the agent id is not registered
  WrongSession,  // computed for another session
  WrongActor,    // names an actor that is not the agent's
  UnknownDof,    // names a DOF the actor does not have
  DuplicateDof,  // names the same DOF twice
  ForbiddenDof,  // names a DOF this agent may not drive
  StaleTick,     // computed from a tick older than the current one
  FutureTick,    // claims a tick the blackboard has not published
  Oversize,      // more deltas, diagnostics or characters than the limits allow
  Paused,        // the agent is paused
  NotDue,        // the agent is not due at this tick (its rate)
  Duplicate,     // a second contribution for the same tick
  AgentLost,     // the agent is not (or no longer) alive
  WrongOrigin,   // sent by another process than the agent's latest incarnation
  BadWeight,     // a weight that is not > 0 or exceeds the limit
};
inline constexpr std::size_t kRefusalCount = 16;

std::string_view to_string(Refusal r);

// A serial chain whose aspect (the sign of its Jacobian's determinant, ik.hpp) the database
// keeps: a tick whose summed update would change it, or bring the chain to a singularity,
// leaves the chain's joints where they were (the rest of the update applies).
struct AspectGuard {
  std::size_t actor = 0;
  std::vector<std::size_t> dofs;  // the chain's joints, actor DOF indices
  IkTarget chain;                 // link, point and (for a 6 x n Jacobian) axis; goal unused
};

struct BlackboardParams {
  std::string session_id;
  double delta_pos = 0.01;
  double delta_or = 0.01;
  Limits limits;
  std::vector<AspectGuard> aspect_guards;
};

struct SubmitResult {
  std::optional<Refusal> refusal;  // empty: accepted
  std::string detail;              // what was wrong, for the log
  bool accepted() const { return !refusal; }
};

struct StepReport {
  std::uint64_t tick = 0;                   // the tick whose contributions were applied
  std::vector<std::size_t> contributors;    // agent indices, in id order
  bool clamped = false;                     // some DOF hit a limit
  std::vector<std::size_t> aspect_held;     // guards (indices) whose chain kept its joints
  std::vector<Waypoint> waypoints_reached;  // removed from the database at this tick
  std::vector<Waypoint> waypoints_added;    // placed by the tick's contributions
  // Placements the database could not take, with why (the contribution's motion applied).
  std::vector<std::pair<std::string, std::string>> waypoints_dropped;  // agent id, reason
};

class Blackboard {
 public:
  // Throws std::invalid_argument for an inconsistent set-up (unknown actor or DOF of an
  // agent, duplicate ids, rate 0, start outside the limits, non-finite Δ).
  Blackboard(SceneModel model, Configuration start, std::vector<AgentSpec> agents,
             BlackboardParams params);

  const SceneModel& model() const { return model_; }
  const Configuration& configuration() const { return q_; }
  std::uint64_t tick() const { return tick_; }
  double delta_pos() const { return params_.delta_pos; }
  const Limits& limits() const { return params_.limits; }
  double delta_or() const { return params_.delta_or; }
  const std::string& session_id() const { return params_.session_id; }

  // Agents sorted by id: this order is the summation order.
  const std::vector<AgentSpec>& agents() const { return agents_; }
  std::optional<std::size_t> agent_index(std::string_view id) const;
  bool alive(std::size_t agent) const { return alive_[agent]; }

  // Working (not paused), alive and tick % rate == 0.
  bool due(std::size_t agent, std::uint64_t tick) const;
  std::vector<std::size_t> due_agents() const;
  bool answered(std::size_t agent) const { return answered_[agent]; }

  SubmitResult submit(const Contribution& c);
  // Applies the accepted contributions of the current tick and advances to the next.
  StepReport step();

  // Control. All throw std::invalid_argument on a bad value; unknown ids give false.
  bool set_paused(std::string_view agent, bool paused);
  bool set_rate(std::string_view agent, std::uint32_t rate);
  void set_deltas(double delta_pos, double delta_or);
  void set_alive(std::size_t agent, bool alive);
  // The process the agent's contributions must come from (empty: any).
  void set_origin(std::size_t agent, std::string origin);
  const std::string& origin(std::size_t agent) const { return origin_[agent]; }
  // Replaces the configuration (operator "move the mobile", resume); clamps to limits.
  void set_configuration(Configuration q);
  // A resumed session (dmu-blackboard --resume): the database as journaled at `tick` — the
  // configuration (clamped), the intermediate targets exactly as they were (armed or not).
  // Nothing pending carries over. Throws std::invalid_argument for a configuration of another
  // shape or a waypoint of an unknown actor.
  void restore(std::uint64_t tick, Configuration q, std::vector<Waypoint> waypoints);

  // Intermediate targets. add_waypoint throws std::invalid_argument for an unknown actor, one
  // without x and y, a non-finite position, a tolerance that is not > 0, an orientation that is
  // not finite within one turn or that the actor cannot take (orientation_unreachable), an
  // orientation tolerance outside (0, pi], or a full list; it arms the waypoint unless the
  // actor is there already (waypoint_within).
  const std::vector<Waypoint>& waypoints() const { return waypoints_; }
  void add_waypoint(Waypoint w);
  // Removes the actor's index-th waypoint (in its own order), or all of them when `index` is
  // empty (every actor's when `actor` is empty too). Returns how many went.
  std::size_t remove_waypoints(std::string_view actor, std::optional<std::size_t> index);
  // Distance from the actor's position to the waypoint, in the DOFs the actor has.
  double waypoint_distance(const Waypoint& w) const;
  // Geodesic angle between the actor's root rotation and the waypoint's orientation (0 when it
  // has none).
  double waypoint_orientation_error(const Waypoint& w) const;
  // Within both tolerances: where a waypoint counts as reached.
  bool waypoint_within(const Waypoint& w) const;

  const std::array<std::uint64_t, kRefusalCount>& refusal_counts() const { return refusals_; }
  std::uint64_t refusal_count(Refusal r) const { return refusals_[static_cast<std::size_t>(r)]; }
  std::uint64_t accepted_count() const { return accepted_; }

 private:
  struct Pending {
    std::vector<double> delta;  // normalised, one entry per DOF of the agent's actor
  };
  SubmitResult refuse(Refusal r, std::string detail);
  void clamp(std::size_t actor, std::vector<double>& q, bool* clamped) const;

  SceneModel model_;
  Configuration q_;
  std::vector<AgentSpec> agents_;
  std::vector<std::size_t> agent_actor_;            // actor index per agent
  std::vector<std::vector<bool>> agent_may_drive_;  // per agent, per DOF of its actor
  std::vector<bool> alive_;
  std::vector<std::string> origin_;
  std::vector<Pending> pending_;  // per agent; `answered_` says which hold this tick's answer
  std::vector<bool> answered_;
  std::vector<bool> seen_;                        // scratch for submit()
  std::vector<std::size_t> index_;                // scratch for submit(): the DOF of each delta
  std::vector<std::vector<double>> held_before_;  // scratch for step(): guarded actors' q
  std::vector<Waypoint> waypoints_;
  std::vector<std::vector<Waypoint>> pending_waypoints_;   // per agent, with its answer
  std::vector<std::vector<std::string>> pending_dropped_;  // per agent: placements refused
  BlackboardParams params_;
  std::uint64_t tick_ = 0;
  std::array<std::uint64_t, kRefusalCount> refusals_{};
  std::uint64_t accepted_ = 0;
};

// Scales the translational entries of `delta` (a vector over `actor`'s DOFs) to Euclidean
// length delta_pos and the rotational entries to delta_or; a zero part stays zero. (The
// blackboard then multiplies by the contribution's weight.)
// Overflow-safe for any finite input.
void normalise(const Actor& actor, std::vector<double>& delta, double delta_pos, double delta_or);

}  // namespace dmu
