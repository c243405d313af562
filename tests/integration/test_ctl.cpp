// dmu-ctl against real processes over Fast DDS: a dmu-blackboard (realtime) with two dmu-agent
// processes on a DDS domain of the test's own, commanded by the dmu-ctl executable as a user
// would, its effects read back from the blackboard's results folder.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "process_test.hpp"

namespace dmu::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// Realtime at 100 ticks/s, the goal too far to be reached during the test: the session runs
// until dmu-ctl stops it. drift turns theta alone, so its contributions are easy to tell.
const char* kScenario = R"(name: ctl-walk
mode: realtime
tick_period: 0.01
angle_unit: deg
delta_pos: 0.001
delta_or: 2
stop: {max_ticks: 100000, stall_ticks: 100000}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
targets:
  - {name: far, position: [9, 9, 0]}
  - {name: side, position: [0, 5, 0]}
goal: {actor: mobile, target: far, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y]}
  - {id: drift, kind: constant, actor: mobile, dofs: [theta], params: {delta: {theta: 1}}}
)";

struct CtlResult {
  std::optional<int> code;  // nullopt: still running at the deadline (killed)
  std::string out;          // stdout and stderr
};

class Ctl : public dmu::test::ProcessTest {
 protected:
  std::vector<std::string> ctl_argv(const std::vector<std::string>& args,
                                    const std::string& timeout = "15") const {
    std::vector<std::string> argv = {DMU_CTL_EXE, "--domain", std::to_string(domain_), "--timeout",
                                     timeout};
    argv.insert(argv.end(), args.begin(), args.end());
    return argv;
  }

  // Runs dmu-ctl to its end (bounded: a hang fails the test, it does not stall it).
  CtlResult ctl(const std::vector<std::string>& args, const std::string& timeout = "15") {
    Process p(ctl_argv(args, timeout), dir_ / ("ctl-" + std::to_string(++runs_) + ".out"));
    CtlResult r;
    r.code = p.wait_exit(30s);
    r.out = p.output();
    return r;
  }

  std::unique_ptr<Process> background_ctl(const std::vector<std::string>& args,
                                          const std::string& name) {
    return std::make_unique<Process>(ctl_argv(args), dir_ / (name + ".out"));
  }

  std::unique_ptr<Process> agent(const std::string& kind, const std::string& id) {
    return std::make_unique<Process>(std::vector<std::string>{DMU_AGENT_EXE, kind, "--id", id,
                                                              "--domain", std::to_string(domain_)},
                                     dir_ / (id + ".out"));
  }

  std::unique_ptr<Process> blackboard() {
    const fs::path scenario = dir_ / "ctl-walk.yaml";
    std::ofstream(scenario) << kScenario;
    return std::make_unique<Process>(
        std::vector<std::string>{DMU_BLACKBOARD_EXE, scenario.string(), "--domain",
                                 std::to_string(domain_), "--results", (dir_ / "run").string(),
                                 "--progress", "0.5"},
        dir_ / "blackboard.out");
  }

  int runs_ = 0;
};

#define EXPECT_CTL(result, expected_code, text)                                           \
  do {                                                                                    \
    const CtlResult& r_ = (result);                                                       \
    ASSERT_TRUE(r_.code) << "dmu-ctl did not end:\n" << r_.out;                           \
    EXPECT_EQ(*r_.code, expected_code) << r_.out;                                         \
    EXPECT_NE(r_.out.find(text), std::string::npos) << "wanted: " << (text) << "\ngot:\n" \
                                                    << r_.out;                            \
  } while (0)

TEST_F(Ctl, WithoutABlackboardItExitsThreeWithinTheTimeout) {
  const auto t0 = std::chrono::steady_clock::now();
  const CtlResult r = ctl({"list"}, "1");
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  EXPECT_CTL(r, 3,
             "no blackboard on DDS domain " + std::to_string(domain_) +
                 " (is dmu-blackboard running? same --domain?)");
  EXPECT_GE(elapsed, 1s);
  EXPECT_LT(elapsed, 5s);
  EXPECT_CTL(ctl({"pause", "drift"}, "1"), 3, "no blackboard on DDS domain");
  // Bad input is refused before looking for a blackboard at all.
  EXPECT_CTL(ctl({"rate", "drift", "abc"}, "1"), 2, "a rate is an integer >= 1");
}

