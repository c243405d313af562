// The real session loop and agent runtime on threads over the in-process bus: arbitration,
// lockstep, liveness and control without DDS.

#include <gtest/gtest.h>

#include <thread>

#include "agent_thread.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

using test::AgentThread;

SessionOptions options(const std::string& id) {
  SessionOptions o;
  o.session_id = id;
  return o;
}

TEST(Session, PlanarMobileReachesItsTargetInProcess) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  Scenario s = builtin_scenario("planar-mobile");
  Session session(s, server, options("inproc"));
  AgentThread a(bus, "attraction", "attraction");
  AgentThread d(bus, "drift", "constant");
  std::atomic<bool> stop{false};
  const SessionResult r = session.run(stop);
  EXPECT_EQ(r.reason, StopReason::TargetReached);
  ASSERT_TRUE(r.goal_distance);
  EXPECT_LE(*r.goal_distance, s.goal->tolerance);
  // Its two agents and the guide it gets: never asked (no stall), never started here, never
  // waited for.
  ASSERT_EQ(r.agents.size(), 3u);
  EXPECT_EQ(r.agents[2].id, "guide");
  EXPECT_FALSE(r.agents[2].alive);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_GT(r.agents[i].contributions, 0u) << r.agents[i].id;
  // The drift agent (rate 3) acts on a third of the ticks.
  EXPECT_NEAR(static_cast<double>(r.agents[1].contributions), r.ticks / 3.0, 1.0);
  EXPECT_EQ(r.refusals, (std::array<std::uint64_t, kRefusalCount>{}));
  a.join();  // agents leave on their own when the session stops
  d.join();
  EXPECT_EQ(a.code, 0);
  EXPECT_EQ(d.code, 0);
}

TEST(Session, RealtimeTicksOnTheWallClock) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  Scenario s = builtin_scenario("planar-mobile");
  s.mode = Mode::Realtime;
  s.timing.tick_period = 0.001;
  Session session(s, server, options("rt"));
  AgentThread a(bus, "attraction", "attraction");
  AgentThread d(bus, "drift", "constant");
  std::atomic<bool> stop{false};
  const SessionResult r = session.run(stop);
  EXPECT_EQ(r.reason, StopReason::TargetReached);
  // Never faster than the period (a lower bound holds on any machine, however loaded).
  EXPECT_GE(r.tick_seconds, 0.95 * static_cast<double>(r.ticks) * s.timing.tick_period);
}

// An agent that never answers: lockstep waits for its timeout, reports it late, goes on.
TEST(Session, LockstepDoesNotHangOnASilentAgent) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  Scenario s = builtin_scenario("planar-mobile");
  s.timing.agent_timeout = 0.05;
  s.stop.max_ticks = 3;
  Session session(s, server, options("silent"));
  bus.inject(AgentSeen{AgentStatusData{"drift", "constant", "h", 1, AgentHealth::Working, "", ""}});
  bus.inject(
      AgentSeen{AgentStatusData{"attraction", "attraction", "h", 2, AgentHealth::Working, "", ""}});
  std::atomic<bool> stop{false};
  const auto t0 = Clock::now();
  const SessionResult r = session.run(stop);
  EXPECT_EQ(r.reason, StopReason::MaxTicks);
  EXPECT_EQ(r.ticks, 3u);
  EXPECT_EQ(r.agents[0].late, 3u);  // attraction: due every tick
  EXPECT_EQ(r.agents[1].late, 1u);  // drift: due at tick 0 only
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(5));
}

// A lost agent is taken out of the schedule at once; lockstep goes on with the others.
TEST(Session, LostAgentLeavesTheScheduleAndRejoins) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  Scenario s = builtin_scenario("planar-mobile");
  s.timing.agent_timeout = 30;  // a hang would show as a test timeout
  s.timing.startup_timeout = 0.5;
  s.goal.reset();
  s.stop.max_ticks = 400;
  s.stop.stall_ticks = 1000;
  Session session(s, server, options("lost"));
  auto a = std::make_unique<AgentThread>(bus, "attraction", "attraction");
  bus.inject(AgentSeen{AgentStatusData{"drift", "constant", "h", 1, AgentHealth::Working, "", ""}});
  // The drift "agent" dies before ever answering; liveliness tracking reports it.
  bus.inject(AgentGone{"drift", "liveliness lost"});
  std::atomic<bool> stop{false};
  const SessionResult r = session.run(stop);
  EXPECT_EQ(r.reason, StopReason::MaxTicks);
  EXPECT_EQ(r.agents[1].losses, 1u);
  EXPECT_EQ(r.agents[1].late, 0u);
  EXPECT_GT(r.agents[0].contributions, 0u);
}

