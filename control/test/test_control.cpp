// The control channel end to end without DDS: a real Session on a thread, real agents on
// threads (lockstep), commands sent through InProcessBus::Controller with send_and_wait, their
// effect read back from the session's trajectory.csv, events and status table.
//
// A command applies at the tick its answer names, T: state T is published with it, so
// trajectory row T shows its configuration and row T+1 (the contributions of tick T) the first
// contributions it governs. Those rules make every check below exact whatever T turns out to be.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <deque>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

#include "agent_thread.hpp"
#include "dmu/control/control_client.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::AgentThread;

constexpr auto kAnswerTimeout = 10s;  // only reached when something is broken

// A planar mobile: attraction pulls x, y toward `far` (outside the limits: it never gets
// there, x grows from 0 until clamped at 3, y stays 0), `spin` turns theta by a constant step,
// alone on that DOF, so that theta moves exactly at the ticks spin contributes.
const char* kRunning = R"(name: ctl
delta_pos: 0.001
delta_or: 1
stop: {max_ticks: 100000000, stall_ticks: 100000000}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -1, upper: 3}
      - {name: y, type: translational, lower: -1, upper: 3}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
targets:
  - {name: far, position: [1000, 0]}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y], params: {target: far}}
  - {id: spin, kind: constant, actor: mobile, dofs: [theta], params: {delta: {theta: 1}}}
)";

// The same mobile with a goal it reaches, and named targets for intermediate ones.
const char* kGoal = R"(name: ctl-goal
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 100000, stall_ticks: 5000}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -1, upper: 3}
      - {name: y, type: translational, lower: -1, upper: 3}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
targets:
  - {name: goal, position: [2, 0]}
  - {name: via, position: [0, 1]}
goal: {actor: mobile, target: goal, tolerance: 0.025}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y]}
)";

struct Row {
  std::uint64_t tick = 0;
  double x = 0, y = 0, theta = 0;
  std::set<std::string> contributors;
  bool has(const std::string& id) const { return contributors.count(id) > 0; }
};

std::vector<Row> read_trajectory(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "tick,mobile.x,mobile.y,mobile.theta,contributors");
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string cell;
    Row r;
    std::getline(ls, cell, ',');
    r.tick = std::stoull(cell);
    std::getline(ls, cell, ',');
    r.x = std::stod(cell);
    std::getline(ls, cell, ',');
    r.y = std::stod(cell);
    std::getline(ls, cell, ',');
    r.theta = std::stod(cell);
    std::string ids;
    std::getline(ls, ids);
    std::istringstream is(ids);
    while (std::getline(is, cell, ';'))
      if (!cell.empty()) r.contributors.insert(cell);
    rows.push_back(r);
  }
  return rows;
}

ControlData command(ControlCommand c, std::string agent = "") {
  ControlData d;
  d.command = c;
  d.agent_id = std::move(agent);
  return d;
}

ControlData rate(std::string agent, std::uint32_t n) {
  ControlData d = command(ControlCommand::SetRate, std::move(agent));
  d.rate = n;
  return d;
}

ControlData deltas(double pos, double orient) {
  ControlData d = command(ControlCommand::SetDeltas);
  d.delta_pos = pos;
  d.delta_or = orient;
  return d;
}

ControlData add_at(std::vector<double> xyz, double tolerance = 0.0, std::string actor = "") {
  ControlData d = command(ControlCommand::AddWaypoint);
  d.values = std::move(xyz);
  d.tolerance = tolerance;
  d.actor = std::move(actor);
  return d;
}

ControlData add_named(std::string target, std::string actor = "") {
  ControlData d = command(ControlCommand::AddWaypoint);
  d.target = std::move(target);
  d.actor = std::move(actor);
  return d;
}

ControlData remove_waypoint(std::int32_t index, std::string actor = "") {
  ControlData d = command(ControlCommand::RemoveWaypoint);
  d.index = index;
  d.actor = std::move(actor);
  return d;
}

ControlData move(std::vector<std::string> dofs, std::vector<double> values,
                 std::string actor = "") {
  ControlData d = command(ControlCommand::MoveActor);
  d.dofs = std::move(dofs);
  d.values = std::move(values);
  d.actor = std::move(actor);
  return d;
}

