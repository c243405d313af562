#include "dmu/session/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>

#include "dmu/model/orientation.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/session/journal.hpp"
#include "dmu/session/trajectory_csv.hpp"
#include "dmu/tasks/goal_reaching.hpp"
#include "dmu/tasks/target_visibility.hpp"

namespace dmu {

std::string_view to_string(StopReason r) {
  switch (r) {
    case StopReason::TargetReached:
      return "target reached";
    case StopReason::MaxTicks:
      return "max ticks";
    case StopReason::Stall:
      return "local minimum: operator help needed";
    case StopReason::Stopped:
      return "stopped";
    case StopReason::NoAgents:
      return "no agent joined";
  }
  return "?";
}

std::string result_text(const SessionResult& r) {
  return r.stop_detail.empty() ? std::string(to_string(r.reason)) : r.stop_detail;
}

std::string path_text(const PathReport& p) {
  std::ostringstream os;
  if (p.collision_free() && p.evaluations == 0) return "no actor has a body: nothing can collide";
  if (p.collision_free()) {
    os << "collision-free at every tick and between ticks (" << p.ticks << " ticks, "
       << p.evaluations << " configurations, at most " << p.resolution * 1000
       << " mm of motion apart)";
    if (p.min_clearance)
      os << "; minimum clearance " << std::fixed << std::setprecision(1) << *p.min_clearance * 1000
         << " mm at tick " << p.min_clearance_tick << ", " << p.clearance_body_a << " x "
         << p.clearance_body_b;
    return os.str();
  }
  os << "collided on the way: " << p.colliding_ticks
     << (p.colliding_ticks == 1 ? " tick" : " ticks") << " from tick " << *p.first_collision
     << " to " << *p.last_collision << ", deepest " << std::fixed << std::setprecision(1)
     << p.deepest * 1000 << " mm, bodies " << p.deepest_body_a << " x " << p.deepest_body_b;
  return os.str();
}

std::string support_text(const PathReport& p) {
  if (p.supported()) return "stance supported at every tick";
  std::ostringstream os;
  os << p.unsupported_actor << " stands on nothing at " << p.unsupported_ticks
     << (p.unsupported_ticks == 1 ? " tick" : " ticks") << " from tick " << *p.first_unsupported
     << " to " << *p.last_unsupported << " (" << p.unsupported_link << " first)";
  return os.str();
}

bool succeeded(const Scenario& scenario, const SessionResult& result) {
  return result.reason == StopReason::TargetReached &&
         (scenario.allow_path_collisions || result.path.valid());
}

int exit_code(const Scenario& scenario, const SessionResult& result) {
  switch (result.reason) {
    case StopReason::TargetReached:
      return succeeded(scenario, result) ? 0 : 6;
    case StopReason::MaxTicks:
      return scenario.goal || scenario.visibility ? 3 : 0;
    case StopReason::Stall:
      return 2;
    case StopReason::NoAgents:
      return 4;
    case StopReason::Stopped:
      return 5;
  }
  return 1;
}

namespace {

// Text from the wire for a log line or events.log: control characters would forge lines and
// fields (events.log is tab-separated), so they become '?'; overlong text is cut.
std::string printable(std::string_view text, std::size_t max = 512) {
  std::string out(text.substr(0, max));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  if (text.size() > max) out += "...";
  return out;
}

// Why a control message cannot even be looked at (empty: it can). Fast DDS 2.9 enforces no
// IDL bound, so a controller could send anything.
std::string malformed(const ControlData& c, const Limits& limits) {
  auto bad_name = [&](const std::string& s) {
    if (s.size() > limits.max_name_length) return true;
    for (char ch : s)
      if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) return true;
    return false;
  };
  if (bad_name(c.issuer) || bad_name(c.agent_id) || bad_name(c.actor) || bad_name(c.target))
    return "a name is longer than " + std::to_string(limits.max_name_length) +
           " characters or holds control characters";
  if (c.dofs.size() > limits.max_deltas || c.values.size() > limits.max_deltas)
    return "more than " + std::to_string(limits.max_deltas) + " DOFs or values";
  for (const auto& d : c.dofs)
    if (bad_name(d)) return "a DOF name is too long or holds control characters";
  return {};
}

BlackboardParams params_for(const Scenario& s, const SessionOptions& o) {
  BlackboardParams p;
  p.session_id = o.session_id;
  p.delta_pos = s.delta_pos;
  p.delta_or = s.delta_or;
  p.aspect_guards = s.aspect_guards;
  return p;
}

// The scenario's task: what its success is and what is recorded of it (tasks/). A new task is
// a class of tasks/ and a line here.
std::unique_ptr<Task> make_task(const Scenario& scenario, const SceneModel& model,
                                const ActorCollision* goal_collision) {
  if (scenario.visibility) return std::make_unique<TargetVisibility>(model, *scenario.visibility);
  if (scenario.goal) return std::make_unique<GoalReaching>(model, *scenario.goal, goal_collision);
  return nullptr;
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

Clock::duration to_duration(double seconds) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

}  // namespace

struct Session::Impl {
  Session& s;
  Blackboard& bb;
  SessionResult result;
  std::vector<AgentReport> reports;
  std::vector<ControlData> pending_controls;
  std::array<std::uint64_t, kRefusalCount> logged_refusals{};
  std::ofstream trajectory;
  std::string row;
  std::vector<std::string_view> ids;          // a row's contributors
  std::vector<std::size_t> row_contributors;  // of the last step, row not written yet
  bool row_pending = false;
  std::ofstream events;
  Clock::time_point last_flush = Clock::now();
  bool stop_now = false;
  Clock::time_point first_tick{};
  // The goal counts only collision-free when the goal actor has geometry.
  std::optional<ActorCollision> goal_collision;
  std::size_t collision_actor = 0;
  // The scenario's task (make_task), judged once per tick; none: the session runs until it
  // stalls, is stopped or reaches max_ticks.
  std::unique_ptr<Task> task;
  // What the journal kept of the agents' reports for the task (a resumed session), until the
  // task is made.
  std::optional<double> restored_report;
  // The whole path: judged tick by tick once the next state is out (off the critical path).
  std::optional<PathMonitor> path;
  std::optional<std::uint64_t> path_judged;  // the last tick judged
  std::uint64_t path_moves = 0;              // result.moves at that tick
  bool path_restart = false;                 // a reset: the path starts over
  Clock::time_point state_published{};
  std::vector<float> latencies_us;  // a sample per accepted contribution
  SessionPhase phase = SessionPhase::WaitingForAgents;
  bool start_requested = false;  // a Start control arrived (with hold_for_start)
  bool progress_reset = false;   // a control moved the mobile: the stall window starts over
  Clock::time_point last_status{};
  std::string result_text;
  // Stall tracking, journaled with every tick (a resumed session goes on with it).
  std::optional<double> best;
  std::uint64_t best_tick = 0;
  std::uint64_t unchanged_since = 0;
  std::optional<Journal> journal;
  // This process's: a resumed session republishes its last journaled tick, which agents take
  // as new only from another incarnation.
  const std::uint64_t incarnation = [] {
    std::random_device rd;
    const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    return v ? v : 1;
  }();
  // The guide agent (Scenario::guide): asked for a plan at the start (at_start) and at a local
  // minimum. The first tick at which it is due after being asked is held until it answers (in
  // both modes), so that a lockstep run does not depend on how long it plans.
  std::optional<std::size_t> guide;
  std::uint64_t help_requests = 0;  // StateData::help_requests, journaled
  std::uint64_t guide_plans = 0;    // asked so far in this process (Scenario::guide.attempts)
  bool guide_asked = false;         // asked and not yet answered
  bool guide_held = false;          // the tick in progress waits for its answer
  struct GuideAnswer {
    bool solved = false;
    double seconds = 0.0;
    double waypoints = 0.0;
    double clearance = 0.0;
    int failure = 0;  // diagnostic_keys::guide_failure
  };
  std::optional<GuideAnswer> guide_answer;
  // Resumed from a journal whose session had started (a held one killed before Start starts
  // over from its set-up).
  bool continuing = false;
  // A resumed session takes contributions only once it has published its state again: those
  // that come before (an agent's last one, kept for late joiners) answered the dead process.
  bool accept_contributions = true;

