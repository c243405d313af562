#pragma once
// The client side of the control channel, as dmu-ctl and the viewer use it: a command sent and
// its answer awaited, and the master agent window's table (paper Fig. 13) as text. Pure logic
// over a ControlBus, no DDS.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/protocol/bus.hpp"
#include "dmu/protocol/messages.hpp"

namespace dmu {

// The blackboard's answer to one command: applied (at `tick`, with what was done) or refused
// (with the reason).
struct ControlAnswer {
  bool applied = false;
  std::string text;
  std::uint64_t tick = 0;
};

// A command id no other command of this process has, and that another process picks with
// probability ~2^-64: answers are matched by issuer AND id, and two dmu-ctl started in the
// same second on one host must not take each other's answers. Never 0 (0 means "not set").
std::uint64_t new_command_id();

// Waits for the event that answers (issuer, command_id): ControlApplied or ControlRefused.
// Other events are skipped (appended to `others` when given). A SessionStopped that arrives
// first ends the wait with a refusal: a stopped session applies nothing more. nullopt when
// nothing answered within `timeout`.
std::optional<ControlAnswer> wait_answer(ControlBus& bus, std::string_view issuer,
                                         std::uint64_t command_id, Clock::duration timeout,
                                         std::vector<EventData>* others = nullptr);

// Sends `command` and waits for its answer. An empty issuer becomes `default_issuer`
// (dmu-ctl passes "dmu-ctl@HOST:PID"); a command_id of 0 becomes new_command_id(). Events
// already queued before the send are skipped first (into `others`), so an old session's
// SessionStopped cannot end the wait.
std::optional<ControlAnswer> send_and_wait(ControlBus& bus, ControlData command,
                                           Clock::duration timeout,
                                           std::string_view default_issuer = "dmu-ctl",
                                           std::vector<EventData>* others = nullptr);

// The agent table as aligned text: one row per agent (id, kind, actor, host, rate, work/pause,
// alive/LOST, contributions, last contribution's tick and size, late answers, the agent's
// message), then Δpos, Δor (degrees), phase and tick, then the intermediate targets.
std::string format_agent_table(const SessionStatusData& status);

// The intermediate targets alone, as aligned text (index per actor, actor, position,
// tolerance, label, armed); "no intermediate targets" when there are none.
std::string format_waypoints(const std::vector<Waypoint>& waypoints);

// One event as a line of text: tick, kind, agent, text, and the command it answers.
std::string format_event(const EventData& event);

}  // namespace dmu
