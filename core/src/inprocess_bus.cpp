#include "dmu/core/inprocess_bus.hpp"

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
  }
  bus_.to_agents_cv_.notify_all();
}

void InProcessBus::Server::publish_state(const StateData& s) {
  {
    std::lock_guard lock(bus_.mutex_);
    bus_.state_ = s;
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
    return bus_.state_ &&
           (!after || bus_.state_->session_id != after->session_id ||
            bus_.state_->tick > after->tick || bus_.state_->running != after->running);
  };
  if (!bus_.to_agents_cv_.wait_until(lock, deadline, newer)) return std::nullopt;
  return bus_.state_;
}

}  // namespace dmu