// A session of `scenario_text` on a thread with an agent thread for each agent it names.
class ControlledRun {
 public:
  ControlledRun(const std::string& scenario_text, const std::string& name, bool hold = false,
                bool start_agents = true)
      : scenario_(parse_scenario(scenario_text, name + ".yaml")), controller_(bus_) {
    SessionOptions o;
    o.session_id = name;
    o.hold_for_start = hold;
    o.results_dir =
        fs::temp_directory_path() / ("dmu-ctl-" + name + "-" + std::to_string(getpid()));
    fs::remove_all(o.results_dir);
    results_ = o.results_dir;
    session_ = std::make_unique<Session>(scenario_, server_, o);
    thread_ = std::thread([this] { result_ = session_->run(stop_); });
    if (start_agents) this->start_agents();
  }
  ControlledRun(const ControlledRun&) = delete;
  ControlledRun& operator=(const ControlledRun&) = delete;
  ~ControlledRun() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    agents_.clear();
    if (!::testing::Test::HasFailure()) fs::remove_all(results_);
  }

  void start_agents() {
    for (const auto& a : scenario_.agents)
      agents_.push_back(std::make_unique<AgentThread>(bus_, a.id, a.kind));
  }

  // Sends and waits for the answer; a missing answer is a failure (and an empty refusal).
  ControlAnswer send(ControlData c) {
    const auto a = send_and_wait(controller_, std::move(c), kAnswerTimeout, "test");
    if (!a) {
      ADD_FAILURE() << "no answer within " << kAnswerTimeout.count() << " s";
      return {};
    }
    return *a;
  }

  // Sends without waiting (to queue commands before a Start); returns the id to wait for.
  std::uint64_t post(ControlData c) {
    c.issuer = "test";
    c.command_id = new_command_id();
    controller_.send(c);
    return c.command_id;
  }
  std::optional<ControlAnswer> answer(std::uint64_t id, Clock::duration timeout = kAnswerTimeout) {
    return wait_answer(controller_, "test", id, timeout);
  }

  // Lets the session tick until `tick`, by the protocol itself: a command naming no agent is
  // answered (refused) at the next tick, so each round trip is at least one tick.
  std::uint64_t advance_to(std::uint64_t tick) {
    std::uint64_t now = 0;
    while (now < tick) {
      const ControlAnswer a = send(command(ControlCommand::PauseAgent, "tick-probe"));
      if (a.text.empty()) break;  // no answer: already reported
      now = a.tick;
    }
    return now;
  }

  // The latest status that satisfies `pred` (the answer comes just before the status that
  // shows it, so a test waits for the one it expects).
  SessionStatusData status(const std::function<bool(const SessionStatusData&)>& pred) {
    const auto deadline = Clock::now() + kAnswerTimeout;
    while (Clock::now() < deadline) {
      if (auto st = bus_.status(); st && pred(*st)) return *st;
      std::this_thread::sleep_for(1ms);
    }
    ADD_FAILURE() << "no such status within " << kAnswerTimeout.count() << " s";
    return bus_.status().value_or(SessionStatusData{});
  }

  // Ends the session with a Stop command and returns its result.
  SessionResult stop() {
    const ControlAnswer a = send(command(ControlCommand::Stop));
    EXPECT_TRUE(a.applied) << a.text;
    return finish();
  }
  SessionResult finish() {
    thread_.join();
    return result_;
  }

  std::vector<Row> trajectory() const { return read_trajectory(results_ / "trajectory.csv"); }
  const fs::path& results() const { return results_; }
  std::vector<EventData> events() const { return bus_.events(); }
  const Scenario& scenario() const { return scenario_; }

 private:
  Scenario scenario_;
  InProcessBus bus_;
  InProcessBus::Server server_{bus_};
  InProcessBus::Controller controller_;
  std::unique_ptr<Session> session_;
  std::atomic<bool> stop_{false};
  SessionResult result_;
  std::thread thread_;
  std::vector<std::unique_ptr<AgentThread>> agents_;
  fs::path results_;
};

const Row& row_at(const std::vector<Row>& rows, std::uint64_t tick) {
  static const Row none;
  for (const auto& r : rows)
    if (r.tick == tick) return r;
  ADD_FAILURE() << "no trajectory row for tick " << tick;
  return none;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---------------------------------------------------------------- send_and_wait

// A ControlBus that plays back events: some queued before the send, some the send causes.
class ScriptedBus final : public ControlBus {
 public:
  std::deque<EventData> queued;
  std::function<std::vector<EventData>(const ControlData&)> on_send;
  std::vector<ControlData> sent;

  bool connected(Clock::time_point) override { return true; }
  void send(const ControlData& c) override {
    sent.push_back(c);
    if (on_send)
      for (auto& e : on_send(c)) queued.push_back(e);
  }
  std::optional<SessionStatusData> status(Clock::time_point) override { return std::nullopt; }
  std::optional<EventData> next_event(Clock::time_point) override {
    if (queued.empty()) return std::nullopt;
    EventData e = queued.front();
    queued.pop_front();
    return e;
  }
};

EventData answer_event(EventKind kind, std::string issuer, std::uint64_t id, std::string text,
                       std::uint64_t tick) {
  EventData e;
  e.kind = kind;
  e.issuer = std::move(issuer);
  e.command_id = id;
  e.text = std::move(text);
  e.tick = tick;
  return e;
}

TEST(ControlClient, SendAndWaitTakesOnlyTheAnswerWithItsIssuerAndId) {
  ScriptedBus bus;
  // Before the send: another session's end and an answer to somebody else.
  bus.queued.push_back(answer_event(EventKind::SessionStopped, "", 0, "stopped", 3));
  bus.queued.push_back(answer_event(EventKind::ControlApplied, "other", 7, "old", 3));
  bus.on_send = [](const ControlData& c) {
    return std::vector<EventData>{
        answer_event(EventKind::ControlApplied, "other", c.command_id, "not ours: issuer", 10),
        answer_event(EventKind::ControlApplied, c.issuer, c.command_id + 1, "not ours: id", 10),
        answer_event(EventKind::AgentLost, "", 0, "agent 'x' lost", 10),
        answer_event(EventKind::ControlRefused, c.issuer, c.command_id, "unknown agent 'ghost'",
                     11),
        answer_event(EventKind::ControlApplied, c.issuer, c.command_id, "too late", 12)};
  };
  std::vector<EventData> others;
  const auto a = send_and_wait(bus, command(ControlCommand::PauseAgent, "ghost"), 1s,
                               "dmu-ctl@host:1", &others);
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->applied);
  EXPECT_EQ(a->text, "unknown agent 'ghost'");
  EXPECT_EQ(a->tick, 11u);
  ASSERT_EQ(bus.sent.size(), 1u);
  EXPECT_EQ(bus.sent[0].issuer, "dmu-ctl@host:1");  // filled in
  EXPECT_NE(bus.sent[0].command_id, 0u);            // assigned
  EXPECT_EQ(bus.sent[0].agent_id, "ghost");
  ASSERT_EQ(others.size(), 5u);  // the two from before and the three that were not its answer
  EXPECT_EQ(others[0].kind, EventKind::SessionStopped);
  EXPECT_EQ(others[4].kind, EventKind::AgentLost);
  EXPECT_EQ(bus.queued.size(), 1u);  // the later duplicate is left alone
}

