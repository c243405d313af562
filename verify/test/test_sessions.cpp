// Honest sessions verify: real sessions of the shipped scenarios, their agents on threads of
// this process over the in-process bus; and what a session does with the outcome (exit code 7
// on a disagreement).

#include <gtest/gtest.h>

#include <sstream>

#include "agent_thread.hpp"
#include "dmu/verify/verify.hpp"
#include "results.hpp"

namespace dmu::verify {
namespace {

TEST(VerifySessions, TheTrapCheckRunInProcessVerifies) {
  const Scenario s = builtin_scenario("trap-visibility");
  const auto run =
      dmu::test::run_in_process(s, "verify-trap", std::filesystem::temp_directory_path());
  ASSERT_EQ(run.result.reason, StopReason::TargetReached);
  const Verification v = verify(run.results, s);
  EXPECT_TRUE(v.verified) << summary_text(v);
  EXPECT_EQ(v.path.rows, run.result.ticks + 1);
  EXPECT_GT(v.path.sub_steps, 0u);
  ASSERT_TRUE(v.view);
  EXPECT_TRUE(v.view->segment_free);
  // Cheap next to the session it re-checks.
  EXPECT_LT(v.seconds, run.result.wall_seconds) << summary_text(v);
  std::filesystem::remove_all(run.results);
}

TEST(VerifySessions, TheBottleThroughTheTrapVerifies) {
  const Scenario s = load_scenario(std::string(DMU_SCENARIOS_DIR) + "/bottle-trap.yaml");
  const auto run =
      dmu::test::run_in_process(s, "verify-bottle", std::filesystem::temp_directory_path());
  ASSERT_EQ(run.result.reason, StopReason::TargetReached);
  const Verification v = verify(run.results, s);
  EXPECT_TRUE(v.verified) << summary_text(v);
  ASSERT_TRUE(v.goal_distance);
  EXPECT_NEAR(*v.goal_distance, *run.result.goal_distance, 1e-12);
  std::filesystem::remove_all(run.results);
}

TEST(VerifySessions, ADisagreementMakesTheSessionsExitCodeSeven) {
  const Scenario s = parse_scenario(R"(name: plate
delta_pos: 0.01
delta_or: 1
environment: [{name: plate, box: {size: [0.02, 2.0, 2.0]}, pose: {xyz: [0, 0, 1]}}]
actors:
  - name: cube
    dofs: [{name: x, type: translational, lower: -5, upper: 5}]
    geometry: [{name: cube-body, box: {size: [0.1, 0.1, 0.1]}, pose: {xyz: [0, 0, 1]}}]
targets: [{name: goal, position: [0.5, 0]}]
goal: {actor: cube, target: goal, tolerance: 0.05}
agents: [{id: a, kind: attraction, actor: cube, dofs: [x]}]
)",
                                    "plate.yaml");
  const auto dir = test::fresh_dir("exit-seven");
  test::write_trajectory(dir, s, {{{-0.5}}, {{0.5}}});
  test::write_file(dir / "summary.yaml",
                   "result: \"target reached\"\nexit_code: 0\nticks: 1\ngoal_distance: 0\n"
                   "path: {collision_free: true}\n");
  std::ostringstream out, err;
  EXPECT_EQ(verify_session(dir, s, 0, out, err), kDisagreementExitCode);
  EXPECT_NE(out.str().find("NOT verified"), std::string::npos) << out.str();
  EXPECT_TRUE(std::filesystem::exists(dir / "verification.json"));
  // The same path claimed as colliding: the session's own exit code stands.
  test::write_file(dir / "summary.yaml",
                   "result: \"target reached\"\nexit_code: 6\nticks: 1\ngoal_distance: 0\n"
                   "path: {collision_free: false}\n");
  out.str("");
  EXPECT_EQ(verify_session(dir, s, 6, out, err), 6);
  EXPECT_EQ(out.str().rfind("verified: the verdict holds", 0), 0u) << out.str();
  // A folder that cannot be re-checked is an error, said on err.
  std::filesystem::remove(dir / "trajectory.csv");
  EXPECT_EQ(verify_session(dir, s, 0, out, err), 1);
  EXPECT_NE(err.str().find("trajectory.csv"), std::string::npos) << err.str();
}

}  // namespace
}  // namespace dmu::verify
