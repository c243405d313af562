#include <gtest/gtest.h>

#include <numbers>

#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

const char* kMinimal = R"(name: t
delta_pos: 0.1
delta_or: 5
actors:
  - name: m
    dofs:
      - {name: x, type: translational, lower: -1, upper: 1}
      - {name: theta, type: rotational, lower: -90, upper: 90}
    start: {x: 0.5, theta: 45}
targets:
  - {name: g, position: [1, 0]}
goal: {actor: m, target: g, tolerance: 0.05}
agents:
  - {id: a, kind: attraction, actor: m, dofs: [x], rate: 3, params: {target: g}}
)";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

void expect_error(const std::string& text, const std::string& message_part) {
  try {
    parse_scenario(text, "bad.yaml");
    FAIL() << "accepted; expected an error containing '" << message_part << "'";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find(message_part), std::string::npos) << what;
  }
}

TEST(Scenario, ParsesUnitsDefaultsAndAgents) {
  const Scenario s = parse_scenario(kMinimal, "t.yaml");
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.mode, Mode::Lockstep);
  EXPECT_DOUBLE_EQ(s.delta_or, 5 * std::numbers::pi / 180);
  ASSERT_EQ(s.model.actors.size(), 1u);
  EXPECT_DOUBLE_EQ(s.model.actors[0].dofs[1].upper, std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(s.start[0][1], std::numbers::pi / 4);
  ASSERT_EQ(s.agents.size(), 2u);  // and the guide, which a scenario that says nothing gets
  EXPECT_EQ(s.agents[0].rate, 3u);
  EXPECT_NE(s.agents[0].params.find("target"), std::string::npos);
  ASSERT_TRUE(s.goal);
  EXPECT_DOUBLE_EQ(s.goal->tolerance, 0.05);
}

// A scenario with a task and no word of a guide gets one, on_stall, for the task's actor in the
// root DOFs its attraction drives, planning to the goal's target within its tolerance.
TEST(Scenario, AScenarioThatSaysNothingGetsTheGuideOnStall) {
  const Scenario s = parse_scenario(kMinimal, "t.yaml");
  EXPECT_EQ(s.guide.when, GuideWhen::OnStall);
  EXPECT_EQ(s.guide.agent, "guide");
  const AgentSpec& g = s.agents.back();
  EXPECT_EQ(g.id, "guide");
  EXPECT_EQ(g.kind, "guide");
  EXPECT_EQ(g.actor, "m");
  EXPECT_EQ(g.dofs, std::vector<std::string>{"x"});
  EXPECT_NE(g.params.find("target: g"), std::string::npos) << g.params;
  EXPECT_NE(g.params.find("radius: 0.05"), std::string::npos) << g.params;
  EXPECT_DOUBLE_EQ(s.guide.budget, 30.0);
}

TEST(Scenario, TheGuideBlockSetsTheGuideOrTurnsItOff) {
  const Scenario off = parse_scenario(with("agents:", "guide: {when: off}\nagents:"), "t.yaml");
  EXPECT_EQ(off.guide.when, GuideWhen::Off);
  EXPECT_EQ(off.agents.size(), 1u);
  const Scenario set = parse_scenario(
      with("agents:",
           "guide: {when: at_start, budget: 5, planners: [RRTConnect, KPIECE1], dofs: [x, "
           "theta], attempts: 2}\nagents:"),
      "t.yaml");
  EXPECT_EQ(set.guide.when, GuideWhen::AtStart);
  EXPECT_DOUBLE_EQ(set.guide.budget, 5.0);
  EXPECT_EQ(set.guide.planners, (std::vector<std::string>{"RRTConnect", "KPIECE1"}));
  EXPECT_EQ(set.guide.attempts, 2u);
  EXPECT_EQ(set.agents.back().dofs, (std::vector<std::string>{"x", "theta"}));
  // A guide listed among the agents is the guide.
  const Scenario listed = parse_scenario(
      with("rate: 3, params: {target: g}}",
           "rate: 3, params: {target: g}}\n  - {id: planner, kind: guide, actor: m, dofs: [x], "
           "params: {budget: 2}}"),
      "t.yaml");
  EXPECT_EQ(listed.guide.agent, "planner");
  EXPECT_EQ(listed.guide.when, GuideWhen::OnStall);
  EXPECT_DOUBLE_EQ(listed.guide.budget, 2.0);
  EXPECT_EQ(listed.agents.size(), 2u);
}

TEST(Scenario, AWrongGuideBlockIsRefusedWithWhatToDo) {
  expect_error(with("agents:", "guide: {when: sometimes}\nagents:"), "sometimes");
  expect_error(with("agents:", "guide: {budjet: 5}\nagents:"), "budjet");
  expect_error(with("agents:", "guide: {budget: -1}\nagents:"), "budget");
  expect_error(with("agents:", "guide: {dofs: [z]}\nagents:"), "no DOF 'z'");
  expect_error(with("agents:", "guide: [on_stall]\nagents:"), "guide must be a mapping");
  expect_error(with("agents:", "guide: {when: off, budget: 3}\nagents:"), "when: off");
  expect_error(with("rate: 3, params: {target: g}}",
                    "rate: 3, params: {target: g}}\n  - {id: p, kind: guide, actor: m, dofs: "
                    "[x]}\nguide: {budget: 3}"),
               "may only say {when: off}");
  std::string no_task = kMinimal;
  no_task.erase(no_task.find("goal:"), no_task.find("agents:") - no_task.find("goal:"));
  expect_error(no_task.replace(no_task.find("agents:"), 7, "guide: {budget: 3}\nagents:"),
               "plans for the task's actor");
}

