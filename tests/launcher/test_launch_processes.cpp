// The real dmu-launch on generated session files: real dmu-blackboard and dmu-agent processes
// over Fast DDS, each test on a DDS domain of its own (the session file's domain:).

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "process_test.hpp"

namespace dmu::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class Launch : public ProcessTest {
 protected:
  // A session file with the test's domain; `body` holds processes: and stop_when:.
  fs::path session(const std::string& body) {
    const fs::path file = dir_ / "session.yaml";
    std::ofstream(file) << "name: t\ndomain: " << domain_ << "\n" << body;
    return file;
  }

  std::unique_ptr<Process> launch(const fs::path& file, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {DMU_LAUNCH_EXE, file.string(), "--logs",
                                     (dir_ / "logs").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_ / "launch.out");
  }

  // The pid of each start the launcher reported, by process name.
  static std::map<std::string, std::vector<int>> started(const std::string& out) {
    std::map<std::string, std::vector<int>> pids;
    const std::regex line(R"(\] (\S+) \(pid (\d+)\) started on )");
    for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator();
         ++it)
      pids[(*it)[1]].push_back(std::stoi((*it)[2]));
    return pids;
  }

  // No live process is left of `pid` and its process group (each child of dmu-launch leads
  // one). A zombie counts as gone: it is dead, only not yet reaped by init (which, in some
  // containers, takes seconds).
  static bool gone(int pid, std::chrono::milliseconds timeout = 3s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!alive_in_group(pid)) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }
  static bool alive_in_group(int pid) {
    for (const auto& entry : fs::directory_iterator("/proc")) {
      const std::string stat = read_file(entry.path() / "stat");
      const auto close = stat.rfind(')');  // the command name may hold anything
      if (close == std::string::npos) continue;
      std::istringstream rest(stat.substr(close + 1));
      char state = 0;
      int ppid = 0, pgrp = 0;
      rest >> state >> ppid >> pgrp;
      const int id = std::atoi(entry.path().filename().c_str());
      if ((id == pid || pgrp == pid) && state != 'Z') return true;
    }
    return false;
  }

  std::string log(const std::string& name) const {
    return read_file(dir_ / "logs" / (name + ".log"));
  }

  const std::string agent_restart_ =
      "restart: {policy: on-failure, backoff: [0.2, 2], max_restarts: 5}";
};

// The README's main job through the launcher: the built-in trap check, lockstep, with its four
// agents, each in its log.
TEST_F(Launch, TheTrapCheckCompletesWithItsLogs) {
  const auto file = session(
      "processes:\n"
      "  - {name: blackboard, run: [dmu-blackboard, --builtin, trap-visibility, --mode, "
      "lockstep, --results, " +
      (dir_ / "run").string() +
      "]}\n"
      "  - {name: attraction, run: [dmu-agent, attraction, --id, attraction], " +
      agent_restart_ +
      "}\n"
      "  - {name: repulsion, run: [dmu-agent, repulsion, --id, repulsion], " +
      agent_restart_ +
      "}\n"
      "  - {name: cone, run: [dmu-agent, head, --id, cone], " +
      agent_restart_ +
      "}\n"
      "  - {name: visual, run: [dmu-agent, visibility, --id, visual], " +
      agent_restart_ +
      "}\n"
      "stop_when: blackboard\n");
  auto l = launch(file);
  const auto code = l->wait_exit(120s);
  ASSERT_TRUE(code) << l->output();
  EXPECT_EQ(*code, 0) << l->output();
  const std::string out = l->output();
  EXPECT_NE(
      out.find("5 processes on DDS domain " + std::to_string(domain_) + " (from the session file)"),
      std::string::npos)
      << out;
  EXPECT_NE(out.find("exit code 0"), std::string::npos) << out;
  EXPECT_EQ(out.find("restart 1"), std::string::npos) << "nothing should have failed:\n" << out;
  EXPECT_NE(log("blackboard").find("view:    target visible"), std::string::npos)
      << log("blackboard");
  EXPECT_TRUE(fs::exists(dir_ / "run" / "report.html"));
  for (const char* id : {"attraction", "repulsion", "cone", "visual"}) {
    EXPECT_NE(log(id).find("--- dmu-launch: run 1 of " + std::string(id)), std::string::npos);
    EXPECT_NE(log(id).find("joined session"), std::string::npos) << id << ":\n" << log(id);
    EXPECT_NE(log("blackboard").find("agent '" + std::string(id) + "'"), std::string::npos);
  }
  // The launcher's own lines are kept beside them.
  EXPECT_EQ(read_file(dir_ / "logs" / "dmu-launch.log"), out);
  for (const auto& [name, pids] : started(out))
    for (int pid : pids) EXPECT_TRUE(gone(pid)) << name;
}

