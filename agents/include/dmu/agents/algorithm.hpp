#pragma once
// Elementary agents (paper §III.B): each is a small algorithm over the immutable session
// description plus its own workspace. The agent runtime calls compute() on every state at
// which the agent is due.

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dmu/model/scene_collision.hpp"  // ContactSegment
#include "dmu/protocol/messages.hpp"

namespace dmu {

class AgentAlgorithm {
 public:
  virtual ~AgentAlgorithm() = default;
  // Fills out.deltas (a direction; the blackboard normalises it) and out.diagnostics.
  // Leaving deltas empty means "nothing to do" — still an answer in lockstep.
  virtual void compute(const StateData& state, Contribution& out) = 0;
  // What the agent wants the blackboard to log about itself (its status message); the runtime
  // announces a change after compute().
  virtual std::string status_message() const { return {}; }
  // Set by the agent runtime: announces a status message at once, for an algorithm whose
  // compute() takes long (the guide's planning progress), from the thread running compute().
  void set_status_announcer(std::function<void(const std::string&)> announce) {
    announce_ = std::move(announce);
  }
  // What a viewer draws of the agent's work at `state`, after compute() at the same state: the
  // intersection lines it found. Called only while a viewer watches, so it may cost an extra
  // evaluation; it must not change later contributions (lockstep runs stay identical).
  virtual void display(const StateData& state, std::vector<ContactSegment>& lines) const {
    (void)state;
    (void)lines;
  }

 protected:
  void announce(const std::string& message) const {
    if (announce_) announce_(message);
  }

 private:
  std::function<void(const std::string&)> announce_;
};

// Bad agent parameters in a scenario, or an agent that does not fit its actor.
class AgentConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The names of the kinds this build knows (the registry's, agents/), for --help and errors.
const std::vector<std::string>& agent_kinds();

// Builds the algorithm for description.agents[agent] through its kind's factory (agents/).
// Throws AgentConfigError.
std::unique_ptr<AgentAlgorithm> make_agent(const SessionDescription& description,
                                           std::size_t agent);

}  // namespace dmu