// With every agent gone mid-run, lockstep waits for one to come back instead of ticking into
// a false stall; if none does within the start-up timeout, the session ends with NoAgents.
TEST(Session, LockstepWaitsWhenEveryAgentIsGone) {
  for (const bool comes_back : {false, true}) {
    SCOPED_TRACE(comes_back ? "agent comes back" : "agent stays away");
    InProcessBus bus;
    InProcessBus::Server server(bus);
    Scenario s = builtin_scenario("planar-mobile");
    s.agents.pop_back();   // attraction only
    s.delta_pos = 0.0005;  // ~20000 ticks: still walking when it is lost
    s.goal->tolerance = 0.001;
    s.stop.max_ticks = 100000;
    // Staying away, the agent is waited for this long. Coming back after 100 ms, it is waited
    // for however late a loaded machine lets the test's thread bring it back: the timeout is
    // then a bound (with 0.3 s, that thread descheduled 0.2 s would end the session).
    s.timing.startup_timeout = comes_back ? 30.0 : 0.3;
    Session session(s, server, options("gone"));
    AgentThread a(bus, "attraction", "attraction");
    std::thread faults([&] {
      auto started = [&] {
        for (const auto& e : bus.events())
          if (e.kind == EventKind::SessionStarted) return true;
        return false;
      };
      while (!started()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      bus.inject(AgentGone{"attraction", "killed"});
      if (comes_back) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        bus.inject(AgentSeen{
            AgentStatusData{"attraction", "attraction", "h", 1, AgentHealth::Working, "", ""}});
      }
    });
    std::atomic<bool> stop{false};
    const SessionResult r = session.run(stop);
    faults.join();
    EXPECT_EQ(r.agents[0].losses, 1u);
    if (comes_back) {
      EXPECT_EQ(r.reason, StopReason::TargetReached);
      EXPECT_EQ(r.agents[0].joins, 2u);
    } else {
      EXPECT_EQ(r.reason, StopReason::NoAgents);
      EXPECT_GT(r.ticks, 0u);
    }
  }
}

TEST(Session, ControlPausesAndChangesRatesFromTheNextTick) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  Scenario s = builtin_scenario("planar-mobile");
  s.goal.reset();
  s.stop.max_ticks = 30;
  s.stop.stall_ticks = 1000;
  Session session(s, server, options("ctl"));
  AgentThread a(bus, "attraction", "attraction");
  AgentThread d(bus, "drift", "constant");
  ControlData pause{"test", 1, ControlCommand::PauseAgent, "drift", 0, 0, 0, "", "", {}, {},
                    0.0,    -1};
  ControlData rate{"test", 2, ControlCommand::SetRate, "attraction", 2, 0, 0, "", "", {}, {},
                   0.0,    -1};
  ControlData bad{"test", 3, ControlCommand::SetRate, "attraction", 0, 0, 0, "", "", {}, {},
                  0.0,    -1};
  ControlData ghost{"test", 4, ControlCommand::PauseAgent, "ghost", 0, 0, 0, "", "", {}, {},
                    0.0,    -1};
  bus.inject(pause);
  bus.inject(rate);
  bus.inject(bad);
  bus.inject(ghost);
  std::atomic<bool> stop{false};
  const SessionResult r = session.run(stop);
  EXPECT_EQ(r.agents[1].contributions, 0u);   // paused before tick 0
  EXPECT_EQ(r.agents[0].contributions, 15u);  // rate 2 over 30 ticks
  EXPECT_EQ(r.agents[0].rate, 2u);
  int refused = 0;
  for (const auto& e : bus.events()) refused += e.kind == EventKind::ControlRefused;
  EXPECT_EQ(refused, 2);
}

