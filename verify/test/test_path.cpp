// Collision along the whole path: what the rows alone miss is found between them, a claim of
// a collision-free path that collides is a disagreement, contact within the tolerance counts
// either way, and the clearance is measured.

#include <gtest/gtest.h>

#include <cmath>

#include "dmu/session/journal.hpp"
#include "dmu/verify/verify.hpp"
#include "results.hpp"
#include "scene.hpp"

namespace dmu::verify {
namespace {

using test::fresh_dir;
using test::write_file;
using test::write_trajectory;

// A 10 cm cube driven along x through the space of a 2 cm plate standing at x = 0.
const char* kPlate = R"(
name: plate
delta_pos: 0.01
delta_or: 1
environment:
  - {name: plate, box: {size: [0.02, 2.0, 2.0]}, pose: {xyz: [0, 0, 1]}}
actors:
  - name: cube
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: z, type: translational, lower: -5, upper: 5}
    geometry: [{name: cube-body, box: {size: [0.1, 0.1, 0.1]}}]
targets: [{name: goal, position: [1, 0, 1]}]
goal: {actor: cube, target: goal, tolerance: 0.05}
agents: [{id: a, kind: attraction, actor: cube, dofs: [x, y]}]
)";

std::string summary(const std::string& path_keys, const std::string& extra = "") {
  return "scenario: plate\nresult: \"target reached\"\nexit_code: 0\nticks: 2\n"
         "goal_distance: 0\ncollision_length: 0\ncrossing_pairs: 0\nmoves_by_control: 0\n"
         "resets: 0\n" +
         extra + path_keys;
}

const Check* find(const Verification& v, const std::string& name) {
  for (const auto& c : v.checks)
    if (c.name == name) return &c;
  return nullptr;
}

TEST(VerifyPath, ACollisionBetweenRowsThatTheRowsMissIsFoundBySubSteps) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("between-rows");
  // Half a metre either side of the plate at the rows: free there, through it on the way.
  write_trajectory(dir, s, {{{-0.5, 0, 1}}, {{0.5, 0, 1}}, {{1, 0, 1}}});
  write_file(dir / "summary.yaml",
             summary("path: {collision_free: true, colliding_ticks: 0, min_clearance: 0.44}\n"));
  const Verification v = verify(dir, s);
  EXPECT_FALSE(v.path.collision_free);
  EXPECT_EQ(v.path.colliding_ticks, 1u);
  EXPECT_EQ(v.path.first_tick, 1u);  // on the way to tick 1
  EXPECT_EQ(v.path.bodies, (std::vector<std::string>{"cube-body", "plate"}));
  EXPECT_GT(v.path.deepest_mm, 10.0);  // through the plate, not a graze
  EXPECT_GE(v.path.sub_steps, 999u);   // a metre at 1 mm
  EXPECT_EQ(v.path.rows, 3u);
  // At the rows the clearance is 0.5 - 0.05 - 0.01 = 0.44 m.
  ASSERT_TRUE(v.path.min_clearance);
  EXPECT_NEAR(*v.path.min_clearance, 0.44, 1e-9);
  EXPECT_FALSE(v.verified);
  ASSERT_TRUE(find(v, "path.collision_free"));
  EXPECT_FALSE(find(v, "path.collision_free")->agree);
  EXPECT_FALSE(find(v, "path.colliding_ticks")->agree);
  ASSERT_TRUE(find(v, "success"));
  EXPECT_FALSE(find(v, "success")->agree);
  // The rows' clearance (0.44 m) is measured, and the motion between them allows down to 0:
  // a claimed 0.44 agrees.
  EXPECT_TRUE(find(v, "path.min_clearance")->agree);
  EXPECT_EQ(v.path.clearance_lower_bound, 0.0);
}

TEST(VerifyPath, ACollidingPathClaimedAsSuchAgrees) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("claimed-collision");
  write_trajectory(dir, s, {{{-0.5, 0, 1}}, {{0.5, 0, 1}}, {{1, 0, 1}}});
  write_file(dir / "summary.yaml",
             "scenario: plate\nresult: \"target reached\"\nexit_code: 6\nticks: 2\n"
             "goal_distance: 0\npath: {collision_free: false, colliding_ticks: 1, first_tick: 1,"
             " last_tick: 1, deepest_mm: 60, bodies: [plate, cube-body]}\n");
  const Verification v = verify(dir, s);
  for (const auto& c : v.checks) EXPECT_TRUE(c.agree) << c.name << ": " << c.detail;
  EXPECT_TRUE(v.verified);
}

