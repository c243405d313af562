// Real processes over Fast DDS: dmu-blackboard and dmu-agent executables, each test on a DDS
// domain of its own.

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <sstream>

#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/scenario.hpp"
#include "process_test.hpp"

namespace dmu::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class Processes : public dmu::test::ProcessTest {
 protected:
  std::unique_ptr<Process> blackboard(const std::string& results,
                                      std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {DMU_BLACKBOARD_EXE,
                                     "--domain",
                                     std::to_string(domain_),
                                     "--results",
                                     (dir_ / results).string(),
                                     "--progress",
                                     "0.1"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_ / (results + ".out"));
  }

  std::unique_ptr<Process> agent(const std::string& kind, const std::string& id) {
    return std::make_unique<Process>(std::vector<std::string>{DMU_AGENT_EXE, kind, "--id", id,
                                                              "--domain", std::to_string(domain_)},
                                     dir_ / (id + "-" + std::to_string(++agent_runs_) + ".out"));
  }

  int agent_runs_ = 0;
};

// The README's main job: the built-in trap-visibility check with its four agents as processes
// ends with the target visible and a report.
TEST_F(Processes, TheTrapVisibilityCheckSucceedsWithItsReport) {
  std::vector<std::unique_ptr<Process>> agents;
  for (auto [kind, id] :
       {std::pair{"attraction", "attraction"}, std::pair{"repulsion", "repulsion"},
        std::pair{"head", "cone"}, std::pair{"visibility", "visual"}})
    agents.push_back(agent(kind, id));
  auto bb = blackboard("run");
  const auto code = bb->wait_exit(60s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_NE(out.find("view:    target visible"), std::string::npos) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(comfort: head inclination \d+\.\d deg \(ISO)")))
      << out;
  EXPECT_NE(out.find("report:  " + (dir_ / "run" / "report.html").string()), std::string::npos)
      << out;
  for (const char* file : {"report.html", "report.json", "view.csv", "trajectory.csv"})
    EXPECT_TRUE(fs::exists(dir_ / "run" / file)) << file;
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_NE(summary.find("visible: true"), std::string::npos) << summary;
  // Every agent joined from its own process and none was lost.
  for (const char* id : {"attraction", "repulsion", "cone", "visual"})
    EXPECT_NE(out.find("agent '" + std::string(id) + "'"), std::string::npos) << id;
  EXPECT_EQ(out.find("not alive"), std::string::npos) << out;
}

// The robot-to-wall task with its five agents as processes: the probe on the spot, the camera
// seeing it, the arm in its aspect.
TEST_F(Processes, TheRobotReachesTheWallSpotAsProcesses) {
  std::vector<std::unique_ptr<Process>> agents;
  for (auto [kind, id] : {std::pair{"attraction", "base"}, std::pair{"ik", "arm"},
                          std::pair{"repulsion", "repulsion"}, std::pair{"visibility", "visual"},
                          std::pair{"head", "cone"}})
    agents.push_back(agent(kind, id));
  auto bb = blackboard("run", {std::string(DMU_SCENARIOS_DIR) + "/robot-wall.yaml"});
  const auto code = bb->wait_exit(60s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_NE(out.find("reach:   tool at 'spot'"), std::string::npos) << out;
  EXPECT_NE(out.find("view:    target visible"), std::string::npos) << out;
  EXPECT_EQ(out.find("not alive"), std::string::npos) << out;
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_NE(summary.find("reached: true"), std::string::npos) << summary;
  EXPECT_TRUE(fs::exists(dir_ / "run" / "report.html"));
}

// The oxygen bottle through the trap with its six agents as processes: in its cradle, the
// path collision-free at every tick.
TEST_F(Processes, TheBottleIsCarriedThroughTheTrapAsProcesses) {
  std::vector<std::unique_ptr<Process>> agents;
  for (auto [kind, id] :
       {std::pair{"attraction", "carry"}, std::pair{"repulsion", "bottle-repulsion"},
        std::pair{"attraction", "walk"}, std::pair{"ik", "left-hand"},
        std::pair{"ik", "right-hand"}, std::pair{"repulsion", "manikin-repulsion"}})
    agents.push_back(agent(kind, id));
  auto bb = blackboard("run", {std::string(DMU_SCENARIOS_DIR) + "/bottle-trap.yaml"});
  const auto code = bb->wait_exit(60s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_NE(out.find("result:  target reached"), std::string::npos) << out;
  EXPECT_NE(out.find("path:    collision-free at every tick"), std::string::npos) << out;
  EXPECT_EQ(out.find("not alive"), std::string::npos) << out;
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_NE(summary.find("  collision_free: true\n  colliding_ticks: 0\n"), std::string::npos)
      << summary;
}

// Issue 16: the variants whose straight way is blocked reach their verdict with no operator; the
// guide (a process like the others) plans their way out. The bottle's guide plans before the
// others move.
TEST_F(Processes, TheBottleGetsOverTheCoamingWithTheGuideAsProcesses) {
  std::vector<std::unique_ptr<Process>> agents;
  for (auto [kind, id] :
       {std::pair{"attraction", "carry"}, std::pair{"repulsion", "bottle-repulsion"},
        std::pair{"attraction", "walk"}, std::pair{"ik", "left-hand"},
        std::pair{"ik", "right-hand"}, std::pair{"repulsion", "manikin-repulsion"},
        std::pair{"guide", "guide"}})
    agents.push_back(agent(kind, id));
  auto bb = blackboard("run", {std::string(DMU_SCENARIOS_DIR) + "/bottle-trap-blocked.yaml"});
  const auto code = bb->wait_exit(240s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_NE(out.find("the guide 'guide' plans before the others move"), std::string::npos) << out;
  EXPECT_NE(out.find("the guide 'guide' planned a path"), std::string::npos) << out;
  EXPECT_NE(out.find("result:  target reached"), std::string::npos) << out;
  EXPECT_NE(out.find("path:    collision-free at every tick"), std::string::npos) << out;
  EXPECT_NE(out.find("support: stance supported at every tick"), std::string::npos) << out;
}

// The trap behind a wall: the local agents stall in front of it, the guide (on_stall, which the
// scenario does not even name) leads the manikin round, and the element is seen.
TEST_F(Processes, TheElementBehindTheWallIsSeenWithTheGuideAsProcesses) {
  std::vector<std::unique_ptr<Process>> agents;
  for (auto [kind, id] :
       {std::pair{"attraction", "attraction"}, std::pair{"repulsion", "repulsion"},
        std::pair{"head", "cone"}, std::pair{"visibility", "visual"}, std::pair{"guide", "guide"}})
    agents.push_back(agent(kind, id));
  auto bb = blackboard("run", {std::string(DMU_SCENARIOS_DIR) + "/trap-visibility-wall.yaml"});
  const auto code = bb->wait_exit(280s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_NE(out.find("the guide 'guide' is asked for a plan (1 of"), std::string::npos) << out;
  EXPECT_NE(out.find("view:    target visible"), std::string::npos) << out;
  EXPECT_NE(out.find("path:    collision-free at every tick"), std::string::npos) << out;
  EXPECT_NE(out.find("support: stance supported at every tick"), std::string::npos) << out;
}

// The local minimum of a U, as processes: the session stalls, asks the guide, and finishes.
TEST_F(Processes, AStalledSessionHandsOverToTheGuideAndFinishesAsProcesses) {
  std::vector<std::unique_ptr<Process>> agents;
  for (auto [kind, id] : {std::pair{"attraction", "attraction"},
                          std::pair{"repulsion", "repulsion"}, std::pair{"guide", "guide"}})
    agents.push_back(agent(kind, id));
  auto bb = blackboard("run", {std::string(DMU_TEST_SCENARIOS) + "/minimum-planar-guide.yaml"});
  const auto code = bb->wait_exit(240s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_TRUE(std::regex_search(
      out, std::regex(R"(tick \d+: local minimum \(no progress in 300 ticks\); the guide 'guide' is asked)")))
      << out;
  EXPECT_NE(out.find("result:  target reached"), std::string::npos) << out;
  EXPECT_NE(out.find("path:    collision-free at every tick"), std::string::npos) << out;
}

// The built-in scenario: a planar mobile, an attraction agent and a drift agent in three processes.
TEST_F(Processes, PlanarMobileReachesItsTarget) {
  auto a = agent("attraction", "attraction");
  auto d = agent("constant", "drift");
  auto bb = blackboard("run", {"--builtin", "planar-mobile"});
  const auto code = bb->wait_exit(60s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string out = bb->output();
  EXPECT_NE(out.find("result:  target reached"), std::string::npos) << out;
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_NE(summary.find("result: \"target reached\""), std::string::npos) << summary;
  // Both agents contributed, over DDS, from their own processes; they leave on their own.
  EXPECT_NE(out.find("joined from"), std::string::npos);
  const std::string traj = read_file(dir_ / "run" / "trajectory.csv");
  EXPECT_NE(traj.find("attraction;drift"), std::string::npos);
  EXPECT_TRUE(a->wait_exit(10s));
  EXPECT_TRUE(d->wait_exit(10s));
}

// Four agent processes on the trap check, twice: the same trajectory and view, byte for byte.
TEST_F(Processes, TwoLockstepRunsGiveByteIdenticalTrajectories) {
  std::string first, first_view;
  for (int run = 0; run < 2; ++run) {
    const std::string name = "run" + std::to_string(run);
    std::vector<std::unique_ptr<Process>> agents;
    for (auto [kind, id] :
         {std::pair{"attraction", "attraction"}, std::pair{"repulsion", "repulsion"},
          std::pair{"head", "cone"}, std::pair{"visibility", "visual"}})
      agents.push_back(agent(kind, id));
    // Different session ids: the trajectory must not depend on them either.
    const std::string session = run == 0 ? "first" : "second";
    auto bb = blackboard(name, {"--session-id", session});
    const auto code = bb->wait_exit(60s);
    ASSERT_TRUE(code && *code == 0) << bb->output();
    const std::string traj = read_file(dir_ / name / "trajectory.csv");
    const std::string view = read_file(dir_ / name / "view.csv");
    ASSERT_GT(traj.size(), 1000u);
    if (run == 0) {
      first = traj;
      first_view = view;
    } else {
      EXPECT_TRUE(traj == first) << "trajectories differ between two lockstep runs";
      EXPECT_TRUE(view == first_view) << "views differ between two lockstep runs";
    }
    for (auto& a : agents) a->wait_exit(10s);
  }
}

// SIGKILL of an agent mid-run: the server notices within about 1.5 s, goes on with the other
// agent, takes the restarted agent back, and the session still reaches its target.
TEST_F(Processes, KilledAgentIsNoticedAndTheSessionFinishes) {
  const std::string scenario = std::string(DMU_TEST_SCENARIOS) + "/kill-walk.yaml";
  auto a = agent("attraction", "pull-a");
  auto b = agent("attraction", "pull-b");
  auto bb = blackboard("run", {scenario});
  ASSERT_TRUE(bb->wait_output("session started", 30s)) << bb->output();
  ASSERT_TRUE(bb->wait_output("ticks/s)", 30s)) << bb->output();  // ticking for real

  b->kill(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_TRUE(bb->wait_output("agent 'pull-b' lost", 10s)) << bb->output();
  const double detect =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  std::cout << "SIGKILL of pull-b noticed after " << detect << " s\n";
  EXPECT_LT(detect, 1.5) << "liveliness should notice a dead agent in about a second";
  EXPECT_TRUE(bb->running()) << bb->output();

  auto b2 = agent("attraction", "pull-b");  // the restarted agent rejoins
  ASSERT_TRUE(bb->wait_output("agent 'pull-b' (attraction) joined", 20s, 2)) << bb->output();

  const auto code = bb->wait_exit(120s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_NE(summary.find("id: pull-b, kind: attraction, rate: 2"), std::string::npos) << summary;
  EXPECT_NE(summary.find("joins: 2, losses: 1"), std::string::npos) << summary;
  // After the loss, ticks went on with pull-a alone, and pull-b came back later.
  const std::string traj = read_file(dir_ / "run" / "trajectory.csv");
  const auto lone = traj.find(",pull-a\n");
  ASSERT_NE(lone, std::string::npos);
  EXPECT_NE(traj.find("pull-b\n", lone), std::string::npos) << "pull-b never contributed again";
}

TEST_F(Processes, RealtimeSessionOverDdsReachesItsTarget) {
  auto a = agent("attraction", "attraction");
  auto d = agent("constant", "drift");
  auto bb = blackboard(
      "run", {"--builtin", "planar-mobile", "--mode", "realtime", "--tick-period", "0.002"});
  const auto code = bb->wait_exit(60s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  EXPECT_NE(bb->output().find("(realtime)"), std::string::npos);
  EXPECT_TRUE(a->wait_exit(10s));
}

// SIGTERM: the agent says goodbye and the server takes it out of the schedule at once.
TEST_F(Processes, TerminatedAgentLeavesCleanly) {
  const std::string scenario = std::string(DMU_TEST_SCENARIOS) + "/long-walk.yaml";
  auto a = agent("attraction", "pull-a");
  auto b = agent("attraction", "pull-b");
  auto bb = blackboard("run", {scenario});
  ASSERT_TRUE(bb->wait_output("ticks/s)", 30s)) << bb->output();
  b->kill(SIGTERM);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(bb->wait_output("agent 'pull-b' lost: left", 5s)) << bb->output();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 900ms)
      << "a clean exit is seen before any lease runs out";
  EXPECT_EQ(b->wait_exit(10s), 0) << b->output();
  EXPECT_EQ(bb->wait_exit(120s), 0) << bb->output();
}

// The last row of a trajectory.csv as a configuration of `s`.
Configuration last_configuration(const Scenario& s, const std::string& csv) {
  auto end = csv.find_last_not_of('\n');
  const auto start = csv.rfind('\n', end) + 1;
  std::istringstream row(csv.substr(start, end - start + 1));
  std::string cell;
  std::getline(row, cell, ',');  // tick
  Configuration q = s.start;
  for (auto& actor : q)
    for (auto& v : actor) {
      std::getline(row, cell, ',');
      v = std::stod(cell);
    }
  return q;
}

// Repulsion and attraction in their own processes free a box that starts inside an obstacle;
// the end pose is checked collision-free here, independently of the agents. Without the
// repulsion agent the same session ends in collision.
TEST_F(Processes, RepulsionFreesABoxFromAnObstacle) {
  const std::string file = std::string(DMU_TEST_SCENARIOS) + "/box-in-obstacle.yaml";
  const Scenario s = load_scenario(file);
  ActorCollision check(s.model, 0);
  ASSERT_GT(check.evaluate(s.start).length, 0.0) << "the box must start in collision";
  {
    auto a = agent("attraction", "attraction");
    auto r = agent("repulsion", "repulsion");
    auto bb = blackboard("with", {file});
    const auto code = bb->wait_exit(60s);
    ASSERT_TRUE(code) << bb->output();
    EXPECT_EQ(*code, 0) << bb->output();
    EXPECT_NE(bb->output().find("collision: none"), std::string::npos) << bb->output();
    const auto q = last_configuration(s, read_file(dir_ / "with" / "trajectory.csv"));
    EXPECT_FALSE(check.evaluate(q).colliding());
    EXPECT_LE(goal_distance(s.model, q, *s.goal), s.goal->tolerance);
  }
  {
    std::string text = read_file(file);
    text.erase(text.find("  - {id: repulsion"));
    std::ofstream(dir_ / "alone.yaml") << text;
    auto a = agent("attraction", "attraction");
    auto bb = blackboard("without", {(dir_ / "alone.yaml").string()});
    const auto code = bb->wait_exit(60s);
    ASSERT_TRUE(code) << bb->output();
    EXPECT_NE(*code, 0) << "attraction alone should not end collision-free:\n" << bb->output();
    const auto q = last_configuration(s, read_file(dir_ / "without" / "trajectory.csv"));
    EXPECT_TRUE(check.evaluate(q).colliding());
  }
}

// A scene of over a million triangles reaches an agent process over DDS alone: the agent has
// no file, and its repulsion needs the geometry before it can answer.
TEST_F(Processes, MillionTriangleSceneReachesAnAgent) {
  const std::string file = std::string(DMU_TEST_SCENARIOS) + "/million-triangles.yaml";
  auto r = agent("repulsion", "repulsion");
  auto bb = blackboard("run", {file});
  // A bound on the exit, not a duration: sending and building the million triangles and
  // re-checking the verdict over them took 77 s beside a full ctest -j2, 112 s inside one and
  // more than 120 s inside ctest -j4 (0.97 s of it ticking).
  const auto code = bb->wait_exit(280s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();  // no goal: max ticks is a normal end
  ASSERT_TRUE(r->wait_exit(20s));
  EXPECT_NE(r->output().find("(2 bodies, 1002012 triangles)"), std::string::npos) << r->output();
  const std::string summary = read_file(dir_ / "run" / "summary.yaml");
  EXPECT_NE(summary.find("id: repulsion, kind: repulsion, rate: 1, contributions: 0, late: 0"),
            std::string::npos)
      << summary;
}

// An articulated actor over DDS: the URDF and the link geometry reach the agent, whose
// repulsion on two arm joints frees the forearm from a shelf.
TEST_F(Processes, RepulsionOnJointsFreesTheManikinsArm) {
  const std::string file = std::string(DMU_TEST_SCENARIOS) + "/manikin-arm.yaml";
  const Scenario s = load_scenario(file);
  ActorCollision check(s.model, 0);
  ASSERT_TRUE(check.evaluate(s.start).colliding());
  auto r = agent("repulsion", "repulsion");
  auto bb = blackboard("run", {file});
  const auto code = bb->wait_exit(60s);
  ASSERT_TRUE(code) << bb->output();
  EXPECT_EQ(*code, 0) << bb->output();
  EXPECT_NE(bb->output().find("collision: none (manikin against the scene)"), std::string::npos)
      << bb->output();
  const auto q = last_configuration(s, read_file(dir_ / "run" / "trajectory.csv"));
  EXPECT_FALSE(check.evaluate(q).colliding());
  ASSERT_TRUE(r->wait_exit(20s));
  EXPECT_NE(r->output().find("(16 bodies, 1380 triangles)"), std::string::npos) << r->output();
}

// Two blackboards on one DDS domain would share every topic: the second one stops at once,
// saying why, and the first one's session goes on to its end.
TEST_F(Processes, ASecondBlackboardOnTheDomainStops) {
  const std::string scenario = std::string(DMU_TEST_SCENARIOS) + "/long-walk.yaml";
  auto a = agent("attraction", "pull-a");
  auto b = agent("attraction", "pull-b");
  auto first = blackboard("first", {scenario});
  ASSERT_TRUE(first->wait_output("session started", 30s)) << first->output();
  auto second = blackboard("second", {"--session-id", "intruder"});
  const auto code = second->wait_exit(30s);
  ASSERT_TRUE(code) << second->output();
  EXPECT_EQ(*code, 5) << second->output();
  EXPECT_NE(second->output().find("was there first"), std::string::npos) << second->output();
  EXPECT_EQ(first->wait_exit(120s), 0) << first->output();
  // The agents stayed with the first session: none was lost to the intruder (the guide it gets,
  // never started here, neither).
  const std::string summary = read_file(dir_ / "first" / "summary.yaml");
  EXPECT_EQ(Process::occurrences(summary, "losses: 0"), 3) << summary;
}

TEST_F(Processes, BadScenarioIsAClearErrorAndHelpExists) {
  std::ofstream(dir_ / "bad.yaml") << "name: x\ndelta_pos: -1\n";
  Process bad({DMU_BLACKBOARD_EXE, (dir_ / "bad.yaml").string()}, dir_ / "bad.out");
  const auto code = bad.wait_exit(20s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 1);
  EXPECT_NE(bad.output().find("bad.yaml:2:"), std::string::npos) << bad.output();
  EXPECT_NE(bad.output().find("delta_pos must be > 0"), std::string::npos) << bad.output();

  for (const char* exe : {DMU_BLACKBOARD_EXE, DMU_AGENT_EXE}) {
    Process help({exe, "--help"}, dir_ / "help.out");
    ASSERT_EQ(help.wait_exit(20s), 0);
    EXPECT_NE(help.output().find("Usage"), std::string::npos) << help.output();
  }
  // An agent whose id is not in the scenario says so and exits with 2.
  auto stray = agent("attraction", "stray");
  auto bb = blackboard("run", {"--builtin", "planar-mobile", "--mode", "realtime"});
  const auto stray_code = stray->wait_exit(30s);
  ASSERT_TRUE(stray_code);
  EXPECT_EQ(*stray_code, 2);
  EXPECT_NE(stray->output().find("has no agent with id 'stray'"), std::string::npos)
      << stray->output();
  bb->kill(SIGTERM);
  EXPECT_EQ(bb->wait_exit(20s), 5) << bb->output();  // stopped by request, results written
  EXPECT_TRUE(fs::exists(dir_ / "run" / "summary.yaml"));
}

}  // namespace
}  // namespace dmu::test