TEST(ControlClient, SendAndWaitKeepsAGivenIssuerAndId) {
  ScriptedBus bus;
  bus.on_send = [](const ControlData& c) {
    return std::vector<EventData>{
        answer_event(EventKind::ControlApplied, c.issuer, c.command_id, "paused agent 'a'", 4)};
  };
  ControlData c = command(ControlCommand::PauseAgent, "a");
  c.issuer = "viewer";
  c.command_id = 42;
  const auto a = send_and_wait(bus, c, 1s, "dmu-ctl@host:1");
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->applied);
  EXPECT_EQ(a->tick, 4u);
  EXPECT_EQ(bus.sent[0].issuer, "viewer");
  EXPECT_EQ(bus.sent[0].command_id, 42u);
}

TEST(ControlClient, SendAndWaitGivesUpAtTheTimeoutOrWhenTheSessionStops) {
  ScriptedBus silent;
  EXPECT_FALSE(send_and_wait(silent, command(ControlCommand::Reset), 10ms));

  ScriptedBus stopping;
  stopping.on_send = [](const ControlData&) {
    return std::vector<EventData>{answer_event(EventKind::SessionStopped, "", 0, "max ticks", 9)};
  };
  const auto a = send_and_wait(stopping, command(ControlCommand::Reset), 1s);
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->applied);
  EXPECT_EQ(a->text, "the session stopped (max ticks) before applying it");
}

TEST(ControlClient, CommandIdsAreDistinctAndNeverZero) {
  std::set<std::uint64_t> ids;
  for (int i = 0; i < 100000; ++i) ids.insert(new_command_id());
  EXPECT_EQ(ids.size(), 100000u);
  EXPECT_EQ(ids.count(0), 0u);
}

// ---------------------------------------------------------------- the table

TEST(ControlClient, TheAgentTableIsAligned) {
  SessionStatusData st;
  st.session_id = "abc";
  st.scenario = "planar";
  st.tick = 1234;
  st.phase = SessionPhase::Running;
  st.delta_pos = 0.02;
  st.delta_or = 2 * std::numbers::pi / 180;
  st.agents = {AgentRow{"attraction", "attraction", "mobile", "host-a", 1, false, true, 1200, 1233,
                        5.25, 0, ""},
               AgentRow{"op", "operator", "mobile", "host-b", 12, true, false, 3, 40, 0.5, 2,
                        "spacenavd lost"},
               AgentRow{"late-comer", "constant", "arm", "", 3, false, false, 0, 0, 0.0, 0, ""}};
  Waypoint a{"mobile", 1, -2.5, 0, 0.05, "dmu-ctl@h:1", true};
  Waypoint b{"arm", 0.25, 0, 1, 0.1, "spot", false};
  Waypoint c{"mobile", 3, 4, 0, 0.02, "via", true};
  st.waypoints = {a, b, c};
  EXPECT_EQ(
      format_agent_table(st),
      "session abc (planar)\n"
      "ID          KIND        ACTOR   HOST    RATE  STATE  ALIVE   CONTRIB  LAST  SIZE  "
      "LATE  MESSAGE\n"
      "attraction  attraction  mobile  host-a     1  Work   alive      1200  1233  5.25     0\n"
      "op          operator    mobile  host-b    12  Pause  LOST          3    40   0.5     2  "
      "spacenavd lost\n"
      "late-comer  constant    arm     -          3  Work   absent        0     -     -     0\n"
      "Δpos 0.02 m   Δor 2 deg   phase running   tick 1234\n"
      "intermediate targets (the first of an actor is its active one):\n"
      "  #  ACTOR      X     Y  Z   TOL  LABEL        ARMED\n"
      "  0  mobile     1  -2.5  0  0.05  dmu-ctl@h:1  yes\n"
      "  0  arm     0.25     0  1   0.1  spot         no\n"
      "  1  mobile     3     4  0  0.02  via          yes\n");
  st.phase = SessionPhase::Stopped;
  st.result = "stopped";
  st.waypoints.clear();
  const std::string stopped = format_agent_table(st);
  EXPECT_TRUE(contains(stopped, "phase stopped")) << stopped;
  EXPECT_TRUE(contains(stopped, "result: stopped\nno intermediate targets\n")) << stopped;
}

TEST(ControlClient, AnEventLineNamesTheCommandItAnswers) {
  EXPECT_EQ(format_event(answer_event(EventKind::ControlRefused, "dmu-ctl@h:7", 99,
                                      "a rate must be >= 1", 12)),
            "tick 12  control-refused  a rate must be >= 1  (dmu-ctl@h:7 #99)");
  EventData lost;
  lost.tick = 3;
  lost.kind = EventKind::AgentLost;
  lost.agent_id = "cone";
  lost.text = "agent 'cone' lost: liveliness lost";
  EXPECT_EQ(format_event(lost), "tick 3  agent-lost  [cone]  agent 'cone' lost: liveliness lost");
}

