// Sessions across hosts (label `faults`): the processes spread over network namespaces made by
// deploy/netns-hosts.sh, with packet loss, a partition, and a discovery server instead of
// multicast. Needs root (CI runs as root); skipped where namespaces cannot be made.

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <regex>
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

const std::string kScript = DMU_DEPLOY_DIR "/netns-hosts.sh";

// The trap check's agents: kind, id.
const std::vector<std::pair<std::string, std::string>> kTrapAgents = {{"attraction", "attraction"},
                                                                      {"repulsion", "repulsion"},
                                                                      {"head", "cone"},
                                                                      {"visibility", "visual"}};

class Hosts : public test::ProcessTest {
 protected:
  void SetUp() override {
    ProcessTest::SetUp();
    // Where hosts can be made (CI: as root) deploy/run-tests.sh sets DMU_REQUIRE_NETNS, and a
    // failure to make them fails the test instead of skipping it.
    required_ = std::getenv("DMU_REQUIRE_NETNS") != nullptr;
    if (geteuid() != 0) {
      if (required_) FAIL() << "DMU_REQUIRE_NETNS is set but the tests do not run as root";
      GTEST_SKIP() << "needs root to make network namespaces";
    }
    prefix_ = "dmuf" + std::to_string(domain_);
    net_ = domain_;  // 10.77.NET.0/24: one test network per DDS domain lease
  }
  void TearDown() override {
    if (up_) script({"down", prefix_});
    for (const auto& p : other_prefixes_) script({"down", p});
    ProcessTest::TearDown();
  }

  int script(const std::vector<std::string>& args) {
    std::string cmd = kScript;
    for (const auto& a : args) cmd += " '" + a + "'";
    return std::system((cmd + " >>" + (dir_ / "netns.log").string() + " 2>&1").c_str());
  }
  void make_hosts(int n, bool multicast = true) {
    std::vector<std::string> args = {"up", prefix_, std::to_string(n), std::to_string(net_)};
    if (!multicast) args.push_back("--no-multicast");
    if (script(args) != 0) {
      if (required_) FAIL() << "cannot make network namespaces: " << read_file(dir_ / "netns.log");
      GTEST_SKIP() << "cannot make network namespaces: " << read_file(dir_ / "netns.log");
    }
    up_ = true;
  }
  std::string address(int host) const {
    return "10.77." + std::to_string(net_) + "." + std::to_string(host);
  }

  std::vector<std::string> env() const {
    std::vector<std::string> e = {"DMU_DOMAIN=" + std::to_string(domain_)};
    if (!profile_.empty()) e.push_back("DMU_DDS_PROFILE=" + profile_.string());
    return e;
  }
  // A process on host `host` (0: this machine, outside the test hosts).
  std::unique_ptr<Process> on(int host, std::vector<std::string> argv, const std::string& log) {
    if (host > 0)
      argv.insert(argv.begin(),
                  {"/usr/sbin/ip", "netns", "exec", prefix_ + "-h" + std::to_string(host)});
    return std::make_unique<Process>(argv, dir_ / log, env());
  }
  std::unique_ptr<Process> agent(int host, const std::string& kind, const std::string& id,
                                 const std::string& run) {
    return on(host, {DMU_AGENT_EXE, kind, "--id", id, "--quiet"}, run + "-" + id + ".log");
  }

  // The trap check in lockstep, the blackboard on `bb_host`, agent i on hosts[i]; returns its
  // trajectory.
  std::string trap_check(const std::string& run, int bb_host, const std::vector<int>& hosts) {
    auto bb = on(bb_host,
                 {DMU_BLACKBOARD_EXE, "--builtin", "trap-visibility", "--quiet", "--results",
                  (dir_ / run).string()},
                 run + "-blackboard.log");
    std::vector<std::unique_ptr<Process>> agents;
    for (std::size_t i = 0; i < kTrapAgents.size(); ++i)
      agents.push_back(agent(hosts[i], kTrapAgents[i].first, kTrapAgents[i].second, run));
    const auto code = bb->wait_exit(120s);
    EXPECT_EQ(code, 0) << bb->output();
    return read_file(dir_ / run / "trajectory.csv");
  }

