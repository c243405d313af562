#include "dmu/viewer/viewer_service.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <future>
#include <iostream>
#include <thread>

#include "dmu/control/control_client.hpp"

namespace dmu::viewer {

namespace {

std::string this_host() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return host;
}

// Text from the wire may be cut in the middle of a UTF-8 sequence (or be no UTF-8 at all):
// replaced, not thrown on.
std::string text_of(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

HttpAnswer json_answer(int status, const json& body) {
  return HttpAnswer{status, "application/json", text_of(body)};
}

// Controls a browser may have waiting for their answers: more are refused (a page that sends
// without end should not fill the blackboard's control topic).
constexpr std::size_t kMaxWaitingPerClient = 64;

}  // namespace

ViewerService::ViewerService(ViewerBus& bus, const std::string& address, unsigned short port,
                             std::filesystem::path web_root, ServiceOptions options)
    : bus_(bus), options_(std::move(options)), host_(this_host()) {
  WebHandlers h;
  // A handler that throws would end the server's thread (and the process): each says why
  // instead.
  h.api = [this](const std::string& path) {
    try {
      return api(path);
    } catch (const std::exception& e) {
      return json_answer(500, {{"error", e.what()}});
    }
  };
  h.greeting = [this](std::uint64_t client) {
    try {
      return greeting(client);
    } catch (const std::exception& e) {
      std::cerr << "dmu-viewer: greeting a browser: " << e.what() << std::endl;
      return std::vector<std::string>{};
    }
  };
  h.message = [this](std::uint64_t client, const std::string& text) {
    try {
      on_message(client, text);
    } catch (const std::exception& e) {
      std::cerr << "dmu-viewer: a browser's message: " << e.what() << std::endl;
    }
  };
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
      try {
        if (got) apply(std::move(update));
        expire_answers();
      } catch (const std::exception& e) {
        std::cerr << "dmu-viewer: " << e.what() << std::endl;
      }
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
    server_->broadcast(text_of(model_.scene_message()), /*drop_latest=*/true);
  }
  if (update.status) {
    std::string text = text_of(status_message(*update.status));
    if (text != status_) {
      status_ = text;
      server_->broadcast(std::move(text));
    }
  }
  for (auto& e : update.events) {
    if (e.issuer == options_.issuer &&
        (e.kind == EventKind::ControlApplied || e.kind == EventKind::ControlRefused)) {
      if (auto it = waiting_.find(e.command_id); it != waiting_.end()) {
        answer(it->second.client, it->second.id, e.kind == EventKind::ControlApplied, e.text,
               e.tick);
        waiting_.erase(it);
      }
    }
    std::string text = text_of(event_message(e));
    events_.push_back(text);
    while (events_.size() > options_.events_kept) events_.pop_front();
    server_->broadcast(std::move(text));
  }
  for (auto& d : update.displays) model_.add_display(std::move(d));
  if (update.state) model_.set_state(std::move(*update.state));
  if (update.state || !update.displays.empty())
    if (auto m = model_.state_message()) server_->broadcast_latest(text_of(*m));
}

std::vector<std::string> ViewerService::greeting(std::uint64_t client) const {
  std::vector<std::string> out;
  out.push_back(text_of(
      {{"type", "hello"}, {"viewer", "dmu-viewer 0.1.0"}, {"host", host_}, {"client", client}}));
  if (model_.has_scene()) out.push_back(text_of(model_.scene_message()));
  if (status_) out.push_back(*status_);
  for (const auto& e : events_) out.push_back(e);
  if (auto m = model_.state_message()) out.push_back(text_of(*m));
  return out;
}

void ViewerService::answer(std::uint64_t client, std::optional<std::int64_t> id, bool ok,
                           std::string_view text, std::optional<std::uint64_t> tick) {
  server_->send(client, text_of(answer_message(id, ok, text, tick)));
}

void ViewerService::on_message(std::uint64_t client, const std::string& text) {
  const std::uint64_t command_id = new_command_id();
  BrowserControl parsed = parse_control(text, options_.issuer, command_id);
  if (!parsed.control) return answer(client, parsed.id, false, parsed.error);
  const auto waiting = std::count_if(waiting_.begin(), waiting_.end(),
                                     [&](const auto& w) { return w.second.client == client; });
  if (static_cast<std::size_t>(waiting) >= kMaxWaitingPerClient)
    return answer(client, parsed.id, false,
                  "too many commands waiting for the blackboard's answer: wait for them");
  if (!bus_.connected(Clock::now()))
    return answer(
        client, parsed.id, false,
        "no blackboard is listening" +
            (options_.blackboard_hint.empty() ? std::string() : " " + options_.blackboard_hint));
  try {
    bus_.send(*parsed.control);
  } catch (const std::exception& e) {
    return answer(client, parsed.id, false, e.what());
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
    answer(it->second.client, it->second.id, false, "no answer from the blackboard");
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