// ---------------------------------------------------------------- on a running session

TEST(Control, PauseStopsAnAgentFromTheNextTickAndWorkResumesIt) {
  ControlledRun run(kRunning, "pause");
  run.advance_to(5);
  const ControlAnswer paused = run.send(command(ControlCommand::PauseAgent, "spin"));
  ASSERT_TRUE(paused.applied) << paused.text;
  EXPECT_EQ(paused.text, "paused agent 'spin'");
  run.advance_to(paused.tick + 10);
  const ControlAnswer resumed = run.send(command(ControlCommand::WorkAgent, "spin"));
  ASSERT_TRUE(resumed.applied) << resumed.text;
  EXPECT_EQ(resumed.text, "resumed agent 'spin'");
  run.advance_to(resumed.tick + 10);
  const SessionResult r = run.stop();
  EXPECT_EQ(r.reason, StopReason::Stopped);

  const auto rows = run.trajectory();
  ASSERT_GT(rows.size(), resumed.tick + 2);
  const std::uint64_t p = paused.tick, w = resumed.tick;
  for (const auto& row : rows) {
    if (row.tick == 0) continue;  // no contributions before tick 0
    // Row k holds the contributions of tick k - 1: spin's stop with the pause's tick p and
    // come back with the work's tick w.
    const bool working = row.tick - 1 < p || row.tick - 1 >= w;
    EXPECT_EQ(row.has("spin"), working)
        << "tick " << row.tick << " (paused " << p << ", resumed " << w << ")";
    EXPECT_TRUE(row.has("attraction")) << "tick " << row.tick;
  }
  // theta is spin's alone: still from the pause's tick to the work's, moving again after.
  for (std::uint64_t k = p; k <= w; ++k)
    EXPECT_EQ(row_at(rows, k).theta, row_at(rows, p).theta) << "tick " << k;
  EXPECT_NE(row_at(rows, p - 1).theta, row_at(rows, p).theta);
  EXPECT_NE(row_at(rows, w + 1).theta, row_at(rows, w).theta);
}

TEST(Control, ARateChangeChangesTheScheduleFromTheNextTick) {
  ControlledRun run(kRunning, "rate");
  run.advance_to(4);
  const ControlAnswer a = run.send(rate("spin", 3));
  ASSERT_TRUE(a.applied) << a.text;
  EXPECT_EQ(a.text, "rate of 'spin' set to 3");
  run.advance_to(a.tick + 30);
  const SessionResult r = run.stop();
  EXPECT_EQ(r.agents[1].id, "spin");
  EXPECT_EQ(r.agents[1].rate, 3u);
  const auto rows = run.trajectory();
  ASSERT_GT(rows.size(), a.tick + 30);
  std::size_t checked_after = 0;
  for (const auto& row : rows) {
    if (row.tick == 0) continue;
    const std::uint64_t k = row.tick - 1;       // the tick whose contributions the row holds
    const bool due = k < a.tick || k % 3 == 0;  // paper Fig. 6: due when k mod rate = 0
    EXPECT_EQ(row.has("spin"), due) << "tick " << k << " (rate 3 from " << a.tick << ")";
    EXPECT_TRUE(row.has("attraction")) << "tick " << k;
    checked_after += k >= a.tick;
  }
  EXPECT_GE(checked_after, 30u);
}

