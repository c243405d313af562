// The walk-through's example kind: the contract every kind passes, its own behaviour, and the
// document (docs/adding-an-agent-kind.md) quoting its files and its outputs as they are.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "agent_contract.hpp"
#include "dmu/agents/hold.hpp"
#include "dmu/agents/registry.hpp"

namespace dmu {
namespace {

const AgentKind& hold() {
  static const AgentKind kind = hold_kind();
  return kind;
}

// ---- The contract, as for every registered kind ----

using contract::AgentContract;
INSTANTIATE_TEST_SUITE_P(Example, AgentContract, ::testing::Values(&hold()), contract::kind_name);

// ---- Its behaviour ----

StateData state_at(const Scenario& s, Configuration q) {
  StateData st;
  st.session_id = "hold";
  st.q = std::move(q);
  st.due = {0};
  st.delta_pos = s.delta_pos;
  st.delta_or = s.delta_or;
  return st;
}

TEST(ExampleHold, PullsEachOfItsDofsTowardHomeAndIsQuietWithinTheDeadband) {
  Scenario s = contract::scene_for(hold());
  s.agents[0].dofs = {"x", "neck"};
  s.agents[0].params = "{home: 0.5, deadband: 0.1}";
  const SessionDescription d = describe(s, "hold");
  auto agent = hold().make(d, d.agents[0]);
  Configuration q = s.start;
  const std::size_t x = *s.model.actors[0].dof_index("x");
  const std::size_t neck = *s.model.actors[0].dof_index("neck");
  const std::size_t y = *s.model.actors[0].dof_index("y");
  q[0][x] = -1.0;     // 1.5 below home
  q[0][neck] = 0.55;  // within the deadband
  q[0][y] = 1.0;      // not its DOF
  Contribution c;
  agent->compute(state_at(s, q), c);
  ASSERT_EQ(c.deltas.size(), 1u);
  EXPECT_EQ(c.deltas[0].first, "x");
  EXPECT_DOUBLE_EQ(c.deltas[0].second, 1.5);
  q[0][x] = 0.5;
  Contribution quiet;
  agent->compute(state_at(s, q), quiet);
  EXPECT_TRUE(quiet.deltas.empty());
}

TEST(ExampleHold, ItsFactoryRefusesParamsThatBreakItsSchema) {
  Scenario s = contract::scene_for(hold());
  for (const auto& [params, expected] : std::vector<std::pair<std::string, std::string>>{
           {"{dedband: 0.1}",
            "unknown parameter 'dedband' of kind hold (did you mean 'deadband'?)"},
           {"{deadband: -1}", "deadband must be >= 0"},
           {"{home: up}", "home must be a number"},
       }) {
    s.agents[0].params = params;
    const SessionDescription d = describe(s, "hold");
    try {
      hold().make(d, d.agents[0]);
      ADD_FAILURE() << params << " accepted";
    } catch (const AgentConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

// ---- The document ----

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in) << p;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::filesystem::path kSource = DMU_SOURCE_DIR;

std::string document() {
  return read(kSource / "docs/adding-an-agent-kind.md");
}

// The fenced block that follows the line `<!-- MARKER -->`; "" when there is none.
std::string block_after(const std::string& doc, const std::string& marker) {
  const auto at = doc.find("<!-- " + marker + " -->\n");
  if (at == std::string::npos) return "";
  const auto fence = doc.find("```", at);
  const auto start = doc.find('\n', fence);
  const auto end = doc.find("\n```\n", start);
  if (fence == std::string::npos || start == std::string::npos || end == std::string::npos)
    return "";
  return doc.substr(start + 1, end - start);
}

TEST(ExampleDoc, QuotesTheExampleFilesAsTheyAre) {
  const std::string doc = document();
  for (const std::string file :
       {"docs/examples/hold/include/dmu/agents/hold.hpp", "docs/examples/hold/src/hold.cpp"}) {
    SCOPED_TRACE(file);
    const std::string quoted = block_after(doc, "file: " + file);
    ASSERT_FALSE(quoted.empty()) << "no <!-- file: " << file << " --> block";
    EXPECT_EQ(quoted, read(kSource / file))
        << "the document shows another " << file << ": copy the file into it";
  }
}

// An excerpt is lines of the file, one after the other.
TEST(ExampleDoc, QuotesExcerptsOfTheExampleFilesAsTheyAre) {
  const std::string doc = document();
  for (const std::string file :
       {"docs/examples/hold/hold.yaml", "docs/examples/hold/test_hold.cpp"}) {
    SCOPED_TRACE(file);
    const std::string quoted = block_after(doc, "excerpt: " + file);
    ASSERT_FALSE(quoted.empty()) << "no <!-- excerpt: " << file << " --> block";
    EXPECT_NE(read(kSource / file).find(quoted), std::string::npos)
        << "not lines of " << file << ":\n"
        << quoted;
  }
}

// What `dmu-agent hold --help` prints first (agents/main.cpp: describe_kind and a newline,
// then the options).
TEST(ExampleDoc, ShowsTheHelpDmuAgentPrints) {
  const std::string quoted = block_after(document(), "output: dmu-agent hold --help");
  const std::string expected =
      "$ build/agents/dmu-agent hold --help\n" + describe_kind(hold()) + "\n";
  EXPECT_EQ(quoted.substr(0, expected.size()), expected);
}

// The refusal the document shows is the schema's, at the line and column of the misspelt key
// (the parser puts them and the agent before the schema's message); the misspelt scenario is
// the walk-through's with that one word changed.
TEST(ExampleDoc, ShowsTheRefusalOfAMisspeltParameter) {
  const std::string quoted = block_after(document(), "output: dmu-blackboard --check");
  ASSERT_FALSE(quoted.empty());
  const std::string good = read(kSource / "docs/examples/hold/hold.yaml");
  const std::string bad = read(kSource / "docs/examples/hold/hold-misspelt.yaml");
  const auto at = bad.find("dedband");
  ASSERT_NE(at, std::string::npos);
  std::string fixed = bad;
  fixed.replace(at, 7, "deadband");
  EXPECT_EQ(fixed, good) << "hold-misspelt.yaml is hold.yaml with deadband spelt dedband";
  const std::size_t line = 1 + std::count(bad.begin(), bad.begin() + at, '\n');
  const std::size_t column = at - bad.rfind('\n', at);  // 1-based
  const auto problem = check_params(hold(), YAML::Load("{home: 0, dedband: 0.05}"));
  ASSERT_TRUE(problem);
  const std::string expected =
      "dmu-blackboard: docs/examples/hold/hold-misspelt.yaml:" + std::to_string(line) + ":" +
      std::to_string(column) + ": agent 'hold' (hold): " + problem->message + "\n";
  EXPECT_NE(quoted.find(expected), std::string::npos) << "expected " << expected << "in\n"
                                                      << quoted;
}

}  // namespace
}  // namespace dmu
