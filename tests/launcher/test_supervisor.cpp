// The supervisor's restart logic, status and stop with fake processes and a fake clock: every
// start, signal and shared-memory clean is recorded with its time.

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <limits>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "dmu/launch/supervisor.hpp"

namespace dmu::launch {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One run of a fake process: how long it runs by itself and how it ends, what SIGTERM does.
struct FakeRun {
  double runs_for = kInf;
  ExitStatus exit = ExitStatus::exited(0);
  bool ignores_term = false;
  double term_delay = 0.1;                     // from SIGTERM to the exit
  ExitStatus on_term = ExitStatus::exited(0);  // how it ends after SIGTERM
};

class FakeSystem : public System {
 public:
  // Runs of a process by name, in order; the last one repeats.
  std::map<std::string, std::vector<FakeRun>> script;
  std::set<std::string> cannot_start;
  std::vector<double> interrupts;  // when the launcher gets SIGINT
  ShmClean::Result shm_result = ShmClean::Result::Cleaned;

  struct Started {
    double t;
    std::string name;
    int pid;
  };
  struct Signalled {
    double t;
    std::string name;
    int sig;
  };
  std::vector<Started> starts;
  std::vector<Signalled> signals;
  std::vector<double> shm_cleans;
  double t0 = 1000.0;  // the launcher's clock does not start at 0
  double t = t0;

  double now() override { return t; }

  Start start(const Command&, const std::string& name, int run) override {
    if (cannot_start.contains(name)) return {-1, "cannot run x: No such file or directory"};
    const auto& runs = script.at(name);
    const FakeRun& r = runs[std::min<std::size_t>(run - 1, runs.size() - 1)];
    const int pid = next_pid_++;
    starts.push_back({t - t0, name, pid});
    live_[pid] = {name, t + r.runs_for, r.exit, r};
    return {pid, {}};
  }

  void signal(int pid, int sig) override {
    auto it = live_.find(pid);
    ASSERT_NE(it, live_.end()) << "signal to a process that is not running";
    signals.push_back({t - t0, it->second.name, sig});
    if (sig == SIGKILL) {
      it->second.exit_at = t;
      it->second.status = ExitStatus::killed(SIGKILL);
    } else if (sig == SIGTERM && !it->second.run.ignores_term &&
               t + it->second.run.term_delay < it->second.exit_at) {
      it->second.exit_at = t + it->second.run.term_delay;
      it->second.status = it->second.run.on_term;
    }
  }

  Wait wait(double deadline) override {
    if (++waits_ > 100000) throw std::runtime_error("the supervisor loops");
    int pid = -1;
    double exit_at = kInf;
    for (const auto& [p, l] : live_)
      if (l.exit_at < exit_at) {
        exit_at = l.exit_at;
        pid = p;
      }
    const double interrupt = interrupts.empty() ? kInf : interrupts.front() + t0;
    const double next = std::min({exit_at, interrupt, deadline});
    if (!std::isfinite(next)) throw std::runtime_error("the supervisor would wait forever");
    t = std::max(t, next);
    if (interrupt <= t && interrupt <= exit_at) {
      interrupts.erase(interrupts.begin());
      return {Wait::Kind::Interrupted, -1, {}, SIGINT};
    }
    if (exit_at <= t) {
      const auto status = live_[pid].status;
      live_.erase(pid);
      return {Wait::Kind::Exited, pid, status, 0};
    }
    return {};
  }

  ShmClean shm_clean() override {
    shm_cleans.push_back(t - t0);
    if (shm_result == ShmClean::Result::Missing) return {shm_result, "no fastdds in PATH"};
    return {shm_result, "0 zombie ports cleaned"};
  }

  std::vector<double> start_times(const std::string& name) const {
    std::vector<double> out;
    for (const auto& s : starts)
      if (s.name == name) out.push_back(s.t);
    return out;
  }

  bool running() const { return !live_.empty(); }