// An agent SIGKILLed mid-session is restarted by the launcher and rejoins; the session reaches
// its target. kill-walk, not long-walk: its goal needs both agents, so a session that ends at
// the target proves the restarted agent took part (with long-walk pull-a alone gets there,
// sometimes before the restarted pull-b has joined).
TEST_F(Launch, AKilledAgentIsRestartedAndTheSessionReachesItsTarget) {
  const auto file = session(
      "processes:\n"
      "  - {name: blackboard, run: [dmu-blackboard, " DMU_TEST_SCENARIOS
      "/kill-walk.yaml, --results, " +
      (dir_ / "run").string() +
      ", --progress, 0.1]}\n"
      "  - {name: pull-a, run: [dmu-agent, attraction, --id, pull-a], " +
      agent_restart_ +
      "}\n"
      "  - {name: pull-b, run: [dmu-agent, attraction, --id, pull-b], " +
      agent_restart_ +
      "}\n"
      "stop_when: blackboard\n");
  auto l = launch(file, {"--status-interval", "0.2"});
  ASSERT_TRUE(l->wait_output("pull-b (pid", 10s)) << l->output();
  const int pid = started(l->output())["pull-b"].at(0);
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (log("blackboard").find("ticks/s)") == std::string::npos) {  // ticking for real
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << log("blackboard");
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const std::string killed =
      "pull-b (pid " + std::to_string(pid) + ") killed by SIGKILL; restart 1 in 0.2 s";
  ASSERT_TRUE(l->wait_output(killed, 5s)) << l->output();
  ASSERT_TRUE(l->wait_output("started on local (restart 1)", 5s)) << l->output();

  const auto code = l->wait_exit(120s);
  ASSERT_TRUE(code) << l->output();
  EXPECT_EQ(*code, 0) << l->output() << log("blackboard");
  const std::string out = l->output();
  // The status table showed the restart while the session ran, and the summary counts it.
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  pull-b\s+local\s+\d+\s+running\s+1\s)")))
      << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  pull-b\s+local\s+1\s+exited with 0)")))
      << out;
  EXPECT_TRUE(out.find("fastdds shm clean (after pull-b's SIGKILL)") != std::string::npos ||
              out.find("fastdds not found") != std::string::npos)
      << out;
  EXPECT_EQ(started(out)["pull-b"].size(), 2u);
  EXPECT_EQ(Process::occurrences(log("pull-b"), "--- dmu-launch: run "), 2) << log("pull-b");
  // The blackboard took the new process as pull-b (before or after it noticed the loss).
  const int again = started(out)["pull-b"].at(1);
  EXPECT_TRUE(std::regex_search(
      log("blackboard"), std::regex("agent 'pull-b' (is now pid|\\(attraction\\) joined from \\S+ "
                                    "pid) " +
                                    std::to_string(again) + "\\b")))
      << log("blackboard");
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_TRUE(std::regex_search(summary, std::regex(R"(id: pull-b, kind: attraction, .*joins: 2)")))
      << summary;
}