TEST(Session, StallIsReportedAsLocalMinimum) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  // Only the drift agent: it pushes away from the goal, the distance never improves.
  Scenario s = builtin_scenario("planar-mobile");
  s.agents.erase(s.agents.begin());
  s.stop.stall_ticks = 20;
  Session session(s, server, options("stall"));
  AgentThread d(bus, "drift", "constant");
  std::atomic<bool> stop{false};
  const SessionResult r = session.run(stop);
  EXPECT_EQ(r.reason, StopReason::Stall);
  EXPECT_EQ(exit_code(s, r), 2);
  EXPECT_EQ(std::string(to_string(r.reason)), "local minimum: operator help needed");
}

}  // namespace
}  // namespace dmu

namespace dmu {
namespace {

// Every path is judged: a mobile pulled straight through a wall reaches its target, but the run
// says the path collided on the way (exit 6, no success) although nothing collides at the end;
// when nothing is in the way it does not; allow_path_collisions keeps the paper's verdict.
TEST(Session, ACollisionOnTheWayIsReportedAndIsNoSuccess) {
  auto scenario = [](const std::string& wall, bool allow) {
    return parse_scenario(R"(name: through
delta_pos: 0.02
delta_or: 1
stop: {max_ticks: 500}
)" + std::string(allow ? "allow_path_collisions: true\n" : "") +
                              R"(environment:
)" + wall + R"(
actors:
  - name: box
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
    geometry:
      - {name: box-body, box: {size: [0.2, 0.2, 0.2]}}
targets:
  - {name: far, position: [2, 0]}
goal: {actor: box, target: far, tolerance: 0.03}
agents:
  - {id: pull, kind: attraction, actor: box, dofs: [x, y]}
)",
                          "through.yaml");
  };
  for (const bool blocked : {true, false})
    for (const bool allow : {false, true}) {
      const Scenario s =
          scenario(blocked ? "  - {name: wall, box: {size: [0.05, 2, 1]}, pose: {xyz: [1, 0, 0]}}"
                           : "  - {name: wall, box: {size: [0.05, 2, 1]}, pose: {xyz: [1, 3, 0]}}",
                   allow);
      InProcessBus bus;
      InProcessBus::Server server(bus);
      Session session(s, server, options(blocked ? "blocked" : "clear"));
      AgentThread a(bus, "pull", "attraction");
      std::atomic<bool> stop{false};
      const SessionResult r = session.run(stop);
      EXPECT_EQ(r.reason, StopReason::TargetReached);
      EXPECT_EQ(r.path.ticks, r.ticks + 1);  // tick 0 and every tick after it
      if (blocked) {
        // The box (0.2 m, from x = 0, 0.02 m a tick) crosses the wall's faces (x in [0.975,
        // 1.025]) from x = 0.875 to 1.125: ticks 44 to 56, the first one on its way from 43.
        EXPECT_EQ(r.path.colliding_ticks, 13u);
        ASSERT_TRUE(r.path.first_collision);
        EXPECT_EQ(*r.path.first_collision, 44u);
        EXPECT_EQ(*r.path.last_collision, 56u);
        EXPECT_EQ(r.path.deepest_body_a, "box-body");
        EXPECT_EQ(r.path.deepest_body_b, "wall");
        EXPECT_GT(r.path.deepest, 0.02);
        EXPECT_EQ(exit_code(s, r), allow ? 0 : 6);
        EXPECT_EQ(succeeded(s, r), allow);
        EXPECT_NE(path_text(r.path).find("collided on the way"), std::string::npos);
      } else {
        EXPECT_TRUE(r.path.collision_free());
        EXPECT_EQ(exit_code(s, r), 0);
      }
    }
}

TEST(Session, TheRemovedCollisionFreePathKeyIsRefusedWithWhatToDo) {
  try {
    parse_scenario(R"(name: old
delta_pos: 0.02
delta_or: 1
actors:
  - name: box
    dofs: [{name: x, type: translational, lower: -5, upper: 5}]
targets: [{name: far, position: [2, 0]}]
goal: {actor: box, target: far, tolerance: 0.03, collision_free_path: true}
agents: [{id: pull, kind: attraction, actor: box, dofs: [x]}]
)",
                   "old.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("old.yaml:8:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("allow_path_collisions"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dmu