TEST(Control, RefusalsNameTheirReason) {
  ControlledRun run(kRunning, "refusals");
  run.advance_to(2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::pair<ControlData, std::string>> cases = {
      {command(ControlCommand::PauseAgent, "ghost"),
       "unknown agent 'ghost' (the session has: attraction spin)"},
      {command(ControlCommand::WorkAgent, "ghost"), "unknown agent 'ghost'"},
      {rate("ghost", 2), "unknown agent 'ghost'"},
      {rate("spin", 0), "a rate must be >= 1 (a period in ticks)"},
      {deltas(nan, 0.01), "delta_pos and delta_or must be finite and > 0"},
      {deltas(0.01, inf), "delta_pos and delta_or must be finite and > 0"},
      {deltas(0.0, 0.01), "delta_pos and delta_or must be finite and > 0"},
      {deltas(0.01, -0.01), "delta_pos and delta_or must be finite and > 0"},
      {add_at({1, 1}, 0.0, "ghost"), "unknown actor 'ghost' (the scenario has: mobile)"},
      {add_named("nowhere"), "unknown target 'nowhere'"},
      {add_at({1}), "an intermediate target needs x y [z] or a target name"},
      {add_at({1, nan}), "the waypoint's position must be finite"},
      {add_at({1, 1}, -0.1), "the waypoint's tolerance must be finite and > 0"},
      {move({"phi"}, {1.0}), "actor 'mobile' has no DOF 'phi'"},
      {move({"x"}, {inf}), "the value of 'x' is not finite"},
      {move({"x", "y"}, {1.0}), "move needs DOF=VALUE pairs"},
      {move({"x"}, {1.0}, "ghost"), "unknown actor 'ghost'"},
      {command(ControlCommand::Start), "the session is already running"},
      {remove_waypoint(-1), "no intermediate target to remove"},
      {remove_waypoint(2, "mobile"), "no intermediate target 2 for 'mobile'"},
      {command(ControlCommand::Invalid), "unknown control command"},
      // Malformed on the wire (Fast DDS 2.9 enforces no IDL bound).
      {command(ControlCommand::PauseAgent, "ghost\n42\ttarget-reached"),
       "malformed control message: a name is longer than 128 characters or holds control"},
      {command(ControlCommand::PauseAgent, std::string(500, 'a')), "malformed control message"},
      {move(std::vector<std::string>(100, "x"), std::vector<double>(100, 1.0)),
       "more than 64 DOFs or values"},
  };
  for (const auto& [c, reason] : cases) {
    const ControlAnswer a = run.send(c);
    EXPECT_FALSE(a.applied) << to_string(c.command) << ": " << a.text;
    EXPECT_TRUE(contains(a.text, reason))
        << to_string(c.command) << ": '" << a.text << "' does not say '" << reason << "'";
  }
  // Nothing refused changed the session: it still runs, with its Δ, rates and no targets.
  const SessionStatusData st = run.status([](const auto& s) { return s.tick > 0; });
  EXPECT_EQ(st.phase, SessionPhase::Running);
  EXPECT_EQ(st.delta_pos, 0.001);
  EXPECT_EQ(st.agents[1].rate, 1u);
  EXPECT_TRUE(st.waypoints.empty());
  const ControlAnswer ok = run.send(deltas(0.002, 0.5 * std::numbers::pi / 180));
  EXPECT_TRUE(ok.applied) << ok.text;
  EXPECT_EQ(ok.text, "delta_pos 0.002 m, delta_or 0.5 deg");
  const SessionResult r = run.stop();
  // Every case, the tick probes of advance_to, and nothing else.
  std::uint64_t probes = 0;
  for (const auto& e : run.events())
    probes += e.kind == EventKind::ControlRefused && contains(e.text, "'tick-probe'");
  EXPECT_EQ(r.controls_refused, cases.size() + probes);
}

TEST(Control, StartIsRefusedWhenTheSessionIsNotHeld) {
  // Lockstep waits for its agents: the session is not running yet, nor held.
  ControlledRun run(kRunning, "not-held", /*hold=*/false, /*start_agents=*/false);
  const ControlAnswer a = run.send(command(ControlCommand::Start));
  EXPECT_FALSE(a.applied);
  EXPECT_EQ(a.text, "the session is not held for a start");
  run.start_agents();
  run.advance_to(1);
  run.stop();
}

TEST(Control, AHeldSessionTicksOnlyAfterStartAndAppliesControlsAtOnce) {
  ControlledRun run(kRunning, "held", /*hold=*/true);
  const SessionStatusData waiting = run.status(
      [](const SessionStatusData& s) { return s.phase == SessionPhase::WaitingForStart; });
  EXPECT_EQ(waiting.tick, 0u);
  for (const auto& a : waiting.agents) {
    EXPECT_TRUE(a.alive) << a.id;
    EXPECT_EQ(a.contributions, 0u) << a.id;
  }
  // Held, the session is being set up: a command applies at once, at tick 0, before any
  // tick (the viewer's user pauses agents and places targets, then starts).
  const ControlAnswer paused = run.send(command(ControlCommand::PauseAgent, "spin"));
  ASSERT_TRUE(paused.applied) << paused.text;
  EXPECT_EQ(paused.tick, 0u);
  const ControlAnswer placed = run.send(add_at({0.5, 0.25}));
  ASSERT_TRUE(placed.applied) << placed.text;
  const SessionStatusData set_up = run.status(
      [](const SessionStatusData& s) { return !s.waypoints.empty() && s.agents[1].paused; });
  EXPECT_EQ(set_up.phase, SessionPhase::WaitingForStart);
  EXPECT_EQ(set_up.waypoints[0].x, 0.5);
  for (const auto& e : run.events()) EXPECT_NE(e.kind, EventKind::SessionStarted);

  const ControlAnswer started = run.send(command(ControlCommand::Start));
  ASSERT_TRUE(started.applied) << started.text;
  EXPECT_EQ(started.text, "start requested by test");
  EXPECT_EQ(started.tick, 0u);
  run.advance_to(10);
  const ControlAnswer again = run.send(command(ControlCommand::Start));
  EXPECT_FALSE(again.applied);
  EXPECT_EQ(again.text, "the session is already running");
  const SessionResult r = run.stop();
  EXPECT_EQ(r.agents[1].contributions, 0u);   // spin: paused from before tick 0
  EXPECT_GE(r.agents[0].contributions, 10u);  // the agents took tick 0 once it had them due
  const auto rows = run.trajectory();
  ASSERT_GE(rows.size(), 11u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].tick, i);  // ticking began at 0, with the Start
    EXPECT_FALSE(rows[i].has("spin"));
  }
  // The waypoint placed while held was the attraction's goal from tick 0: x, y both grew.
  EXPECT_GT(rows[5].y, 0.0);
}

