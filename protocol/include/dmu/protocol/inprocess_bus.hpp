#pragma once
// Both ends of the blackboard protocol in one process, over queues: lets tests run the real
// session loop and agent runtime on threads, without DDS.

#include <condition_variable>
#include <deque>
#include <mutex>

#include "dmu/protocol/bus.hpp"

namespace dmu {

class InProcessBus {
 public:
  class Server final : public ServerBus {
   public:
    explicit Server(InProcessBus& bus) : bus_(bus) {}
    void publish_description(const SessionDescription& d) override;
    void publish_state(const StateData& s) override;
    void publish_event(const EventData& e) override;
    void publish_status(const SessionStatusData& s) override;
    void receive(std::vector<ServerInput>& out, Clock::time_point deadline) override;

   private:
    InProcessBus& bus_;
  };

  class Agent final : public AgentBus {
   public:
    explicit Agent(InProcessBus& bus) : bus_(bus) {}
    void announce(const AgentStatusData& s) override;
    void publish(const Contribution& c) override;
    std::optional<SessionDescription> description(Clock::time_point deadline) override;
    std::optional<StateData> next_state(const std::optional<StateData>& after,
                                        Clock::time_point deadline) override;
    bool display_wanted() override;
    void publish_display(const AgentDisplayData& d) override;

   private:
    InProcessBus& bus_;
  };

  class Controller final : public ControlBus {
   public:
    explicit Controller(InProcessBus& bus) : bus_(bus) {}
    bool connected(Clock::time_point) override { return true; }
    void send(const ControlData& c) override { bus_.inject(c); }
    std::optional<SessionStatusData> status(Clock::time_point deadline) override;
    std::optional<EventData> next_event(Clock::time_point deadline) override;

   private:
    InProcessBus& bus_;
    std::size_t next_ = 0;  // events taken so far
  };

  // A viewer: agents publish displays while one exists.
  class Viewer final : public ViewerBus {
   public:
    explicit Viewer(InProcessBus& bus);
    ~Viewer() override;
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;
    bool connected(Clock::time_point) override { return true; }
    void send(const ControlData& c) override { bus_.inject(c); }
    std::optional<SessionStatusData> status(Clock::time_point deadline) override;
    std::optional<EventData> next_event(Clock::time_point deadline) override;
    bool take(ViewerUpdate& out, Clock::time_point deadline) override;

   private:
    InProcessBus& bus_;
    std::uint64_t description_seen_ = 0, state_seen_ = 0, status_seen_ = 0, displays_seen_ = 0;
    std::size_t events_seen_ = 0;
  };

  // What a transport's liveliness tracking would report, and what a controller would send.
  void inject(ServerInput input);
  std::vector<EventData> events() const;
  std::optional<SessionStatusData> status() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable to_server_cv_;
  std::condition_variable to_agents_cv_;
  std::deque<ServerInput> to_server_;
  std::optional<SessionDescription> description_;
  std::optional<StateData> state_;
  std::vector<EventData> events_;
  std::optional<SessionStatusData> status_;
  // Versions of what was published, for viewers to tell what is new.
  std::uint64_t description_version_ = 0, state_version_ = 0, status_version_ = 0;
  // The latest display per agent, with the display_version_ it was published at.
  std::vector<std::pair<AgentDisplayData, std::uint64_t>> displays_;
  std::uint64_t display_version_ = 0;
  int viewers_ = 0;
};

}  // namespace dmu
