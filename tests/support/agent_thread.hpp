#pragma once
// An agent runtime on a thread of the test, over the in-process bus: the real agent code
// without processes or DDS.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dmu/agents/agent_runtime.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/report/report.hpp"
#include "dmu/session/session.hpp"

namespace dmu::test {

struct AgentThread {
  InProcessBus::Agent bus;
  std::atomic<bool> stop{false};
  int code = -1;
  std::thread thread;
  AgentThread(InProcessBus& b, std::string id, std::string kind,
              std::chrono::milliseconds display_period = AgentOptions{}.display_period)
      : bus(b) {
    thread = std::thread([this, id, kind, display_period] {
      AgentOptions o;
      o.id = id;
      o.kind = kind;
      o.host = "test";
      o.display_period = display_period;
      code = run_agent(bus, o, stop);
    });
  }
  AgentThread(const AgentThread&) = delete;
  AgentThread& operator=(const AgentThread&) = delete;
  void join() {
    if (thread.joinable()) thread.join();
  }
  ~AgentThread() {
    stop = true;
    join();
  }
};

struct InProcessRun {
  SessionResult result;
  std::filesystem::path results;  // the session's results folder
};

// Runs the scenario to its end with every agent it names on a thread of its own, its results in
// a folder of the temporary directory named after `name` and this process (ctest runs tests in
// parallel processes).
inline InProcessRun run_in_process(const Scenario& s, const std::string& name,
                                   const std::filesystem::path& temp_dir) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  SessionOptions o;
  o.session_id = name;
  o.results_dir = temp_dir / ("dmu-" + name + "-" + std::to_string(::getpid()));
  o.write_report = write_task_report;  // as dmu-blackboard does
  std::filesystem::remove_all(o.results_dir);
  Session session(s, server, o);
  std::vector<std::unique_ptr<AgentThread>> agents;
  for (const auto& a : s.agents) agents.push_back(std::make_unique<AgentThread>(bus, a.id, a.kind));
  std::atomic<bool> stop{false};
  return {session.run(stop), o.results_dir};
}

}  // namespace dmu::test
