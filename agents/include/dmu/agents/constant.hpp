#pragma once
#include <string>
#include <utility>
#include <vector>

#include "dmu/agents/algorithm.hpp"

namespace dmu {

// A constant push on some DOFs — a disturbance in demonstrations, and the "trivial agent"
// of the benchmarks.
class ConstantAgent final : public AgentAlgorithm {
 public:
  explicit ConstantAgent(std::vector<std::pair<std::string, double>> delta)
      : delta_(std::move(delta)) {}
  void compute(const StateData& state, Contribution& out) override;

 private:
  std::vector<std::pair<std::string, double>> delta_;
};

// The kind's registry entry (kinds.cpp lists it).
struct AgentKind;
AgentKind constant_kind();

}  // namespace dmu