TEST(Control, MoveSetsDofsClampedToTheirLimitsAndResetGoesBackToTheStart) {
  ControlledRun run(kRunning, "move");
  run.advance_to(3);
  // x and y stay where the commands put them with attraction paused; spin keeps theta moving
  // (and the lockstep ticks listening: a tick with no agent due receives nothing).
  ASSERT_TRUE(run.send(command(ControlCommand::PauseAgent, "attraction")).applied);
  // The session ticks on between the test's commands, as fast as its agents answer: by the
  // move, attraction may have pushed x to its upper limit already (a test thread descheduled
  // for ~0.3 s is 3000 ticks), so x goes to the lower limit, where attraction never takes it.
  const ControlAnswer moved = run.send(move({"x", "y", "theta"}, {-5.0, 0.5, 4.0}, "mobile"));
  ASSERT_TRUE(moved.applied) << moved.text;
  EXPECT_TRUE(contains(moved.text, "moved 'mobile':")) << moved.text;
  ASSERT_TRUE(run.send(add_at({2, 2})).applied);
  const SessionStatusData with_target =
      run.status([](const SessionStatusData& s) { return s.waypoints.size() == 1; });
  EXPECT_EQ(with_target.waypoints[0].label, "test");
  run.advance_to(moved.tick + 5);
  const ControlAnswer reset = run.send(command(ControlCommand::Reset));
  ASSERT_TRUE(reset.applied) << reset.text;
  EXPECT_EQ(reset.text, "reset to the start configuration");
  const SessionStatusData after = run.status(
      [&](const SessionStatusData& s) { return s.tick >= reset.tick && s.waypoints.empty(); });
  EXPECT_TRUE(after.waypoints.empty());
  run.advance_to(reset.tick + 2);
  run.stop();
  const auto rows = run.trajectory();
  for (std::uint64_t k = moved.tick; k < reset.tick; ++k) {
    const Row& row = row_at(rows, k);
    EXPECT_EQ(row.x, -1.0) << "tick " << k;  // x's lower limit
    EXPECT_EQ(row.y, 0.5) << "tick " << k;
  }
  // theta is continuous: wrapped into (-pi, pi] at the tick of the move, spun on from there.
  EXPECT_DOUBLE_EQ(row_at(rows, moved.tick).theta, 4.0 - 2 * std::numbers::pi);
  // Before the move attraction had x >= 0 and y = 0: the values above are the move's.
  EXPECT_GE(row_at(rows, moved.tick - 1).x, 0.0);
  EXPECT_EQ(row_at(rows, moved.tick - 1).y, 0.0);
  const Row& back = row_at(rows, reset.tick);
  EXPECT_EQ(back.x, 0.0);
  EXPECT_EQ(back.y, 0.0);
  EXPECT_EQ(back.theta, 0.0);
}

// ---------------------------------------------------------------- intermediate targets

// The rows from the start until the actor first comes within `tol` of (x, y), and that tick.
// The distance as the blackboard computes it (Blackboard::waypoint_distance), so that a row
// exactly at the tolerance counts the same here and there.
double distance(const Row& r, double x, double y) {
  return std::sqrt((r.x - x) * (r.x - x) + (r.y - y) * (r.y - y));
}

std::uint64_t first_within(const std::vector<Row>& rows, double x, double y, double tol) {
  for (const auto& r : rows)
    if (distance(r, x, y) <= tol) return r.tick;
  return std::numeric_limits<std::uint64_t>::max();
}

std::vector<EventData> of_kind(const std::vector<EventData>& events, EventKind kind) {
  std::vector<EventData> out;
  for (const auto& e : events)
    if (e.kind == kind) out.push_back(e);
  return out;
}

// The attraction agent makes for the waypoint first, along x = 0 (the waypoint is straight
// ahead), until the blackboard sees it reached; then for the task's target.
void expect_detour_via(const ControlledRun& run, const SessionResult& r, double wx, double wy,
                       double tolerance) {
  EXPECT_EQ(r.reason, StopReason::TargetReached);
  EXPECT_EQ(r.waypoints_reached, 1u);
  const auto rows = run.trajectory();
  for (std::size_t k = 0; k < rows.size(); ++k) ASSERT_EQ(rows[k].tick, k);
  const std::uint64_t reached = first_within(rows, wx, wy, tolerance);
  ASSERT_LT(reached, rows.size());
  const auto events = run.events();
  const auto reached_events = of_kind(events, EventKind::WaypointReached);
  ASSERT_EQ(reached_events.size(), 1u);
  EXPECT_EQ(reached_events[0].tick, reached);
  std::ostringstream where;
  where << "(" << wx << ", " << wy << ", 0)";
  EXPECT_TRUE(contains(reached_events[0].text, where.str())) << reached_events[0].text;
  // Toward the waypoint: its distance falls at every tick.
  for (std::uint64_t k = 1; k <= reached; ++k)
    EXPECT_LT(distance(rows[k], wx, wy), distance(rows[k - 1], wx, wy)) << "tick " << k;
  // Then toward the goal (2, 0): its distance falls at every tick until the end.
  const double gx = 2, gy = 0;
  for (std::size_t k = reached + 1; k < rows.size(); ++k)
    EXPECT_LT(distance(rows[k], gx, gy), distance(rows[k - 1], gx, gy)) << "tick " << k;
  EXPECT_LE(distance(rows.back(), gx, gy), 0.025);
  // The waypoint was the goal before the target: reached before it, and the session ended
  // only with the target reached.
  const auto target = of_kind(events, EventKind::TargetReached);
  ASSERT_EQ(target.size(), 1u);
  EXPECT_GT(target[0].tick, reached);
}

TEST(Control, AWaypointByCoordinatesIsTheAttractionGoalUntilReached) {
  ControlledRun run(kGoal, "waypoint-xy", /*hold=*/true);
  // Placed while held (applied at once): the waypoint is in the database from tick 0 on.
  const std::uint64_t add = run.post(add_at({0, 1}, 0.03));
  const auto added = run.answer(add);
  ASSERT_TRUE(run.send(command(ControlCommand::Start)).applied);
  ASSERT_TRUE(added);
  EXPECT_TRUE(added->applied) << added->text;
  EXPECT_EQ(added->tick, 0u);
  EXPECT_EQ(added->text, "intermediate target for 'mobile' at (0, 1, 0) within 0.03 m");
  const SessionResult r = run.finish();
  expect_detour_via(run, r, 0, 1, 0.03);
  // The straight way up: the x of every row before the waypoint is exactly 0.
  const auto rows = run.trajectory();
  for (std::uint64_t k = 0; k <= first_within(rows, 0, 1, 0.03); ++k)
    EXPECT_EQ(rows[k].x, 0.0) << "tick " << k;
}

