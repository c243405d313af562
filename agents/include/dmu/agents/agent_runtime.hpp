#pragma once
// The loop every agent process shares: announce itself, wait for the scene description,
// compute from the latest state whenever the blackboard lists it as due, publish, and stop
// cleanly when asked or when the session ends.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "dmu/agents/algorithm.hpp"
#include "dmu/protocol/bus.hpp"

namespace dmu {

struct AgentOptions {
  std::string id;
  std::string kind;
  std::string host;
  std::uint32_t pid = 0;
  bool exit_when_session_stops = true;
  std::ostream* log = nullptr;  // progress and errors; nullptr: silent
  // Builds the algorithm for a session (default: make_agent); the operator bridge gives its
  // own. May throw AgentConfigError.
  std::function<std::unique_ptr<AgentAlgorithm>(const SessionDescription&, std::size_t)> make;
  // Called after every contribution is published (the operator bridge stops a finished replay).
  std::function<void(const StateData&, const Contribution&)> after_publish;
  // At most one display (AgentDisplayData) per period, and only while a viewer listens: a
  // lockstep run ticks far faster than anyone watches.
  std::chrono::milliseconds display_period{30};
};

struct AgentRunStats {
  std::uint64_t contributions = 0;
  std::uint64_t sessions = 0;
};

// Returns the process exit code: 0 on a clean stop, 2 on a configuration error (the agent is
// not in the scenario, is declared with another kind, or has bad parameters).
int run_agent(AgentBus& bus, const AgentOptions& options, const std::atomic<bool>& stop,
              AgentRunStats* stats = nullptr);

}  // namespace dmu
