// The operator bridge end to end, as real processes over DDS on a domain of their own:
// dmu-fake-spacenavd -> (libspnav) dmu-operator -> dmu-blackboard, with dmu-agent processes
// where the scenario has automatic agents; the keyboard through a FIFO; recordings replayed.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <regex>
#include <sstream>

#include "dmu/agents/operator_input.hpp"
#include "process_test.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dmu::test::DomainLease;
using dmu::test::Process;
using dmu::test::read_file;

namespace {

struct Row {
  std::uint64_t tick = 0;
  std::vector<double> q;
  std::string contributors;
};

std::vector<Row> read_trajectory(const fs::path& file) {
  std::vector<Row> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (line.back() == ',') cells.emplace_back();
    Row r;
    r.tick = std::stoull(cells.front());
    for (std::size_t i = 1; i + 1 < cells.size(); ++i) r.q.push_back(std::stod(cells[i]));
    r.contributors = cells.back();
    rows.push_back(std::move(r));
  }
  return rows;
}

// The tick of the blackboard's last progress line ("  tick N (M ticks/s)").
std::optional<std::uint64_t> last_progress_tick(const std::string& log) {
  static const std::regex line(R"(\n  tick (\d+) \()");
  std::optional<std::uint64_t> tick;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it)
    tick = std::stoull((*it)[1].str());
  return tick;
}

