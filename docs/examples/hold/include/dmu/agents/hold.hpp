#pragma once
// The kind `hold` (docs/adding-an-agent-kind.md): pulls the DOFs it is given toward one value.

#include <string>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/registry.hpp"

namespace dmu {

struct HoldParams {
  std::size_t actor = 0;
  std::vector<std::size_t> dofs;   // indices in the actor's configuration
  std::vector<std::string> names;  // of those DOFs, as contributions name them
  double home = 0.0;
  double deadband = 0.01;  // quiet within this of home (the DOF's unit)
};

class HoldAgent final : public AgentAlgorithm {
 public:
  explicit HoldAgent(HoldParams p) : p_(std::move(p)) {}
  void compute(const StateData& state, Contribution& out) override;
  const HoldParams& params() const { return p_; }

 private:
  HoldParams p_;
};

AgentKind hold_kind();

}  // namespace dmu