  explicit Impl(Session& session) : s(session), bb(session.blackboard_) {
    for (const auto& a : bb.agents())
      reports.push_back(AgentReport{a.id, a.kind, "", a.rate, false, 0, 0, 0, 0, 0, 0.0, ""});
  }

  void log(const std::string& line) const {
    if (s.options_.log) *s.options_.log << printable(line, 4096) << std::endl;
  }

  void event(EventKind kind, const std::string& agent, const std::string& text, double value = 0.0,
             const ControlData* answers = nullptr) {
    EventData e{s.options_.session_id, bb.tick(), kind, agent, text, value, "", 0};
    if (answers) {
      e.issuer = answers->issuer;
      e.command_id = answers->command_id;
    }
    s.bus_.publish_event(e);
    if (journal) journal->record_event(e);
    if (events.is_open()) {
      events << e.tick << '\t' << to_string(kind) << '\t' << printable(agent) << '\t'
             << printable(text);
      if (answers) events << '\t' << printable(answers->issuer) << '#' << answers->command_id;
      events << '\n';
    }
  }

  // The master agent window's table; at most every status_interval unless `now`.
  void publish_status(bool now) {
    if (!now && Clock::now() - last_status < to_duration(s.options_.status_interval)) return;
    last_status = Clock::now();
    SessionStatusData st;
    st.session_id = s.options_.session_id;
    st.scenario = s.scenario_.name;
    st.tick = bb.tick();
    st.phase = phase;
    st.delta_pos = bb.delta_pos();
    st.delta_or = bb.delta_or();
    st.result = result_text;
    for (std::size_t i = 0; i < bb.agents().size(); ++i) {
      const AgentSpec& spec = bb.agents()[i];
      const AgentReport& r = reports[i];
      st.agents.push_back(AgentRow{spec.id, spec.kind, spec.actor, r.host, spec.rate, spec.paused,
                                   bb.alive(i), r.contributions, r.last_tick, r.last_size, r.late,
                                   r.message});
    }
    st.waypoints = bb.waypoints();
    s.bus_.publish_status(st);
  }

  void open_results() {
    const auto& dir = s.options_.results_dir;
    if (dir.empty()) return;
    std::filesystem::create_directories(dir);
    trajectory.open(dir / "trajectory.csv", std::ios::binary | std::ios::trunc);
    events.open(dir / "events.log", std::ios::binary | std::ios::trunc);
    if (!trajectory || !events)
      throw std::runtime_error("cannot write the results folder " + dir.string());
    trajectory << trajectory_header(trajectory_columns(bb.model()));
  }

  // One row per tick: the configuration at that tick and the agents whose contributions
  // produced it.
  void write_row(std::uint64_t tick, const std::vector<std::size_t>& contributors) {
    if (!trajectory.is_open()) return;
    row.clear();
    ids.clear();
    for (std::size_t i : contributors) ids.push_back(bb.agents()[i].id);
    append_trajectory_row(row, tick, bb.configuration(), ids);
    trajectory << row;
    // Flush at least once a second so a killed server loses at most a second of rows.
    if (Clock::now() - last_flush > std::chrono::seconds(1)) {
      trajectory.flush();
      events.flush();
      last_flush = Clock::now();
    }
  }

  void handle(ServerInput& input) {
    if (auto* c = std::get_if<Contribution>(&input)) {
      if (!accept_contributions) return;
      const auto r = bb.submit(*c);
      if (r.accepted()) {
        if (journal) journal->record_contribution(*c);
        if (task) task->observe(*c);
        if (guide_held && bb.agent_index(c->agent_id) == guide) take_guide_answer(*c);
        latencies_us.push_back(static_cast<float>(
            std::chrono::duration<double, std::micro>(Clock::now() - state_published).count()));
        if (!c->deltas.empty() || !c->waypoints.empty())
          if (auto i = bb.agent_index(c->agent_id)) {
            AgentReport& rep = reports[*i];
            ++rep.contributions;
            rep.last_tick = c->tick;
            double sum = 0.0;
            for (const auto& [name, value] : c->deltas) sum += value * value;
            rep.last_size = std::sqrt(sum);
          }
        return;
      }
      // Rate-limited: the first 5 of each reason, then every 1000th.
      auto& n = logged_refusals[static_cast<std::size_t>(*r.refusal)];
      ++n;
      if (n <= 5 || n % 1000 == 0) {
        const std::string text = "refused contribution of '" + c->agent_id + "' for tick " +
                                 std::to_string(c->tick) + ": " +
                                 std::string(to_string(*r.refusal)) + " (" + r.detail + ")" +
                                 (n > 1 ? " [" + std::to_string(n) + " so far]" : "");
        log("  tick " + std::to_string(bb.tick()) + ": " + text);
        event(EventKind::ContributionRefused, c->agent_id, text, static_cast<double>(n));
      }
    } else if (auto* seen = std::get_if<AgentSeen>(&input)) {
      const auto& st = seen->status;
      const auto i = bb.agent_index(st.agent_id);
      if (!i) {
        log("  agent '" + st.agent_id + "' (" + st.kind + ") on " + st.host +
            " is not in the scenario; ignored");
        return;
      }
      if (st.health == AgentHealth::Leaving || st.health == AgentHealth::Failed) {
        lose(*i, st.health == AgentHealth::Failed ? "failed: " + st.message : "left");
        return;
      }
      reports[*i].host = printable(st.host, 128);
      if (printable(st.message) != reports[*i].message && st.health == AgentHealth::Working) {
        // An agent's own news (the operator bridge's device lost or back): logged as it comes.
        if (!st.message.empty())
          log("  tick " + std::to_string(bb.tick()) + ": agent '" + st.agent_id +
              "': " + st.message);
        reports[*i].message = printable(st.message);
        publish_status(true);
      }
      // An agent counts from the moment it has bound to the session (Working): before that
      // it may still be receiving the scene's geometry.
      if (st.health != AgentHealth::Working) return;
      if (bb.alive(*i) && st.origin != bb.origin(*i)) {
        // Another process now speaks for this agent (a restart while the old one still
        // lives, or a partition): the newest wins, the old one's contributions are refused.
        const std::string text = "agent '" + st.agent_id + "' is now pid " +
                                 std::to_string(st.pid) + " on " + st.host +
                                 "; contributions of its previous process are refused";
        log("  tick " + std::to_string(bb.tick()) + ": " + text);
        event(EventKind::AgentJoined, st.agent_id, text);
        ++reports[*i].joins;
      }
      bb.set_origin(*i, st.origin);
      if (!bb.alive(*i)) {
        bb.set_alive(*i, true);
        ++reports[*i].joins;
        reports[*i].alive = true;
        const std::string text = "agent '" + st.agent_id + "' (" + st.kind + ") joined from " +
                                 st.host + " pid " + std::to_string(st.pid);
        log("  tick " + std::to_string(bb.tick()) + ": " + text);
        event(EventKind::AgentJoined, st.agent_id, text);
        publish_status(true);
      }
    } else if (auto* gone = std::get_if<AgentGone>(&input)) {
      if (const auto i = bb.agent_index(gone->agent_id)) lose(*i, gone->why);
    } else if (auto* ctl = std::get_if<ControlData>(&input)) {
      if (const auto why = malformed(*ctl, bb.limits()); !why.empty()) {
        ++result.controls_refused;
        ControlData answer = *ctl;  // answered with what can be shown of its issuer
        answer.issuer = printable(ctl->issuer, bb.limits().max_name_length);
        log("  tick " + std::to_string(bb.tick()) + ": refused a control message: " + why);
        event(EventKind::ControlRefused, "", "malformed control message: " + why, 0.0, &answer);
        if (journal)
          journal->record_control(answer, bb.tick(), false, "malformed control message: " + why);
        return;
      }
      if (ctl->command == ControlCommand::Stop) {
        stop_now = true;
        ++result.controls_applied;
        log("  tick " + std::to_string(bb.tick()) + ": stop requested by " + ctl->issuer);
        event(EventKind::ControlApplied, "", "stop requested by " + ctl->issuer, 0.0, ctl);
        if (journal)
          journal->record_control(*ctl, bb.tick(), true, "stop requested by " + ctl->issuer);
      } else if (ctl->command == ControlCommand::Start && phase != SessionPhase::Running) {
        // Nothing ticks yet, so there is no next tick to wait for.
        if (phase == SessionPhase::WaitingForStart || s.options_.hold_for_start) {
          start_requested = true;
          ++result.controls_applied;
          log("  start requested by " + ctl->issuer);
          event(EventKind::ControlApplied, "", "start requested by " + ctl->issuer, 0.0, ctl);
          if (journal)
            journal->record_control(*ctl, bb.tick(), true, "start requested by " + ctl->issuer);
        } else {
          ++result.controls_refused;
          event(EventKind::ControlRefused, "", "the session is not held for a start", 0.0, ctl);
          if (journal)
            journal->record_control(*ctl, bb.tick(), false, "the session is not held for a start");
        }
      } else {
        pending_controls.push_back(*ctl);  // applied at the next tick
      }
    }
  }

