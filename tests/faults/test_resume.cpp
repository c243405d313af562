// Fault injection (label `faults`): the blackboard SIGKILLed mid-run and resumed from its
// journal, with the agents left running. In lockstep the resumed session must end with the
// trajectory of an uninterrupted one, byte for byte, and the journal must hold every tick once.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dmu/session/journal.hpp"
#include "process_test.hpp"
#include "reliability.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::Process;
using test::read_file;
using Clock = std::chrono::steady_clock;

class BlackboardResume : public test::ProcessTest {
 protected:
  std::vector<std::string> env() const { return {"DMU_DOMAIN=" + std::to_string(domain_)}; }

  std::unique_ptr<Process> blackboard(std::vector<std::string> args, const std::string& log) {
    args.insert(args.begin(), DMU_BLACKBOARD_EXE);
    return std::make_unique<Process>(args, dir_ / log, env());
  }
  std::vector<std::unique_ptr<Process>> agents(
      const std::vector<std::pair<std::string, std::string>>& kinds_ids,
      const std::string& prefix) {
    std::vector<std::unique_ptr<Process>> out;
    for (const auto& [kind, id] : kinds_ids)
      out.push_back(std::make_unique<Process>(
          std::vector<std::string>{DMU_AGENT_EXE, kind, "--id", id, "--quiet"},
          dir_ / (prefix + "-" + id + ".log"), env()));
    return out;
  }

  // The last committed tick of a journal being written; nullopt before there is one.
  static std::optional<std::uint64_t> journaled(const fs::path& file) {
    try {
      return JournalReader(file).last_tick();
    } catch (const JournalError&) {
      return std::nullopt;  // not created yet
    }
  }

  // Runs `scenario` uninterrupted, then again with the blackboard SIGKILLed once its journal
  // holds `kill_after` ticks and resumed; returns both trajectories and the resumed journal.
  struct Runs {
    std::string uninterrupted, resumed;
    fs::path journal;
    std::uint64_t killed_at = 0;
    std::optional<double> recover_seconds;  // from --resume to its first tick
  };
  Runs run_twice(const std::vector<std::string>& scenario,
                 const std::vector<std::pair<std::string, std::string>>& kinds_ids,
                 std::uint64_t kill_after) {
    Runs runs;
    {
      auto args = scenario;
      for (std::string a : {"--quiet", "--session-id", "clean", "--results"}) args.push_back(a);
      args.push_back((dir_ / "clean").string());
      auto bb = blackboard(args, "clean.log");
      auto procs = agents(kinds_ids, "clean");
      const auto code = bb->wait_exit(120s);
      EXPECT_EQ(code, 0) << bb->output();
      runs.uninterrupted = read_file(dir_ / "clean" / "trajectory.csv");
    }
    runs.journal = dir_ / "faulty" / "journal.db";
    auto procs = agents(kinds_ids, "faulty");
    {
      auto args = scenario;
      for (std::string a : {"--quiet", "--session-id", "faulty", "--results"}) args.push_back(a);
      args.push_back((dir_ / "faulty").string());
      auto bb = blackboard(args, "faulty-1.log");
      const auto deadline = Clock::now() + 60s;
      while (Clock::now() < deadline && bb->running()) {
        if (const auto t = journaled(runs.journal); t && *t >= kill_after) {
          runs.killed_at = *t;
          break;
        }
        std::this_thread::sleep_for(1ms);
      }
      EXPECT_TRUE(bb->running()) << "the session ended before the kill: " << bb->output();
      bb->kill(SIGKILL);
      EXPECT_EQ(bb->wait_exit(10s), 128 + SIGKILL);
    }
    const auto resume_started = Clock::now();
    auto resumed = blackboard({"--resume", runs.journal.string()}, "faulty-2.log");
    if (resumed->wait_output("session started", 60s))
      runs.recover_seconds = std::chrono::duration<double>(Clock::now() - resume_started).count();
    const auto code = resumed->wait_exit(120s);
    EXPECT_EQ(code, 0) << resumed->output();
    EXPECT_NE(resumed->output().find("resuming session faulty at tick"), std::string::npos)
        << resumed->output();
    runs.resumed = read_file(dir_ / "faulty" / "trajectory.csv");
    return runs;
  }

