#pragma once
// The two ends of the blackboard protocol. The DDS adapter (dds/) implements them over Fast DDS;
// InProcessBus implements them with queues for tests.

#include <chrono>
#include <optional>
#include <vector>

#include "dmu/protocol/messages.hpp"

namespace dmu {

using Clock = std::chrono::steady_clock;

class ServerBus {
 public:
  virtual ~ServerBus() = default;
  virtual void publish_description(const SessionDescription& d) = 0;
  virtual void publish_state(const StateData& s) = 0;
  virtual void publish_event(const EventData& e) = 0;
  virtual void publish_status(const SessionStatusData& s) = 0;
  // Appends what has arrived to `out`; waits until something has, or `deadline` passes.
  virtual void receive(std::vector<ServerInput>& out, Clock::time_point deadline) = 0;
};

class AgentBus {
 public:
  virtual ~AgentBus() = default;
  virtual void announce(const AgentStatusData& s) = 0;
  virtual void publish(const Contribution& c) = 0;
  // The latest description, once one has arrived (waits until `deadline`).
  virtual std::optional<SessionDescription> description(Clock::time_point deadline) = 0;
  // The latest state newer than `after` (any state when `after` is empty, or a state of
  // another session): a later tick, or the same tick with `running` or `due` changed (a
  // session stopped between ticks; a held session's tick 0 when it starts), or any tick of
  // another incarnation (a resumed blackboard). Waits until `deadline`.
  virtual std::optional<StateData> next_state(const std::optional<StateData>& after,
                                              Clock::time_point deadline) = 0;
  // Whether a viewer listens to this agent's display (dmu/agent_display); only then does the
  // runtime compute and publish one.
  virtual bool display_wanted() { return false; }
  virtual void publish_display(const AgentDisplayData& d) { (void)d; }
};

// The control channel's client end (dmu-ctl, the viewer).
class ControlBus {
 public:
  virtual ~ControlBus() = default;
  // Waits until the blackboard can hear commands (until `deadline`); false if it cannot.
  virtual bool connected(Clock::time_point deadline) = 0;
  virtual void send(const ControlData& c) = 0;
  // The latest session status, once one has arrived (waits until `deadline`).
  virtual std::optional<SessionStatusData> status(Clock::time_point deadline) = 0;
  // The next event not taken yet (waits until `deadline`).
  virtual std::optional<EventData> next_event(Clock::time_point deadline) = 0;
};

// What a viewer reads: everything the blackboard publishes, the agents' displays, and the
// control channel to act with.
struct ViewerUpdate {
  std::optional<SessionDescription> description;  // a new session's (meshes included)
  std::optional<StateData> state;                 // the latest, if newer than the last taken
  std::optional<SessionStatusData> status;        // the latest, if new
  std::vector<EventData> events;                  // in arrival order
  std::vector<AgentDisplayData> displays;         // the latest per agent since the last take
};

class ViewerBus : public ControlBus {
 public:
  // Moves what arrived since the last call into `out` (cleared first); waits until something
  // has, or `deadline` passes. Returns whether anything is in `out`.
  virtual bool take(ViewerUpdate& out, Clock::time_point deadline) = 0;
};

}  // namespace dmu