  void lose(std::size_t i, const std::string& why) {
    if (!bb.alive(i)) return;
    bb.set_alive(i, false);
    reports[i].alive = false;
    ++reports[i].losses;
    const std::string text = "agent '" + bb.agents()[i].id + "' lost: " + why;
    log("  tick " + std::to_string(bb.tick()) + ": " + text);
    event(EventKind::AgentLost, bb.agents()[i].id, text);
    publish_status(true);
  }

  // Applies one control to the database; returns what was done, or throws
  // std::invalid_argument with the reason it is refused.
  std::string apply(const ControlData& c) {
    const Scenario& sc = s.scenario_;
    auto actor_named = [&](const std::string& name) -> std::size_t {
      if (name.empty()) {
        // One actor, or the goal's / task's: the one a user means without naming it.
        if (bb.model().actors.size() == 1) return 0;
        const std::string main = sc.task_actor();
        if (const auto a = bb.model().actor_index(main)) return *a;
        throw std::invalid_argument("name the actor (the scenario has several)");
      }
      const auto a = bb.model().actor_index(name);
      if (!a) {
        std::string known;
        for (const auto& actor : bb.model().actors) known += " " + actor.name;
        throw std::invalid_argument("unknown actor '" + name + "' (the scenario has:" + known +
                                    ")");
      }
      return *a;
    };
    auto unknown_agent = [&] {
      std::string known;
      for (const auto& a : bb.agents()) known += " " + a.id;
      return std::invalid_argument("unknown agent '" + c.agent_id + "' (the session has:" + known +
                                   ")");
    };
    switch (c.command) {
      case ControlCommand::PauseAgent:
      case ControlCommand::WorkAgent: {
        const bool pause = c.command == ControlCommand::PauseAgent;
        if (!bb.set_paused(c.agent_id, pause)) throw unknown_agent();
        return std::string(pause ? "paused" : "resumed") + " agent '" + c.agent_id + "'";
      }
      case ControlCommand::SetRate:
        if (!bb.agent_index(c.agent_id)) throw unknown_agent();
        if (c.rate == 0) throw std::invalid_argument("a rate must be >= 1 (a period in ticks)");
        bb.set_rate(c.agent_id, c.rate);
        reports[*bb.agent_index(c.agent_id)].rate = c.rate;
        return "rate of '" + c.agent_id + "' set to " + std::to_string(c.rate);
      case ControlCommand::SetDeltas: {
        bb.set_deltas(c.delta_pos, c.delta_or);
        std::ostringstream os;
        os << "delta_pos " << c.delta_pos << " m, delta_or " << c.delta_or * 180 / std::numbers::pi
           << " deg";
        return os.str();
      }
      case ControlCommand::AddWaypoint: {
        Waypoint w;
        w.actor = bb.model().actors[actor_named(c.actor)].name;
        if (!c.target.empty()) {
          const auto t = bb.model().target_index(c.target);
          if (!t) {
            std::string known;
            for (const auto& target : bb.model().targets) known += " " + target.name;
            throw std::invalid_argument("unknown target '" + c.target + "' (the scenario has:" +
                                        (known.empty() ? " none" : known) + ")");
          }
          const Target& target = bb.model().targets[*t];
          w.x = target.x;
          w.y = target.y;
          w.z = target.z;
          w.orientation = target.orientation;
          w.label = c.target;
        } else {
          if (c.values.size() < 2 || c.values.size() > 3)
            throw std::invalid_argument("an intermediate target needs x y [z] or a target name");
          w.x = c.values[0];
          w.y = c.values[1];
          // Without z, the actor's own height: a part carried at some height is not sent to
          // the floor by a target given on a plan.
          const std::size_t a = actor_named(c.actor);
          const auto zd = bb.model().actors[a].dof_index("z");
          w.z = c.values.size() > 2 ? c.values[2] : zd ? bb.configuration()[a][*zd] : 0.0;
          w.label = c.issuer;
        }
        w.tolerance = c.tolerance != 0.0 ? c.tolerance : sc.goal ? sc.goal->tolerance : 0.05;
        if (c.orientation) w.orientation = c.orientation;
        w.orientation_tolerance = c.orientation_tolerance != 0.0 ? c.orientation_tolerance
                                  : sc.goal                      ? sc.goal->orientation_tolerance
                                                                 : kDefaultOrientationTolerance;
        bb.add_waypoint(w);
        progress_reset = true;
        std::ostringstream os;
        os << "intermediate target for '" << w.actor << "' at (" << w.x << ", " << w.y << ", "
           << w.z << ") within " << w.tolerance << " m";
        if (w.orientation)
          os << ", roll/pitch/yaw (" << (*w.orientation)[0] * 180 / std::numbers::pi << ", "
             << (*w.orientation)[1] * 180 / std::numbers::pi << ", "
             << (*w.orientation)[2] * 180 / std::numbers::pi << ") deg within "
             << w.orientation_tolerance * 180 / std::numbers::pi << " deg";
        event(EventKind::WaypointAdded, c.agent_id, os.str());
        return os.str();
      }
      case ControlCommand::RemoveWaypoint: {
        std::string actor;
        if (!c.actor.empty()) actor = bb.model().actors[actor_named(c.actor)].name;
        std::optional<std::size_t> index;
        if (c.index >= 0) index = static_cast<std::size_t>(c.index);
        const auto n = bb.remove_waypoints(actor, index);
        if (n == 0)
          throw std::invalid_argument(index ? "no intermediate target " + std::to_string(*index) +
                                                  (actor.empty() ? "" : " for '" + actor + "'")
                                            : "no intermediate target to remove");
        progress_reset = true;
        return "removed " + std::to_string(n) + " intermediate target" + (n > 1 ? "s" : "");
      }
      case ControlCommand::MoveActor: {
        const std::size_t a = actor_named(c.actor);
        const Actor& actor = bb.model().actors[a];
        if (c.dofs.empty() || c.dofs.size() != c.values.size())
          throw std::invalid_argument("move needs DOF=VALUE pairs");
        Configuration q = bb.configuration();
        std::vector<std::size_t> moved;
        for (std::size_t k = 0; k < c.dofs.size(); ++k) {
          const auto d = actor.dof_index(c.dofs[k]);
          if (!d) {
            std::string known;
            for (const auto& dof : actor.dofs) known += " " + dof.name;
            throw std::invalid_argument("actor '" + actor.name + "' has no DOF '" + c.dofs[k] +
                                        "' (it has:" + known + ")");
          }
          if (!std::isfinite(c.values[k]))
            throw std::invalid_argument("the value of '" + c.dofs[k] + "' is not finite");
          q[a][*d] = c.values[k];
          moved.push_back(*d);
        }
        bb.set_configuration(std::move(q));
        progress_reset = true;
        ++result.moves;
        // What the DOFs became: limits clamp, continuous angles wrap.
        std::ostringstream os;
        os << "moved '" << actor.name << "':";
        for (auto d : moved) {
          const double v = bb.configuration()[a][d];
          if (actor.dofs[d].kind == DofKind::Rotational)
            os << " " << actor.dofs[d].name << "=" << v * 180 / std::numbers::pi << " deg";
          else
            os << " " << actor.dofs[d].name << "=" << v << " m";
        }
        return os.str();
      }
      case ControlCommand::Reset:
        bb.set_configuration(sc.start);
        bb.remove_waypoints("", std::nullopt);
        for (const auto& w : sc.waypoints) bb.add_waypoint(w);
        progress_reset = true;
        ++result.moves;
        ++result.resets;
        // The path starts over from the start: what it hit before the reset is not its.
        path_restart = true;
        return "reset to the start configuration" +
               std::string(sc.waypoints.empty() ? "" : " and the scenario's intermediate targets");
      case ControlCommand::Start:
        throw std::invalid_argument("the session is already running");
      case ControlCommand::Stop:
        return "stop";  // handled on receipt
      case ControlCommand::Invalid:
        break;
    }
    throw std::invalid_argument("unknown control command");
  }

