// dmu-blackboard re-checks every session at the end: real dmu-blackboard and dmu-agent
// processes over Fast DDS, each test on a DDS domain of its own.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "process_test.hpp"

namespace dmu::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class VerifyBlackboard : public ProcessTest {
 protected:
  // The scenario's agents as processes, then the blackboard; its exit code.
  int session(const std::vector<std::string>& extra,
              const std::vector<std::pair<std::string, std::string>>& agents) {
    for (const auto& [kind, id] : agents)
      agents_.push_back(
          std::make_unique<Process>(std::vector<std::string>{DMU_AGENT_EXE, kind, "--id", id,
                                                             "--domain", std::to_string(domain_)},
                                    dir_ / (id + ".out")));
    std::vector<std::string> argv = {DMU_BLACKBOARD_EXE,
                                     "--domain",
                                     std::to_string(domain_),
                                     "--results",
                                     (dir_ / "run").string(),
                                     "--progress",
                                     "0.5"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    blackboard_ = std::make_unique<Process>(argv, dir_ / "run.out");
    const auto code = blackboard_->wait_exit(120s);
    return code ? *code : -1;
  }
  std::string output() const { return blackboard_->output(); }

  std::vector<std::unique_ptr<Process>> agents_;
  std::unique_ptr<Process> blackboard_;
};

const std::vector<std::pair<std::string, std::string>> kTrapAgents = {{"attraction", "attraction"},
                                                                      {"repulsion", "repulsion"},
                                                                      {"head", "cone"},
                                                                      {"visibility", "visual"}};

TEST_F(VerifyBlackboard, TheTrapCheckEndsVerified) {
  const int code = session({}, kTrapAgents);
  EXPECT_EQ(code, 0) << output();
  EXPECT_NE(output().find("verified: the verdict holds (re-checked 128 ticks"), std::string::npos)
      << output();
  const auto v = nlohmann::json::parse(read_file(dir_ / "run" / "verification.json"));
  EXPECT_EQ(v["verified"], true) << v.dump(2);
  EXPECT_EQ(v["path"]["rows"], 128);
  EXPECT_GT(v["path"]["sub_steps"].get<int>(), 0);
  EXPECT_EQ(v["view"]["segment_free"], true);
  // Well under the session's own time.
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  const auto at = summary.find("wall_seconds: ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_LT(v["seconds"].get<double>(), 0.5 * std::stod(summary.substr(at + 14))) << summary;
  const std::string html = read_file(dir_ / "run" / "report.html");
  EXPECT_NE(html.find("<span class=\"verdict ok\">verified</span>"), std::string::npos);
  const auto report = nlohmann::json::parse(read_file(dir_ / "run" / "report.json"));
  EXPECT_EQ(report["verification"]["verified"], true);
}

TEST_F(VerifyBlackboard, NoVerifyLeavesItOut) {
  const int code = session({"--no-verify"}, kTrapAgents);
  EXPECT_EQ(code, 0) << output();
  EXPECT_EQ(output().find("verified"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir_ / "run" / "verification.json"));
}

// Whatever the robot-to-wall verdict is, the exit code follows the re-check: 7 exactly when
// verification.json disagrees, each disagreement printed and red in the report. (Until the
// sight line runs to the spot, the camera sees the spot through its own probe: 7.)
TEST_F(VerifyBlackboard, TheExitCodeFollowsTheReCheck) {
  const int code =
      session({std::string(DMU_SCENARIOS_DIR) + "/robot-wall.yaml"}, {{"attraction", "base"},
                                                                      {"ik", "arm"},
                                                                      {"repulsion", "repulsion"},
                                                                      {"visibility", "visual"},
                                                                      {"head", "cone"}});
  const auto v = nlohmann::json::parse(read_file(dir_ / "run" / "verification.json"));
  const std::string html = read_file(dir_ / "run" / "report.html");
  if (v["verified"] == true) {
    EXPECT_NE(code, 7) << output();
    EXPECT_NE(output().find("verified: the verdict holds"), std::string::npos) << output();
  } else {
    EXPECT_EQ(code, 7) << output();
    EXPECT_NE(output().find("NOT verified"), std::string::npos) << output();
    for (const auto& c : v["checks"]) {
      if (c["agree"] == true) continue;
      EXPECT_NE(output().find("  " + c["name"].get<std::string>() + ": claimed"), std::string::npos)
          << c.dump();
    }
    EXPECT_NE(html.find("NOT verified"), std::string::npos);
  }
}

}  // namespace
}  // namespace dmu::test
