#pragma once
// The two ends of the blackboard protocol. The DDS adapter (dds/) implements them over Fast DDS;
// InProcessBus implements them with queues for tests.

#include <chrono>
#include <optional>
#include <vector>

#include "dmu/core/messages.hpp"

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
  // another session); waits until `deadline`.
  virtual std::optional<StateData> next_state(const std::optional<StateData>& after,
                                              Clock::time_point deadline) = 0;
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

}  // namespace dmu