TEST_F(Ctl, CommandsARealSession) {
  auto attraction = agent("attraction", "attraction");
  auto drift = agent("constant", "drift");
  auto bb = blackboard();
  ASSERT_TRUE(bb->wait_output("joined from", 30s, 2)) << bb->output();
  auto events = background_ctl({"events"}, "events");
  auto watch = background_ctl({"list", "--watch"}, "watch");
  // The followers need their own DDS discovery before they can report anything: a refused
  // command, repeated until the events client shows it, says they are there.
  bool following = false;
  for (int i = 0; i < 10 && !following; ++i) {
    EXPECT_CTL(ctl({"pause", "ghost"}), 1,
               "refused: unknown agent 'ghost' (the session has: attraction drift guide)");
    following = events->wait_output("unknown agent 'ghost'", 1s);
  }
  ASSERT_TRUE(following) << events->output();
  ASSERT_TRUE(watch->wait_output("phase running", 10s)) << watch->output();

  const CtlResult list = ctl({"list"});
  EXPECT_CTL(list, 0, "phase running");
  for (const char* part : {"attraction  attraction  mobile", "drift       constant    mobile",
                           "Work   alive", "no intermediate targets"})
    EXPECT_NE(list.out.find(part), std::string::npos) << part << "\n" << list.out;

  const CtlResult pause = ctl({"pause", "drift"});
  EXPECT_CTL(pause, 0, "paused agent 'drift'");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(pause.out, m, std::regex(R"(applied at tick (\d+): paused agent)")))
      << pause.out;
  const std::uint64_t paused_at = std::stoull(m[1]);

  EXPECT_CTL(ctl({"rate", "attraction", "0"}), 1,
             "refused: a rate must be >= 1 (a period in ticks)");
  EXPECT_CTL(ctl({"rate", "attraction", "abc"}), 2,
             "a rate is an integer >= 1 (a period in ticks), not 'abc'");
  EXPECT_CTL(ctl({"rate", "attraction", "-2"}), 2, "not '-2'");
  EXPECT_CTL(ctl({"deltas", "--pos", "inf"}), 2, "--pos must be finite");
  EXPECT_CTL(ctl({"deltas", "--pos", "0.002"}), 0, "delta_pos 0.002 m, delta_or 2 deg");
  EXPECT_CTL(ctl({"move", "theta=90deg"}), 0, "moved 'mobile': theta=90 deg");
  EXPECT_CTL(ctl({"move", "mobile", "phi=1"}), 1, "refused: actor 'mobile' has no DOF 'phi'");
  EXPECT_CTL(ctl({"target", "add", "8", "-8"}), 0,
             "intermediate target for 'mobile' at (8, -8, 0) within 0.02 m");
  EXPECT_CTL(ctl({"target", "add", "side", "--tolerance", "0.1"}), 0,
             "intermediate target for 'mobile' at (0, 5, 0) within 0.1 m");
  const CtlResult targets = ctl({"targets"});
  EXPECT_CTL(targets, 0, "intermediate targets");
  EXPECT_TRUE(std::regex_search(targets.out, std::regex(R"(0  mobile  8  -8  0  0\.02  dmu-ctl@)")))
      << targets.out;
  EXPECT_TRUE(std::regex_search(targets.out, std::regex(R"(1  mobile  0   5  0   0\.1  side)")))
      << targets.out;
  EXPECT_CTL(ctl({"target", "remove", "all"}), 0, "removed 2 intermediate targets");
  EXPECT_CTL(ctl({"target", "remove", "all"}), 1, "refused: no intermediate target to remove");
  EXPECT_CTL(ctl({"start"}), 1, "refused: the session is already running");
  const CtlResult after = ctl({"list"});
  EXPECT_CTL(after, 0, "Pause  alive");
  EXPECT_NE(after.out.find("Δpos 0.002 m"), std::string::npos) << after.out;

  EXPECT_CTL(ctl({"stop"}), 0, "stop requested by dmu-ctl@");
  const auto code = bb->wait_exit(20s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 5) << bb->output();
  EXPECT_NE(bb->output().find("result:  stopped"), std::string::npos) << bb->output();

  // The trajectory: drift (theta) no longer contributes from the tick after the pause's.
  std::ifstream traj(dir_ / "run" / "trajectory.csv");
  std::string line;
  std::getline(traj, line);
  ASSERT_EQ(line, "tick,mobile.x,mobile.y,mobile.theta,contributors");
  std::size_t before_with_drift = 0, after_rows = 0;
  while (std::getline(traj, line)) {
    const std::uint64_t tick = std::stoull(line.substr(0, line.find(',')));
    const std::string contributors = line.substr(line.rfind(',') + 1);
    const bool has_drift = contributors.find("drift") != std::string::npos;
    if (tick <= paused_at) {
      before_with_drift += has_drift;
    } else {
      ++after_rows;
      EXPECT_FALSE(has_drift) << "tick " << tick << " (paused at " << paused_at << "): " << line;
    }
  }
  EXPECT_GT(before_with_drift, 0u);
  EXPECT_GT(after_rows, 10u);
  // events.log records who asked, with the command's id.
  const std::string log = read_file(dir_ / "run" / "events.log");
  EXPECT_TRUE(std::regex_search(
      log, std::regex(std::to_string(paused_at) +
                      R"(\tcontrol-applied\tdrift\tpaused agent 'drift'\tdmu-ctl@[^:]+:\d+#\d+)")))
      << log;
  EXPECT_NE(log.find("control-refused\tghost\tunknown agent 'ghost'"), std::string::npos) << log;

  // The followers saw it all as it came.
  events->kill(SIGINT);
  watch->kill(SIGINT);
  EXPECT_EQ(events->wait_exit(10s), 0);
  EXPECT_EQ(watch->wait_exit(10s), 0);
  const std::string ev = events->output();
  EXPECT_NE(ev.find("control-applied  [drift]  paused agent 'drift'  (dmu-ctl@"), std::string::npos)
      << ev;
  EXPECT_NE(ev.find("session-stopped"), std::string::npos) << ev;
  const std::string w = watch->output();
  EXPECT_GE(Process::occurrences(w, "--- "), 2) << w;
  EXPECT_NE(w.find("Pause  alive"), std::string::npos) << w;
}

