// `dmu-blackboard --check` as a user runs it: a misspelt or ill-typed agent parameter is refused
// with the file, line and column, before any process starts; `dmu-agent KIND --help` prints
// the kind's schema.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "process.hpp"

namespace dmu::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("dmu-check-" + std::to_string(::getpid()) + "-" + name);
}

std::string scenario(const std::string& params) {
  return "name: check\ndelta_pos: 0.01\ndelta_or: 2\nactors:\n  - name: mobile\n    dofs:\n"
         "      - {name: x, type: translational, lower: -10, upper: 10}\n"
         "      - {name: y, type: translational, lower: -10, upper: 10}\n"
         "targets: [{name: far, position: [9, 9, 0]}]\n"
         "goal: {actor: mobile, target: far, tolerance: 0.02}\n"
         "agents:\n"
         "  - {id: go, kind: attraction, actor: mobile, dofs: [x, y],\n"
         "     params: " +
         params + "}\n";
}

// Runs `dmu-blackboard --check` on the scenario; returns its exit code and output.
std::pair<int, std::string> check(const std::string& name, const std::string& text) {
  const fs::path file = temp(name + ".yaml"), out = temp(name + ".out");
  std::ofstream(file) << text;
  Process p({DMU_BLACKBOARD_EXE, "--check", file.string()}, out);
  const auto code = p.wait_exit(60s);
  const std::string output = p.output();
  fs::remove(file);
  return {code.value_or(-1), output};
}

TEST(Check, RefusesAMisspeltParameterWithItsLine) {
  const auto [ok, ok_out] = check("good", scenario("{via_tolerance: 0.1}"));
  EXPECT_EQ(ok, 0) << ok_out;
  EXPECT_NE(ok_out.find(": ok ("), std::string::npos) << ok_out;

  const auto [code, out] = check("misspelt", scenario("{via_tolerence: 0.1}"));
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("misspelt.yaml:13:15: agent 'go' (attraction): unknown parameter "
                     "'via_tolerence'"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("did you mean 'via_tolerance'"), std::string::npos) << out;

  const auto [typed, typed_out] = check("typed", scenario("{target: [far]}"));
  EXPECT_EQ(typed, 1) << typed_out;
  EXPECT_NE(typed_out.find("typed.yaml:13:23: agent 'go' (attraction): target must be a name"),
            std::string::npos)
      << typed_out;

  // Only the scene can tell: every agent is built at --check.
  const auto [scene, scene_out] = check("scene", scenario("{target: near}"));
  EXPECT_EQ(scene, 1) << scene_out;
  EXPECT_NE(scene_out.find("unknown target 'near'"), std::string::npos) << scene_out;
}

TEST(Check, AgentHelpPrintsTheKindsSchema) {
  const fs::path out = temp("help.out");
  Process p({DMU_AGENT_EXE, "visibility", "--help"}, out);
  ASSERT_EQ(p.wait_exit(30s), 0) << p.output();
  EXPECT_NE(p.output().find("cone_min (number, m, > 0) default 0.02"), std::string::npos)
      << p.output();
  Process list({DMU_AGENT_EXE, "--list-kinds"}, temp("list.out"));
  ASSERT_EQ(list.wait_exit(30s), 0) << list.output();
  for (const char* kind : {"attraction:", "repulsion:", "operator:", "runs in: dmu-operator"})
    EXPECT_NE(list.output().find(kind), std::string::npos) << kind;
}

}  // namespace
}  // namespace dmu::test