 private:
  struct Live {
    std::string name;
    double exit_at;
    ExitStatus status;
    FakeRun run;
  };
  std::map<int, Live> live_;
  int next_pid_ = 100;
  int waits_ = 0;
};

// Times to a microsecond: the fake clock adds up binary fractions.
std::vector<double> us(std::vector<double> v) {
  for (auto& x : v) x = std::round(x * 1e6) / 1e6;
  return v;
}

// The gaps between one run's end and the next start.
std::vector<double> gaps(const std::vector<double>& starts, double runs_for) {
  std::vector<double> out;
  for (std::size_t i = 1; i < starts.size(); ++i)
    out.push_back(std::round((starts[i] - starts[i - 1] - runs_for) * 1e6) / 1e6);
  return out;
}

struct Launch {
  Session session;
  FakeSystem sys;
  std::ostringstream out;
  SupervisorOptions options;
  std::vector<ProcessStatus> final;

  explicit Launch(const std::string& processes, const std::string& stop_when = "bb") {
    session = parse_session("name: t\nprocesses:\n" + processes + "stop_when: " + stop_when + "\n",
                            "t.yaml", "/");
  }
  int run() {
    Supervisor s(session, std::vector<Command>(session.processes.size(), Command{{"x"}, {}}), sys,
                 out, options);
    const int code = s.run();
    final = s.processes();
    EXPECT_FALSE(sys.running()) << "a process outlived the session";
    return code;
  }
  const ProcessStatus& proc(const std::string& name) const {
    for (const auto& p : final)
      if (p.name == name) return p;
    throw std::runtime_error("no process " + name);
  }
};

const std::string kBlackboard100s = "  - {name: bb, run: [x]}\n";

TEST(Supervisor, BackoffDoublesUpToItsMaximumThenMaxRestartsKeepsItDown) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: {policy: on-failure, backoff: [0.5, 4], "
           "max_restarts: 6}}\n");
  l.sys.script["bb"] = {{100.0}};
  l.sys.script["a"] = {{0.1, ExitStatus::exited(1)}};
  EXPECT_EQ(l.run(), 0);
  const auto starts = l.sys.start_times("a");
  ASSERT_EQ(starts.size(), 7u);  // the first run and 6 restarts
  EXPECT_EQ(gaps(starts, 0.1), (std::vector<double>{0.5, 1, 2, 4, 4, 4}));
  EXPECT_EQ(l.proc("a").restarts, 6);
  EXPECT_NE(l.out.str().find("a (pid 107) exited with 1; max_restarts 6 reached: it stays down"),
            std::string::npos)
      << l.out.str();
  EXPECT_NE(l.out.str().find("a (pid 101) exited with 1; restart 1 in 0.5 s"), std::string::npos)
      << l.out.str();
  EXPECT_NE(l.out.str().find("a (pid 102) started on local (restart 1)"), std::string::npos);
}

TEST(Supervisor, TenSecondsOfRunningResetTheBackoff) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: {policy: always, backoff: [0.5, 8]}}\n");
  l.sys.script["bb"] = {{100.0}};
  const auto quick = FakeRun{0.1, ExitStatus::exited(1)};
  // 9.5 s is not long enough; 10.5 s is.
  l.sys.script["a"] = {quick, quick, {9.5, ExitStatus::exited(1)}, {10.5, ExitStatus::exited(1)},
                       quick, quick};
  l.run();
  const auto s = l.sys.start_times("a");
  ASSERT_GE(s.size(), 7u);
  const double runs[] = {0.1, 0.1, 9.5, 10.5, 0.1, 0.1};
  std::vector<double> delays;
  for (std::size_t i = 0; i + 1 < 7; ++i)
    delays.push_back(std::round((s[i + 1] - s[i] - runs[i]) * 1e6) / 1e6);
  EXPECT_EQ(delays, (std::vector<double>{0.5, 1, 2, 0.5, 1, 2}));
}