// An intermediate target with an orientation, as a user types it: degrees on the command line,
// the blackboard's answer and the targets table in degrees, what the planar mobile cannot take
// refused with the reason.
TEST_F(Ctl, PlacesATargetWithAnOrientation) {
  auto attraction = agent("attraction", "attraction");
  auto drift = agent("constant", "drift");
  auto bb = blackboard();
  ASSERT_TRUE(bb->wait_output("joined from", 30s, 2)) << bb->output();
  EXPECT_CTL(
      ctl({"target", "add", "1", "2", "--rpy", "0", "0", "90", "--orientation-tolerance", "4"}), 0,
      "intermediate target for 'mobile' at (1, 2, 0) within 0.02 m, roll/pitch/yaw (0, 0, "
      "90) deg within 4 deg");
  EXPECT_CTL(ctl({"target", "add", "side", "--rpy", "10", "0", "0"}), 1,
             "refused: the waypoint's orientation cannot be reached: actor 'mobile' has no root "
             "DOF roll");
  EXPECT_CTL(ctl({"target", "add", "1", "2", "--rpy", "0", "0"}), 2, "--rpy");
  EXPECT_CTL(ctl({"target", "add", "1", "2", "--rpy", "0", "0", "x"}), 2, "--rpy Y");
  EXPECT_CTL(
      ctl({"target", "add", "1", "2", "--rpy", "0", "0", "1", "--orientation-tolerance", "0"}), 2,
      "--orientation-tolerance must be > 0");
  const CtlResult targets = ctl({"targets"});
  EXPECT_CTL(targets, 0, "RPY(DEG)");
  EXPECT_TRUE(std::regex_search(targets.out,
                                std::regex(R"(0  mobile  1  2  0  0\.02  0/0/90 +4  dmu-ctl@)")))
      << targets.out;
  EXPECT_CTL(ctl({"stop"}), 0, "stop requested by dmu-ctl@");
  ASSERT_TRUE(bb->wait_exit(20s)) << bb->output();
}

}  // namespace
}  // namespace dmu::test