  void apply_controls() {
    if (pending_controls.empty()) return;
    // The answers go out after the status that shows their effect: a client that reads the
    // table on its answer sees the change.
    std::vector<std::pair<bool, std::string>> answers;
    for (const auto& c : pending_controls) {
      try {
        const std::string done = apply(c);
        ++result.controls_applied;
        log("  tick " + std::to_string(bb.tick()) + ": " + done + " (by " + c.issuer + ")");
        answers.emplace_back(true, done);
        if (journal) journal->record_control(c, bb.tick(), true, done);
      } catch (const std::invalid_argument& e) {
        ++result.controls_refused;
        log("  tick " + std::to_string(bb.tick()) + ": refused " +
            std::string(to_string(c.command)) + " from " + c.issuer + ": " + e.what());
        answers.emplace_back(false, e.what());
        if (journal) journal->record_control(c, bb.tick(), false, e.what());
      }
    }
    publish_status(true);
    for (std::size_t k = 0; k < answers.size(); ++k) {
      const ControlData& c = pending_controls[k];
      event(answers[k].first ? EventKind::ControlApplied : EventKind::ControlRefused, c.agent_id,
            answers[k].second, 0.0, &c);
    }
    pending_controls.clear();
  }

  // Every live agent paused: nothing can change, so the stall clock stops (and lockstep stops
  // ticking until an agent works again).
  bool all_paused() const {
    bool any = false;
    for (std::size_t i = 0; i < bb.agents().size(); ++i) {
      if (!bb.alive(i)) continue;
      if (!bb.agents()[i].paused) return false;
      any = true;
    }
    return any;
  }

  // The state to publish, rebuilt in place every tick (its buffers are reused).
  StateData current;
  const StateData& state(bool running) {
    StateData& st = current;
    st.session_id = s.options_.session_id;
    st.tick = bb.tick();
    st.q.resize(bb.configuration().size());
    for (std::size_t a = 0; a < st.q.size(); ++a)
      st.q[a].assign(bb.configuration()[a].begin(), bb.configuration()[a].end());
    st.due.clear();
    if (running)
      for (std::size_t i = 0; i < bb.agents().size(); ++i)
        if (bb.due(i, bb.tick())) st.due.push_back(static_cast<std::uint16_t>(i));
    st.delta_pos = bb.delta_pos();
    st.delta_or = bb.delta_or();
    st.running = running;
    st.waypoints = bb.waypoints();
    st.moves = result.moves;
    st.resets = result.resets;
    st.incarnation = incarnation;
    st.help_requests = help_requests;
    return st;
  }

  SessionLoopState loop_state() const {
    return SessionLoopState{best,
                            best_tick,
                            unchanged_since,
                            result.path.colliding_ticks,
                            result.path.first_collision,
                            result.aspect_held_ticks,
                            result.waypoints_reached,
                            result.controls_applied,
                            result.controls_refused,
                            task ? task->kept_report() : restored_report,
                            help_requests};
  }

  // A new journal, or the journal of the session to resume, taken for writing (a second
  // writer is refused).
  void acquire_journal() {
    const auto& file = s.options_.journal;
    if (!s.options_.resume) {
      if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
      JournalSession js = journal_session(s.scenario_, s.options_.session_id);
      js.scenario_text = s.options_.scenario_text;
      if (!s.options_.scenario_source.empty()) js.scenario_source = s.options_.scenario_source;
      js.scenario_base_dir = s.options_.scenario_base_dir;
      js.hold_for_start = s.options_.hold_for_start;
      journal.emplace(Journal::create(file, js));
      return;
    }
    {
      const JournalReader reader(file, s.options_.session_id);
      const auto last = reader.last_tick();
      if (!last)
        throw JournalError("the journal " + file.string() +
                           " holds no tick yet: start the session afresh instead of resuming it");
      // Its final state is committed before its end: killed in between, it had stopped.
      if (!reader.state_at(*last)->running)
        throw JournalError("the session of " + file.string() + " had stopped at tick " +
                           std::to_string(*last) + ": nothing to resume");
    }
    journal.emplace(Journal::resume(file, s.options_.session_id));
  }