  // Every tick 0..last once, the session ended as `result`.
  static void expect_complete(const fs::path& journal, const std::string& result) {
    const JournalReader reader(journal);
    ASSERT_TRUE(reader.first_tick() && reader.last_tick());
    EXPECT_EQ(*reader.first_tick(), 0u);
    EXPECT_EQ(reader.tick_count(), *reader.last_tick() + 1);  // none lost, none twice
    ASSERT_TRUE(reader.end());
    EXPECT_EQ(reader.end()->result, result);
    std::ostringstream exported;
    reader.export_trajectory(exported);
    EXPECT_EQ(exported.str(), read_file(journal.parent_path() / "trajectory.csv"));
  }
};

TEST_F(BlackboardResume, AKilledLockstepSessionResumesToTheSameTrajectory) {
  const Runs runs = run_twice({DMU_TEST_SCENARIOS "/long-walk.yaml"},
                              {{"attraction", "pull-a"}, {"attraction", "pull-b"}}, 1500);
  EXPECT_GE(runs.killed_at, 1500u);
  ASSERT_FALSE(runs.uninterrupted.empty());
  EXPECT_EQ(runs.resumed, runs.uninterrupted);  // byte for byte
  expect_complete(runs.journal, "target reached");
  // dmu-journal exports the same trajectory, and says how the session ended.
  Process exported({DMU_JOURNAL_EXE, "trajectory", runs.journal.string()}, dir_ / "exported.csv");
  ASSERT_EQ(exported.wait_exit(30s), 0);
  EXPECT_EQ(read_file(dir_ / "exported.csv"), runs.uninterrupted);
  Process info({DMU_JOURNAL_EXE, "info", runs.journal.string()}, dir_ / "info.txt");
  ASSERT_EQ(info.wait_exit(30s), 0);
  EXPECT_NE(info.output().find("ended:     target reached (exit 0)"), std::string::npos)
      << info.output();
  test::record_fault({"SIGKILL of the blackboard (lockstep walk, tick " +
                          std::to_string(runs.killed_at) + "), then --resume",
                      1, !HasFailure(), std::nullopt, runs.recover_seconds,
                      "none: trajectory byte-identical to an uninterrupted run, every tick "
                      "journaled once",
                      "BlackboardResume.AKilledLockstepSessionResumesToTheSameTrajectory"});
}

// The trap check: the visibility agent adapts ε_c each time it computes, so asked for the
// same tick twice it would answer differently; agents resend their answer instead.
TEST_F(BlackboardResume, TheTrapCheckResumesToTheSameTrajectoryAndVerdict) {
  const Runs runs = run_twice({"--builtin", "trap-visibility"},
                              {{"attraction", "attraction"},
                               {"repulsion", "repulsion"},
                               {"head", "cone"},
                               {"visibility", "visual"}},
                              40);
  EXPECT_EQ(runs.resumed, runs.uninterrupted);
  expect_complete(runs.journal, "target reached");
  test::record_fault({"SIGKILL of the blackboard (trap check, tick " +
                          std::to_string(runs.killed_at) + "), then --resume",
                      1, !HasFailure(), std::nullopt, runs.recover_seconds,
                      "none: trajectory and verdict as uninterrupted, every tick journaled once",
                      "BlackboardResume.TheTrapCheckResumesToTheSameTrajectoryAndVerdict"});
}