TEST(Control, AWaypointByTargetNameTakesTheTargetsPositionAndTheGoalsTolerance) {
  ControlledRun run(kGoal, "waypoint-name", /*hold=*/true);
  const std::uint64_t add = run.post(add_named("via", "mobile"));
  const auto added = run.answer(add);
  ASSERT_TRUE(run.send(command(ControlCommand::Start)).applied);
  ASSERT_TRUE(added);
  EXPECT_TRUE(added->applied) << added->text;
  EXPECT_EQ(added->text, "intermediate target for 'mobile' at (0, 1, 0) within 0.025 m");
  const SessionResult r = run.finish();
  expect_detour_via(run, r, 0, 1, 0.025);
}

TEST(Control, RemovedWaypointsAreNoLongerGoals) {
  {
    SCOPED_TRACE("remove the first of two");
    ControlledRun run(kGoal, "waypoint-remove", /*hold=*/true);
    const std::uint64_t a = run.post(add_named("via"));
    const std::uint64_t b = run.post(add_at({2, 1}, 0.03));
    const std::uint64_t rm = run.post(remove_waypoint(0, "mobile"));
    // Held, each applies at once, in order; the answers come before the start.
    for (auto id : {a, b}) {
      const auto ans = run.answer(id);
      ASSERT_TRUE(ans);
      EXPECT_TRUE(ans->applied) << ans->text;
    }
    const auto removed = run.answer(rm);
    ASSERT_TRUE(removed);
    EXPECT_TRUE(removed->applied) << removed->text;
    EXPECT_EQ(removed->text, "removed 1 intermediate target");
    ASSERT_TRUE(run.send(command(ControlCommand::Start)).applied);
    const SessionResult r = run.finish();
    EXPECT_EQ(r.reason, StopReason::TargetReached);
    // Up to (2, 1), never near (0, 1), then down to the goal.
    const auto rows = run.trajectory();
    EXPECT_EQ(first_within(rows, 0, 1, 0.5), std::numeric_limits<std::uint64_t>::max());
    EXPECT_LT(first_within(rows, 2, 1, 0.03), rows.size());
    const auto reached = of_kind(run.events(), EventKind::WaypointReached);
    ASSERT_EQ(reached.size(), 1u);
    EXPECT_TRUE(contains(reached[0].text, "(2, 1, 0)")) << reached[0].text;
  }
  {
    SCOPED_TRACE("remove all");
    ControlledRun run(kGoal, "waypoint-remove-all", /*hold=*/true);
    run.post(add_named("via"));
    run.post(add_at({2, 1}));
    const std::uint64_t rm = run.post(remove_waypoint(-1));
    const auto removed = run.answer(rm);
    ASSERT_TRUE(removed);
    EXPECT_EQ(removed->text, "removed 2 intermediate targets");
    ASSERT_TRUE(run.send(command(ControlCommand::Start)).applied);
    const SessionResult r = run.finish();
    EXPECT_EQ(r.reason, StopReason::TargetReached);
    EXPECT_EQ(r.waypoints_reached, 0u);
    for (const auto& row : run.trajectory()) EXPECT_EQ(row.y, 0.0) << "tick " << row.tick;
  }
}

// ---------------------------------------------------------------- the status table

TEST(Control, TheStatusTableListsTheAgentsAndFollowsChanges) {
  ControlledRun run(kRunning, "status");
  run.advance_to(5);
  const SessionStatusData st = run.status([](const SessionStatusData& s) {
    return s.tick >= 5 && s.agents.size() == 2 && s.agents[0].contributions > 0 &&
           s.agents[1].contributions > 0;
  });
  EXPECT_EQ(st.session_id, "status");
  EXPECT_EQ(st.scenario, "ctl");
  EXPECT_EQ(st.phase, SessionPhase::Running);
  EXPECT_EQ(st.delta_pos, 0.001);
  EXPECT_DOUBLE_EQ(st.delta_or, std::numbers::pi / 180);
  ASSERT_EQ(st.agents.size(), 2u);
  const std::vector<std::pair<std::string, std::string>> ids = {{"attraction", "attraction"},
                                                                {"spin", "constant"}};
  for (std::size_t i = 0; i < 2; ++i) {
    const AgentRow& a = st.agents[i];
    EXPECT_EQ(a.id, ids[i].first);
    EXPECT_EQ(a.kind, ids[i].second);
    EXPECT_EQ(a.actor, "mobile");
    EXPECT_EQ(a.host, "test");
    EXPECT_EQ(a.rate, 1u);
    EXPECT_FALSE(a.paused);
    EXPECT_TRUE(a.alive);
    EXPECT_LE(a.last_tick, st.tick);
    EXPECT_GT(a.last_size, 0.0);
  }
  EXPECT_EQ(st.agents[1].last_size, 1.0);  // spin's theta: 1, as sent

  const ControlAnswer paused = run.send(command(ControlCommand::PauseAgent, "spin"));
  const ControlAnswer rated = run.send(rate("attraction", 2));
  ASSERT_TRUE(paused.applied && rated.applied);
  const SessionStatusData changed = run.status([&](const SessionStatusData& s) {
    return s.tick >= rated.tick && s.agents[1].paused && s.agents[0].rate == 2;
  });
  const std::uint64_t spin_contributions = changed.agents[1].contributions;
  EXPECT_LE(changed.agents[1].last_tick, paused.tick);  // nothing since the pause
  const std::string table = format_agent_table(changed);
  for (const char* column : {"ID", "KIND", "ACTOR", "HOST", "RATE", "STATE", "ALIVE", "CONTRIB",
                             "LAST", "SIZE", "LATE", "MESSAGE"})
    EXPECT_TRUE(contains(table, column)) << column << "\n" << table;
  for (const char* cell : {"attraction  attraction  mobile  test     2  Work   alive",
                           "spin        constant    mobile  test     1  Pause  alive",
                           "Δpos 0.001 m   Δor 1 deg   phase running", "no intermediate targets"})
    EXPECT_TRUE(contains(table, cell)) << cell << "\n" << table;

  run.advance_to(rated.tick + 10);
  const SessionStatusData later =
      run.status([&](const SessionStatusData& s) { return s.tick >= rated.tick + 10; });
  EXPECT_EQ(later.agents[1].contributions, spin_contributions);  // paused: no more
  EXPECT_GT(later.agents[0].contributions, changed.agents[0].contributions);
  run.stop();
  const SessionStatusData stopped =
      run.status([](const SessionStatusData& s) { return s.phase == SessionPhase::Stopped; });
  EXPECT_EQ(stopped.result, "stopped");
}

}  // namespace
}  // namespace dmu