  // The database, the loop's state and the results files as the journal's last committed tick
  // has them (the session goes on from there); a held session killed before its Start is set
  // up again, from its journaled controls' effect, and waits for a Start.
  void restore_from_journal() {
    const auto& file = s.options_.journal;
    const JournalReader reader(file, s.options_.session_id);
    const JournalTick t = *reader.state_at(*reader.last_tick());
    bool started_before = !s.options_.hold_for_start;
    for (const auto& c : reader.controls(0, t.tick))
      if (c.control.command == ControlCommand::Start && c.applied) started_before = true;
    bb.restore(t.tick, t.q, t.waypoints);
    bb.set_deltas(t.delta_pos, t.delta_or);
    for (const auto& a : t.agents) {
      bb.set_rate(a.id, a.rate);
      bb.set_paused(a.id, a.paused);
      if (const auto i = bb.agent_index(a.id)) reports[*i].rate = a.rate;
    }
    result.moves = t.moves;
    result.resets = t.resets;
    result.aspect_held_ticks = t.loop.aspect_held_ticks;
    result.waypoints_reached = t.loop.waypoints_reached;
    result.controls_applied = t.loop.controls_applied;
    result.controls_refused = t.loop.controls_refused;
    restored_report = t.loop.cone_radius;
    help_requests = t.loop.help_requests;
    if (events.is_open())
      for (const auto& e : reader.events(0, t.tick)) {
        events << e.tick << '\t' << to_string(e.kind) << '\t' << printable(e.agent_id) << '\t'
               << printable(e.text);
        if (!e.issuer.empty()) events << '\t' << printable(e.issuer) << '#' << e.command_id;
        events << '\n';
      }
    if (!started_before) {
      log("resuming session " + s.options_.session_id + ", held for its start, from " +
          file.string());
      return;  // tick 0 again, from the set-up: its row is written as in a fresh run
    }
    for (const auto& id : t.contributors)
      if (const auto i = bb.agent_index(id)) row_contributors.push_back(*i);
    result.ticks = t.tick;
    best = t.loop.best;
    best_tick = t.loop.best_tick;
    unchanged_since = t.loop.unchanged_since;
    // The trajectory up to the last tick, whose row is not written again.
    if (trajectory.is_open()) {
      trajectory.close();
      trajectory.open(s.options_.results_dir / "trajectory.csv",
                      std::ios::binary | std::ios::trunc);
      reader.export_trajectory(trajectory);
    }
    continuing = true;
    accept_contributions = false;
    log("resuming session " + s.options_.session_id + " at tick " + std::to_string(t.tick) +
        " from " + file.string());
  }

  // Whether every agent a lockstep start waits for has joined: all but a guide that is asked
  // only at a stall (before one it changes nothing; a stall waits for it instead).
  bool startup_complete() const {
    const GuideSettings& g = s.scenario_.guide;
    for (std::size_t i = 0; i < bb.agents().size(); ++i)
      if (!bb.alive(i) && !(g.when == GuideWhen::OnStall && bb.agents()[i].id == g.agent))
        return false;
    return true;
  }

  bool any_alive() const {
    for (std::size_t i = 0; i < bb.agents().size(); ++i)
      if (bb.alive(i)) return true;
    return false;
  }

  // The planners the guide runs, for messages: the scenario's, else its kind's default.
  std::string guide_planners() const {
    const auto& p = s.scenario_.guide.planners;
    if (p.empty()) return "its default planners";
    std::string out = p.size() == 1 ? "planner " : "planners ";
    for (std::size_t k = 0; k < p.size(); ++k) out += (k ? ", " : "") + p[k];
    return out;
  }

  // Whether the guide can be asked for a plan now; else why not (for the verdict).
  std::string guide_unavailable() const {
    const GuideSettings& g = s.scenario_.guide;
    if (!guide || g.when == GuideWhen::Off) return "no guide";
    if (!bb.alive(*guide)) return "the guide agent '" + g.agent + "' is not running";
    if (bb.agents()[*guide].paused) return "the guide agent '" + g.agent + "' is paused";
    if (guide_plans >= g.attempts)
      return "the guide's " + std::to_string(guide_plans) +
             (guide_plans == 1 ? " plan" : " plans") + " did not lead out of it";
    return {};
  }

  // Asks the guide for a plan from the current configuration: its intermediate targets still
  // in the database are dropped (the way they led is the one that stalled), the request goes
  // out with the next state.
  void ask_guide(const std::string& why) {
    const GuideSettings& g = s.scenario_.guide;
    const std::string actor = bb.agents()[*guide].actor;
    std::size_t dropped = 0;
    for (bool again = true; again;) {
      again = false;
      std::size_t k = 0;
      for (const auto& w : bb.waypoints()) {
        if (w.actor != actor) continue;
        if (w.label.rfind(g.agent + " ", 0) == 0) {  // its labels: "ID k/n"
          bb.remove_waypoints(actor, k);
          ++dropped;
          again = true;
          break;
        }
        ++k;
      }
    }
    ++help_requests;
    ++guide_plans;
    guide_asked = true;
    guide_answer.reset();
    std::ostringstream os;
    os << "tick " << bb.tick() << ": " << why << "; the guide '" << g.agent
       << "' is asked for a plan (" << guide_plans << " of at most " << g.attempts << ", "
       << g.budget << " s, " << guide_planners() << ")";
    if (dropped) os << "; " << dropped << " of its intermediate targets dropped";
    log("  " + os.str());
    event(EventKind::GuideAsked, g.agent, os.str(), static_cast<double>(guide_plans));
    progress_reset = true;
    publish_status(true);
  }

  void take_guide_answer(const Contribution& c) {
    GuideAnswer a;
    bool answered = false;
    for (const auto& [name, value] : c.diagnostics) {
      if (name == diagnostic_keys::guide_solved) {
        answered = true;
        a.solved = value > 0.5;
      } else if (name == diagnostic_keys::guide_seconds) {
        a.seconds = value;
      } else if (name == diagnostic_keys::guide_waypoints) {
        a.waypoints = value;
      } else if (name == diagnostic_keys::guide_clearance) {
        a.clearance = value;
      } else if (name == diagnostic_keys::guide_failure) {
        a.failure = static_cast<int>(value);
      }
    }
    if (answered) guide_answer = a;
  }

  // After the held tick's step: the guide's answer taken, or the session's end (its text).
  std::optional<std::string> settle_guide() {
    guide_held = false;
    const GuideSettings& g = s.scenario_.guide;
    std::ostringstream os;
    if (!guide_answer) {
      os << "not reached: the local agents stalled and the guide '" << g.agent
         << "' gave no plan within " << g.budget << " s (" << guide_planners() << ")";
      event(EventKind::GuideAnswered, g.agent, os.str(), 0.0);
      return os.str();
    }
    guide_asked = false;
    if (!guide_answer->solved) {
      if (guide_answer->failure == 2)
        os << "local minimum: the guide's DOFs are at the target already, what stalls is in "
              "others (operator help needed)";
      else if (guide_answer->failure == 3)
        os << "local minimum: the guide could not plan from here (its start or goal is "
              "invalid: its status in the log says why)";
      else
        os << "not reached within " << g.budget << " s (" << guide_planners()
           << "): the local agents stalled and the guide found no path";
      event(EventKind::GuideAnswered, g.agent, os.str(), 0.0);
      return os.str();
    }
    os << "tick " << bb.tick() << ": the guide '" << g.agent << "' planned a path in " << std::fixed
       << std::setprecision(2) << guide_answer->seconds
       << " s: " << static_cast<int>(guide_answer->waypoints) << " intermediate targets, clearance "
       << std::setprecision(1) << guide_answer->clearance * 1000 << " mm";
    log("  " + os.str());
    event(EventKind::GuideAnswered, g.agent, os.str(), guide_answer->waypoints);
    progress_reset = true;
    return std::nullopt;
  }

  void receive_until(Clock::time_point deadline, const std::atomic<bool>& stop, const auto& done) {
    std::vector<ServerInput> inputs;
    while (!done() && !stop_now && !stop.load()) {
      const auto now = Clock::now();
      if (now >= deadline) break;
      // Wake at least every 100 ms to notice a stop request.
      inputs.clear();
      s.bus_.receive(inputs, std::min({deadline, now + std::chrono::milliseconds(100),
                                       last_status + to_duration(s.options_.status_interval)}));
      for (auto& in : inputs) handle(in);
      publish_status(false);
    }
  }

