#pragma once
// An agent runtime on a thread of the test, over the in-process bus: the real agent code
// without processes or DDS.

#include <atomic>
#include <string>
#include <thread>

#include "dmu/core/agent_runtime.hpp"
#include "dmu/core/inprocess_bus.hpp"

namespace dmu::test {

struct AgentThread {
  InProcessBus::Agent bus;
  std::atomic<bool> stop{false};
  int code = -1;
  std::thread thread;
  AgentThread(InProcessBus& b, std::string id, std::string kind) : bus(b) {
    thread = std::thread([this, id, kind] {
      AgentOptions o;
      o.id = id;
      o.kind = kind;
      o.host = "test";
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

}  // namespace dmu::test