// Hosts as command prefixes: the trap check with its processes spread over two network
// namespaces (deploy/netns-hosts.sh). `ip netns exec` execs the program, so the pid the
// launcher reports is the agent's own (the blackboard sees the same one), and the domain
// reaches it through `env` on the command line.
TEST_F(Launch, TheTrapCheckRunsOnTwoNamespaceHosts) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root for network namespaces";
  std::string ip;
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
    if (::access(p, X_OK) == 0) ip = p;
  if (ip.empty()) GTEST_SKIP() << "needs iproute2";
  const std::string prefix = "dmuln" + std::to_string(domain_);
  const std::string probe = ip + " netns add " + prefix + "-probe 2>/dev/null && " + ip +
                            " netns del " + prefix + "-probe";
  if (std::system(probe.c_str()) != 0) GTEST_SKIP() << "this machine cannot make namespaces";
  const std::string hosts = DMU_NETNS_HOSTS;
  ASSERT_EQ(std::system((hosts + " up " + prefix + " 2 " + std::to_string(domain_)).c_str()), 0);
  struct Down {
    std::string cmd;
    ~Down() { [[maybe_unused]] int rc = std::system(cmd.c_str()); }
  } down{hosts + " down " + prefix};

  const auto on = [&](int h) {
    return "[" + ip + ", netns, exec, " + prefix + "-h" + std::to_string(h) + "]";
  };
  const auto file = session("hosts:\n  h1: {wrap: " + on(1) + "}\n  h2: {wrap: " + on(2) +
                            "}\n"
                            "processes:\n"
                            "  - {name: blackboard, host: h1, run: [dmu-blackboard, --results, " +
                            (dir_ / "run").string() +
                            "]}\n"
                            "  - {name: attraction, host: h2, run: [dmu-agent, attraction, --id, "
                            "attraction]}\n"
                            "  - {name: repulsion, host: h2, run: [dmu-agent, repulsion, --id, "
                            "repulsion]}\n"
                            "  - {name: cone, host: h1, run: [dmu-agent, head, --id, cone]}\n"
                            "  - {name: visual, host: h2, run: [dmu-agent, visibility, --id, "
                            "visual]}\n"
                            "stop_when: blackboard\n");
  auto l = launch(file);
  const auto code = l->wait_exit(120s);
  ASSERT_TRUE(code) << l->output();
  EXPECT_EQ(*code, 0) << l->output() << log("blackboard");
  const std::string out = l->output();
  EXPECT_NE(log("attraction").find("env DMU_DOMAIN=" + std::to_string(domain_) + " "),
            std::string::npos)
      << log("attraction");
  const auto pids = started(out);
  for (const char* id : {"attraction", "repulsion", "cone", "visual"}) {
    ASSERT_EQ(pids.count(id), 1u) << out;
    EXPECT_TRUE(std::regex_search(
        log("blackboard"),
        std::regex("agent '" + std::string(id) + "' \\(\\w+\\) joined from \\S+ pid " +
                   std::to_string(pids.at(id).at(0)) + "\\b")))
        << id << " is not the launcher's own child:\n"
        << log("blackboard") << out;
  }
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  attraction\s+h2\s+0\s+exited with 0)")))
      << out;
}

// SIGTERM to dmu-launch: SIGTERM to everything, SIGKILL to what ignores it after
// --stop-timeout, every process (and what it started) gone, exit 130.
TEST_F(Launch, SigtermStopsEverything) {
  const auto file = session(
      "processes:\n"
      "  - {name: blackboard, run: [dmu-blackboard, " DMU_TEST_SCENARIOS
      "/long-walk.yaml, --results, " +
      (dir_ / "run").string() +
      ", --progress, 0.1]}\n"
      "  - {name: pull-a, run: [dmu-agent, attraction, --id, pull-a], " +
      agent_restart_ +
      "}\n"
      "  - {name: pull-b, run: [dmu-agent, attraction, --id, pull-b], " +
      agent_restart_ +
      "}\n"
      "  - {name: stubborn, run: [sh, -c, \"trap '' TERM; sleep 60 & wait\"]}\n"
      "stop_when: blackboard\n");
  auto l = launch(file, {"--stop-timeout", "1"});
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (log("blackboard").find("session started") == std::string::npos) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << log("blackboard") << l->output();
    std::this_thread::sleep_for(10ms);
  }
  const auto pids = started(l->output());
  ASSERT_EQ(pids.size(), 4u) << l->output();
  l->kill(SIGTERM);
  const auto code = l->wait_exit(20s);
  ASSERT_TRUE(code) << l->output();
  EXPECT_EQ(*code, 130) << l->output();
  const std::string out = l->output();
  EXPECT_NE(out.find("stopping (SIGTERM to dmu-launch): SIGTERM to 4 processes"), std::string::npos)
      << out;
  EXPECT_NE(out.find("SIGKILL to 1 process still running"), std::string::npos) << out;
  EXPECT_TRUE(std::regex_search(
      out, std::regex(R"(\n  stubborn\s+local\s+0\s+killed by SIGKILL after the 1 s stop)")))
      << out;
  for (const auto& [name, list] : pids)
    for (int pid : list) EXPECT_TRUE(gone(pid)) << name << " (pid " << pid << ") is left";
  // The blackboard was stopped, not killed: its session ended by request (exit 5).
  EXPECT_TRUE(std::regex_search(
      out, std::regex(R"(\n  blackboard\s+local\s+0\s+exited with 5 after SIGTERM)")))
      << out;
}

