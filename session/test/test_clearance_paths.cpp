// The shipped scenarios with the repulsion's clearance mode: each run in process to its end and
// its recorded trajectory judged again here, independently of the session's own path check —
// every actor against the scene at every tick and at sub-steps between ticks — with the least
// clearance it keeps from anything but the floor it stands on.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <thread>

#include "agent_thread.hpp"
#include "dmu/agents/operator.hpp"
#include "dmu/agents/operator_input.hpp"
#include "path_clearance.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

// The operator agent on a thread, replaying a recording by tick.
struct ReplayThread {
  InProcessBus::Agent bus;
  ReplayInput input;
  std::atomic<bool> stop{false};
  std::thread thread;
  ReplayThread(InProcessBus& b, const std::string& id, std::vector<RecordedEvent> events)
      : bus(b), input(std::move(events), ReplayInput::Clock::Ticks) {
    thread = std::thread([this, id] {
      AgentOptions o;
      o.id = id;
      o.kind = "operator";
      o.host = "test";
      o.make = [this](const SessionDescription& d,
                      std::size_t index) -> std::unique_ptr<AgentAlgorithm> {
        return std::make_unique<OperatorAgent>(d, index, operator_params(d, index), input);
      };
      run_agent(bus, o, stop);
    });
  }
  ReplayThread(const ReplayThread&) = delete;
  ReplayThread& operator=(const ReplayThread&) = delete;
  ~ReplayThread() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

struct PathRun {
  SessionResult result;
  test::PathJudgement path;
  double off_support = std::numeric_limits<double>::infinity();  // metres
  std::string off_support_pair;
};

// Least clearance over the rows from pairs other than a body resting (within 1 mm) on the
// level of another's top: the feet on the floor, which the clearance itself reports.
void off_supports(const Scenario& s, const test::TrajectoryRows& rows, PathRun& run) {
  std::vector<ClearanceResult> near;
  for (std::size_t a = 0; a < s.model.actors.size(); ++a) {
    const ActorClearance c(s.model, a);
    if (!c.has_geometry()) continue;
    for (const auto& q : rows.q) {
      c.near_pairs(q, 0.5, near);
      for (const auto& p : near) {
        const double gap = p.box_a.min().z() - p.box_b.max().z();
        if (gap >= -1e-9 && gap < 1e-3) continue;
        if (p.distance < run.off_support) {
          run.off_support = p.distance;
          run.off_support_pair =
              s.model.bodies[p.body_a].name + " x " + s.model.bodies[p.body_b].name;
        }
      }
    }
  }
}

PathRun run(const Scenario& s, const std::string& name,
            const std::vector<std::pair<std::string, fs::path>>& recordings = {}) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  SessionOptions o;
  o.session_id = name;
  o.results_dir =
      fs::path(::testing::TempDir()) / ("dmu-clearance-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(o.results_dir);
  PathRun r;
  {
    Session session(s, server, o);
    std::vector<std::unique_ptr<test::AgentThread>> agents;
    std::vector<std::unique_ptr<ReplayThread>> operators;
    for (const auto& a : s.agents) {
      if (a.kind != "operator") {
        agents.push_back(std::make_unique<test::AgentThread>(bus, a.id, a.kind));
        continue;
      }
      std::vector<RecordedEvent> events;
      for (const auto& [id, file] : recordings)
        if (id == a.id) events = load_recording(file);
      operators.push_back(std::make_unique<ReplayThread>(bus, a.id, std::move(events)));
    }
    std::atomic<bool> stop{false};
    r.result = session.run(stop);
  }
  const auto rows = test::read_trajectory(s, o.results_dir / "trajectory.csv");
  r.path = test::judge_path(s, rows);
  off_supports(s, rows, r);
  std::cout << "[ clearance ] " << s.name << ": " << r.result.ticks << " ticks, least clearance "
            << r.path.min_clearance * 1000 << " mm (" << r.path.min_pair << "), off supports "
            << r.off_support * 1000 << " mm (" << r.off_support_pair << ")\n";
  fs::remove_all(o.results_dir);
  return r;
}

void expect_clear(const PathRun& r, double least_off_support) {
  EXPECT_EQ(r.result.reason, StopReason::TargetReached);
  EXPECT_TRUE(r.path.clear()) << r.path.colliding_rows << " rows, " << r.path.colliding_substeps
                              << " sub-steps from tick " << r.path.first_colliding << " ("
                              << r.path.first_pair << ")";
  EXPECT_GT(r.path.min_clearance, 0.0);
  EXPECT_GE(r.off_support, least_off_support) << r.off_support_pair;
}

TEST(ClearancePaths, TrapVisibility) {
  const Scenario s = load_scenario(fs::path(DMU_SCENARIOS_DIR) / "trap-visibility.yaml");
  expect_clear(run(s, "trap"), 0.02);
}

TEST(ClearancePaths, RobotWall) {
  const Scenario s = load_scenario(fs::path(DMU_SCENARIOS_DIR) / "robot-wall.yaml");
  expect_clear(run(s, "robot-wall"), 0.005);
}

TEST(ClearancePaths, BottleTrap) {
  const Scenario s = load_scenario(fs::path(DMU_SCENARIOS_DIR) / "bottle-trap.yaml");
  expect_clear(run(s, "bottle"), 0.01);
}

TEST(ClearancePaths, CooperativeWithItsOperators) {
  const fs::path dir = fs::path(DMU_SCENARIOS_DIR);
  const Scenario s = load_scenario(dir / "cooperative.yaml");
  expect_clear(run(s, "cooperative",
                   {{"op-cart", dir / "cooperative" / "op-cart.rec"},
                    {"op-crate", dir / "cooperative" / "op-crate.rec"}}),
               0.02);
}

// The local minima the paper's operator help is for stay local minima, now clear of the walls.
TEST(ClearancePaths, TheLocalMinimaStayAndKeepClear) {
  for (const char* file : {"minimum-planar.yaml", "minimum-trap.yaml"}) {
    const Scenario s = load_scenario(fs::path(DMU_TEST_SCENARIOS) / file);
    const PathRun r = run(s, s.name);
    EXPECT_EQ(r.result.reason, StopReason::Stall) << file;
    EXPECT_TRUE(r.path.clear()) << file << ": from tick " << r.path.first_colliding << " ("
                                << r.path.first_pair << ")";
    EXPECT_GT(r.off_support, 0.01) << file << ": " << r.off_support_pair;
  }
}

}  // namespace
}  // namespace dmu