TEST(Supervisor, OnFailureRestartsFailuresAndSignalsButNotACleanExit) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: on-failure}\n"
           "  - {name: b, run: [x], restart: on-failure}\n");
  l.sys.script["bb"] = {{100.0}};
  l.sys.script["a"] = {{1.0, ExitStatus::exited(3)},
                       {1.0, ExitStatus::killed(SIGSEGV)},
                       {1.0, ExitStatus::exited(0)}};
  l.sys.script["b"] = {{1.0, ExitStatus::exited(0)}};
  l.run();
  EXPECT_EQ(l.sys.start_times("a").size(), 3u);
  EXPECT_EQ(l.proc("a").restarts, 2);
  EXPECT_EQ(l.proc("a").last_exit->describe(), "exited with 0");
  EXPECT_EQ(l.sys.start_times("b").size(), 1u);
  EXPECT_NE(l.out.str().find("killed by SIGSEGV; restart 2 in 1 s"), std::string::npos)
      << l.out.str();
}

TEST(Supervisor, AlwaysRestartsACleanExitAndNeverLeavesAFailureDown) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: {policy: always, backoff: [1, 1], max_restarts: "
           "3}}\n"
           "  - {name: n, run: [x], restart: never}\n");
  l.sys.script["bb"] = {{100.0}};
  l.sys.script["a"] = {{2.0, ExitStatus::exited(0)}};
  l.sys.script["n"] = {{2.0, ExitStatus::exited(2)}};
  l.run();
  EXPECT_EQ(l.sys.start_times("a"), (std::vector<double>{0, 3, 6, 9}));
  EXPECT_EQ(l.proc("a").state, State::Stopped);  // its last exit was a clean one
  EXPECT_EQ(l.sys.start_times("n").size(), 1u);
  EXPECT_EQ(l.proc("n").state, State::Failed);
  EXPECT_NE(l.out.str().find("n (pid 102) exited with 2; restart never: it stays down"),
            std::string::npos)
      << l.out.str();
}

TEST(Supervisor, StopWhenEndsTheSessionWithItsExitCode) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x]}\n"
           "  - {name: c, run: [x], restart: {policy: always, backoff: [5, 5]}}\n");
  l.sys.script["bb"] = {{4.0, ExitStatus::exited(3)}};
  l.sys.script["a"] = {{}};
  l.sys.script["c"] = {{3.5, ExitStatus::exited(1)}};
  EXPECT_EQ(l.run(), 3);
  ASSERT_EQ(l.sys.signals.size(), 1u);  // c was in backoff: nothing to signal, not restarted
  EXPECT_EQ(l.sys.signals[0].name, "a");
  EXPECT_EQ(l.sys.signals[0].sig, SIGTERM);
  EXPECT_DOUBLE_EQ(l.sys.signals[0].t, 4.0);
  EXPECT_EQ(l.sys.start_times("c").size(), 1u);
  EXPECT_EQ(l.proc("c").state, State::Stopped);
  EXPECT_NE(l.out.str().find("stopping (stop_when bb exited with 3): SIGTERM to 1 process"),
            std::string::npos)
      << l.out.str();
  EXPECT_NE(l.out.str().find("session t ended (stop_when bb exited with 3): exit code 3"),
            std::string::npos);
}

TEST(Supervisor, AStopWhenKilledBySignalGivesItsShellCode) {
  Launch l(kBlackboard100s);
  l.sys.script["bb"] = {{1.0, ExitStatus::killed(SIGKILL)}};
  EXPECT_EQ(l.run(), 128 + SIGKILL);
}

TEST(Supervisor, AStopWhenThatIsRestartedDoesNotEndTheSession) {
  Launch l("  - {name: bb, run: [x], restart: {policy: on-failure, backoff: [1, 1]}}\n");
  l.sys.script["bb"] = {{2.0, ExitStatus::exited(1)}, {2.0, ExitStatus::exited(0)}};
  EXPECT_EQ(l.run(), 0);
  EXPECT_EQ(l.sys.start_times("bb"), (std::vector<double>{0, 3}));
}