  SessionResult run(const std::atomic<bool>& stop) {
    const Scenario& sc = s.scenario_;
    const auto started = Clock::now();
    // The journal first: one that cannot be taken (another blackboard writes it, it exists)
    // must leave the results folder as it is.
    if (!s.options_.journal.empty()) acquire_journal();
    open_results();
    if (s.options_.resume) restore_from_journal();

    const SessionDescription d = describe(sc, s.options_.session_id);
    s.bus_.publish_description(d);
    log("dmu-blackboard: scenario '" + sc.name + "' (" + std::string(to_string(sc.mode)) +
        "), session " + d.session_id + ", " + std::to_string(bb.agents().size()) + " agents, " +
        std::to_string(bb.model().dof_count()) + " DOF");

    // Lockstep waits for every agent of the scenario so that the run is reproducible;
    // realtime starts at once and takes agents as they come.
    if (sc.mode == Mode::Lockstep) {
      std::ostringstream os;
      os << "waiting for agents (up to " << sc.timing.startup_timeout << " s)...";
      log(os.str());
      receive_until(started + to_duration(sc.timing.startup_timeout), stop,
                    [&] { return startup_complete(); });
      if (!startup_complete()) {
        std::string missing;
        for (std::size_t i = 0; i < bb.agents().size(); ++i)
          if (!bb.alive(i) &&
              !(sc.guide.when == GuideWhen::OnStall && bb.agents()[i].id == sc.guide.agent))
            missing += " " + bb.agents()[i].id;
        log("warning: agents missing after the start-up timeout:" + missing);
      }
      if (!any_alive() && !stop.load() && !stop_now) return finish(StopReason::NoAgents, started);
    }
    if (s.options_.hold_for_start && !start_requested && !continuing) {
      phase = SessionPhase::WaitingForStart;
      publish_status(true);
      // Held, the session is set up: controls apply at once, and the state of tick 0, with
      // nobody due, shows viewers where everything stands (and agents do nothing with it).
      auto publish_held = [&] {
        StateData held = state(true);
        held.due.clear();
        if (journal) journal->commit_tick(held, bb.agents(), {}, loop_state());
        s.bus_.publish_state(held);
      };
      publish_held();
      log("waiting for a start command (dmu-ctl start)...");
      receive_until(Clock::time_point::max(), stop, [&] {
        if (!pending_controls.empty()) {
          apply_controls();
          publish_held();
        }
        return start_requested;
      });
      if (stop.load() || stop_now) return finish(StopReason::Stopped, started);
    }
    phase = SessionPhase::Running;
    publish_status(true);
    event(EventKind::SessionStarted, "",
          "scenario " + sc.name +
              (continuing ? " resumed at tick " + std::to_string(bb.tick()) + " from its journal"
                          : ""));
    log("session started");

    // The actor whose collisions the session reports (the goal's, else the first with a body)
    // and the task: made once the agents are in, so that their building (BVHs of a large scene)
    // does not eat into the agents' start-up timeout. A session that ends before has no
    // verdict.
    for (std::size_t a = 0; a < bb.model().actors.size(); ++a) {
      if (sc.goal && bb.model().actors[a].name != sc.goal->actor) continue;
      goal_collision.emplace(bb.model(), a);
      if (goal_collision->has_geometry()) {
        collision_actor = a;
        break;
      }
      goal_collision.reset();
    }
    task = make_task(sc, bb.model(), goal_collision ? &*goal_collision : nullptr);
    if (!sc.guide.agent.empty() && sc.guide.when != GuideWhen::Off)
      guide = bb.agent_index(sc.guide.agent);
    if (guide && sc.guide.when == GuideWhen::AtStart && !continuing) {
      ++help_requests;
      ++guide_plans;
      guide_asked = true;
      const std::string text = "the guide '" + sc.guide.agent + "' plans before the others move (" +
                               guide_planners() + ")";
      log("  " + text);
      event(EventKind::GuideAsked, sc.guide.agent, text, 1.0);
    }
    if (task) task->restore_kept_report(restored_report);
    // While an intermediate target is active, progress is the way to it: a detour the operator
    // asked for is not a stall.
    const std::string main_actor = task ? task->actor() : std::string();
    auto progress = [&](double distance) {
      const auto& wps = bb.waypoints();
      const auto active = std::find_if(wps.begin(), wps.end(),
                                       [&](const Waypoint& w) { return w.actor == main_actor; });
      if (active != wps.end())
        distance = bb.waypoint_distance(*active) + active->tolerance /
                                                       active->orientation_tolerance *
                                                       bb.waypoint_orientation_error(*active);
      if (!best || distance < *best - sc.stop.stall_epsilon) {
        best = distance;
        best_tick = bb.tick();
      }
    };
    path.emplace(bb.model(), sc.supports, sc.path_resolution);
    if (continuing) replay_path();
    // Row 0 goes out with state 0, after the controls that came before the first tick. A
    // resumed session's rows up to its last tick are in the trajectory already (from the
    // journal), its progress is the journal's.
    if (!continuing) {
      row_contributors.clear();
      row_pending = true;
    }
    if (task && !continuing) {
      const TaskJudgement j = task->judge(bb.tick(), bb.configuration(), result);
      progress(j.progress);
      if (j.achieved) return finish(StopReason::TargetReached, started);
    }

    const auto period = to_duration(sc.timing.tick_period);
    first_tick = Clock::now();
    auto tick_start = Clock::now();
    auto last_progress = Clock::now();
    Configuration previous = bb.configuration();
    if (!continuing) unchanged_since = bb.tick();
    while (true) {
      if (stop.load() || stop_now) return finish(StopReason::Stopped, started);
      if (sc.mode == Mode::Lockstep && !any_alive()) {
        // Every agent is gone: ticking on would only run into a false stall. Wait for one to
        // come back, as long as we waited for them at start-up.
        log("  tick " + std::to_string(bb.tick()) + ": no live agent; waiting up to " +
            std::to_string(static_cast<int>(sc.timing.startup_timeout)) + " s for one to rejoin");
        receive_until(Clock::now() + to_duration(sc.timing.startup_timeout), stop,
                      [&] { return any_alive(); });
        if (!any_alive()) {
          if (stop.load() || stop_now) return finish(StopReason::Stopped, started);
          return finish(StopReason::NoAgents, started);
        }
      }
      apply_controls();
      if (all_paused()) {
        if (sc.mode == Mode::Lockstep) {
          // Nothing would move: wait for the command that lets an agent work again.
          receive_until(Clock::now() + std::chrono::milliseconds(100), stop,
                        [&] { return !pending_controls.empty(); });
          continue;
        }
        progress_reset = true;
      }
      if (progress_reset) {
        // The operator moved things: progress is measured afresh from here.
        best.reset();
        best_tick = bb.tick();
        previous = bb.configuration();
        unchanged_since = bb.tick();
        progress_reset = false;
      }
      const StateData& st = state(true);
      // Journaled before it is published: an agent never answers a state a resume would not
      // know.
      if (journal) journal->commit_tick(st, bb.agents(), row_contributors, loop_state());
      state_published = Clock::now();
      s.bus_.publish_state(st);
      accept_contributions = true;
      if (row_pending) {
        write_row(st.tick, row_contributors);
        row_pending = false;
      }
      judge_path();
      guide_held = guide_asked && std::find(st.due.begin(), st.due.end(),
                                            static_cast<std::uint16_t>(*guide)) != st.due.end();
      if (guide_asked && !guide_held && reports[*guide].joins > 0 &&
          (!bb.alive(*guide) || bb.agents()[*guide].paused)) {
        // Asked, it will not answer: lost or paused before its next due tick (one that has not
        // joined yet, a realtime at_start guide, is waited for).
        result.stop_detail = "local minimum: the guide agent '" + sc.guide.agent + "' " +
                             (bb.alive(*guide) ? "was paused" : "was lost") +
                             " before it answered (operator help needed)";
        return finish(StopReason::Stall, started);
      }
      // The guide plans for up to its budget, builds its planner first (the actor's collision
      // models) and polishes the path after (up to a tenth of the budget, 5 s at most): the held
      // tick waits for all of it, with room to spare on a loaded machine.
      const auto guide_wait = to_duration(1.5 * sc.guide.budget + 15.0);
      if (sc.mode == Mode::Lockstep) {
        const auto deadline = Clock::now() + to_duration(sc.timing.agent_timeout) +
                              (guide_held ? guide_wait : Clock::duration::zero());
        auto all_answered = [&] {
          for (auto i : st.due)
            if (bb.alive(i) && !bb.answered(i)) return false;
          return true;
        };
        if (all_answered()) {
          // Nobody due at this tick: still read what came (controls), without waiting.
          std::vector<ServerInput> inputs;
          s.bus_.receive(inputs, Clock::now());
          for (auto& in : inputs) handle(in);
        }
        receive_until(deadline, stop, all_answered);
        if (!all_answered() && !stop.load() && !stop_now)
          for (auto i : st.due)
            if (bb.alive(i) && !bb.answered(i)) {
              ++reports[i].late;
              const std::string text =
                  "agent '" + bb.agents()[i].id + "' did not answer tick " +
                  std::to_string(st.tick) + " within " +
                  std::to_string(static_cast<int>(sc.timing.agent_timeout * 1000)) + " ms";
              log("  " + text);
              event(EventKind::AgentLate, bb.agents()[i].id, text);
            }
      } else {
        tick_start += period;
        if (tick_start < Clock::now()) tick_start = Clock::now();  // running behind: no burst
        receive_until(tick_start, stop, [] { return false; });
        if (guide_held)
          receive_until(Clock::now() + guide_wait, stop,
                        [&] { return guide_answer.has_value() || !bb.alive(*guide); });
      }
      if (stop.load() || stop_now) return finish(StopReason::Stopped, started);

      const StepReport report = bb.step();
      if (!report.aspect_held.empty()) {
        ++result.aspect_held_ticks;
        const auto n = result.aspect_held_ticks;
        if (n <= 5 || n % 1000 == 0) {
          const auto& guard = sc.aspect_guards[report.aspect_held.front()];
          const std::string text =
              "tick " + std::to_string(report.tick) + ": the joints of '" +
              bb.model().actors[guard.actor].name +
              "' held still: the summed update would have left the chain's aspect" +
              (n > 1 ? " [" + std::to_string(n) + " ticks so far]" : "");
          log("  " + text);
          event(EventKind::AspectHeld, "", text, static_cast<double>(n));
        }
      }
      for (const auto& w : report.waypoints_added) {
        std::ostringstream os;
        os << "tick " << report.tick << ": intermediate target for '" << w.actor << "' at (" << w.x
           << ", " << w.y << ", " << w.z << ") placed by " << w.label;
        log("  " + os.str());
        event(EventKind::WaypointAdded, "", os.str());
        progress_reset = true;
      }
      for (const auto& w : report.waypoints_reached) {
        ++result.waypoints_reached;
        std::ostringstream os;
        os << "tick " << report.tick << ": '" << w.actor << "' reached its intermediate target ("
           << w.x << ", " << w.y << ", " << w.z << ")";
        log("  " + os.str());
        event(EventKind::WaypointReached, "", os.str());
        progress_reset = true;
      }
      for (const auto& [agent, why] : report.waypoints_dropped) {
        const std::string text = "tick " + std::to_string(report.tick) +
                                 ": an intermediate target placed by '" + agent +
                                 "' was dropped: " + why;
        log("  " + text);
        event(EventKind::ContributionRefused, agent, text);
      }
      if (!report.waypoints_added.empty() || !report.waypoints_reached.empty())
        publish_status(true);
      // Its row is written once the next state is out, while the agents compute: the file
      // stays off the lockstep critical path.
      row_contributors = report.contributors;
      row_pending = true;
      result.ticks = bb.tick();

      if (guide_held)
        if (auto end = settle_guide()) {
          result.stop_detail = *end;
          return finish(StopReason::Stall, started);
        }
      if (task) {
        const TaskJudgement j = task->judge(bb.tick(), bb.configuration(), result);
        progress(j.progress);
        if (j.achieved) return finish(StopReason::TargetReached, started);
        // While the guide plans (realtime: it has not been due yet), nothing is a stall.
        if (!guide_asked && bb.tick() - best_tick >= sc.stop.stall_ticks) {
          if (guide && !bb.alive(*guide) && sc.mode == Mode::Lockstep) {
            // Reproducible: the run goes on as if the guide had been there all along.
            log("  tick " + std::to_string(bb.tick()) + ": local minimum; waiting up to " +
                std::to_string(static_cast<int>(sc.timing.startup_timeout)) + " s for the guide '" +
                sc.guide.agent + "' to join");
            receive_until(Clock::now() + to_duration(sc.timing.startup_timeout), stop,
                          [&] { return bb.alive(*guide); });
            if (stop.load() || stop_now) return finish(StopReason::Stopped, started);
          }
          const std::string unavailable = guide_unavailable();
          if (!unavailable.empty()) {
            if (guide) result.stop_detail = "local minimum: " + unavailable;
            return finish(StopReason::Stall, started);
          }
          std::ostringstream why;
          why << "local minimum (no progress in " << sc.stop.stall_ticks << " ticks)";
          ask_guide(why.str());
        }
      } else {
        if (bb.configuration() != previous) {
          previous = bb.configuration();
          unchanged_since = bb.tick();
        } else if (bb.tick() - unchanged_since >= sc.stop.stall_ticks) {
          return finish(StopReason::Stall, started);
        }
      }
      if (bb.tick() >= sc.stop.max_ticks) return finish(StopReason::MaxTicks, started);
      if (seconds_since(last_progress) >= s.options_.progress_interval) {
        last_progress = Clock::now();
        std::ostringstream os;
        os << "  tick " << bb.tick() << std::fixed << std::setprecision(0) << " ("
           << bb.tick() / std::max(1e-9, seconds_since(first_tick)) << " ticks/s)";
        if (task) task->write_progress(os);
        log(os.str());
      }
    }
  }