namespace dmu {
namespace {

// A name with a newline and a tab cannot forge a line of events.log (tab-separated, one event
// a line): what comes from the wire is shown with its control characters as '?'.
TEST(Control, WireTextCannotForgeEventLines) {
  ControlledRun run(kRunning, "forge");
  run.advance_to(1);
  ControlData c = command(ControlCommand::PauseAgent, "ghost");
  c.issuer = "test";
  const ControlAnswer a = run.send(c);
  EXPECT_FALSE(a.applied);
  ControlData forged = command(ControlCommand::PauseAgent, "ghost\n42\ttarget-reached\t\tfake");
  EXPECT_FALSE(run.send(forged).applied);
  run.stop();
  // One line per event, none of them the forged kind (the scenario has no goal to reach). Not
  // "no line starts with 42": the session ticks freely, and a refusal at tick 42 is genuine.
  std::ifstream in(run.results() / "events.log");
  std::string line;
  std::size_t lines = 0;
  while (std::getline(in, line)) {
    ++lines;
    std::istringstream fields(line);
    std::string tick, kind;
    std::getline(fields, tick, '\t');
    std::getline(fields, kind, '\t');
    EXPECT_TRUE(!tick.empty() && tick.find_first_not_of("0123456789") == std::string::npos) << line;
    EXPECT_NE(kind, "target-reached") << line;
  }
  EXPECT_EQ(lines, run.events().size());
}

// After a reset the attraction agent's own via list starts over.
TEST(Control, AResetStartsAnAgentsViaListOver) {
  const std::string scenario = R"(name: ctl-via
delta_pos: 0.05
delta_or: 5
stop: {max_ticks: 100000000, stall_ticks: 100000000}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
targets:
  - {name: via, position: [0.5, 0]}
  - {name: far, position: [100, 100]}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y], params: {target: far, via: [via]}}
)";
  ControlledRun run(scenario, "via-reset");
  run.advance_to(40);  // the via is 10 steps away: well passed
  const ControlAnswer reset = run.send(command(ControlCommand::Reset));
  ASSERT_TRUE(reset.applied) << reset.text;
  run.advance_to(reset.tick + 8);
  const SessionResult r = run.stop();
  EXPECT_EQ(r.resets, 1u);
  EXPECT_EQ(r.moves, 1u);
  // From the start again, the mobile heads for the via (+x only), not for far (+x and +y).
  const Row& after = row_at(run.trajectory(), reset.tick + 5);
  EXPECT_GT(after.x, 0.0);
  EXPECT_EQ(after.y, 0.0) << "the agent kept its via progress across the reset";
}

// An intermediate target given on a plan (x y) keeps the actor's own height.
TEST(Control, ATargetOnAPlanKeepsTheActorsHeight) {
  const std::string scenario = R"(name: ctl-z
delta_pos: 0.05
delta_or: 5
stop: {max_ticks: 100000000, stall_ticks: 100000000}
actors:
  - name: part
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: z, type: translational, lower: -5, upper: 5}
    start: {x: 0, y: 0, z: 1.25}
targets:
  - {name: far, position: [100, 100, 1]}
agents:
  - {id: attraction, kind: attraction, actor: part, dofs: [x, y], params: {target: far}}
)";
  ControlledRun run(scenario, "plan-z");
  run.advance_to(1);
  const ControlAnswer added = run.send(add_at({2.0, 2.0}));
  ASSERT_TRUE(added.applied) << added.text;
  EXPECT_TRUE(contains(added.text, "at (2, 2, 1.25)")) << added.text;
  const ControlAnswer high = run.send(add_at({2.0, 2.0, 3.0}));
  EXPECT_TRUE(contains(high.text, "at (2, 2, 3)")) << high.text;
  run.stop();
}

}  // namespace
}  // namespace dmu