// Processes die with the launcher even when it cannot stop them (SIGKILL).
TEST_F(Launch, AKilledLauncherTakesItsProcessesWithIt) {
  const auto file = session(
      "processes:\n"
      "  - {name: a, run: [sleep, 60]}\n"
      "  - {name: b, run: [sleep, 60]}\n"
      "stop_when: a\n");
  auto l = launch(file);
  ASSERT_TRUE(l->wait_output("] status", 10s)) << l->output();
  const auto pids = started(l->output());
  ASSERT_EQ(pids.size(), 2u);
  l->kill(SIGKILL);
  l->wait_exit(5s);
  for (const auto& [name, list] : pids) EXPECT_TRUE(gone(list.at(0))) << name;
}

// Real programs from PATH: a failing one restarted with backoff until max_restarts, one that
// cannot start, every one with DMU_DOMAIN (and DMU_DDS_PROFILE) set; stop_when's exit code
// is the launcher's.
TEST_F(Launch, RealProgramsRestartSeeTheDomainAndGiveTheExitCode) {
  std::ofstream(dir_ / "peers.xml") << "<profiles/>\n";
  const auto file = session(
      "profile: peers.xml\n"
      "processes:\n"
      "  - {name: main, run: [sh, -c, \"sleep 1.5; exit 4\"]}\n"
      "  - {name: env, run: [sh, -c, 'echo domain=$DMU_DOMAIN profile=$DMU_DDS_PROFILE']}\n"
      "  - {name: flaky, run: [sh, -c, \"exit 3\"],\n"
      "     restart: {policy: on-failure, backoff: [0.1, 0.2], max_restarts: 3}}\n"
      "  - {name: missing, run: [no-such-program-of-dmu-test]}\n"
      "stop_when: main\n");
  auto l = launch(file, {"--status-interval", "0"});
  const auto code = l->wait_exit(20s);
  ASSERT_TRUE(code) << l->output();
  EXPECT_EQ(*code, 4) << l->output();
  const std::string out = l->output();
  EXPECT_EQ(started(out)["flaky"].size(), 4u) << out;
  EXPECT_NE(out.find("exited with 3; restart 1 in 0.1 s"), std::string::npos) << out;
  EXPECT_NE(out.find("exited with 3; restart 2 in 0.2 s"), std::string::npos) << out;
  EXPECT_NE(out.find("exited with 3; restart 3 in 0.2 s"), std::string::npos) << out;
  EXPECT_NE(out.find("exited with 3; max_restarts 3 reached: it stays down"), std::string::npos)
      << out;
  EXPECT_NE(out.find("missing cannot start: cannot run no-such-program-of-dmu-test: No such file"),
            std::string::npos)
      << out;
  EXPECT_NE(log("env").find("domain=" + std::to_string(domain_) +
                            " profile=" + (dir_ / "peers.xml").string()),
            std::string::npos)
      << log("env");
  EXPECT_NE(out.find("session t ended (stop_when main exited with 4): exit code 4"),
            std::string::npos)
      << out;
}

TEST_F(Launch, ABadSessionFileIsNamedWithLineAndColumn) {
  const auto file = session(
      "processes:\n"
      "  - {name: blackboard, run: [dmu-blackboard]}\n"
      "  - {name: a, run: [dmu-agent, attraction, --id, a], host: h2}\n"
      "stop_when: blackboard\n");
  auto l = launch(file);
  const auto code = l->wait_exit(10s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 1);
  EXPECT_NE(l->output().find("dmu-launch: " + file.string() +
                             ":5:60: process 'a' names an unknown host 'h2' (there are: local; "
                             "define others under hosts:)"),
            std::string::npos)
      << l->output();
  EXPECT_FALSE(fs::exists(dir_ / "logs")) << "nothing may start from a bad file";
}

TEST_F(Launch, HelpAndCheck) {
  Process help({DMU_LAUNCH_EXE, "--help"}, dir_ / "help.out");
  EXPECT_EQ(help.wait_exit(10s), 0);
  for (const char* text : {"stop_when", "--status-interval", "--stop-timeout", "--logs", "--check",
                           "130 when interrupted"})
    EXPECT_NE(help.output().find(text), std::string::npos) << text << "\n" << help.output();

  const auto file = session(
      "processes:\n"
      "  - {name: blackboard, run: [dmu-blackboard, --hold]}\n"
      "stop_when: blackboard\n");
  Process check({DMU_LAUNCH_EXE, file.string(), "--check"}, dir_ / "check.out");
  EXPECT_EQ(check.wait_exit(10s), 0) << check.output();
  EXPECT_NE(
      check.output().find("blackboard on local (restart never): " DMU_BLACKBOARD_EXE " --hold"),
      std::string::npos)
      << check.output();
}

}  // namespace
}  // namespace dmu::test