  // Judges the path up to the current tick (once per tick): continuous from the last judged
  // one, or starting over after a control moved an actor (a jump) or a reset.
  void judge_path() {
    if (!path || path_judged == bb.tick()) return;
    const auto judging = Clock::now();
    const std::uint64_t collided = result.path.colliding_ticks;
    const std::uint64_t unsupported = result.path.unsupported_ticks;
    if (path_restart) {
      path.emplace(bb.model(), s.scenario_.supports, s.scenario_.path_resolution);
      path_restart = false;
    }
    if (!path_judged || result.moves != path_moves)
      path->begin(bb.tick(), bb.configuration());
    else
      path->advance(bb.tick(), bb.configuration());
    path_judged = bb.tick();
    path_moves = result.moves;
    result.path = path->report();
    result.path_seconds += seconds_since(judging);
    if (collided == 0 && result.path.colliding_ticks > 0) {
      const std::string text = "tick " + std::to_string(bb.tick()) + ": '" +
                               result.path.deepest_actor + "' collides (" +
                               result.path.deepest_body_a + " x " + result.path.deepest_body_b +
                               "): the path is no longer collision-free";
      log("  " + text);
      event(EventKind::PathCollision, "", text);
    }
    if (unsupported == 0 && result.path.unsupported_ticks > 0) {
      const std::string text = "tick " + std::to_string(bb.tick()) + ": '" +
                               result.path.unsupported_actor + "' stands on nothing (" +
                               result.path.unsupported_link + ")";
      log("  " + text);
      event(EventKind::PathCollision, "", text);
    }
  }

