#include "dmu/agents/agent_runtime.hpp"

#include <algorithm>
#include <memory>
#include <thread>

#include "dmu/agents/algorithm.hpp"
#include "dmu/geometry/geometry.hpp"

namespace dmu {

namespace {

struct Bound {
  SessionDescription description;
  std::size_t index = 0;
  std::unique_ptr<AgentAlgorithm> algorithm;
};

// Whether `now` asks what `before` asked: the same tick of the same session with the same
// database (its publisher and who is due aside).
bool same_question(const StateData& before, const StateData& now) {
  return before.session_id == now.session_id && before.tick == now.tick && before.q == now.q &&
         before.delta_pos == now.delta_pos && before.delta_or == now.delta_or &&
         before.waypoints == now.waypoints && before.moves == now.moves &&
         before.resets == now.resets && before.running == now.running;
}

void publish_display(AgentBus& bus, const AgentAlgorithm& algorithm, const StateData& state,
                     const Contribution& c) {
  thread_local std::vector<ContactSegment> lines;
  lines.clear();
  algorithm.display(state, lines);
  AgentDisplayData d;
  d.agent_id = c.agent_id;
  d.session_id = c.session_id;
  d.tick = c.tick;
  d.actor = c.actor;
  d.diagnostics = c.diagnostics;
  d.lines.reserve(std::min(lines.size(), kMaxDisplaySegments));
  for (const auto& l : lines) {
    if (d.lines.size() == kMaxDisplaySegments) break;
    d.lines.push_back(DisplaySegment{
        {l.a.x(), l.a.y(), l.a.z()}, {l.b.x(), l.b.y(), l.b.z()}, l.body_a, l.body_b});
  }
  bus.publish_display(d);
}

}  // namespace

int run_agent(AgentBus& bus, const AgentOptions& options, const std::atomic<bool>& stop,
              AgentRunStats* stats) {
  using namespace std::chrono_literals;
  auto log = [&](const std::string& line) {
    if (options.log) *options.log << "dmu-agent " << options.id << ": " << line << std::endl;
  };
  AgentStatusData status{
      options.id, options.kind, options.host, options.pid, AgentHealth::Starting, "", ""};
  bus.announce(status);

  std::optional<Bound> bound;
  std::optional<StateData> last;
  AgentRunStats local;
  auto waiting_since = Clock::now();
  auto bound_seen = Clock::now();  // the last state of the session the agent is bound to
  auto next_display = Clock::now();
  std::optional<Contribution> answered;  // the last answer, and the state it was for
  StateData answered_state;
  // After this long without a state of its running session, the agent follows a new one (a
  // restarted blackboard); before, a foreign session is ignored.
  constexpr auto kSessionSilence = std::chrono::seconds(10);
  bool said_waiting = false;

  // Binds to a (new) session description; returns an exit code on a configuration error.
  auto bind = [&](SessionDescription d) -> std::optional<int> {
    const auto it = std::find_if(d.agents.begin(), d.agents.end(),
                                 [&](const AgentSpec& a) { return a.id == options.id; });
    std::string error;
    if (it == d.agents.end()) {
      error = "scenario '" + d.scenario + "' has no agent with id '" + options.id + "' (it has:";
      for (const auto& a : d.agents) error += " " + a.id;
      error += ")";
    } else if (it->kind != options.kind) {
      error = "scenario '" + d.scenario + "' declares agent '" + options.id + "' as kind '" +
              it->kind + "', but this process is kind '" + options.kind + "'";
    }
    if (error.empty()) {
      const auto index = static_cast<std::size_t>(it - d.agents.begin());
      try {
        auto algorithm = options.make ? options.make(d, index) : make_agent(d, index);
        std::size_t triangles = 0;
        for (const auto& body : d.model.bodies) triangles += body.mesh->triangle_count();
        log("joined session " + d.session_id + " of scenario '" + d.scenario + "'" +
            (d.model.bodies.empty() ? std::string()
                                    : " (" + std::to_string(d.model.bodies.size()) + " bodies, " +
                                          std::to_string(triangles) + " triangles)"));
        algorithm->set_status_announcer([&bus, &status](const std::string& message) {
          AgentStatusData now = status;
          now.message = message;
          bus.announce(now);
        });
        bound = Bound{std::move(d), index, std::move(algorithm)};
        ++local.sessions;
        status.health = AgentHealth::Working;
        status.message.clear();
        bus.announce(status);
        return std::nullopt;
      } catch (const AgentConfigError& e) {
        error = e.what();
      } catch (const std::exception& e) {
        // Whatever else a factory throws is still a start that failed: said on the bus and in
        // the exit code, not an uncaught exception.
        error = "agent '" + options.id + "' could not start: " + e.what();
      }
    }
    log("error: " + error);
    status.health = AgentHealth::Failed;
    status.message = error;
    bus.announce(status);
    return 2;
  };

  int code = 0;
  while (!stop.load()) {
    if (!bound) {
      auto d = bus.description(Clock::now() + 100ms);
      if (!d) {
        if (!said_waiting && Clock::now() - waiting_since > 3s) {
          log("waiting for a blackboard...");
          said_waiting = true;
        }
        continue;
      }
      if (auto rc = bind(std::move(*d))) {
        code = *rc;
        break;
      }
    }
    auto s = bus.next_state(last, Clock::now() + 100ms);
    if (!s) continue;
    if (s->session_id != bound->description.session_id) {
      // Another session. While ours still runs and its states still come, that is another
      // blackboard on the domain (which stops itself): not ours to follow.
      if (last && last->running && Clock::now() - bound_seen < kSessionSilence) {
        std::this_thread::sleep_for(2ms);
        continue;
      }
      // A new session (or a restarted blackboard): take its description when it is here.
      auto d = bus.description(Clock::now() + 100ms);
      if (!d || d->session_id != s->session_id) {
        std::this_thread::sleep_for(5ms);  // its description is still on the way
        continue;
      }
      bound.reset();
      answered.reset();
      last.reset();
      if (auto rc = bind(std::move(*d))) {
        code = *rc;
        break;
      }
    }
    last.emplace(std::move(*s));
    bound_seen = Clock::now();
    const StateData& st = *last;
    if (!st.running) {
      if (options.exit_when_session_stops) {
        log("session " + st.session_id + " stopped at tick " + std::to_string(st.tick));
        break;
      }
      continue;
    }
    if (std::find(st.due.begin(), st.due.end(), bound->index) == st.due.end()) continue;
    if (answered && same_question(answered_state, st)) {
      // A resumed blackboard asks for its last journaled tick again: the same answer, not a
      // second computation (agents that adapt as they go, like ε_c, would answer differently).
      bus.publish(*answered);
      continue;
    }
    Contribution c;
    c.agent_id = options.id;
    c.session_id = st.session_id;
    c.tick = st.tick;
    c.actor = bound->description.agents[bound->index].actor;
    bound->algorithm->compute(st, c);
    bus.publish(c);
    answered = c;
    answered_state = st;
    ++local.contributions;
    if (auto message = bound->algorithm->status_message(); message != status.message) {
      status.message = std::move(message);
      bus.announce(status);
    }
    if (Clock::now() >= next_display && bus.display_wanted()) {
      next_display = Clock::now() + options.display_period;
      publish_display(bus, *bound->algorithm, st, c);
    }
    if (options.after_publish) options.after_publish(st, c);
  }
  if (code == 0) {
    status.health = AgentHealth::Leaving;
    status.message = "stopped";
    bus.announce(status);
  }
  if (stats) *stats = local;
  return code;
}

}  // namespace dmu