TEST(Supervisor, AnInterruptStopsAllAndKillsWhatIgnoresSigtermAfterTheTimeout) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x]}\n"
           "  - {name: stubborn, run: [x]}\n"
           "  - {name: waiting, run: [x], restart: {policy: always, backoff: [3, 3]}}\n");
  l.options.stop_timeout = 5.0;
  l.sys.script["bb"] = {{kInf, {}, false, 0.5, ExitStatus::exited(5)}};
  l.sys.script["a"] = {{kInf, {}, false, 0.2}};
  l.sys.script["stubborn"] = {{kInf, {}, true}};
  l.sys.script["waiting"] = {{1.0, ExitStatus::exited(1)}};
  l.sys.interrupts = {2.0};
  EXPECT_EQ(l.run(), 130);
  // SIGTERM to everything running at once, SIGKILL only to what is left after the timeout.
  ASSERT_EQ(l.sys.signals.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(l.sys.signals[i].sig, SIGTERM);
    EXPECT_DOUBLE_EQ(l.sys.signals[i].t, 2.0);
  }
  EXPECT_EQ(l.sys.signals[3].name, "stubborn");
  EXPECT_EQ(l.sys.signals[3].sig, SIGKILL);
  EXPECT_DOUBLE_EQ(l.sys.signals[3].t, 7.0);
  EXPECT_EQ(l.sys.start_times("waiting").size(), 1u);  // its restart at 4 s was cancelled
  EXPECT_TRUE(l.proc("stubborn").killed);
  const std::string out = l.out.str();
  EXPECT_NE(out.find("stopping (SIGINT to dmu-launch): SIGTERM to 3 processes"), std::string::npos)
      << out;
  EXPECT_NE(out.find("stubborn local 0        killed by SIGKILL after the 5 s stop timeout"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("bb       local 0        exited with 5 after SIGTERM"), std::string::npos)
      << out;
  // The blackboard's own code after SIGTERM does not replace the interrupt's.
  EXPECT_NE(out.find("exit code 130"), std::string::npos);
}

TEST(Supervisor, ASecondInterruptKillsAtOnce) {
  Launch l(kBlackboard100s);
  l.sys.script["bb"] = {{kInf, {}, true}};
  l.sys.interrupts = {1.0, 1.5};
  EXPECT_EQ(l.run(), 130);
  ASSERT_EQ(l.sys.signals.size(), 2u);
  EXPECT_EQ(l.sys.signals[1].sig, SIGKILL);
  EXPECT_DOUBLE_EQ(l.sys.signals[1].t, 1.5);
}

TEST(Supervisor, SharedMemoryIsCleanedAfterADeathBySignalBeforeTheRestart) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: {policy: on-failure, backoff: [0.2, 1]}}\n");
  l.sys.script["bb"] = {{10.0}};
  l.sys.script["a"] = {{1.0, ExitStatus::exited(1)}, {1.0, ExitStatus::killed(SIGKILL)}, {}};
  l.run();
  // Not after the plain failure at 1 s; after the SIGKILL at 2.2 s, before the restart at 2.6 s
  // (1 + 0.2 + 1 + 0.4); and once at the end.
  EXPECT_EQ(us(l.sys.shm_cleans), (std::vector<double>{2.2, 10.1}));
  EXPECT_EQ(us(l.sys.start_times("a")), (std::vector<double>{0, 1.2, 2.6}));
  EXPECT_NE(l.out.str().find("a (pid 102) killed by SIGKILL; restart 2 in 0.4 s\n"),
            std::string::npos)
      << l.out.str();
  EXPECT_NE(l.out.str().find("fastdds shm clean (after a's SIGKILL): 0 zombie ports cleaned"),
            std::string::npos);
}