// Waits until the blackboard's progress lines have reached `tick`.
bool wait_tick(Process& bb, std::uint64_t tick, std::chrono::milliseconds timeout = 20s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (last_progress_tick(bb.output()).value_or(0) >= tick) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

// Waits until the running session's trajectory (flushed at least once a second) shows DOF `k`
// of the mobile beyond `value`: a realtime session on a loaded machine applies only some of the
// bridge's answers, so a number of ticks does not say how far it went.
bool wait_beyond(const fs::path& file, std::size_t k, double value,
                 std::chrono::milliseconds timeout = 30s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    try {
      for (const auto& r : read_trajectory(file))
        if (r.q.size() == 3 && r.q[k] > value) return true;
    } catch (const std::exception&) {
      // a row being written
    }
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

class Operator : public dmu::test::ProcessTest {
 protected:
  void SetUp() override {
    ProcessTest::SetUp();
    domain_text_ = std::to_string(domain_);
    socket_ = (dir_ / "spnav.sock").string();
  }
  void TearDown() override {
    processes_.clear();  // before the folder goes
    ProcessTest::TearDown();
  }

  Process& spawn(std::vector<std::string> argv, const std::string& name,
                 std::vector<std::string> env = {}, const fs::path& input = {}) {
    processes_.push_back(
        std::make_unique<Process>(std::move(argv), dir_ / (name + ".out"), std::move(env), input));
    return *processes_.back();
  }

  Process& daemon(const std::vector<std::string>& script, const std::string& name = "spacenavd") {
    std::string text;
    for (const auto& line : script) text += line + "\n";
    std::ofstream(dir_ / (name + ".txt")) << text;
    Process& d = spawn({DMU_FAKE_SPACENAVD_EXE, "--socket", socket_, "--script",
                        (dir_ / (name + ".txt")).string()},
                       name);
    EXPECT_TRUE(d.wait_output("listening on " + socket_, 10s)) << d.output();
    return d;
  }

  Process& blackboard(const fs::path& scenario, const std::string& results,
                      std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {
        DMU_BLACKBOARD_EXE, scenario.string(),         "--domain",   domain_text_,
        "--results",        (dir_ / results).string(), "--progress", "0.1"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return spawn(argv, results);
  }

  Process& agent(const std::string& kind, const std::string& id) {
    return spawn({DMU_AGENT_EXE, kind, "--id", id, "--domain", domain_text_},
                 id + "-" + domain_text_ + std::to_string(++runs_));
  }

  Process& operator_bridge(std::vector<std::string> extra, const std::string& name = "operator",
                           const fs::path& input = {}) {
    std::vector<std::string> argv = {DMU_OPERATOR_EXE, "--domain", domain_text_};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return spawn(argv, name, {"SPNAV_SOCKET=" + socket_}, input);
  }

  static fs::path scenario(const std::string& name) { return fs::path(DMU_TEST_SCENARIOS) / name; }

  // A lockstep run of minimum-planar-operator.yaml with the operator replaying `recording`.
  int run_minimum(const fs::path& recording, const std::string& results) {
    const fs::path file = scenario("minimum-planar-operator.yaml");
    agent("attraction", "attraction");
    agent("repulsion", "repulsion");
    operator_bridge({"--replay", recording.string()}, "operator-" + results);
    Process& bb = blackboard(file, results);
    const auto code = bb.wait_exit(60s);
    EXPECT_TRUE(code) << bb.output();
    return code.value_or(-1);
  }

  std::string domain_text_;  // for command lines
  std::string socket_;
  int runs_ = 0;
  std::vector<std::unique_ptr<Process>> processes_;
};

// spacenavd's motion events, read by the real libspnav inside dmu-operator, become
// contributions that move the mobile on the blackboard; the bridge records what it applied;
// when spacenavd goes away the input is zeroed at once and the blackboard logs why.
TEST_F(Operator, SpaceMouseDeflectionMovesTheMobileUntilSpacenavdIsLost) {
  Process& d = daemon({"wait-client", "motion 350 0 0 0 0 0"});
  Process& bb = blackboard(scenario("operator-drive.yaml"), "run");
  Process& op = operator_bridge({"--record", (dir_ / "rec.txt").string()});
  ASSERT_TRUE(bb.wait_output("agent 'operator': SpaceMouse: ", 20s)) << bb.output() << op.output();
  // Pushed right at full deflection: x grows by delta_pos (1 cm) a tick, 50 ticks a second.
  ASSERT_TRUE(wait_tick(bb, 100)) << bb.output();
  ASSERT_TRUE(wait_beyond(dir_ / "run" / "trajectory.csv", 0, 0.51)) << bb.output();
  d.kill(SIGKILL);
  ASSERT_TRUE(bb.wait_output("spacenavd lost", 10s)) << bb.output() << op.output();
  const auto lost_at = last_progress_tick(bb.output());
  ASSERT_TRUE(wait_tick(bb, *lost_at + 50)) << bb.output();
  bb.kill(SIGINT);
  ASSERT_EQ(bb.wait_exit(20s), 5) << bb.output();
  EXPECT_EQ(op.wait_exit(20s), 0) << op.output();

  const auto rows = read_trajectory(dir_ / "run" / "trajectory.csv");
  ASSERT_GT(rows.size(), 100u);
  double moved = 0;
  std::uint64_t last_operator = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double dx = rows[i].q[0] - rows[i - 1].q[0];
    if (rows[i].contributors == "operator") {
      EXPECT_NEAR(dx, 0.01, 1e-12) << "tick " << rows[i].tick;
      EXPECT_EQ(rows[i].q[1], 0.0);
      moved += dx;
      last_operator = rows[i].tick;
    } else {
      EXPECT_EQ(dx, 0.0) << "tick " << rows[i].tick;
    }
  }
  EXPECT_GT(moved, 0.5);
  // Zeroed when the loss was seen (progress lines come every 5 ticks), not a lease later.
  EXPECT_LE(last_operator, *lost_at + 15) << bb.output();
  EXPECT_GT(rows.back().tick, last_operator + 40);

  const auto recorded = dmu::load_recording((dir_ / "rec.txt").string());
  ASSERT_GE(recorded.size(), 2u);
  EXPECT_EQ(recorded.front().event.kind, dmu::InputKind::Motion);
  EXPECT_EQ(recorded.front().event.axes[0], 350.0);
  EXPECT_EQ(recorded.back().event, dmu::InputEvent{});  // the deadman's zero
}

// A SpaceMouse unplugged while spacenavd keeps running (spacenavd sends no zero motion then):
// the bridge zeroes its input at the removal event and says so.
TEST_F(Operator, UnpluggedSpaceMouseStopsTheMobile) {
  daemon({"wait-client", "motion 350 0 0 0 0 0", "sleep 1000", "device-remove"});
  Process& bb = blackboard(scenario("operator-drive.yaml"), "run");
  Process& op = operator_bridge({});
  ASSERT_TRUE(bb.wait_output("SpaceMouse removed: input zeroed", 20s))
      << bb.output() << op.output();
  const auto removed_at = last_progress_tick(bb.output());
  ASSERT_TRUE(wait_tick(bb, *removed_at + 30)) << bb.output();
  bb.kill(SIGINT);
  ASSERT_EQ(bb.wait_exit(20s), 5) << bb.output();
  const auto rows = read_trajectory(dir_ / "run" / "trajectory.csv");
  std::uint64_t last_operator = 0;
  for (const auto& r : rows)
    if (r.contributors == "operator") last_operator = r.tick;
  EXPECT_GT(rows.back().q[0], 0.1);
  EXPECT_LE(last_operator, *removed_at + 15) << bb.output();
  EXPECT_GT(rows.back().tick, last_operator + 20);
}

// A killed bridge: its contribution stops with it (every contribution is for one tick), and
// the blackboard reports the agent lost within about a second (its liveliness lease).
TEST_F(Operator, KilledBridgeStopsAtOnceAndIsReportedLost) {
  daemon({"wait-client", "motion 0 0 -350 0 0 0"});
  Process& bb = blackboard(scenario("operator-drive.yaml"), "run");
  Process& op = operator_bridge({});
  ASSERT_TRUE(bb.wait_output("agent 'operator': SpaceMouse: ", 20s)) << bb.output() << op.output();
  ASSERT_TRUE(wait_tick(bb, 60)) << bb.output();
  ASSERT_TRUE(wait_beyond(dir_ / "run" / "trajectory.csv", 1, 0.31)) << bb.output();
  op.kill(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  const auto killed_at = last_progress_tick(bb.output());
  ASSERT_TRUE(bb.wait_output("agent 'operator' lost", 10s)) << bb.output();
  const double detect =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  EXPECT_LT(detect, 3.0);
  ASSERT_TRUE(wait_tick(bb, *killed_at + 100)) << bb.output();
  bb.kill(SIGINT);
  ASSERT_EQ(bb.wait_exit(20s), 5) << bb.output();

  const auto rows = read_trajectory(dir_ / "run" / "trajectory.csv");
  std::uint64_t last_operator = 0;
  for (const auto& r : rows)
    if (r.contributors == "operator") last_operator = r.tick;
  ASSERT_GT(last_operator, 0u);
  // Forward is +y (the cap pushed away from the user, spacenavd's -z).
  EXPECT_GT(rows.back().q[1], 0.3);
  EXPECT_EQ(rows.back().q[0], 0.0);
  EXPECT_LE(last_operator, *killed_at + 15) << "the operator's effect outlived its process";
  const std::string events = read_file(dir_ / "run" / "events.log");
  EXPECT_NE(events.find("agent-lost\toperator"), std::string::npos) << events;
}

// The U-shaped local minimum: the automatic agents alone stall; the operator's recording
// (two intermediate targets at tick 150) gets them to the goal; replayed twice, by tick, the
// lockstep runs are identical byte for byte.
TEST_F(Operator, RecordedOperatorGetsTheAgentsOutOfTheLocalMinimumTheSameWayTwice) {
  std::ofstream(dir_ / "nothing.rec") << "# no operator input\n";
  EXPECT_EQ(run_minimum(dir_ / "nothing.rec", "alone"), 2);
  const fs::path recording = scenario("operator-minimum.rec");
  EXPECT_EQ(run_minimum(recording, "first"), 0);
  EXPECT_EQ(run_minimum(recording, "second"), 0);
  const std::string first = read_file(dir_ / "first" / "trajectory.csv");
  EXPECT_GT(first.size(), 1000u);
  EXPECT_EQ(first, read_file(dir_ / "second" / "trajectory.csv"));
  const std::string events = read_file(dir_ / "first" / "events.log");
  EXPECT_EQ(Process::occurrences(events, "waypoint-reached"), 2) << events;
  EXPECT_NE(events.find("151\twaypoint-added"), std::string::npos) << events;
}

// The two local minima and what an intermediate target does for them, without an operator: the
// scenario's own waypoint (planar, held by the blackboard) or the attraction's via (trap).
TEST_F(Operator, TheLocalMinimaStallAndTheirIntermediateTargetsSolveThem) {
  auto run = [&](const std::string& file, std::vector<std::pair<std::string, std::string>> agents) {
    for (const auto& [kind, id] : agents) agent(kind, id);
    Process& bb = blackboard(scenario(file), file);
    const auto code = bb.wait_exit(60s);
    EXPECT_TRUE(code) << bb.output();
    return code.value_or(-1);
  };
  const std::vector<std::pair<std::string, std::string>> planar = {{"attraction", "attraction"},
                                                                   {"repulsion", "repulsion"}};
  const std::vector<std::pair<std::string, std::string>> manikin = {{"attraction", "attraction"},
                                                                    {"repulsion", "repulsion"},
                                                                    {"head", "cone"},
                                                                    {"visibility", "visual"}};
  EXPECT_EQ(run("minimum-planar.yaml", planar), 2);
  EXPECT_EQ(run("minimum-planar-via.yaml", planar), 0);
  EXPECT_NE(read_file(dir_ / "minimum-planar-via.yaml" / "events.log").find("waypoint-reached"),
            std::string::npos);
  EXPECT_EQ(run("minimum-trap.yaml", manikin), 2);
  EXPECT_EQ(run("minimum-trap-via.yaml", manikin), 0);
}

// The manikin behind a cabinet under the aircraft trap: the operator's intermediate target
// beside the cabinet lets the automatic agents find the view.
TEST_F(Operator, RecordedOperatorSolvesTheTrapLocalMinimum) {
  const fs::path file = scenario("minimum-trap-operator.yaml");
  auto run = [&](const std::string& recording, const std::string& name) {
    agent("attraction", "attraction");
    agent("repulsion", "repulsion");
    agent("head", "cone");
    agent("visibility", "visual");
    operator_bridge({"--replay", scenario(recording).string()}, "operator-" + name);
    Process& bb = blackboard(file, name);
    EXPECT_EQ(bb.wait_exit(60s), 0) << bb.output();
    EXPECT_NE(bb.output().find("view:    target visible"), std::string::npos) << bb.output();
  };
  // An intermediate target from the operator's list.
  run("operator-trap.rec", "target");
  const std::string events = read_file(dir_ / "target" / "events.log");
  EXPECT_NE(events.find("waypoint-reached"), std::string::npos) << events;
  // The operator driving the manikin past the cabinet: a recording made with --record of a
  // live session (the fake spacenavd as the device).
  run("operator-trap-drive.rec", "drive");
  std::size_t driven = 0;
  for (const auto& r : read_trajectory(dir_ / "drive" / "trajectory.csv"))
    driven += r.contributors.find("operator") != std::string::npos;
  EXPECT_GT(driven, 100u);
}

// A session driven live becomes a regression test: the recording of a realtime session driven
// through spacenavd, replayed by tick in lockstep, moves the mobile the same way.
TEST_F(Operator, RecordingOfALiveSessionReplaysInLockstep) {
  // The button press is one contribution: when the bridge's answer to that tick comes after the
  // tick has ended (realtime ticks do not wait; the bridge also writes its recording then), the
  // blackboard refuses it as stale and the placement is lost with it. Such a live run shows
  // nothing to replay; it is run again, up to three times, and only for that reason.
  std::string name;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    name = "live-" + std::to_string(attempt);
    socket_ = (dir_ / ("spnav-" + std::to_string(attempt) + ".sock")).string();
    daemon({"wait-client", "motion 350 0 0 0 0 0", "sleep 400", "motion 0 0 -350 0 100 0",
            "sleep 400", "press 0", "release 0", "motion 0 0 0 0 0 0"},
           name + "-spacenavd");
    Process& bb = blackboard(scenario("operator-drive.yaml"), name);
    Process& op = operator_bridge({"--record", (dir_ / (name + ".rec")).string()}, name + "-op");
    // The tick the bridge took the press at, from its recording (written as it applies input).
    std::optional<std::uint64_t> pressed;
    for (auto until = std::chrono::steady_clock::now() + 20s;
         !pressed && std::chrono::steady_clock::now() < until; std::this_thread::sleep_for(10ms)) {
      try {
        for (const auto& e : dmu::load_recording((dir_ / (name + ".rec")).string()))
          if (e.event.kind == dmu::InputKind::Press) pressed = e.tick;
      } catch (const std::exception&) {
        // not written yet
      }
    }
    ASSERT_TRUE(pressed) << bb.output() << op.output();
    // The placement is logged at the press's tick, before the progress line 10 ticks later.
    ASSERT_TRUE(wait_tick(bb, *pressed + 10)) << bb.output();
    const bool placed = bb.output().find("placed by operator (here)") != std::string::npos;
    ASSERT_TRUE(wait_tick(bb, last_progress_tick(bb.output()).value_or(0) + 20)) << bb.output();
    bb.kill(SIGINT);
    ASSERT_EQ(bb.wait_exit(20s), 5) << bb.output();
    ASSERT_EQ(op.wait_exit(20s), 0) << op.output();
    if (placed) break;
    // Lost only if the live session refused some of the bridge's answers as stale.
    std::smatch m;
    const std::string summary = read_file(dir_ / name / "summary.yaml");
    ASSERT_TRUE(std::regex_search(summary, m, std::regex("\"stale tick\": (\\d+)"))) << summary;
    ASSERT_GT(std::stoi(m[1].str()), 0)
        << "the press at tick " << *pressed << " was not placed, and no answer was stale\n"
        << bb.output();
    std::cout << "[ info ] " << name << ": the press at tick " << *pressed
              << " came in a stale answer; the live run again\n";
    ASSERT_LT(attempt, 3) << "three live runs lost their press in a stale answer";
  }
  const auto live = read_trajectory(dir_ / name / "trajectory.csv");

  // The same scene in lockstep, as long as the live run.
  std::string yaml = read_file(scenario("operator-drive.yaml"));
  yaml = std::regex_replace(yaml, std::regex("mode: realtime"), "mode: lockstep");
  yaml = std::regex_replace(yaml, std::regex(R"(max_ticks: \d+)"),
                            "max_ticks: " + std::to_string(live.back().tick));
  std::ofstream(dir_ / "lockstep.yaml") << yaml;
  operator_bridge({"--replay", (dir_ / (name + ".rec")).string()}, "replay");
  Process& replay = blackboard(dir_ / "lockstep.yaml", "replayed");
  ASSERT_EQ(replay.wait_exit(60s), 0) << replay.output();
  const auto replayed = read_trajectory(dir_ / "replayed" / "trajectory.csv");
  ASSERT_EQ(replayed.size(), live.size());
  // Every motion the live session applied, at the tick it applied it. Realtime ticks (20 ms)
  // do not wait: on a loaded machine the live bridge answered some tick after it had ended
  // (refused as stale) or never saw its state (it takes the newest), so that tick moved nothing
  // live; the replay, in lockstep, answers every tick. Those ticks aside the moves are the same,
  // and where live missed none the trajectories are the same value for value.
  const auto turn = [](double a, double b) {  // theta is continuous: the step across +-pi
    return std::remainder(a - b, 2 * std::numbers::pi);
  };
  std::size_t applied = 0, missed = 0;
  EXPECT_EQ(replayed[0].q, live[0].q);
  for (std::size_t i = 1; i < live.size(); ++i) {
    ASSERT_EQ(replayed[i].tick, live[i].tick);
    const auto& l = live[i].q;
    const auto& lb = live[i - 1].q;
    const auto& r = replayed[i].q;
    const auto& rb = replayed[i - 1].q;
    if (live[i].contributors != "operator") {  // row i holds the contributions of tick i - 1
      EXPECT_EQ(l, lb) << "tick " << live[i].tick << ": moved live without the operator";
      missed += r != rb;
      continue;
    }
    ++applied;
    EXPECT_EQ(replayed[i].contributors, "operator") << "tick " << live[i].tick;
    for (std::size_t k = 0; k < 2; ++k)
      EXPECT_NEAR(r[k] - rb[k], l[k] - lb[k], 1e-12) << "tick " << live[i].tick << ", DOF " << k;
    EXPECT_NEAR(turn(r[2], rb[2]), turn(l[2], lb[2]), 1e-12) << "tick " << live[i].tick;
  }
  EXPECT_GT(applied, 0u);  // however few a loaded machine let through
  if (missed == 0) {
    for (std::size_t i = 0; i < live.size(); ++i)
      EXPECT_EQ(replayed[i].q, live[i].q) << "tick " << live[i].tick;
  }
  std::cout << "[ info ] " << applied << " operator moves applied live, " << missed
            << " ticks moved only in the replay (answered late or skipped live)\n";
  const std::string events = read_file(dir_ / "replayed" / "events.log");
  EXPECT_NE(events.find("placed by operator (here)"), std::string::npos) << events;
}

// Several bridges in one session, each driving its own actor or the same one: every
// contribution is normalised to delta_pos and the blackboard sums them.
TEST_F(Operator, SeveralBridgesDriveTheirOwnActorOrTheSameOne) {
  auto recording = [&](const std::string& name, const std::string& lines) {
    std::ofstream(dir_ / name) << lines;
    return (dir_ / name).string();
  };
  // op-a pushes mobile-a right, op-c pushes it forward until tick 25, op-b pushes mobile-b
  // forward: spacenavd's +x is right, -z forward.
  const auto a = recording("a.rec", "0 0 motion 350 0 0 0 0 0\n");
  const auto b = recording("b.rec", "0 0 motion 0 0 -350 0 0 0\n");
  const auto c = recording("c.rec", "0 0 motion 0 0 -200 0 0 0\n25 0.5 motion 0 0 0 0 0 0\n");
  operator_bridge({"--id", "op-a", "--replay", a}, "op-a");
  operator_bridge({"--id", "op-b", "--replay", b}, "op-b");
  operator_bridge({"--id", "op-c", "--replay", c}, "op-c");
  Process& bb = blackboard(scenario("two-operators.yaml"), "run");
  ASSERT_EQ(bb.wait_exit(60s), 0) << bb.output();
  const auto rows = read_trajectory(dir_ / "run" / "trajectory.csv");
  ASSERT_EQ(rows.back().tick, 50u);
  const auto& q = rows.back().q;  // mobile-a x y theta, mobile-b x y theta
  EXPECT_NEAR(q[0], 0.50, 1e-9);  // op-a, 50 ticks
  EXPECT_NEAR(q[1], 0.25, 1e-9);  // op-c, 25 ticks: its own full step, not a share of op-a's
  EXPECT_NEAR(q[3], 5.00, 1e-9);
  EXPECT_NEAR(q[4], 0.50, 1e-9);  // op-b, 50 ticks
  EXPECT_EQ(rows[10].contributors, "op-a;op-b;op-c");
  EXPECT_EQ(rows[40].contributors, "op-a;op-b");
}

// The keyboard of a terminal (here a FIFO): d pushes right, space stops, p places an
// intermediate target where the mobile stands.
TEST_F(Operator, KeyboardDrivesTheMobileAndPlacesATarget) {
  const fs::path fifo = dir_ / "keys";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Process& bb = blackboard(scenario("operator-drive.yaml"), "run");
  Process& op = operator_bridge({"--input", "keyboard", "--key-hold", "0.3"}, "operator", fifo);
  const int keys = ::open(fifo.c_str(), O_WRONLY);
  ASSERT_GE(keys, 0);
  ASSERT_TRUE(bb.wait_output("agent 'operator': keyboard", 20s)) << bb.output() << op.output();
  auto press = [&](const char* k) { ASSERT_EQ(::write(keys, k, 1), 1); };
  for (int i = 0; i < 5; ++i) {
    press("d");
    std::this_thread::sleep_for(100ms);  // a key's auto-repeat, 10 per second
  }
  press(" ");
  // A key's answer that comes after its 20 ms tick is refused as stale, and a placement with
  // it (seen on a loaded machine): p again, until the blackboard has placed one.
  bool placed = false;
  for (int n = 0; n < 5 && !placed; ++n) {
    press("p");
    ASSERT_TRUE(wait_tick(bb, last_progress_tick(bb.output()).value_or(0) + 25)) << bb.output();
    placed = bb.output().find("placed by operator (here)") != std::string::npos;
  }
  ASSERT_TRUE(placed) << bb.output();
  ::close(keys);  // the terminal closes: the bridge zeroes its input and says so
  ASSERT_TRUE(bb.wait_output("keyboard input closed", 20s)) << bb.output() << op.output();
  bb.kill(SIGINT);
  ASSERT_EQ(bb.wait_exit(20s), 5) << bb.output();
  const auto rows = read_trajectory(dir_ / "run" / "trajectory.csv");
  EXPECT_GT(rows.back().q[0], 0.1);
  EXPECT_EQ(rows.back().q[1], 0.0);
}

// A remote operator: the bridge on another host (a network namespace) of a network that carries
// no multicast joins the session through the unicast peers of a DDS profile like
// deploy/dds/unicast-peers.xml. Without the profile nothing is discovered there at all.
TEST_F(Operator, RemoteBridgeJoinsThroughUnicastPeers) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root for network namespaces";
  std::string ip;
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
    if (::access(p, X_OK) == 0) ip = p;
  if (ip.empty() || std::system("command -v nft > /dev/null") != 0)
    GTEST_SKIP() << "needs iproute2 and nftables";
  const std::string hosts = DMU_NETNS_HOSTS;
  const std::string prefix = "dmuop" + domain_text_;
  // A container without CAP_NET_ADMIN cannot make namespaces at all: nothing to test there.
  const std::string probe = ip + " netns add " + prefix + "-probe 2>/dev/null && " + ip +
                            " netns del " + prefix + "-probe";
  if (std::system(probe.c_str()) != 0) GTEST_SKIP() << "this machine cannot make namespaces";
  const std::string net = domain_text_;  // one test network per leased domain
  ASSERT_EQ(std::system((hosts + " up " + prefix + " 2 " + net + " --no-multicast").c_str()), 0);
  struct Down {
    std::string cmd;
    ~Down() { [[maybe_unused]] int rc = std::system(cmd.c_str()); }
  } down{hosts + " down " + prefix};

  std::string profile = read_file(fs::path(DMU_DEPLOY_DIR) / "dds" / "unicast-peers.xml");
  profile = std::regex_replace(profile, std::regex("127\\.0\\.0\\.1"), "10.77." + net + ".1");
  profile = std::regex_replace(profile, std::regex("192\\.0\\.2\\.10"), "10.77." + net + ".2");
  std::ofstream(dir_ / "peers.xml") << profile;
  std::string yaml = read_file(scenario("minimum-planar-operator.yaml"));
  yaml = std::regex_replace(yaml, std::regex("\nstop:"), "\nstartup_timeout: 4\nstop:");
  std::ofstream(dir_ / "remote.yaml") << yaml;

  auto session = [&](const std::string& name, bool with_profile) {
    std::vector<std::string> env;
    if (with_profile) env.push_back("DMU_DDS_PROFILE=" + (dir_ / "peers.xml").string());
    auto on = [&](int host, std::vector<std::string> argv, const std::string& out) -> Process& {
      argv.insert(argv.begin(), {ip, "netns", "exec", prefix + "-h" + std::to_string(host)});
      return spawn(argv, name + "-" + out, env);
    };
    Process& bb = on(1,
                     {DMU_BLACKBOARD_EXE, (dir_ / "remote.yaml").string(), "--domain", domain_text_,
                      "--results", (dir_ / name).string()},
                     "blackboard");
    on(1, {DMU_AGENT_EXE, "attraction", "--domain", domain_text_}, "attraction");
    on(1, {DMU_AGENT_EXE, "repulsion", "--domain", domain_text_}, "repulsion");
    Process& op = on(2,
                     {DMU_OPERATOR_EXE, "--domain", domain_text_, "--replay",
                      scenario("operator-minimum.rec").string()},
                     "operator");
    const auto code = bb.wait_exit(60s);
    EXPECT_TRUE(code) << bb.output();
    return std::pair{code.value_or(-1), bb.output() + op.output()};
  };
  const auto [alone, alone_log] = session("multicast-only", false);
  EXPECT_EQ(alone, 4) << alone_log;  // no agent joined: the network carries no multicast
  processes_.clear();
  const auto [remote, remote_log] = session("unicast-peers", true);
  EXPECT_EQ(remote, 0) << remote_log;
  const std::string events = read_file(dir_ / "unicast-peers" / "events.log");
  EXPECT_EQ(Process::occurrences(events, "waypoint-reached"), 2) << events;
}

TEST_F(Operator, HelpAndBadInput) {
  Process& help = operator_bridge({"--help"}, "help");
  EXPECT_EQ(help.wait_exit(10s), 0);
  EXPECT_NE(help.output().find("--replay"), std::string::npos) << help.output();
  std::ofstream(dir_ / "bad.rec") << "12 0.5 motion 1 2 3\n";
  Process& bad = operator_bridge({"--replay", (dir_ / "bad.rec").string()}, "bad");
  EXPECT_EQ(bad.wait_exit(10s), 2);
  EXPECT_NE(bad.output().find("bad.rec:1: motion needs six finite axis values"), std::string::npos)
      << bad.output();
  Process& map = operator_bridge({"--map", "tq:x"}, "map");
  EXPECT_EQ(map.wait_exit(10s), 2);
  EXPECT_NE(map.output().find("unknown axis 'tq'"), std::string::npos) << map.output();
}

}  // namespace
