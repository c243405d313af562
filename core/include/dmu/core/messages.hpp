#pragma once
// What crosses the bus, in core types. The DDS adapter (dds/) converts these to and from the
// IDL types; the in-process bus passes them as they are.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "dmu/core/blackboard.hpp"
#include "dmu/core/model.hpp"
#include "dmu/core/scenario.hpp"

namespace dmu {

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

// The description of a session of `scenario`, agents sorted by id (the summation order).
SessionDescription describe(const Scenario& scenario, const std::string& session_id);

struct StateData {
  std::string session_id;
  std::uint64_t tick = 0;
  Configuration q;
  std::vector<std::uint16_t> due;  // indices into SessionDescription::agents
  double delta_pos = 0.0;
  double delta_or = 0.0;
  bool running = true;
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

// Invalid stands for a command value this build does not know (refused with a reason).
enum class ControlCommand : std::uint8_t {
  PauseAgent,
  WorkAgent,
  SetRate,
  SetDeltas,
  Start,
  Stop,
  Invalid
};

struct ControlData {
  std::string issuer;
  std::uint64_t command_id = 0;
  ControlCommand command = ControlCommand::Stop;
  std::string agent_id;
  std::uint32_t rate = 0;
  double delta_pos = 0.0;
  double delta_or = 0.0;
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
  PathCollision,  // goal.collision_free_path: the goal actor collided on the way
  AspectHeld      // keep_aspect: a chain's joints were held for a tick
};
std::string_view to_string(EventKind k);

struct EventData {
  std::string session_id;
  std::uint64_t tick = 0;
  EventKind kind = EventKind::SessionStarted;
  std::string agent_id;
  std::string text;
  double value = 0.0;
};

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