// A target may name the static body it lies on; an unknown body, or an actor's, is refused.
TEST(Scenario, ATargetNamesTheStaticBodyItLiesOn) {
  const std::string with_env =
      with("targets:\n", "environment:\n  - {name: table, box: {size: [1, 1, 0.1]}}\ntargets:\n");
  const std::string text = with_env;
  std::string on = text;
  on.replace(on.find("position: [1, 0]}"), 17, "position: [1, 0], body: table}");
  const Scenario s = parse_scenario(on, "t.yaml");
  EXPECT_EQ(s.model.targets[0].body, "table");
  EXPECT_EQ(parse_scenario(text, "t.yaml").model.targets[0].body, "");
  std::string unknown = text;
  unknown.replace(unknown.find("position: [1, 0]}"), 17, "position: [1, 0], body: chair}");
  expect_error(unknown, "no body of the environment");
  std::string carried = text;
  carried.replace(carried.find("    start: {x: 0.5"), 0,
                  "    geometry:\n      - {name: tray, box: {size: [0.1, 0.1, 0.1]}}\n");
  carried.replace(carried.find("position: [1, 0]}"), 17, "position: [1, 0], body: tray}");
  expect_error(carried, "no body of the environment");
}

TEST(Scenario, BuiltInScenarioIsValid) {
  const Scenario s = builtin_scenario("planar-mobile");
  EXPECT_EQ(s.name, "planar-mobile");
  EXPECT_EQ(s.agents.size(), 3u);  // its two and the guide
  EXPECT_EQ(s.agents.back().kind, "guide");
  EXPECT_TRUE(s.goal);
}

// yaml-cpp keeps both entries of a key written twice and finds only the first: the second
// would be ignored without a word, so a scenario saying delta_pos twice is refused with both
// lines, in the fixed mappings and in the free ones (start values, an agent's params).
TEST(Scenario, AKeyGivenTwiceIsRefusedWithBothLines) {
  expect_error(with("delta_or: 5\n", "delta_or: 5\ndelta_pos: 0.2\n"),
               "bad.yaml:4:1: 'delta_pos' is given twice in the scenario (first at line 2); "
               "keep one");
  expect_error(with("lower: -1, upper: 1}", "lower: -1, upper: 1, lower: -2}"),
               "bad.yaml:7:61: 'lower' is given twice in a DOF (first at line 7)");
  expect_error(with("start: {x: 0.5, theta: 45}", "start: {x: 0.5, theta: 45, x: 0.2}"),
               "'x' is given twice in start of actor 'm' (first at line 9)");
  expect_error(with("params: {target: g}", "params: {target: g, target: h}"),
               "'target' is given twice in params of agent 'a' (first at line 14)");
  expect_error(with("goal: {actor: m,", "goal: {actor: m, actor: m,"),
               "'actor' is given twice in goal");
  // The same key in two different mappings is no repetition.
  EXPECT_NO_THROW(parse_scenario(kMinimal, "t.yaml"));
}

TEST(Scenario, ErrorsNameTheFileTheLineAndTheFix) {
  expect_error("name: [", "YAML syntax error");
  expect_error(with("delta_pos: 0.1", "delta_pso: 0.1"), "unknown key 'delta_pso'");
  expect_error(with("delta_pos: 0.1\n", ""), "needs 'delta_pos'");
  expect_error(with("delta_pos: 0.1", "delta_pos: .nan"), "must be a finite number");
  expect_error(with("delta_pos: 0.1", "delta_pos: -2"), "must be > 0");
  expect_error(with("delta_pos: 0.1", "delta_pos: fast"), "must be a number");
  expect_error(with("name: t", "name: t\nmode: batch"), "mode must be 'lockstep' or 'realtime'");
  expect_error(with("start: {x: 0.5", "start: {x: 5"), "outside its limits");
  expect_error(with("start: {x: 0.5", "start: {q: 5"), "unknown DOF 'q'");
  expect_error(with("type: translational", "type: prismatic"), "translational' or 'rotational");
  expect_error(with("lower: -1, upper: 1", "lower: 1, upper: -1"), "lower must be < upper");
  expect_error(with("dofs: [x]", "dofs: [z]"), "has no DOF 'z'");
  expect_error(with("actor: m, dofs", "actor: n, dofs"), "unknown actor 'n'");
  expect_error(with("rate: 3", "rate: 0"), "whole number >= 1");
  expect_error(with("rate: 3", "rate: 1.5"), "whole number >= 1");
  expect_error(with("target: g, tolerance", "target: h, tolerance"), "unknown target 'h'");
  expect_error(with("position: [1, 0]", "position: [1]"), "must be [x, y] or [x, y, z]");
  expect_error(with("  - {id: a,", "  - {id: a, kind: x, actor: m, dofs: [x]}\n  - {id: a,"),
               "two agents have the id 'a'");
  expect_error(with("id: a,", "id: 'a;b',"), "letters, digits");
}

TEST(Scenario, ErrorCarriesLineNumber) {
  try {
    parse_scenario(with("rate: 3", "rate: -3"), "bad.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:14:"), std::string::npos) << e.what();
  }
}

TEST(Scenario, MissingFileIsAClearError) {
  EXPECT_THROW(load_scenario("/nonexistent/scenario.yaml"), ScenarioError);
}

}  // namespace
}  // namespace dmu