TEST(VerifyPath, WithAJumpThatCannotBeLocatedOnlyTheRowsAreJudged) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("rows-only");
  write_trajectory(dir, s, {{{-0.5, 0, 1}}, {{0.5, 0, 1}}, {{1, 0, 1}}});
  // Moved by a control, and no journal to say when: no interpolation across it.
  write_file(dir / "summary.yaml",
             "result: \"target reached\"\nexit_code: 0\nticks: 2\nmoves_by_control: 1\n"
             "path: {collision_free: true}\n");
  const Verification v = verify(dir, s);
  EXPECT_TRUE(v.path.rows_only);
  EXPECT_EQ(v.path.sub_steps, 0u);
  EXPECT_TRUE(v.path.collision_free);  // the rows alone miss it
  EXPECT_NE(v.path.note.find("rows only"), std::string::npos) << v.path.note;
}

TEST(VerifyPath, AJumpTheJournalLocatesIsNotInterpolatedAcross) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("jump");
  // Moved across the plate by a control before tick 1 (the journal's move counter says so),
  // then on through the open: nothing collides on the path the actor took.
  const std::vector<Configuration> rows = {{{-0.5, 0, 1}}, {{0.5, 0, 1}}, {{1, 0, 1}}};
  write_trajectory(dir, s, rows);
  {
    JournalSession js = journal_session(s, "jump");
    js.scenario_text = kPlate;
    Journal j = Journal::create(dir / "journal.db", js);
    for (std::uint64_t k = 0; k < rows.size(); ++k) {
      StateData st;
      st.session_id = "jump";
      st.tick = k;
      st.q = rows[k];
      st.delta_pos = s.delta_pos;
      st.delta_or = s.delta_or;
      st.moves = k >= 1 ? 1 : 0;
      j.commit_tick(st, s.agents, {}, {});
    }
  }
  write_file(dir / "summary.yaml",
             "result: \"target reached\"\nexit_code: 0\nticks: 2\nmoves_by_control: 1\n"
             "path: {collision_free: true}\n");
  const Verification v = verify(dir, s);
  EXPECT_FALSE(v.path.rows_only);
  EXPECT_EQ(v.path.jumps, std::vector<std::uint64_t>{1});
  EXPECT_EQ(v.path.intervals, 1u);  // 1 -> 2 only
  EXPECT_TRUE(v.path.collision_free);
  EXPECT_TRUE(v.verified) << summary_text(v);
  // The scenario comes from the journal as well.
  EXPECT_EQ(scenario_for(dir).name, "plate");
}

TEST(VerifyPath, CollisionAtARowAndTodaysGoalPathClaim) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("at-a-row");
  // Tick 1 inside the plate; the session claims the goal actor collided at no tick.
  write_trajectory(dir, s, {{{-0.2, 0, 1}}, {{0.02, 0, 1}}, {{0.2, 0, 1}}});
  write_file(dir / "summary.yaml", summary("", "path_collision_ticks: 0\n"));
  const Verification v = verify(dir, s);
  EXPECT_FALSE(v.path.collision_free);
  ASSERT_TRUE(find(v, "path_collision_ticks"));
  EXPECT_FALSE(find(v, "path_collision_ticks")->agree);
  // Ticks 1 (at the row) and 2 (leaving the plate on the way) collide.
  EXPECT_EQ(v.path.colliding_ticks, 2u);
  EXPECT_EQ(v.path.first_tick, 1u);
  EXPECT_EQ(v.path.last_tick, 2u);
  ASSERT_EQ(v.path.spans.size(), 1u);
  EXPECT_EQ(v.path.spans[0].first_tick, 1u);
  EXPECT_EQ(v.path.spans[0].last_tick, 2u);
  // The same claim with the count the session would give (tick 1 at its row) agrees.
  write_file(dir / "summary.yaml", summary("", "path_collision_ticks: 1\n"));
  EXPECT_TRUE(find(verify(dir, s), "path_collision_ticks")->agree);
}