  std::string prefix_;
  int net_ = 0;
  bool up_ = false;
  bool required_ = false;
  std::vector<std::string> other_prefixes_;  // hosts a script under test makes
  fs::path profile_;
  int blackboards_ = 0;
};

TEST_F(Hosts, OverFourHostsAndWithTenPercentLossTheLockstepTrajectoryIsTheOneHostOne) {
  const std::string one_host = trap_check("local", 0, {0, 0, 0, 0});
  ASSERT_FALSE(one_host.empty());
  make_hosts(4);
  const std::string spread = trap_check("spread", 1, {2, 3, 3, 4});
  EXPECT_EQ(spread, one_host);
  for (int h = 1; h <= 4; ++h) ASSERT_EQ(script({"loss", prefix_, std::to_string(h), "10"}), 0);
  const auto t0 = Clock::now();
  const std::string lossy = trap_check("lossy", 1, {2, 3, 3, 4});
  std::cout << "[ info ] the trap check over 4 hosts with 10 % loss on every host took "
            << std::chrono::duration<double>(Clock::now() - t0).count() << " s\n";
  EXPECT_EQ(lossy, one_host);  // reliable topics resend what is lost; lockstep waits for it
  test::record_fault(
      {"10 % random packet loss on every one of 4 hosts (trap check, lockstep)", 1, !HasFailure(),
       std::nullopt, std::nullopt,
       "none: trajectory byte-identical to the one-host run (slower: lost packets "
       "are resent)",
       "Hosts.OverFourHostsAndWithTenPercentLossTheLockstepTrajectoryIsTheOneHostOne"});
}

TEST_F(Hosts, AnAgentCutOffForThreeSecondsIsLostThenRejoinsAndTheSessionSucceeds) {
  make_hosts(3);
  auto bb = on(1,
               {DMU_BLACKBOARD_EXE, DMU_TEST_SCENARIOS "/partition-walk.yaml", "--results",
                (dir_ / "run").string(), "--progress", "0.5"},
               "blackboard.log");
  auto a = agent(2, "attraction", "pull-a", "run");
  auto b = agent(3, "attraction", "pull-b", "run");
  ASSERT_TRUE(bb->wait_output("agent 'pull-b' (attraction) joined", 30s)) << bb->output();
  ASSERT_TRUE(bb->wait_output("session started", 30s)) << bb->output();
  std::this_thread::sleep_for(1s);
  ASSERT_EQ(script({"partition", prefix_, "3", "on"}), 0);
  const auto cut = Clock::now();
  EXPECT_TRUE(bb->wait_output("agent 'pull-b' lost", 5s)) << bb->output();
  const double detected = std::chrono::duration<double>(Clock::now() - cut).count();
  std::this_thread::sleep_until(cut + 3s);
  ASSERT_EQ(script({"partition", prefix_, "3", "off"}), 0);
  const auto healed = Clock::now();
  EXPECT_TRUE(bb->wait_output("agent 'pull-b' (attraction) joined", 20s, 2)) << bb->output();
  const double rejoined = std::chrono::duration<double>(Clock::now() - healed).count();
  std::cout << "[ info ] pull-b lost " << detected << " s after the cut, rejoined " << rejoined
            << " s after the heal\n";
  EXPECT_LT(detected, 3.0);
  EXPECT_EQ(bb->wait_exit(60s), 0) << bb->output();  // the target reached
  test::record_fault({"3 s partition of one agent's host, then healed (realtime walk)", 1,
                      !HasFailure(), detected, rejoined,
                      "none of the session's: the agent's contributions during the cut are "
                      "missing (it was cut off), the others' go on",
                      "Hosts.AnAgentCutOffForThreeSecondsIsLostThenRejoinsAndTheSessionSucceeds"});
}