TEST_F(BlackboardResume, ResumeRefusesWhatItCannotResume) {
  // An ended session, a file that is no journal, options the journal decides.
  {
    auto bb =
        blackboard({"--builtin", "planar-mobile", "--quiet", "--results", (dir_ / "done").string()},
                   "done.log");
    auto procs = agents({{"attraction", "attraction"}, {"constant", "drift"}}, "done");
    ASSERT_TRUE(bb->wait_exit(60s));
  }
  auto ended = blackboard({"--resume", (dir_ / "done" / "journal.db").string()}, "ended.log");
  EXPECT_EQ(ended->wait_exit(20s), 1);
  EXPECT_NE(ended->output().find("has ended"), std::string::npos) << ended->output();
  std::ofstream(dir_ / "not-a-journal.db") << "hello";
  auto junk = blackboard({"--resume", (dir_ / "not-a-journal.db").string()}, "junk.log");
  EXPECT_EQ(junk->wait_exit(20s), 1);
  EXPECT_NE(junk->output().find("not-a-journal.db"), std::string::npos) << junk->output();
  auto both = blackboard(
      {"--resume", (dir_ / "done" / "journal.db").string(), "--mode", "realtime"}, "both.log");
  EXPECT_EQ(both->wait_exit(20s), 1);
  EXPECT_NE(both->output().find("from the journal"), std::string::npos) << both->output();
}

// A held session killed before its Start is set up again and waits for the Start; the trap
// check then runs as a fresh one would.
TEST_F(BlackboardResume, AHeldSessionKilledBeforeItsStartWaitsForItAgain) {
  const auto journal = dir_ / "held" / "journal.db";
  auto procs = agents({{"attraction", "attraction"},
                       {"repulsion", "repulsion"},
                       {"head", "cone"},
                       {"visibility", "visual"}},
                      "held");
  {
    auto bb = blackboard(
        {"--builtin", "trap-visibility", "--hold", "--results", (dir_ / "held").string()},
        "held-1.log");
    ASSERT_TRUE(bb->wait_output("waiting for a start command", 30s)) << bb->output();
    bb->kill(SIGKILL);
    ASSERT_EQ(bb->wait_exit(10s), 128 + SIGKILL);
  }
  auto resumed = blackboard({"--resume", journal.string()}, "held-2.log");
  ASSERT_TRUE(resumed->wait_output("waiting for a start command", 30s)) << resumed->output();
  EXPECT_NE(resumed->output().find("held for its start"), std::string::npos) << resumed->output();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(resumed->output().find("session started"), std::string::npos)
      << "it started without a Start: " << resumed->output();
  Process start({DMU_CTL_EXE, "--timeout", "15", "start"}, dir_ / "start.log", env());
  EXPECT_EQ(start.wait_exit(30s), 0) << start.output();
  EXPECT_EQ(resumed->wait_exit(60s), 0) << resumed->output();
  EXPECT_NE(resumed->output().find("view:    target visible"), std::string::npos);
  expect_complete(journal, "target reached");
}

// Killed between its final state and its end, a session had stopped: nothing to resume.
TEST_F(BlackboardResume, ASessionThatHadStoppedIsNotResumed) {
  auto bb = blackboard(
      {"--builtin", "planar-mobile", "--quiet", "--results", (dir_ / "done").string()}, "done.log");
  auto procs = agents({{"attraction", "attraction"}, {"constant", "drift"}}, "done");
  ASSERT_TRUE(bb->wait_exit(60s));
  // The journal as a kill between the two commits leaves it: the final state, no end.
  const auto file = dir_ / "done" / "journal.db";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    char* error = nullptr;
    const int rc = sqlite3_exec(db,
                                "UPDATE session SET result = NULL, exit_code = NULL, "
                                "end_tick = NULL, ended_unix_ns = NULL",
                                nullptr, nullptr, &error);
    EXPECT_EQ(rc, SQLITE_OK) << (error ? error : "");
    sqlite3_free(error);
    sqlite3_close(db);
  }
  auto again = blackboard({"--resume", file.string()}, "again.log");
  EXPECT_EQ(again->wait_exit(20s), 1);
  EXPECT_NE(again->output().find("had stopped at tick"), std::string::npos) << again->output();
}

}  // namespace
}  // namespace dmu