TEST(VerifyPath, ContactWithinTheToleranceCountsEitherWay) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("contact");
  // The cube's face 0.05 mm into the plate's face (x = -0.01): a graze; then 0.5 mm: a
  // collision.
  for (double into : {0.00005, 0.0005}) {
    const double x = -0.01 - 0.05 + into;
    write_trajectory(dir, s, {{{x, 0, 1}}});
    write_file(dir / "summary.yaml",
               "result: max ticks\nexit_code: 3\nticks: 0\npath: {collision_free: true}\n");
    const Verification v = verify(dir, s);
    EXPECT_EQ(find(v, "path.collision_free")->agree, into < 1e-4) << into;
    EXPECT_EQ(v.path.collision_free, into < 1e-4) << into;
    if (into > 1e-4) {
      EXPECT_NEAR(v.path.deepest_mm, into * 1000, 0.05);
    }
    write_file(dir / "summary.yaml",
               "result: max ticks\nexit_code: 3\nticks: 0\npath: {collision_free: false}\n");
    EXPECT_TRUE(find(verify(dir, s), "path.collision_free")->agree) << into;
  }
}

// FCL's distance between meshes whose surfaces cross is 0, which the sub-steps rely on.
TEST(VerifyPath, DistanceOfCrossingBodiesIsZero) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const Scene scene(s);
  auto body = [&](const std::string& name) -> const SceneBody& {
    for (const auto& b : scene.bodies())
      if (b.name == name) return b;
    throw std::runtime_error("no body " + name);
  };
  const SceneBody& cube = body("cube-body");
  const SceneBody& plate = body("plate");
  Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  for (double x : {0.0, 0.03, -0.055, 0.055}) {
    at.translation() = Eigen::Vector3d(x, 0.3, 1.0);
    EXPECT_TRUE(bodies_collide(cube, at, plate, Eigen::Isometry3d::Identity())) << x;
    EXPECT_EQ(bodies_distance(cube, at, plate, Eigen::Isometry3d::Identity()), 0.0) << x;
  }
  at.translation() = Eigen::Vector3d(0.1, 0.3, 1.0);
  EXPECT_NEAR(bodies_distance(cube, at, plate, Eigen::Isometry3d::Identity()), 0.04, 1e-12);
}

TEST(VerifyPath, ABodyWhollyInsideAnotherCollides) {
  const Scenario s = parse_scenario(
      std::string(kPlate).replace(std::string(kPlate).find("0.02, 2.0, 2.0"), 14, "0.50, 2.0, 2.0"),
      "block.yaml");
  const auto dir = fresh_dir("inside");
  write_trajectory(dir, s, {{{0, 0, 1}}});
  write_file(dir / "summary.yaml", "result: max ticks\nexit_code: 3\nticks: 0\n");
  const Verification v = verify(dir, s);
  EXPECT_FALSE(v.path.collision_free);
  EXPECT_NEAR(v.path.deepest_mm, 200.0, 1e-6);  // 0.25 - 0.05 from the block's faces
}

TEST(VerifyPath, ASessionThatEndedBeforeItsFirstRowIsJudgedAtTheStart) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("no-rows");
  write_trajectory(dir, s, {});
  write_file(dir / "summary.yaml",
             "result: \"no agent joined\"\nexit_code: 4\nticks: 0\ngoal_distance: 1.41421\n"
             "moves_by_control: 0\n");
  const Verification v = verify(dir, s);
  EXPECT_EQ(v.path.rows, 1u);
  EXPECT_NE(v.path.note.find("start configuration"), std::string::npos) << v.path.note;
  ASSERT_TRUE(v.goal_distance);
  EXPECT_NEAR(*v.goal_distance, std::sqrt(2.0), 1e-12);  // the start (0, 0, 0) to (1, 0, 1)
  EXPECT_TRUE(v.verified) << summary_text(v);
}

TEST(VerifyPath, BadInputNamesTheFile) {
  const Scenario s = parse_scenario(kPlate, "plate.yaml");
  const auto dir = fresh_dir("bad-input");
  try {
    verify(dir, s);
    FAIL() << "no summary.yaml";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("summary.yaml"), std::string::npos) << e.what();
  }
  write_file(dir / "summary.yaml", "result: max ticks\n");
  write_file(dir / "trajectory.csv", "tick,cube.x,contributors\n0,1,\n");
  try {
    verify(dir, s);
    FAIL() << "columns that do not fit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory.csv"), std::string::npos) << e.what();
  }
  write_trajectory(dir, s, {{{0, 0, 1}}});
  write_file(dir / "summary.yaml", "result: [max ticks\n");
  EXPECT_THROW(verify(dir, s), InputError);
  EXPECT_THROW(scenario_for(dir), InputError);  // no journal, no scenario file
}

}  // namespace
}  // namespace dmu::verify