  // A resumed session's path up to its last journaled tick, judged again from the journal's
  // states (the same states give the same judgement).
  void replay_path() {
    const JournalReader reader(s.options_.journal, s.options_.session_id);
    std::uint64_t moves = 0, resets = 0;
    for (std::uint64_t k = 0; k <= bb.tick(); ++k) {
      const auto t = reader.state_at(k);
      if (!t) continue;
      if (t->resets != resets) {
        path.emplace(bb.model(), s.scenario_.supports, s.scenario_.path_resolution);
        resets = t->resets;
      }
      if (!path_judged || t->moves != moves)
        path->begin(k, t->q);
      else
        path->advance(k, t->q);
      moves = t->moves;
      path_judged = k;
    }
    path_moves = moves;
    result.path = path->report();
  }

  SessionResult finish(StopReason reason, Clock::time_point started) {
    if (row_pending) {
      write_row(bb.tick(), row_contributors);
      row_pending = false;
    }
    judge_path();
    result.reason = reason;
    result.ticks = bb.tick();
    if (task) task->conclude(bb.configuration(), result);
    result.final_configuration = bb.configuration();
    if (goal_collision) {
      const auto c = goal_collision->evaluate(bb.configuration());
      result.collision_length = c.length;
      result.crossing_pairs = c.crossing_pairs;
      result.collision_actor = bb.model().actors[collision_actor].name;
    }
    result.wall_seconds = seconds_since(started);
    if (first_tick != Clock::time_point{}) result.tick_seconds = seconds_since(first_tick);
    if (!latencies_us.empty()) {
      auto pct = [&](double p) {
        const auto k = static_cast<std::size_t>(p * static_cast<double>(latencies_us.size() - 1));
        std::nth_element(latencies_us.begin(), latencies_us.begin() + k, latencies_us.end());
        return static_cast<double>(latencies_us[k]);
      };
      result.latency_p50_us = pct(0.50);
      result.latency_p99_us = pct(0.99);
    }
    result.agents = reports;
    result.refusals = bb.refusal_counts();
    result.accepted = bb.accepted_count();
    switch (reason) {
      case StopReason::TargetReached:
        event(EventKind::TargetReached, "", "target reached", result.goal_distance.value_or(0));
        break;
      case StopReason::Stall:
        event(EventKind::Stall, "", dmu::result_text(result));
        break;
      case StopReason::MaxTicks:
        event(EventKind::MaxTicks, "", "max ticks reached");
        break;
      default:
        break;
    }
    if (journal) journal->commit_tick(state(false), bb.agents(), row_contributors, loop_state());
    s.bus_.publish_state(state(false));
    event(EventKind::SessionStopped, "", dmu::result_text(result));
    phase = SessionPhase::Stopped;
    result_text = dmu::result_text(result);
    publish_status(true);
    if (journal) journal->end_session(result_text, exit_code(s.scenario_, result));
    trajectory.flush();
    events.flush();
    if (!s.options_.results_dir.empty()) {
      write_summary_file();
      try {
        if (s.options_.write_report)
          s.options_.write_report(s.options_.results_dir, s.scenario_, result);
      } catch (const std::exception& e) {
        log(std::string("warning: no report: ") + e.what());
      }
    }
    return result;
  }

  void write_summary_file() const {
    std::ofstream out(s.options_.results_dir / "summary.yaml", std::ios::trunc);
    out << "scenario: " << s.scenario_.name << "\n"
        << "session_id: " << s.options_.session_id << "\n"
        << "mode: " << to_string(s.scenario_.mode) << "\n"
        << "result: \"" << dmu::result_text(result) << "\"\n"
        << "exit_code: " << exit_code(s.scenario_, result) << "\n"
        << "ticks: " << result.ticks << "\n"
        << "wall_seconds: " << result.wall_seconds << "\n"
        << "tick_seconds: " << result.tick_seconds << "\n"
        << "ticks_per_second: "
        << (result.tick_seconds > 0 ? static_cast<double>(result.ticks) / result.tick_seconds : 0.0)
        << "\n";
    if (result.latency_p50_us)
      out << "latency_p50_us: " << *result.latency_p50_us << "\n"
          << "latency_p99_us: " << *result.latency_p99_us << "\n";
    if (task) task->write_summary(out, result);
    if (result.collision_length)
      out << "collision_length: " << *result.collision_length << "\n"
          << "crossing_pairs: " << result.crossing_pairs << "\n";
    const PathReport& path = result.path;
    out << "success: " << (succeeded(s.scenario_, result) ? "true" : "false") << "\n"
        << "path:\n"
        << "  collision_free: " << (path.collision_free() ? "true" : "false") << "\n"
        << "  colliding_ticks: " << path.colliding_ticks << "\n";
    if (path.first_collision)
      out << "  first_tick: " << *path.first_collision << "\n"
          << "  last_tick: " << *path.last_collision << "\n"
          << "  deepest_mm: " << path.deepest * 1000 << "\n"
          << "  actor: " << path.deepest_actor << "\n"
          << "  bodies: [" << path.deepest_body_a << ", " << path.deepest_body_b << "]\n";
    if (path.min_clearance)
      out << "  min_clearance: " << *path.min_clearance << "\n"
          << "  min_clearance_tick: " << path.min_clearance_tick << "\n"
          << "  min_clearance_bodies: [" << path.clearance_body_a << ", " << path.clearance_body_b
          << "]\n";
    out << "  seconds: " << result.path_seconds << "\n"
        << "  ticks_judged: " << path.ticks << "\n"
        << "  evaluations: " << path.evaluations << "\n"
        << "  resolution: " << path.resolution << "\n"
        << "  jumps: " << path.jumps << "\n"
        << "  allow_path_collisions: " << (s.scenario_.allow_path_collisions ? "true" : "false")
        << "\n";
    if (!s.scenario_.supports.empty()) {
      out << "support:\n  ok: " << (path.supported() ? "true" : "false") << "\n"
          << "  unsupported_ticks: " << path.unsupported_ticks << "\n";
      if (path.first_unsupported)
        out << "  first_tick: " << *path.first_unsupported << "\n"
            << "  last_tick: " << *path.last_unsupported << "\n"
            << "  link: " << path.unsupported_actor << "." << path.unsupported_link << "\n";
    }
    if (!s.scenario_.aspect_guards.empty())
      out << "aspect_held_ticks: " << result.aspect_held_ticks << "\n";
    out << "moves_by_control: " << result.moves << "\n"
        << "resets: " << result.resets << "\n";
    out << "controls_applied: " << result.controls_applied << "\n"
        << "controls_refused: " << result.controls_refused << "\n"
        << "waypoints_reached: " << result.waypoints_reached << "\n";
    out << "accepted_contributions: " << result.accepted << "\n"
        << "refused:\n";
    for (std::size_t r = 0; r < kRefusalCount; ++r)
      out << "  \"" << to_string(static_cast<Refusal>(r)) << "\": " << result.refusals[r] << "\n";
    out << "agents:\n";
    for (const auto& a : result.agents)
      out << "  - {id: " << a.id << ", kind: " << a.kind << ", rate: " << a.rate
          << ", contributions: " << a.contributions << ", late: " << a.late
          << ", joins: " << a.joins << ", losses: " << a.losses << "}\n";
  }
};

Session::Session(Scenario scenario, ServerBus& bus, SessionOptions options)
    : scenario_(std::move(scenario)),
      bus_(bus),
      options_(std::move(options)),
      blackboard_(scenario_.model, scenario_.start, scenario_.agents,
                  params_for(scenario_, options_)),
      impl_(std::make_unique<Impl>(*this)) {
  for (const auto& w : scenario_.waypoints) blackboard_.add_waypoint(w);
}

Session::~Session() = default;

SessionResult Session::run(const std::atomic<bool>& stop_requested) {
  return impl_->run(stop_requested);
}

}  // namespace dmu
