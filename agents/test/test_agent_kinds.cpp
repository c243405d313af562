// The agent kinds' registry: every kind's schema is well formed, the parser refuses what breaks
// it with its place in the file, and the contract every kind that runs in dmu-agent passes
// (agent_contract.cpp) instantiated over the registry, so that a kind added later is covered
// without touching this file (the idea of OMPL's PlannerTest).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string_view>

#include "agent_contract.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/agents/repulsion.hpp"
#include "dmu/agents/visibility.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

using contract::AgentContract;
using contract::default_params;
using contract::scene_dir;
using contract::scene_for;
using contract::scene_text;

TEST(AgentRegistry, EveryKindIsWellFormedAndItsDefaultsPassItsOwnSchema) {
  std::set<std::string> names;
  ASSERT_FALSE(agent_registry().empty());
  for (const auto& k : agent_registry()) {
    EXPECT_TRUE(names.insert(k.name).second) << "two kinds named " << k.name;
    contract::expect_well_formed_kind(k);
  }
  std::vector<std::string> in_dmu_agent;
  for (const AgentKind* k : contract::kinds_in_dmu_agent()) in_dmu_agent.push_back(k->name);
  EXPECT_EQ(in_dmu_agent, agent_kinds());
}

// Every shipped scenario parses, so every kind they name is registered (the registry is an
// explicit list; a kind that went missing from it fails here), and their params fit.
TEST(AgentRegistry, EveryShippedScenarioPassesTheSchemas) {
  std::size_t agents = 0;
  for (const auto& e : std::filesystem::directory_iterator(DMU_SCENARIOS_DIR)) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(e.path()));
    for (const auto& a : s.agents) EXPECT_TRUE(find_agent_kind(a.kind)) << a.kind;
    agents += s.agents.size();
  }
  EXPECT_GT(agents, 10u);
}

TEST(AgentRegistry, DefaultsAreTheAlgorithmsOwn) {
  // The schema's numbers are what an agent built without params uses.
  const AgentKind& repulsion = *find_agent_kind("repulsion");
  const Scenario s = scene_for(repulsion);
  auto agent = make_agent(describe(s, "s"), 0);
  const auto& r = dynamic_cast<const RepulsionAgent&>(*agent).params();
  EXPECT_EQ(r.gain, *find_param(repulsion, "gain")->default_value);
  EXPECT_EQ(r.max_weight, *find_param(repulsion, "max_weight")->default_value);
  EXPECT_EQ(r.mode, RepulsionParams::Mode::Clearance);
  EXPECT_EQ(find_param(repulsion, "mode")->default_text, "clearance");
  const AgentKind& visibility = *find_agent_kind("visibility");
  auto v = make_agent(describe(scene_for(visibility), "s"), 0);
  EXPECT_EQ(dynamic_cast<const VisibilityAgent&>(*v).cone_radius(),
            *find_param(visibility, "cone_min")->default_value);
}

TEST(AgentRegistry, DidYouMeanFindsMisspellingsOnly) {
  EXPECT_EQ(edit_distance("safty_distance", "safety_distance"), 1u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  const std::vector<std::string> names = {"cone_min", "cone_max", "eye"};
  EXPECT_EQ(did_you_mean("cone_mni", names), " (did you mean 'cone_min'?)");
  EXPECT_EQ(did_you_mean("radius", names), "");
}

// The parser refuses what breaks a schema, at its line and column.
std::string parse_error(const std::string& agent) {
  try {
    parse_scenario(scene_text(agent), "bad.yaml", scene_dir());
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(AgentRegistry, TheParserRefusesWhatBreaksASchemaWithItsPlace) {
  // The agent entry starts on line 18 (scene_text), column 5.
  const std::string misspelt =
      parse_error("{id: r, kind: repulsion, actor: robot, dofs: [x], params: {safty_distance: 1}}");
  EXPECT_NE(misspelt.find("bad.yaml:18:"), std::string::npos) << misspelt;
  EXPECT_NE(misspelt.find("unknown parameter 'safty_distance'"), std::string::npos) << misspelt;
  EXPECT_NE(misspelt.find("did you mean 'safety_distance'"), std::string::npos) << misspelt;

  const std::string kind = parse_error("{id: r, kind: repulsoin, actor: robot, dofs: [x]}");
  EXPECT_NE(kind.find("bad.yaml:18:19: agent 'r': unknown kind 'repulsoin'"), std::string::npos)
      << kind;
  EXPECT_NE(kind.find("did you mean 'repulsion'"), std::string::npos) << kind;

  for (const auto& [params, expected] : std::vector<std::pair<std::string, std::string>>{
           {"{gain: fast}", "gain must be a number, not 'fast'"},
           {"{gain: .inf}", "gain must be finite"},
           {"{gain: .nan}", "gain must be finite"},
           {"{gain: 0}", "gain must be > 0"},
           {"{max_weight: 11}", "max_weight must be >= 1 and <= 10"},
           {"{mode: lines}", "did you mean 'line'"},
           {"{step_rotation: [1, 2]}", "step_rotation must be a number"},
       }) {
    const std::string e =
        parse_error("{id: r, kind: repulsion, actor: robot, dofs: [x], params: " + params + "}");
    EXPECT_NE(e.find("bad.yaml:18:"), std::string::npos) << params << ": " << e;
    EXPECT_NE(e.find(expected), std::string::npos) << params << ": " << e;
  }
  EXPECT_NE(parse_error("{id: c, kind: constant, actor: robot, dofs: [x]}")
                .find("kind constant needs the parameter 'delta'"),
            std::string::npos);
  EXPECT_NE(parse_error("{id: h, kind: head, actor: robot, dofs: [x, neck]}")
                .find("bad.yaml:18:46: agent 'h' (head) drives joints only"),
            std::string::npos)
      << parse_error("{id: h, kind: head, actor: robot, dofs: [x, neck]}");
  EXPECT_NE(parse_error("{id: h, kind: head, actor: robot, dofs: [neck], params: {comfort: "
                        "{neck: [0, x]}}}")
                .find("comfort neck: each must be a number"),
            std::string::npos);
  EXPECT_NE(parse_error("{id: a, kind: attraction, actor: robot, dofs: [x], params: {via: spot}}")
                .find("via must be a list of names"),
            std::string::npos);
  EXPECT_EQ(
      parse_error("{id: a, kind: attraction, actor: robot, dofs: [x], params: {via: [spot]}}"),
      "accepted");
}

// The contract (agent_contract.cpp) over every kind of the registry that runs in dmu-agent.
INSTANTIATE_TEST_SUITE_P(EveryKind, AgentContract,
                         ::testing::ValuesIn(contract::kinds_in_dmu_agent()), contract::kind_name);

// A kind that runs elsewhere (the operator, in dmu-operator) is refused by dmu-agent's factory
// with where it runs.
TEST(AgentRegistry, AKindThatRunsElsewhereSaysWhere) {
  for (const auto& k : agent_registry()) {
    if (k.make) continue;
    SCOPED_TRACE(k.name);
    const Scenario s = parse_scenario(
        scene_text("{id: o, kind: " + k.name + ", actor: robot, dofs: [x, y, theta]}"), "o.yaml",
        scene_dir());
    try {
      make_agent(describe(s, "s"), 0);
      ADD_FAILURE() << "built";
    } catch (const AgentConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(k.runs_in), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dmu