TEST_F(Hosts, ADiscoveryServerReplacesMulticast) {
  make_hosts(3, /*multicast=*/false);
  // The project's profile with the server's address on host 1.
  std::string xml = read_file(DMU_DEPLOY_DIR "/dds/discovery-server.xml");
  xml = std::regex_replace(xml, std::regex("<address>127\\.0\\.0\\.1</address>"),
                           "<address>" + address(1) + "</address>");
  profile_ = dir_ / "discovery-server.xml";
  std::ofstream(profile_) << xml;
  auto server = on(1, {"/usr/bin/fastdds", "discovery", "-i", "0", "-l", address(1), "-p", "11811"},
                   "server.log");
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(server->running()) << server->output();
  const std::string spread = trap_check("served", 1, {2, 3, 2, 3});
  EXPECT_FALSE(spread.empty());
}

// The "done when": one four-host session with 10 % loss throughout, agents killed (and
// restarted once reported lost), a 3 s partition of a host, the blackboard killed and resumed
// from its journal, ends with the verdict of a clean run of the same session.
TEST_F(Hosts, AFourHostSessionThroughEveryFaultEndsWithTheVerdictOfACleanOne) {
  make_hosts(4);
  // Realtime at ~7 ticks a second: the check takes ~25 s, time for every fault.
  const std::vector<std::string> realtime = {"--builtin", "trap-visibility", "--mode",
                                             "realtime",  "--tick-period",   "0.15"};
  // Agent i runs on host kHost[i]: attraction on 2, repulsion and cone on 3, visual on 4.
  const std::array<int, 4> kHost = {2, 3, 3, 4};
  auto run_blackboard = [&](const std::string& run, std::vector<std::string> args) {
    args.insert(args.begin(), DMU_BLACKBOARD_EXE);
    return on(1, args, run + "-blackboard-" + std::to_string(++blackboards_) + ".log");
  };
  auto verdict = [](const std::string& out) {
    const auto at = out.find("view:    ");
    return at == std::string::npos ? std::string() : out.substr(at, out.find('\n', at) - at);
  };
  std::string clean_verdict;
  {
    auto args = realtime;
    args.insert(args.end(), {"--results", (dir_ / "clean").string()});
    auto bb = run_blackboard("clean", args);
    std::vector<std::unique_ptr<Process>> agents;
    for (std::size_t i = 0; i < kTrapAgents.size(); ++i)
      agents.push_back(agent(kHost[i], kTrapAgents[i].first, kTrapAgents[i].second, "clean"));
    ASSERT_EQ(bb->wait_exit(120s), 0) << bb->output();
    clean_verdict = verdict(bb->output());
    ASSERT_NE(clean_verdict.find("target visible"), std::string::npos) << bb->output();
  }

  for (int h = 1; h <= 4; ++h) ASSERT_EQ(script({"loss", prefix_, std::to_string(h), "10"}), 0);
  auto args = realtime;
  args.insert(args.end(), {"--results", (dir_ / "faulty").string()});
  auto bb = run_blackboard("faulty", args);
  std::array<std::unique_ptr<Process>, 4> agents;
  std::array<int, 4> generation{};
  auto start = [&](std::size_t i) {
    agents[i] = agent(kHost[i], kTrapAgents[i].first, kTrapAgents[i].second,
                      "faulty-" + std::to_string(generation[i]++));
  };
  for (std::size_t i = 0; i < agents.size(); ++i) start(i);
  auto count = [&](std::size_t i, const std::string& what) {
    return Process::occurrences(bb->output(), "agent '" + kTrapAgents[i].second + "' " + what);
  };
  auto joined = [&](std::size_t i) { return "(" + kTrapAgents[i].first + ") joined"; };
  int kills = 0;
  std::vector<double> detect;
  // Killed, reported lost, started again and joined again.
  auto kill_agent = [&](std::size_t i) {
    const int lost = count(i, "lost"), back = count(i, joined(i));
    agents[i]->kill(SIGKILL);
    ++kills;
    const auto t0 = Clock::now();
    EXPECT_TRUE(bb->wait_output("agent '" + kTrapAgents[i].second + "' lost", 10s, lost + 1))
        << bb->output();
    detect.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    start(i);
    EXPECT_TRUE(
        bb->wait_output("agent '" + kTrapAgents[i].second + "' " + joined(i), 20s, back + 1))
        << bb->output();
  };
  ASSERT_TRUE(bb->wait_output("session started", 30s)) << bb->output();
  for (std::size_t i = 0; i < agents.size(); ++i)  // in realtime, agents join as they come
    ASSERT_TRUE(bb->wait_output("agent '" + kTrapAgents[i].second + "' " + joined(i), 30s))
        << bb->output();
  std::this_thread::sleep_for(1500ms);
  kill_agent(3);                                            // visual
  kill_agent(0);                                            // attraction
  ASSERT_EQ(script({"partition", prefix_, "3", "on"}), 0);  // repulsion and cone cut off
  std::this_thread::sleep_for(3s);
  ASSERT_EQ(script({"partition", prefix_, "3", "off"}), 0);
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(bb->running()) << "the session ended before the blackboard's kill: " << bb->output();
  bb->kill(SIGKILL);
  ASSERT_EQ(bb->wait_exit(10s), 128 + SIGKILL);
  const auto resumed_at = Clock::now();
  bb = run_blackboard("faulty", {"--resume", (dir_ / "faulty" / "journal.db").string()});
  ASSERT_TRUE(bb->wait_output("session started", 30s)) << bb->output();
  const double resume_seconds = std::chrono::duration<double>(Clock::now() - resumed_at).count();
  ASSERT_TRUE(bb->wait_output("agent 'cone' (head) joined", 30s)) << bb->output();
  kill_agent(2);  // cone
  EXPECT_EQ(bb->wait_exit(120s), 0) << bb->output();
  EXPECT_EQ(verdict(bb->output()), clean_verdict) << bb->output();
  const JournalReader journal(dir_ / "faulty" / "journal.db");
  ASSERT_TRUE(journal.last_tick());
  EXPECT_EQ(journal.tick_count(), *journal.last_tick() + 1);  // no tick lost or twice
  std::cout << "[ info ] " << kills << " agent kills (lost after " << test::median(detect)
            << " s median), a 3 s partition and the blackboard resumed in " << resume_seconds
            << " s, with 10 % loss: " << verdict(bb->output()) << "\n";
  test::record_fault(
      {"all at once over 4 hosts: 10 % loss, 3 agent kills, a 3 s partition, the "
       "blackboard killed and resumed (trap check, realtime)",
       1, !HasFailure(), test::median(detect), resume_seconds,
       "none: the clean run's verdict, every tick journaled once",
       "Hosts.AFourHostSessionThroughEveryFaultEndsWithTheVerdictOfACleanOne"});
}

// The harness itself (deploy/run-multihost.sh): the cooperative session — two operators on two
// hosts replaying their recordings, each driving its own actor, the automatic agents on a
// third, the blackboard on a fourth — ends as it does on one host, trajectory and all.
TEST_F(Hosts, TheCooperativeSessionOverFourHostsIsTheOneHostSession) {
  other_prefixes_.push_back("dmum" + std::to_string(net_));  // run-multihost.sh's
  Process run({"/bin/bash", DMU_DEPLOY_DIR "/run-multihost.sh", "--compare", "--net",
               std::to_string(net_), "--out", (dir_ / "multihost").string()},
              dir_ / "run-multihost.log", env());
  const auto code = run.wait_exit(180s);
  EXPECT_EQ(code, 0) << run.output();
  EXPECT_NE(run.output().find("the trajectories over 4 hosts and on one are identical"),
            std::string::npos)
      << run.output();
  // Both operators drove their actors.
  const std::string trajectory = read_file(dir_ / "multihost" / "spread" / "trajectory.csv");
  EXPECT_NE(trajectory.find("op-cart"), std::string::npos);
  EXPECT_NE(trajectory.find("op-crate"), std::string::npos);
}

}  // namespace
}  // namespace dmu