TEST(Supervisor, AMissingFastddsIsToldOnce) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: {policy: always, backoff: [1, 1]}}\n");
  l.sys.shm_result = System::ShmClean::Result::Missing;
  l.sys.script["bb"] = {{10.0}};
  l.sys.script["a"] = {{2.0, ExitStatus::killed(SIGKILL)}};
  l.run();
  EXPECT_EQ(l.sys.shm_cleans.size(), 1u);
  std::string out = l.out.str();
  int told = 0;
  for (auto pos = out.find("fastdds not found"); pos != std::string::npos;
       pos = out.find("fastdds not found", pos + 1))
    ++told;
  EXPECT_EQ(told, 1) << out;
}

TEST(Supervisor, AProgramThatCannotStartFailsLikeExit127) {
  Launch l(kBlackboard100s +
           "  - {name: a, run: [x], restart: {policy: on-failure, backoff: [1, 1], "
           "max_restarts: 2}}\n");
  l.sys.script["bb"] = {{10.0}};
  l.sys.cannot_start = {"a"};
  l.run();
  EXPECT_EQ(l.proc("a").restarts, 2);
  EXPECT_EQ(l.proc("a").state, State::Failed);
  EXPECT_EQ(l.proc("a").last_exit->code(), 127);
  const std::string out = l.out.str();
  EXPECT_NE(out.find("a cannot start: cannot run x: No such file or directory"), std::string::npos)
      << out;
  EXPECT_NE(out.find("a exited with 127; max_restarts 2 reached: it stays down"), std::string::npos)
      << out;
}

// The times of the status tables in the output.
std::vector<double> table_times(const std::string& out) {
  std::vector<double> t;
  const std::regex line(R"(\[\s*([0-9.]+)\] status\n)");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator();
       ++it)
    t.push_back(std::stod((*it)[1]));
  return t;
}

TEST(Supervisor, TheStatusTableFollowsChangesAtMostOncePerInterval) {
  const std::string procs =
      kBlackboard100s + "  - {name: a, run: [x], restart: {policy: on-failure, backoff: [1, 1]}}\n";
  {
    Launch l(procs);
    l.options.status_interval = 5.0;
    l.sys.script["bb"] = {{30.0}};
    // Exits at 2, restarts at 3, exits at 5, restarts at 6; then runs.
    l.sys.script["a"] = {{2.0, ExitStatus::exited(1)}, {2.0, ExitStatus::exited(1)}, {}};
    l.run();
    // At the start; the changes from 2 to 6 s at 5 and 10 s; nothing changes after that.
    EXPECT_EQ(table_times(l.out.str()), (std::vector<double>{0, 5, 10})) << l.out.str();
    const std::string out = l.out.str();
    const auto at5 = out.find("[    5.00] status\n");
    ASSERT_NE(at5, std::string::npos);
    EXPECT_NE(out.find("  a    local -        backoff (1.0 s) 1        -\n", at5),
              std::string::npos)
        << out;
  }
  {
    Launch l(procs);
    l.options.status_interval = 0.0;
    l.sys.script["bb"] = {{30.0}};
    l.sys.script["a"] = {{2.0, ExitStatus::exited(1)}, {2.0, ExitStatus::exited(1)}, {}};
    l.run();
    EXPECT_EQ(table_times(l.out.str()), (std::vector<double>{0, 2, 3, 5, 6})) << l.out.str();
  }
}

TEST(Supervisor, TheTableShowsEveryColumn) {
  Launch l(kBlackboard100s);
  l.sys.script["bb"] = {{75.0}};
  l.options.status_interval = 0.0;
  l.run();
  const std::string out = l.out.str();
  EXPECT_NE(out.find("  NAME HOST  PID      STATE    RESTARTS UPTIME\n"
                     "  bb   local 100      running  0        0.0 s\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("  NAME HOST  RESTARTS EXIT\n  bb   local 0        exited with 0\n"),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace dmu::launch
