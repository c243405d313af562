#pragma once
// The blackboard protocol over eProsima Fast DDS: one participant per process, the topics and
// QoS of docs/architecture.md, and liveliness tracking that turns a dead agent into AgentGone
// within about a second.

#include <memory>
#include <string>

#include "dmu/protocol/bus.hpp"

namespace dmu::dds {

// Udp is the default: with shared memory, Fast DDS 2.9.1 keeps writing to the segment of a
// SIGKILLed process after a restarted one reopens its port, so the restarted process never
// hears from the others (upstream PR 4728, not in 2.9.1). Shm and Builtin (shared memory +
// UDP, Fast DDS's default) are there for runs without faults; see docs/architecture.md.
enum class Transport { Udp, SharedMemory, Builtin };

struct DdsOptions {
  int domain = 0;
  Transport transport = Transport::Udp;
  std::string participant_name = "dmu";
  // A Fast DDS XML profiles file whose participant profile "dmu" gives the transports and
  // discovery (e.g. deploy/dds/unicast-peers.xml: initial peers for hosts without multicast);
  // `transport` is then ignored. Empty: $DMU_DDS_PROFILE, else none. The leases stay ours.
  std::string profile_file;
};

// Parses "udp", "shm" or "builtin"; throws std::invalid_argument otherwise.
Transport parse_transport(const std::string& text);

// Domain from the DMU_DOMAIN environment variable, else `fallback`.
int default_domain(int fallback = 0);

class DdsServerBus final : public ServerBus {
 public:
  explicit DdsServerBus(const DdsOptions& options);
  ~DdsServerBus() override;
  void publish_description(const SessionDescription& d) override;
  void publish_state(const StateData& s) override;
  void publish_event(const EventData& e) override;
  void publish_status(const SessionStatusData& s) override;
  void receive(std::vector<ServerInput>& out, Clock::time_point deadline) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DdsAgentBus final : public AgentBus {
 public:
  DdsAgentBus(const DdsOptions& options, const std::string& agent_id);
  ~DdsAgentBus() override;
  void announce(const AgentStatusData& s) override;
  void publish(const Contribution& c) override;
  std::optional<SessionDescription> description(Clock::time_point deadline) override;
  std::optional<StateData> next_state(const std::optional<StateData>& after,
                                      Clock::time_point deadline) override;
  bool display_wanted() override;
  void publish_display(const AgentDisplayData& d) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A viewer: reads every topic the blackboard writes and the agents' displays; sends controls.
// Joins no session (announces nothing): any number can watch.
class DdsViewerBus final : public ViewerBus {
 public:
  explicit DdsViewerBus(const DdsOptions& options);
  ~DdsViewerBus() override;
  bool connected(Clock::time_point deadline) override;
  void send(const ControlData& c) override;
  std::optional<SessionStatusData> status(Clock::time_point deadline) override;
  std::optional<EventData> next_event(Clock::time_point deadline) override;
  bool take(ViewerUpdate& out, Clock::time_point deadline) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The control channel's client: dmu-ctl and the viewer.
class DdsControlBus final : public ControlBus {
 public:
  explicit DdsControlBus(const DdsOptions& options);
  ~DdsControlBus() override;
  bool connected(Clock::time_point deadline) override;
  void send(const ControlData& c) override;
  std::optional<SessionStatusData> status(Clock::time_point deadline) override;
  std::optional<EventData> next_event(Clock::time_point deadline) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dmu::dds
