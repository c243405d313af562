#pragma once
// What crosses the bus, in the project's own types (the only place they live). The DDS adapter
// (dds/) converts these to and from the IDL types; the in-process bus passes them as they are.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "dmu/model/model.hpp"

namespace dmu {

enum class Mode { Lockstep, Realtime };
std::string_view to_string(Mode m);

// An intermediate target (paper §IV: the operator "gives to the MAS intermediate targets that
// will lead to a valid solution"): the attraction goal of its actor until the actor's position
// (x, y, and z where the actor has it) comes within `tolerance` of it — and, when it has an
// orientation, the actor's root rotation within `orientation_tolerance` of that. Kept in the
// database, in order; an actor's first one is its active one.
struct Waypoint {
  std::string actor;
  double x = 0.0, y = 0.0, z = 0.0;
  double tolerance = 0.05;  // metres
  std::string label;        // who placed it, or the scenario target it copies
  // A waypoint placed where the actor stands counts only once the actor has been away from it
  // (farther than the tolerance): one cannot arrive where one already is.
  bool armed = true;
  std::optional<std::array<double, 3>> orientation = {};        // roll, pitch, yaw (radians)
  double orientation_tolerance = kDefaultOrientationTolerance;  // radians
  friend bool operator==(const Waypoint&, const Waypoint&) = default;
};

struct Contribution {
  std::string agent_id;
  std::string session_id;
  std::uint64_t tick = 0;  // the state tick it was computed from
  std::string actor;
  std::vector<std::pair<std::string, double>> deltas;  // direction only; empty = nothing to do
  std::vector<std::pair<std::string, double>> diagnostics;
  // Which process sent it, as the transport identifies it (empty: unknown). Set on receipt,
  // never taken from the message.
  std::string origin;
  // Intermediate targets for the agent's actor, appended when the contribution is applied
  // (actor and armed are the blackboard's to set). The operator's button places them: riding
  // with the contribution, they take effect at the same tick in every lockstep run.
  std::vector<Waypoint> waypoints;
  // How many steps of Δpos / Δor the normalised direction is worth: 1 for every agent but one
  // that must outweigh the others' sum (a repulsion near an obstacle), at most
  // Limits::max_weight.
  double weight = 1.0;
};

// What the blackboard accepts of a contribution (an agent keeps within them: a repulsion's
// weight).
struct Limits {
  std::size_t max_deltas = 64;
  std::size_t max_diagnostics = 64;
  std::size_t max_name_length = 128;
  std::size_t max_waypoints = 64;  // in the database, and per contribution
  double max_weight = 10.0;        // Contribution::weight: at most this many Δpos / Δor a tick
};

struct SessionDescription {
  std::string session_id;
  std::string scenario;
  Mode mode = Mode::Lockstep;
  double delta_pos = 0.0;
  double delta_or = 0.0;
  SceneModel model;
  std::vector<AgentSpec> agents;  // sorted by id: indices match StateData::due
  std::optional<Goal> goal;
};

struct StateData {
  std::string session_id;
  std::uint64_t tick = 0;
  Configuration q;
  std::vector<std::uint16_t> due;  // indices into SessionDescription::agents
  double delta_pos = 0.0;
  double delta_or = 0.0;
  bool running = true;
  // The intermediate targets, in order (an actor's first is its active one).
  std::vector<Waypoint> waypoints;
  // Jumps a control made: agents that keep state across ticks (a via list's progress, the
  // ik agent's aspect) start over when these change.
  std::uint64_t moves = 0;   // MoveActor and Reset commands applied so far
  std::uint64_t resets = 0;  // Reset commands applied so far
  // The blackboard process that published it (random, never 0): a resumed blackboard
  // publishes its last journaled tick again, and agents take it as new.
  std::uint64_t incarnation = 0;
  // Local minima the session asked the guide agent about so far (issue 16): a guide plans
  // when this changes, and the session holds the tick at which the guide is next due until
  // it answers (with intermediate targets, or with guide_solved = 0).
  std::uint64_t help_requests = 0;
};

enum class AgentHealth : std::uint8_t { Starting, Working, Leaving, Failed };

struct AgentStatusData {
  std::string agent_id;
  std::string kind;
  std::string host;
  std::uint32_t pid = 0;
  AgentHealth health = AgentHealth::Starting;
  std::string message;
  std::string origin;  // set by the transport on receipt (see Contribution::origin)
};

// The control channel (dmu-ctl, the viewer). Every command is applied at the next tick, or
// refused with a reason, and answered by an event that carries its issuer and command_id.
// Invalid stands for a command value this build does not know (refused with a reason).
enum class ControlCommand : std::uint8_t {
  PauseAgent,      // agent_id
  WorkAgent,       // agent_id
  SetRate,         // agent_id, rate
  SetDeltas,       // delta_pos (m), delta_or (rad); a value <= 0 or non-finite is refused
  Start,           // a session held for a start (dmu-blackboard --hold) begins to tick
  Stop,            // the session ends (results written)
  AddWaypoint,     // actor; target (a scenario target's name) or values = {x, y[, z]}; tolerance;
                   // orientation (else the named target's), orientation_tolerance
  RemoveWaypoint,  // actor (empty: every actor); index among the actor's, or among all
                   // when no actor is named (< 0: all of them)
  MoveActor,       // actor; dofs and values: those DOFs set (clamped to their limits)
  Reset,           // back to the scenario's start configuration, intermediate targets cleared
  Invalid
};
std::string_view to_string(ControlCommand c);

struct ControlData {
  std::string issuer;
  std::uint64_t command_id = 0;
  ControlCommand command = ControlCommand::Stop;
  std::string agent_id;
  std::uint32_t rate = 0;
  double delta_pos = 0.0;
  double delta_or = 0.0;
  std::string actor;
  std::string target;
  std::vector<std::string> dofs;
  std::vector<double> values;
  double tolerance = 0.0;  // AddWaypoint: 0 takes the goal's tolerance (else 5 cm)
  std::int32_t index = -1;
  // AddWaypoint: roll, pitch, yaw (radians); none takes the named target's, if any.
  std::optional<std::array<double, 3>> orientation = {};
  double orientation_tolerance = 0.0;  // radians; 0 takes the goal's (else 5 degrees)
};

enum class EventKind : std::uint8_t {
  SessionStarted,
  AgentJoined,
  AgentLost,
  AgentLate,
  ContributionRefused,
  ControlApplied,
  ControlRefused,
  TargetReached,
  Stall,
  MaxTicks,
  SessionStopped,
  PathCollision,    // goal.collision_free_path: the goal actor collided on the way
  AspectHeld,       // keep_aspect: a chain's joints were held for a tick
  WaypointAdded,    // an intermediate target placed (by an agent's contribution or control)
  WaypointReached,  // an actor reached its active intermediate target
  GuideAsked,       // the session asked the guide agent for a plan (at the start, or a stall)
  GuideAnswered     // the guide answered: a path (value: its targets) or none (value 0)
};
std::string_view to_string(EventKind k);

struct EventData {
  std::string session_id;
  std::uint64_t tick = 0;
  EventKind kind = EventKind::SessionStarted;
  std::string agent_id;
  std::string text;
  double value = 0.0;
  // For ControlApplied / ControlRefused: the command answered.
  std::string issuer;
  std::uint64_t command_id = 0;
};

// The master agent window's table (paper Fig. 13), published a few times a second and after
// every change: what dmu-ctl list and the viewer show.
struct AgentRow {
  std::string id;
  std::string kind;
  std::string actor;
  std::string host;
  std::uint32_t rate = 1;
  bool paused = false;
  bool alive = false;
  std::uint64_t contributions = 0;  // accepted, non-empty
  std::uint64_t last_tick = 0;      // of its last non-empty contribution (valid if contributions)
  double last_size = 0.0;           // Euclidean norm of that contribution's deltas, as sent
  std::uint64_t late = 0;
  std::string message;  // the agent's last status message (e.g. "spacenavd lost")
};

enum class SessionPhase : std::uint8_t { WaitingForAgents, WaitingForStart, Running, Stopped };
std::string_view to_string(SessionPhase p);

struct SessionStatusData {
  std::string session_id;
  std::string scenario;
  std::uint64_t tick = 0;
  SessionPhase phase = SessionPhase::WaitingForAgents;
  double delta_pos = 0.0;
  double delta_or = 0.0;
  std::vector<AgentRow> agents;  // in id order
  std::vector<Waypoint> waypoints;
  std::string result;  // once stopped: why
};

// What an agent shows a viewer of its last contribution (topic dmu/agent_display): published
// only while a viewer listens, never read by the blackboard. Untrusted on read like the rest.
struct DisplaySegment {
  std::array<double, 3> a{}, b{};
  std::int32_t body_a = -1, body_b = -1;  // indices into the description's bodies; -1: none
};

struct AgentDisplayData {
  std::string agent_id;
  std::string session_id;
  std::uint64_t tick = 0;  // the state it was computed at
  std::string actor;
  std::vector<std::pair<std::string, double>> diagnostics;  // the contribution's
  std::vector<DisplaySegment> lines;                        // intersection lines, world frame
};
inline constexpr std::size_t kMaxDisplaySegments = 4096;  // more are cut (a display only)

// What the blackboard receives. AgentSeen/AgentLost come from the transport's liveliness
// tracking, not from a message an agent sends.
struct AgentSeen {
  AgentStatusData status;
};
struct AgentGone {
  std::string agent_id;
  std::string why;
};
using ServerInput = std::variant<Contribution, AgentSeen, AgentGone, ControlData>;

}  // namespace dmu
