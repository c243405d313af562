// Killing agents (label `faults`): 20 SIGKILLs spread over every agent kind of the trap check
// while it runs; each killed agent is started again once the blackboard reports it lost (as
// dmu-launch does). The session must reach its verdict, the blackboard never stop, and the
// journal hold every tick.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "dmu/session/journal.hpp"
#include "process_test.hpp"
#include "reliability.hpp"

namespace dmu {
namespace {

using namespace std::chrono_literals;
using test::Process;
using Clock = std::chrono::steady_clock;

class AgentKills : public test::ProcessTest {
 protected:
  std::vector<std::string> env() const { return {"DMU_DOMAIN=" + std::to_string(domain_)}; }
};

TEST_F(AgentKills, TwentyKillsOverEveryKindAndTheTrapCheckStillSucceeds) {
  struct Agent {
    Agent(std::string k, std::string i) : kind(std::move(k)), id(std::move(i)) {}
    std::string kind, id;
    std::unique_ptr<Process> process;
    int generation = 0;
    bool down = false;  // killed, not yet reported lost
    Clock::time_point killed{}, restarted{};
    int lost_seen = 0, joined_seen = 0;  // occurrences in the blackboard's output so far
    bool rejoining = false;
  };
  std::array<Agent, 4> agents{Agent{"attraction", "attraction"}, Agent{"repulsion", "repulsion"},
                              Agent{"head", "cone"}, Agent{"visibility", "visual"}};
  auto start = [&](Agent& a) {
    a.process = std::make_unique<Process>(
        std::vector<std::string>{DMU_AGENT_EXE, a.kind, "--id", a.id, "--quiet"},
        dir_ / (a.id + "-" + std::to_string(a.generation++) + ".log"), env());
  };
  // Realtime at ~7 ticks a second: the check takes ~24 s undisturbed, time for 20 kills.
  Process bb({DMU_BLACKBOARD_EXE, "--builtin", "trap-visibility", "--mode", "realtime",
              "--tick-period", "0.15", "--results", (dir_ / "run").string()},
             dir_ / "blackboard.log", env());
  for (auto& a : agents) start(a);
  for (auto& a : agents)
    ASSERT_TRUE(bb.wait_output("agent '" + a.id + "' (" + a.kind + ") joined", 30s)) << bb.output();
  for (auto& a : agents) a.joined_seen = 1;

  std::vector<double> detect, recover;
  int kills = 0;
  auto next_kill = Clock::now() + 500ms;
  const auto deadline = Clock::now() + 90s;
  std::size_t turn = 0;
  while (Clock::now() < deadline && bb.running()) {
    const std::string out = bb.output();
    for (auto& a : agents) {
      const int lost = Process::occurrences(out, "agent '" + a.id + "' lost");
      const int joined = Process::occurrences(out, "agent '" + a.id + "' (" + a.kind + ") joined");
      if (a.down && lost > a.lost_seen) {
        // Reported lost: start it again.
        detect.push_back(std::chrono::duration<double>(Clock::now() - a.killed).count());
        a.lost_seen = lost;
        a.down = false;
        a.rejoining = true;
        a.restarted = Clock::now();
        start(a);
      }
      if (a.rejoining && joined > a.joined_seen) {
        recover.push_back(std::chrono::duration<double>(Clock::now() - a.restarted).count());
        a.joined_seen = joined;
        a.rejoining = false;
      }
    }
    if (kills < 20 && Clock::now() >= next_kill) {
      // The next agent in turn that is up and joined.
      for (std::size_t k = 0; k < agents.size(); ++k) {
        Agent& a = agents[(turn + k) % agents.size()];
        if (a.down || a.rejoining) continue;
        a.process->kill(SIGKILL);
        a.killed = Clock::now();
        a.down = true;
        ++kills;
        turn = (turn + k + 1) % agents.size();
        break;
      }
      next_kill = Clock::now() + 400ms;
    }
    std::this_thread::sleep_for(5ms);
  }
  const auto code = bb.wait_exit(90s);
  EXPECT_EQ(kills, 20);
  EXPECT_EQ(code, 0) << "the blackboard must reach the verdict: " << bb.output();
  EXPECT_NE(bb.output().find("view:    target visible"), std::string::npos) << bb.output();
  EXPECT_GE(detect.size(), 18u);  // the last kills may fall after the verdict
  for (double d : detect) EXPECT_LT(d, 3.0);
  // Every tick journaled once, the session ended as reached.
  const JournalReader journal(dir_ / "run" / "journal.db");
  ASSERT_TRUE(journal.last_tick());
  EXPECT_EQ(journal.tick_count(), *journal.last_tick() + 1);
  ASSERT_TRUE(journal.end());
  EXPECT_EQ(journal.end()->result, "target reached");
  std::cout << "[ info ] " << kills << " kills; lost after " << test::median(detect)
            << " s (median), rejoined " << test::median(recover) << " s after the restart\n";
  test::record_fault({"SIGKILL of an agent (every kind, in turn), restarted once reported lost",
                      kills, !HasFailure(), test::median(detect), test::median(recover),
                      journal.tick_count() == *journal.last_tick() + 1
                          ? "none (every tick journaled)"
                          : "ticks missing",
                      "AgentKills.TwentyKillsOverEveryKindAndTheTrapCheckStillSucceeds"});
}

// The operator bridge SIGKILLed while it drives (a recording replayed by tick, in realtime):
// nothing of it is applied after the tick it last saw — a contribution is for one tick — and
// the blackboard reports it lost within about a second.
TEST_F(AgentKills, AKilledOperatorBridgeStopsDrivingAtOnce) {
  std::ofstream(dir_ / "push.rec") << "0 0 motion 350 0 0 0 0 0\n";  // +x from the first tick
  Process bb({DMU_BLACKBOARD_EXE, DMU_TEST_SCENARIOS "/operator-drive.yaml", "--results",
              (dir_ / "run").string()},
             dir_ / "blackboard.log", env());
  Process op({DMU_OPERATOR_EXE, "--id", "operator", "--replay", (dir_ / "push.rec").string()},
             dir_ / "operator.log", env());
  const auto journal = dir_ / "run" / "journal.db";
  auto last_tick = [&]() -> std::uint64_t {
    try {
      return JournalReader(journal).last_tick().value_or(0);
    } catch (const JournalError&) {
      return 0;  // not there yet
    }
  };
  for (auto until = Clock::now() + 30s; Clock::now() < until && last_tick() < 100;)
    std::this_thread::sleep_for(5ms);
  const std::uint64_t before_kill = last_tick();  // it has seen this state, or is about to
  op.kill(SIGKILL);
  const auto killed = Clock::now();
  const std::uint64_t killed_at = last_tick();  // the newest state it can have seen
  ASSERT_GE(before_kill, 100u) << bb.output();
  ASSERT_TRUE(bb.wait_output("agent 'operator' lost", 10s)) << bb.output();
  const double detect = std::chrono::duration<double>(Clock::now() - killed).count();
  EXPECT_LT(detect, 3.0);
  for (auto until = Clock::now() + 30s; Clock::now() < until && last_tick() < killed_at + 100;)
    std::this_thread::sleep_for(5ms);
  bb.kill(SIGINT);
  ASSERT_EQ(bb.wait_exit(20s), 5) << bb.output();
  // Row k of the trajectory holds the contributions of tick k - 1.
  const JournalReader reader(journal);
  std::uint64_t last_driven = 0;
  for (std::uint64_t k = 1; k <= *reader.last_tick(); ++k) {
    const auto t = reader.state_at(k);
    ASSERT_TRUE(t);
    if (std::find(t->contributors.begin(), t->contributors.end(), "operator") !=
        t->contributors.end())
      last_driven = k - 1;
  }
  EXPECT_GE(last_driven + 5, before_kill);  // it drove until it was killed
  EXPECT_LE(last_driven, killed_at + 1) << "the operator's effect outlived its process";
  test::record_fault({"SIGKILL of the operator bridge while it drives", 1, !HasFailure(), detect,
                      std::nullopt,
                      "none: its last contribution was for tick " + std::to_string(last_driven) +
                          ", the newest state when it was killed " + std::to_string(killed_at) +
                          "; nothing applied after its death",
                      "AgentKills.AKilledOperatorBridgeStopsDrivingAtOnce"});
}

}  // namespace
}  // namespace dmu
