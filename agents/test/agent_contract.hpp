#pragma once
// The contract every agent kind passes (the idea of OMPL's PlannerTest), callable for any
// AgentKind: the value-parametrised suite AgentContract, instantiated over the registry in
// test_agent_kinds.cpp and over the walk-through's example kind in its own binary
// (docs/examples/hold). A binary that instantiates it compiles agent_contract.cpp.

#include <gtest/gtest.h>

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "dmu/agents/registry.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
// The suite's parameter as the tests' names show it (its name, not its address).
inline void PrintTo(const AgentKind* kind, std::ostream* os) {
  *os << kind->name;
}
}  // namespace dmu

namespace dmu::contract {

// The parameter: a kind that runs in dmu-agent (it has a factory), registered or not. It must
// outlive the tests (the registry's entries, or a static).
class AgentContract : public ::testing::TestWithParam<const AgentKind*> {
 protected:
  const AgentKind& kind() const { return *GetParam(); }
};
// The test's name for its kind.
std::string kind_name(const ::testing::TestParamInfo<const AgentKind*>& info);

// Every kind of the registry that runs in dmu-agent.
std::vector<const AgentKind*> kinds_in_dmu_agent();

// Its schema and what it displays are well formed: params named once with a help, defaults the
// schema accepts, examples for required ones, colours, plots and a cone the viewer has. Called
// for every kind of the registry (those that run elsewhere too) and by the suite.
void expect_well_formed_kind(const AgentKind& k);

// The contract's scene (a small robot, a table with the target, a wall; scene_text) with one
// agent of the kind, given every DOF its DofUse allows and only its required parameters.
std::filesystem::path scene_dir();
std::string scene_text(const std::string& agent);
std::string default_params(const AgentKind& kind);
// A registered kind through the scenario parser, as a scenario file would give it; a kind the
// registry does not know (the parser refuses it) through the same parse with the agent's spec
// set afterwards and its params checked against its schema.
Scenario scene_for(const AgentKind& kind);

}  // namespace dmu::contract
