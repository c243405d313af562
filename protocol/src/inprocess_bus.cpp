#include "dmu/protocol/inprocess_bus.hpp"

#include <algorithm>

namespace dmu {

void InProcessBus::inject(ServerInput input) {
  {
    std::lock_guard lock(mutex_);
    to_server_.push_back(std::move(input));
  }
  to_server_cv_.notify_all();
}

std::vector<EventData> InProcessBus::events() const {
  std::lock_guard lock(mutex_);
  return events_;
}

void InProcessBus::Server::publish_description(const SessionDescription& d) {
  {
    std::lock_guard lock(bus_.mutex_);
    bus_.description_ = d;
    ++bus_.description_version_;
  }
  bus_.to_agents_cv_.notify_all();
}

void InProcessBus::Server::publish_state(const StateData& s) {
  {
    std::lock_guard lock(bus_.mutex_);
    bus_.state_ = s;
    ++bus_.state_version_;
  }
  bus_.to_agents_cv_.notify_all();
}

void InProcessBus::Server::publish_event(const EventData& e) {
  {
    std::lock_guard lock(bus_.mutex_);
    bus_.events_.push_back(e);
  }
  bus_.to_agents_cv_.notify_all();
}

void InProcessBus::Server::publish_status(const SessionStatusData& s) {
  {
    std::lock_guard lock(bus_.mutex_);
    bus_.status_ = s;
    ++bus_.status_version_;
  }
  bus_.to_agents_cv_.notify_all();
}

std::optional<SessionStatusData> InProcessBus::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

std::optional<SessionStatusData> InProcessBus::Controller::status(Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  bus_.to_agents_cv_.wait_until(lock, deadline, [&] { return bus_.status_.has_value(); });
  return bus_.status_;
}

std::optional<EventData> InProcessBus::Controller::next_event(Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  if (!bus_.to_agents_cv_.wait_until(lock, deadline, [&] { return bus_.events_.size() > next_; }))
    return std::nullopt;
  return bus_.events_[next_++];
}

void InProcessBus::Server::receive(std::vector<ServerInput>& out, Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  bus_.to_server_cv_.wait_until(lock, deadline, [&] { return !bus_.to_server_.empty(); });
  while (!bus_.to_server_.empty()) {
    out.push_back(std::move(bus_.to_server_.front()));
    bus_.to_server_.pop_front();
  }
}

void InProcessBus::Agent::announce(const AgentStatusData& s) {
  bus_.inject(AgentSeen{s});
}

void InProcessBus::Agent::publish(const Contribution& c) {
  bus_.inject(c);
}

std::optional<SessionDescription> InProcessBus::Agent::description(Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  bus_.to_agents_cv_.wait_until(lock, deadline, [&] { return bus_.description_.has_value(); });
  return bus_.description_;
}

std::optional<StateData> InProcessBus::Agent::next_state(const std::optional<StateData>& after,
                                                         Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  auto newer = [&] {
    const auto& s = bus_.state_;
    return s && (!after || s->session_id != after->session_id || s->tick > after->tick ||
                 s->running != after->running || s->incarnation != after->incarnation ||
                 (s->tick == after->tick && s->due != after->due));
  };
  if (!bus_.to_agents_cv_.wait_until(lock, deadline, newer)) return std::nullopt;
  return bus_.state_;
}

bool InProcessBus::Agent::display_wanted() {
  std::lock_guard lock(bus_.mutex_);
  return bus_.viewers_ > 0;
}

void InProcessBus::Agent::publish_display(const AgentDisplayData& d) {
  {
    std::lock_guard lock(bus_.mutex_);
    const std::uint64_t version = ++bus_.display_version_;
    auto same = std::find_if(bus_.displays_.begin(), bus_.displays_.end(),
                             [&](const auto& e) { return e.first.agent_id == d.agent_id; });
    if (same != bus_.displays_.end())
      *same = {d, version};
    else
      bus_.displays_.emplace_back(d, version);
  }
  bus_.to_agents_cv_.notify_all();
}

InProcessBus::Viewer::Viewer(InProcessBus& bus) : bus_(bus) {
  std::lock_guard lock(bus_.mutex_);
  ++bus_.viewers_;
}

InProcessBus::Viewer::~Viewer() {
  std::lock_guard lock(bus_.mutex_);
  --bus_.viewers_;
}

std::optional<SessionStatusData> InProcessBus::Viewer::status(Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  bus_.to_agents_cv_.wait_until(lock, deadline, [&] { return bus_.status_.has_value(); });
  return bus_.status_;
}

std::optional<EventData> InProcessBus::Viewer::next_event(Clock::time_point deadline) {
  std::unique_lock lock(bus_.mutex_);
  if (!bus_.to_agents_cv_.wait_until(lock, deadline,
                                     [&] { return bus_.events_.size() > events_seen_; }))
    return std::nullopt;
  return bus_.events_[events_seen_++];
}

bool InProcessBus::Viewer::take(ViewerUpdate& out, Clock::time_point deadline) {
  out = ViewerUpdate{};
  std::unique_lock lock(bus_.mutex_);
  auto news = [&] {
    return bus_.description_version_ != description_seen_ || bus_.state_version_ != state_seen_ ||
           bus_.status_version_ != status_seen_ || bus_.events_.size() > events_seen_ ||
           bus_.display_version_ != displays_seen_;
  };
  if (!bus_.to_agents_cv_.wait_until(lock, deadline, news)) return false;
  if (bus_.description_version_ != description_seen_) out.description = bus_.description_;
  if (bus_.state_version_ != state_seen_) out.state = bus_.state_;
  if (bus_.status_version_ != status_seen_) out.status = bus_.status_;
  description_seen_ = bus_.description_version_;
  state_seen_ = bus_.state_version_;
  status_seen_ = bus_.status_version_;
  out.events.assign(bus_.events_.begin() + static_cast<std::ptrdiff_t>(events_seen_),
                    bus_.events_.end());
  events_seen_ = bus_.events_.size();
  for (const auto& [display, version] : bus_.displays_)
    if (version > displays_seen_) out.displays.push_back(display);
  displays_seen_ = bus_.display_version_;
  return true;
}

}  // namespace dmu
