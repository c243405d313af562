#include "dmu/viewer/viewer_service.hpp"

#include <unistd.h>

#include <charconv>
#include <future>
#include <thread>

#include "dmu/core/control_client.hpp"

namespace dmu::viewer {

namespace {

std::string this_host() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return host;
}

HttpAnswer json_answer(int status, const json& body) {
  return HttpAnswer{status, "application/json", body.dump()};
}

}  // namespace

ViewerService::ViewerService(ViewerBus& bus, const std::string& address, unsigned short port,
                             std::filesystem::path web_root, ServiceOptions options)
    : bus_(bus), options_(std::move(options)), host_(this_host()) {
  WebHandlers h;
  h.api = [this](const std::string& path) { return api(path); };
  h.greeting = [this](std::uint64_t client) { return greeting(client); };
  h.message = [this](std::uint64_t client, const std::string& text) { on_message(client, text); };
  server_ = std::make_unique<WebServer>(address, port, std::move(web_root), std::move(h));
}

ViewerService::~ViewerService() {
  server_.reset();
}

void ViewerService::run(const std::atomic<bool>& stop) {
  using namespace std::chrono_literals;
  auto last_state = Clock::now() - options_.state_period;
  while (!stop.load()) {
    ViewerUpdate update;
    const bool got = bus_.take(update, Clock::now() + 100ms);
    const bool had_state = got && update.state.has_value();
    // Handed to the server's thread, and waited for: while it works, the bus gathers (and
    // coalesces states) instead of this loop queueing work behind it.
    std::promise<void> done;
    server_->run_on_server([&] {
      if (got) apply(std::move(update));
      expire_answers();
      done.set_value();
    });
    done.get_future().wait();
    if (had_state) {
      const auto next = last_state + options_.state_period;
      last_state = std::max(Clock::now(), next);
      if (next > Clock::now()) std::this_thread::sleep_until(next);
    }
  }
}

void ViewerService::apply(ViewerUpdate update) {
  if (update.description) {
    model_.set_description(std::move(*update.description));
    events_.clear();
    server_->broadcast(model_.scene_message().dump());
  }
  if (update.status) {
    std::string text = status_message(*update.status).dump();
    if (text != status_) {
      status_ = text;
      server_->broadcast(std::move(text));
    }
  }
  for (auto& e : update.events) {
    if (e.issuer == options_.issuer &&
        (e.kind == EventKind::ControlApplied || e.kind == EventKind::ControlRefused)) {
      if (auto it = waiting_.find(e.command_id); it != waiting_.end()) {
        server_->send(
            it->second.client,
            answer_message(it->second.id, e.kind == EventKind::ControlApplied, e.text, e.tick)
                .dump());
        waiting_.erase(it);
      }
    }
    std::string text = event_message(e).dump();
    events_.push_back(text);
    while (events_.size() > options_.events_kept) events_.pop_front();
    server_->broadcast(std::move(text));
  }
  for (auto& d : update.displays) model_.add_display(std::move(d));
  if (update.state) model_.set_state(std::move(*update.state));
  if (update.state || !update.displays.empty())
    if (auto m = model_.state_message()) server_->broadcast_latest(m->dump());
}

std::vector<std::string> ViewerService::greeting(std::uint64_t client) const {
  std::vector<std::string> out;
  out.push_back(
      json{{"type", "hello"}, {"viewer", "dmu-viewer 0.1.0"}, {"host", host_}, {"client", client}}
          .dump());
  if (model_.has_scene()) out.push_back(model_.scene_message().dump());
  if (status_) out.push_back(*status_);
  for (const auto& e : events_) out.push_back(e);
  if (auto m = model_.state_message()) out.push_back(m->dump());
  return out;
}

void ViewerService::on_message(std::uint64_t client, const std::string& text) {
  const std::uint64_t command_id = new_command_id();
  BrowserControl parsed = parse_control(text, options_.issuer, command_id);
  if (!parsed.control) {
    server_->send(client, answer_message(parsed.id, false, parsed.error).dump());
    return;
  }
  if (!bus_.connected(Clock::now())) {
    server_->send(client, answer_message(
                              parsed.id, false,
                              "no blackboard is listening" + (options_.blackboard_hint.empty()
                                                                  ? std::string()
                                                                  : " " + options_.blackboard_hint))
                              .dump());
    return;
  }
  try {
    bus_.send(*parsed.control);
  } catch (const std::exception& e) {
    server_->send(client, answer_message(parsed.id, false, e.what()).dump());
    return;
  }
  waiting_[command_id] = Waiting{client, parsed.id, Clock::now() + options_.answer_timeout};
}

void ViewerService::expire_answers() {
  const auto now = Clock::now();
  for (auto it = waiting_.begin(); it != waiting_.end();) {
    if (it->second.deadline > now) {
      ++it;
      continue;
    }
    server_->send(it->second.client,
                  answer_message(it->second.id, false, "no answer from the blackboard").dump());
    it = waiting_.erase(it);
  }
}

HttpAnswer ViewerService::api(const std::string& path) const {
  if (path == "/api/health")
    return json_answer(200, {{"session", model_.has_scene() ? json(model_.session_id()) : json()},
                             {"clients", server_->clients()}});
  if (path == "/api/scene") {
    if (!model_.has_scene())
      return json_answer(503, {{"error",
                                "no session seen yet: is a blackboard running on this "
                                "DDS domain?"}});
    return json_answer(200, model_.scene_message());
  }
  constexpr std::string_view mesh = "/api/mesh/";
  if (path.starts_with(mesh)) {
    const std::string_view rest = std::string_view(path).substr(mesh.size());
    const auto slash = rest.find('/');
    std::size_t body = 0;
    if (slash != std::string_view::npos) {
      const auto digits = rest.substr(slash + 1);
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), body);
      if (ec == std::errc() && end == digits.data() + digits.size())
        if (auto bytes = model_.mesh_bytes(rest.substr(0, slash), body))
          return HttpAnswer{200, "application/octet-stream", std::move(*bytes)};
    }
    return json_answer(404, {{"error", "no such mesh (of another session, or no such body)"}});
  }
  return json_answer(404, {{"error", "unknown API path " + path}});
}

}  // namespace dmu::viewer
