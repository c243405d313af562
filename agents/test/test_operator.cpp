// The operator: the input-recording format, the device-to-DOF mapping, the operator agent and
// its input sources, the intermediate targets (waypoints) it places in the blackboard, the
// attraction agent that follows them, and whole in-process sessions replayed from a recording.
// Deterministic: no sleeps, no DDS; sessions run lockstep on threads over InProcessBus.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "agent_thread.hpp"
#include "dmu/agents/agent_runtime.hpp"
#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/operator.hpp"
#include "dmu/agents/operator_input.hpp"
#include "dmu/blackboard/blackboard.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/protocol/messages.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

InputEvent motion(double tx, double ty, double tz, double rx, double ry, double rz) {
  InputEvent e;
  e.kind = InputKind::Motion;
  e.axes = {tx, ty, tz, rx, ry, rz};
  return e;
}

InputEvent press(int button) {
  InputEvent e;
  e.kind = InputKind::Press;
  e.button = button;
  return e;
}

InputEvent release(int button) {
  InputEvent e;
  e.kind = InputKind::Release;
  e.button = button;
  return e;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The message of the exception `f` throws as E; fails the test when it throws nothing.
template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "nothing was thrown";
  return {};
}

double delta_of(const Contribution& c, const std::string& dof) {
  for (const auto& [n, v] : c.deltas)
    if (n == dof) return v;
  return 0.0;
}

bool drives(const Contribution& c, const std::string& dof) {
  for (const auto& [n, v] : c.deltas)
    if (n == dof) return true;
  return false;
}

// ================================================================ the recording format

std::vector<RecordedEvent> parse_text(const std::string& text,
                                      const std::string& source = "t.rec") {
  std::istringstream in(text);
  return parse_recording(in, source);
}

std::string parse_error(const std::string& text) {
  return message_of<InputFileError>([&] { parse_text(text, "bad.rec"); });
}

TEST(OperatorRecording, AValidFileWithCommentsAndBlankLinesParses) {
  const auto events = parse_text(
      "# dmu-operator input recording\n"
      "\n"
      "0 0.000 motion 10 -20 30.5 0 0 -350   # a comment after the event\n"
      "   \t  \n"
      "# 99 9.0 press 3 (commented out)\n"
      "4 0.040 press 1\n"
      "4 0.050 release 1\n"
      "12 1.5 motion 0 0 0 0 0 0\n");
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0], (RecordedEvent{0, 0.0, motion(10, -20, 30.5, 0, 0, -350)}));
  EXPECT_EQ(events[1], (RecordedEvent{4, 0.04, press(1)}));
  EXPECT_EQ(events[2], (RecordedEvent{4, 0.05, release(1)}));
  EXPECT_EQ(events[3], (RecordedEvent{12, 1.5, motion(0, 0, 0, 0, 0, 0)}));
  EXPECT_TRUE(parse_text("").empty());
  EXPECT_TRUE(parse_text("# nothing but a comment\n\n").empty());
}

TEST(OperatorRecording, TheTestsRecordingLoadsFromItsFile) {
  const auto events = load_recording(DMU_TEST_SCENARIOS "/operator-minimum.rec");
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0], (RecordedEvent{150, 3.0, press(1)}));
  EXPECT_EQ(events[3], (RecordedEvent{150, 3.3, release(1)}));
  const std::string missing = message_of<InputFileError>(
      [] { load_recording(DMU_TEST_SCENARIOS "/no-such-recording.rec"); });
  EXPECT_TRUE(contains(missing, "no-such-recording.rec")) << missing;
}

TEST(OperatorRecording, WriteThenParseGivesTheSameEventsWithMillisecondTimes) {
  const std::vector<RecordedEvent> written = {
      {0, 0.0, motion(0, 0, 0, 0, 0, 0)},
      {0, 0.0004, motion(350, -350, 12, -1, 0, 7)},
      {3, 0.0126, press(0)},
      {3, 0.25, release(0)},
      {7, 1.23449, motion(0.5, -0.25, 1e-3, 123.456789, -2.5e-7, 349.99)},  // non-integers
      {7, 2.0, press(63)},
      {1000000, 12345.6789, release(63)},
  };
  std::stringstream file;
  write_recording_header(file);
  for (const auto& e : written) write_recorded_event(file, e);
  // One line per event, after the header (a comment).
  const std::string text = file.str();
  EXPECT_EQ(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')),
            written.size() + 1);
  EXPECT_EQ(text.rfind('#', 0), 0u);
  EXPECT_TRUE(contains(text, "3 0.013 press 0\n")) << text;
  EXPECT_TRUE(contains(text, "0 0.000 motion 350 -350 12 -1 0 7\n")) << text;  // integers stay so
  const auto read = parse_text(text);
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].tick, written[i].tick) << i;
    EXPECT_EQ(read[i].event, written[i].event) << i;  // axes exactly: shortest round-trip text
    EXPECT_NEAR(read[i].time, written[i].time, 0.0005 + 1e-9) << i;
    EXPECT_EQ(read[i].time, std::round(read[i].time * 1000) / 1000) << i;
  }
}

struct BadLine {
  std::string text;    // the whole file
  std::string where;   // "bad.rec:N"
  std::string reason;  // a part of the message
};

TEST(OperatorRecording, EveryErrorNamesTheSourceLineAndTheReason) {
  const std::string ok = "# header\n1 0.5 press 0\n";  // lines 1 and 2
  const std::vector<BadLine> cases = {
      {ok + "0 0.6 press 0\n", "bad.rec:3: ", "ticks must not decrease"},
      {ok + "1 0.4 press 0\n", "bad.rec:3: ", "times must not decrease"},
      {ok + "\n2 0.6 wiggle 0\n", "bad.rec:4: ", "unknown event kind 'wiggle'"},
      {"0 0 motion 1 2 nan 4 5 6\n", "bad.rec:1: ", "motion needs six finite axis values"},
      {"0 0 motion 1 2 3 inf 5 6\n", "bad.rec:1: ", "motion needs six finite axis values"},
      {"0 0 motion 1 2 3 4 5 -inf\n", "bad.rec:1: ", "motion needs six finite axis values"},
      {"0 0 motion 1 2 3 4 5\n", "bad.rec:1: ", "motion needs six finite axis values"},
      {"0 0 motion 1 2 3 4 5 6 7\n", "bad.rec:1: ", "unexpected '7' after the event"},
      {ok + "2 0.6 press 1 2\n", "bad.rec:3: ", "unexpected '2' after the event"},
      {"0 0 press\n", "bad.rec:1: ", "a button number in 0..63 is needed"},
      {"0 0 press one\n", "bad.rec:1: ", "a button number in 0..63 is needed"},
      {"0 0 release 64\n", "bad.rec:1: ", "a button number in 0..63 is needed"},
      {"0 0 press -1\n", "bad.rec:1: ", "a button number in 0..63 is needed"},
      {"0 -0.5 press 0\n", "bad.rec:1: ", "the time must be a finite number of seconds >= 0"},
      {"0 nan press 0\n", "bad.rec:1: ", "the time must be a finite number of seconds >= 0"},
      {"0 inf press 0\n", "bad.rec:1: ", "the time must be a finite number of seconds >= 0"},
      {"-1 0 press 0\n", "bad.rec:1: ", "the tick must be a whole number >= 0"},
      {"1.5 0 press 0\n", "bad.rec:1: ", "the tick must be a whole number >= 0"},
      {"0 0\n", "bad.rec:1: ", "no event kind"},
  };
  for (const auto& c : cases) {
    const std::string m = parse_error(c.text);
    EXPECT_EQ(m.rfind(c.where, 0), 0u) << "file:\n" << c.text << "message: " << m;
    EXPECT_TRUE(contains(m, c.reason)) << "file:\n" << c.text << "message: " << m;
    // The offending line is quoted, with the format expected.
    const std::string last_line = c.text.substr(c.text.rfind('\n', c.text.size() - 2) + 1);
    EXPECT_TRUE(contains(m, "(line: '" + last_line.substr(0, last_line.size() - 1) + "'")) << m;
    EXPECT_TRUE(contains(m, "expected 'TICK TIME motion TX TY TZ RX RY RZ'")) << m;
  }
}

// ================================================================ the device-to-DOF mapping

TEST(OperatorBindings, PlanarDefaultsAreTxToXMinusTzToYAndRyToTheta) {
  const auto b = default_bindings({"x", "y", "theta"});
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[0].dof, "x");
  EXPECT_EQ(b[0].axis, 0);  // tx
  EXPECT_EQ(b[0].weight, 1.0);
  EXPECT_EQ(b[1].dof, "y");
  EXPECT_EQ(b[1].axis, 2);  // tz
  EXPECT_EQ(b[1].weight, -1.0);
  EXPECT_EQ(b[2].dof, "theta");
  EXPECT_EQ(b[2].axis, 4);  // ry
  EXPECT_EQ(b[2].weight, 1.0);
  // Only the DOFs asked for; none without a natural axis.
  EXPECT_EQ(default_bindings({"y"}).size(), 1u);
  EXPECT_TRUE(default_bindings({"shoulder", "elbow"}).empty());
}

// spacenavd: x right, y up, z toward the user; world: x right, y forward, z up. The world axes
// in device axes form a rotation matrix (orthonormal, det +1), and because it is proper the
// rotation axes (pseudo-vectors) map exactly as the translations do.
TEST(OperatorBindings, SixDofDefaultsAreAProperRotationOfTheDeviceFrame) {
  const auto b = default_bindings({"x", "y", "z", "roll", "pitch", "yaw"});
  ASSERT_EQ(b.size(), 6u);
  double translation[3][3] = {};  // [world x y z][device tx ty tz]
  double rotation[3][3] = {};     // [world roll pitch yaw][device rx ry rz]
  const std::vector<std::string> world_t = {"x", "y", "z"}, world_r = {"roll", "pitch", "yaw"};
  for (const auto& binding : b) {
    for (int w = 0; w < 3; ++w) {
      if (binding.dof == world_t[static_cast<std::size_t>(w)]) {
        ASSERT_LT(binding.axis, 3) << binding.dof;
        translation[w][binding.axis] += binding.weight;
      }
      if (binding.dof == world_r[static_cast<std::size_t>(w)]) {
        ASSERT_GE(binding.axis, 3) << binding.dof;
        rotation[w][binding.axis - 3] += binding.weight;
      }
    }
  }
  const double(&m)[3][3] = translation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += m[i][k] * m[j][k];
      EXPECT_EQ(dot, i == j ? 1.0 : 0.0) << i << " " << j;  // orthonormal
      EXPECT_EQ(rotation[i][j], translation[i][j]) << i << " " << j;
    }
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                     m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  EXPECT_EQ(det, 1.0);
  // The frames as the header states them: tx -> x, -tz -> y, ty -> z.
  EXPECT_EQ(translation[0][0], 1.0);
  EXPECT_EQ(translation[1][2], -1.0);
  EXPECT_EQ(translation[2][1], 1.0);
}

TEST(OperatorBindings, ParseReadsSignsAndWeights) {
  const auto b = parse_bindings("tx:x,-tz:y,ry:theta");
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[0].axis, 0);
  EXPECT_EQ(b[0].dof, "x");
  EXPECT_EQ(b[0].weight, 1.0);
  EXPECT_EQ(b[1].axis, 2);
  EXPECT_EQ(b[1].dof, "y");
  EXPECT_EQ(b[1].weight, -1.0);
  EXPECT_EQ(b[2].axis, 4);
  EXPECT_EQ(b[2].dof, "theta");
  EXPECT_EQ(b[2].weight, 1.0);

  const auto w = parse_bindings("-0.5ry:theta,2.5rz:yaw,+ty:z,0.25rx:roll");
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[0].axis, 4);
  EXPECT_EQ(w[0].weight, -0.5);
  EXPECT_EQ(w[1].axis, 5);
  EXPECT_EQ(w[1].weight, 2.5);
  EXPECT_EQ(w[2].axis, 1);
  EXPECT_EQ(w[2].weight, 1.0);
  EXPECT_EQ(w[3].axis, 3);
  EXPECT_EQ(w[3].weight, 0.25);
  // Every axis name, in spacenavd's order.
  const auto& names = axis_names();
  for (int a = 0; a < 6; ++a) {
    const auto one = parse_bindings(names[static_cast<std::size_t>(a)] + ":q");
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(one[0].axis, a);
  }
}

TEST(OperatorBindings, ParseErrorsSayWhatIsWrong) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"tq:x", "unknown axis 'tq'"},
      {"x:x", "unknown axis 'x'"},
      {"tx:x,-rw:y", "unknown axis 'rw'"},
      {"tx-x", "'tx-x' is not AXIS:DOF"},
      {"tx:x,ty", "'ty' is not AXIS:DOF"},
      {"tx:", "'tx:' is not AXIS:DOF"},
      {"", "the axis map is empty"},
      {",", "empty entry in the axis map"},
      {"tx:x,,ty:y", "empty entry in the axis map 'tx:x,,ty:y'"},
      {"abctx:x", "'abc' is not a weight"},
      {"0.5.5tx:x", "'0.5.5' is not a weight"},
      {"1e999tx:x", "'1e999' is not a weight"},
      {"nantx:x", "'nan' is not a weight"},
      {"-inftx:x", "'-inf' is not a weight"},
  };
  for (const auto& [text, reason] : cases) {
    const std::string m = message_of<std::invalid_argument>([&] { parse_bindings(text); });
    EXPECT_TRUE(contains(m, reason)) << "'" << text << "': " << m;
  }
}

// ================================================================ the operator agent

// A planar mobile and a 6-DOF part, both driven by operator agents, and an attraction agent
// with a stand-off (for the waypoint tests further down).
const char* kOperatorScene = R"(name: operator-unit
delta_pos: 0.02
delta_or: 0.05
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
  - name: part
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: z, type: translational, lower: -5, upper: 5}
      - {name: roll, type: rotational, continuous: true}
      - {name: pitch, type: rotational, continuous: true}
      - {name: yaw, type: rotational, continuous: true}
    start: {x: 0, y: 0, z: 1, roll: 0, pitch: 0, yaw: 0}
targets:
  - {name: goal, position: [4, 3]}
  - {name: first, position: [1, 2]}
  - {name: second, position: [-1, 0.5, 0.25]}
goal: {actor: mobile, target: goal, tolerance: 0.03}
agents:
  - {id: operator, kind: operator, actor: mobile, dofs: [x, y, theta],
     params: {targets: [first, second], tolerance: 0.07}}
  - {id: part-operator, kind: operator, actor: part, dofs: [x, y, z, roll, pitch, yaw]}
  - {id: mover, kind: operator, actor: mobile, dofs: [x, y]}
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta],
     params: {target: goal, standoff: 1.0}}
)";

class OperatorAgentTest : public ::testing::Test {
 protected:
  SessionDescription d = describe(parse_scenario(kOperatorScene, "test"), "s");
  LiveInput input;
  std::vector<double> mobile{0, 0, 0};
  std::vector<double> part{0, 0, 1, 0, 0, 0};

  std::size_t index(const std::string& id) const {
    for (std::size_t i = 0; i < d.agents.size(); ++i)
      if (d.agents[i].id == id) return i;
    ADD_FAILURE() << "no agent " << id;
    return 0;
  }
  // The agent `id` with `params` (flow YAML) instead of the scenario's, when given.
  std::unique_ptr<OperatorAgent> make(const std::string& id = "operator",
                                      const std::string& params = "",
                                      std::ostream* record = nullptr) {
    if (!params.empty()) d.agents[index(id)].params = params;
    return std::make_unique<OperatorAgent>(d, index(id), operator_params(d, index(id)), input,
                                           record);
  }
  OperatorParams params_of(const std::string& id, const std::string& params) {
    d.agents[index(id)].params = params;
    return operator_params(d, index(id));
  }
  std::string config_error(const std::string& id, const std::string& params) {
    return message_of<AgentConfigError>([&] { make(id, params); });
  }
  StateData state(std::uint64_t tick) const {
    StateData st;
    st.session_id = "s";
    st.tick = tick;
    st.q = {mobile, part};
    st.delta_pos = d.delta_pos;
    st.delta_or = d.delta_or;
    return st;
  }
  Contribution compute(OperatorAgent& agent, std::uint64_t tick,
                       const std::string& id = "operator") {
    Contribution c;
    c.agent_id = id;
    c.session_id = "s";
    c.tick = tick;
    c.actor = d.agents[index(id)].actor;
    agent.compute(state(tick), c);
    return c;
  }
};

TEST_F(OperatorAgentTest, ParamsDefaultToTheNaturalMappingAndTheGoalsTolerance) {
  const OperatorParams p = operator_params(d, index("part-operator"));
  EXPECT_EQ(p.actor, 1u);
  EXPECT_EQ(p.mapping.axes.size(), 6u);
  EXPECT_EQ(p.mapping.dead_zone, 20.0);
  EXPECT_EQ(p.mapping.sensitivity, 1.0);
  EXPECT_EQ(p.mapping.place_button, 0);
  EXPECT_EQ(p.mapping.next_button, 1);
  EXPECT_TRUE(p.targets.empty());
  EXPECT_EQ(p.tolerance, 0.03);  // the goal's
  const OperatorParams q = operator_params(d, index("operator"));
  EXPECT_EQ(q.tolerance, 0.07);
  ASSERT_EQ(q.targets.size(), 2u);
  EXPECT_EQ(q.targets[0].first, "first");
  EXPECT_EQ(q.targets[1].second, (std::array<double, 3>{-1, 0.5, 0.25}));
}

TEST_F(OperatorAgentTest, BelowTheDeadZoneNothingMoves) {
  auto agent = make("operator", "{dead_zone: 20}");
  input.push(motion(20, 19, -20, 15, 20, -5));  // |v| <= dead zone on every axis
  const Contribution c = compute(*agent, 0);
  EXPECT_TRUE(c.deltas.empty());
  EXPECT_TRUE(c.waypoints.empty());
  // The deflection is reported all the same.
  ASSERT_EQ(c.diagnostics.size(), 1u);
  EXPECT_EQ(c.diagnostics[0].first, diagnostic_keys::deflection);
  EXPECT_DOUBLE_EQ(c.diagnostics[0].second, std::sqrt(400.0 + 361 + 400 + 225 + 400 + 25));
}

TEST_F(OperatorAgentTest, BeyondTheDeadZoneDeltasHaveTheBindingsSignsAndWeights) {
  auto agent = make("operator", "{map: 'tx:x,-tz:y,-0.5ry:theta', dead_zone: 20}");
  input.push(motion(100, 300, -120, 300, 60, 300));  // ty, rx, rz are not bound
  const Contribution c = compute(*agent, 0);
  ASSERT_EQ(c.deltas.size(), 3u);
  EXPECT_DOUBLE_EQ(delta_of(c, "x"), 80.0);       // 100 - 20
  EXPECT_DOUBLE_EQ(delta_of(c, "y"), 100.0);      // -(-120 + 20)
  EXPECT_DOUBLE_EQ(delta_of(c, "theta"), -20.0);  // -0.5 (60 - 20)
  // Negative deflections lose the dead zone toward zero as well.
  input.push(motion(-100, 0, 120, 0, -60, 0));
  const Contribution n = compute(*agent, 1);
  EXPECT_DOUBLE_EQ(delta_of(n, "x"), -80.0);
  EXPECT_DOUBLE_EQ(delta_of(n, "y"), -100.0);
  EXPECT_DOUBLE_EQ(delta_of(n, "theta"), 20.0);
}

// OperatorMapping: the dead zone is in "device units, after sensitivity" and the sensitivity
// "scales the device's values before the dead zone": delta = weight (s v - dz sign(v)).
TEST_F(OperatorAgentTest, SensitivityScalesTheDeviceValueBeforeTheDeadZone) {
  auto agent = make("operator", "{map: 'tx:x,-2ty:y', dead_zone: 10, sensitivity: 2}");
  input.push(motion(4, 0, 0, 0, 0, 0));  // 2 * 4 = 8 <= 10
  EXPECT_TRUE(compute(*agent, 0).deltas.empty());
  input.push(motion(30, -30, 0, 0, 0, 0));
  const Contribution c = compute(*agent, 1);
  EXPECT_DOUBLE_EQ(delta_of(c, "x"), 50.0);   // 2 * 30 - 10
  EXPECT_DOUBLE_EQ(delta_of(c, "y"), 100.0);  // -2 (2 * -30 + 10)
}

TEST_F(OperatorAgentTest, TwoAxesBoundToOneDofAddUp) {
  auto agent = make("operator", "{map: 'tx:x,-ty:x', dead_zone: 0}");
  input.push(motion(50, 20, 0, 0, 0, 0));
  EXPECT_DOUBLE_EQ(delta_of(compute(*agent, 0), "x"), 30.0);
  input.push(motion(50, 50, 0, 0, 0, 0));  // they cancel: no delta at all
  EXPECT_FALSE(drives(compute(*agent, 1), "x"));
}

TEST_F(OperatorAgentTest, PushingTheCapAwayFromTheUserMovesForward) {
  auto agent = make();                      // the natural mapping
  input.push(motion(0, 0, -200, 0, 0, 0));  // tz < 0: away from the user
  const Contribution c = compute(*agent, 0);
  ASSERT_EQ(c.deltas.size(), 1u);
  EXPECT_GT(delta_of(c, "y"), 0.0);
  // The part: away is +y, up (ty > 0) is +z, a twist to the left (ry > 0) is +yaw.
  auto part_agent = make("part-operator");
  input.push(motion(0, 200, -200, 0, 200, 0));
  const Contribution p = compute(*part_agent, 0, "part-operator");
  ASSERT_EQ(p.deltas.size(), 3u);
  EXPECT_DOUBLE_EQ(delta_of(p, "y"), 180.0);
  EXPECT_DOUBLE_EQ(delta_of(p, "z"), 180.0);
  EXPECT_DOUBLE_EQ(delta_of(p, "yaw"), 180.0);
  // Every axis drives its own DOF of the part.
  input.push(motion(100, 100, 100, 100, 100, 100));
  const Contribution all = compute(*part_agent, 1, "part-operator");
  EXPECT_EQ(all.deltas.size(), 6u);
  EXPECT_DOUBLE_EQ(delta_of(all, "x"), 80.0);
  EXPECT_DOUBLE_EQ(delta_of(all, "y"), -80.0);
  EXPECT_DOUBLE_EQ(delta_of(all, "z"), 80.0);
  EXPECT_DOUBLE_EQ(delta_of(all, "roll"), 80.0);
  EXPECT_DOUBLE_EQ(delta_of(all, "pitch"), -80.0);
  EXPECT_DOUBLE_EQ(delta_of(all, "yaw"), 80.0);
}

TEST_F(OperatorAgentTest, AMotionIsHeldUntilTheNextMotion) {
  auto agent = make("operator", "{map: 'tx:x', dead_zone: 0}");
  input.push(motion(100, 0, 0, 0, 0, 0));
  EXPECT_DOUBLE_EQ(delta_of(compute(*agent, 0), "x"), 100.0);
  // No event: the deflection holds, through buttons too.
  EXPECT_DOUBLE_EQ(delta_of(compute(*agent, 1), "x"), 100.0);
  input.push(press(5));
  input.push(release(5));
  EXPECT_DOUBLE_EQ(delta_of(compute(*agent, 2), "x"), 100.0);
  EXPECT_EQ(agent->axes(), (std::array<double, 6>{100, 0, 0, 0, 0, 0}));
  // Of several motions between two ticks the last one counts.
  input.push(motion(-7, 0, 0, 0, 0, 0));
  input.push(motion(40, 0, 0, 0, 0, 0));
  EXPECT_DOUBLE_EQ(delta_of(compute(*agent, 3), "x"), 40.0);
  // Back to rest: nothing from there on.
  input.push(motion(0, 0, 0, 0, 0, 0));
  EXPECT_TRUE(compute(*agent, 4).deltas.empty());
  EXPECT_TRUE(compute(*agent, 5).deltas.empty());
}

TEST_F(OperatorAgentTest, ThePlaceButtonPutsOneWaypointWhereTheActorIs) {
  auto agent = make();
  mobile = {1.5, -0.25, 0.3};
  input.push(press(0));
  const Contribution c = compute(*agent, 7);
  ASSERT_EQ(c.waypoints.size(), 1u);
  const Waypoint& w = c.waypoints[0];
  EXPECT_EQ(w.x, 1.5);
  EXPECT_EQ(w.y, -0.25);
  EXPECT_EQ(w.z, 0.0);           // the mobile has no z
  EXPECT_EQ(w.tolerance, 0.07);  // the params'
  EXPECT_EQ(w.label, "operator (here)");
  EXPECT_TRUE(c.deltas.empty());
  // Not again until the next press; the release does nothing.
  input.push(release(0));
  EXPECT_TRUE(compute(*agent, 8).waypoints.empty());
  // A 6-DOF part's waypoint has its z, and the goal's tolerance by default.
  auto part_agent = make("part-operator");
  part = {0.5, 0.2, 1.1, 0.1, 0.2, 0.3};
  input.push(press(0));
  const Contribution p = compute(*part_agent, 9, "part-operator");
  ASSERT_EQ(p.waypoints.size(), 1u);
  EXPECT_EQ(p.waypoints[0].x, 0.5);
  EXPECT_EQ(p.waypoints[0].y, 0.2);
  EXPECT_EQ(p.waypoints[0].z, 1.1);
  EXPECT_EQ(p.waypoints[0].tolerance, 0.03);
  EXPECT_EQ(p.waypoints[0].label, "part-operator (here)");
}

TEST_F(OperatorAgentTest, TheNextButtonWalksTheTargetListInOrderThenDoesNothing) {
  auto agent = make();
  input.push(press(1));
  const Contribution a = compute(*agent, 0);
  ASSERT_EQ(a.waypoints.size(), 1u);
  EXPECT_EQ(a.waypoints[0].label, "operator (first)");
  EXPECT_EQ(a.waypoints[0].x, 1.0);
  EXPECT_EQ(a.waypoints[0].y, 2.0);
  EXPECT_EQ(a.waypoints[0].z, 0.0);
  EXPECT_EQ(a.waypoints[0].tolerance, 0.07);
  input.push(release(1));
  EXPECT_TRUE(compute(*agent, 1).waypoints.empty());
  input.push(press(1));
  input.push(release(1));
  input.push(press(1));  // the list is exhausted by the first of these two
  const Contribution b = compute(*agent, 2);
  ASSERT_EQ(b.waypoints.size(), 1u);
  EXPECT_EQ(b.waypoints[0].label, "operator (second)");
  EXPECT_EQ(b.waypoints[0].x, -1.0);
  EXPECT_EQ(b.waypoints[0].y, 0.5);
  EXPECT_EQ(b.waypoints[0].z, 0.25);
  input.push(press(1));
  EXPECT_TRUE(compute(*agent, 3).waypoints.empty());
  // Without a list the button does nothing from the start.
  auto part_agent = make("part-operator");
  input.push(press(1));
  EXPECT_TRUE(compute(*part_agent, 0, "part-operator").waypoints.empty());
}

// A target with an orientation keeps it as an intermediate target; place_orientation makes the
// place button record the actor's own orientation.
TEST_F(OperatorAgentTest, PlacedTargetsCarryAnOrientation) {
  d.model.targets[*d.model.target_index("second")].orientation = std::array<double, 3>{0, 0, 0.5};
  auto agent = make("operator", "{targets: [first, second], orientation_tolerance: 4}");
  input.push(press(1));
  input.push(release(1));
  input.push(press(1));
  const Contribution c = compute(*agent, 0);
  ASSERT_EQ(c.waypoints.size(), 2u);
  EXPECT_FALSE(c.waypoints[0].orientation);
  ASSERT_TRUE(c.waypoints[1].orientation);
  EXPECT_EQ(*c.waypoints[1].orientation, (std::array<double, 3>{0, 0, 0.5}));
  EXPECT_DOUBLE_EQ(c.waypoints[1].orientation_tolerance, 4 * std::numbers::pi / 180);
  part = {0.5, 0, 1, 0.1, -0.2, 0.3};
  auto part_agent = make("part-operator", "{place_orientation: true}");
  input.push(press(0));
  const Contribution here = compute(*part_agent, 1, "part-operator");
  ASSERT_EQ(here.waypoints.size(), 1u);
  ASSERT_TRUE(here.waypoints[0].orientation);
  EXPECT_EQ(*here.waypoints[0].orientation, (std::array<double, 3>{0.1, -0.2, 0.3}));
  auto plain = make("part-operator", "{}");
  input.push(press(0));
  const Contribution without = compute(*plain, 2, "part-operator");
  ASSERT_EQ(without.waypoints.size(), 1u);
  EXPECT_FALSE(without.waypoints[0].orientation);
  EXPECT_TRUE(contains(config_error("operator", "{place_orientation: maybe}"),
                       "place_orientation must be true or false"));
  EXPECT_TRUE(contains(config_error("operator", "{orientation_tolerance: 0}"),
                       "orientation_tolerance must be > 0"));
}

TEST_F(OperatorAgentTest, TwoPressesInOneTickGiveTwoWaypointsInOrder) {
  auto agent = make();
  mobile = {0.5, 0.5, 0};
  input.push(press(1));
  input.push(press(0));
  const Contribution c = compute(*agent, 0);
  ASSERT_EQ(c.waypoints.size(), 2u);
  EXPECT_EQ(c.waypoints[0].label, "operator (first)");
  EXPECT_EQ(c.waypoints[1].label, "operator (here)");
}

TEST_F(OperatorAgentTest, ButtonsCanBeRenumberedOrSwitchedOff) {
  auto agent = make("operator", "{targets: [first], place_button: 4, next_button: -1}");
  input.push(press(0));
  input.push(press(1));
  EXPECT_TRUE(compute(*agent, 0).waypoints.empty());
  input.push(release(4));
  EXPECT_TRUE(compute(*agent, 1).waypoints.empty());
  input.push(press(4));
  const Contribution c = compute(*agent, 2);
  ASSERT_EQ(c.waypoints.size(), 1u);
  EXPECT_EQ(c.waypoints[0].label, "operator (here)");
  EXPECT_FALSE(params_of("operator", "{next_button: -1}").mapping.next_button);
  EXPECT_EQ(params_of("operator", "{next_button: 63}").mapping.next_button, 63);
}

TEST_F(OperatorAgentTest, ABindingToADofTheAgentMayNotDriveIsRefusedNamingTheAllowedOnes) {
  // `mover` may drive x and y of the mobile, not theta.
  const std::string m = config_error("mover", "{map: 'tx:x,ry:theta'}");
  EXPECT_TRUE(contains(m, "agent 'mover'")) << m;
  EXPECT_TRUE(contains(m, "'theta'")) << m;
  EXPECT_TRUE(contains(m, "(it may drive: x y)")) << m;
  // The natural mapping takes only what it may drive.
  auto agent = make("mover", "{}");
  input.push(motion(0, 0, 0, 0, 300, 0));
  EXPECT_TRUE(compute(*agent, 0, "mover").deltas.empty());
  // A map set after operator_params (the bridge's --map) is checked the same way.
  OperatorParams p = operator_params(d, index("mover"));
  p.mapping.axes = parse_bindings("tx:z");
  const std::string bridge = message_of<AgentConfigError>(
      [&] { [[maybe_unused]] OperatorAgent agent(d, index("mover"), p, input); });
  EXPECT_TRUE(contains(bridge, "(it may drive: x y)")) << bridge;
}

TEST_F(OperatorAgentTest, BadParamsAreConfigErrorsNamingTheAgent) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{targets: [first, nowhere]}", "unknown target 'nowhere'"},
      {"{targets: first}", "targets must be a list"},
      {"{dead_zone: -1}", "dead_zone must be >= 0"},
      {"{sensitivity: 0}", "sensitivity must be > 0"},
      {"{sensitivity: -2}", "sensitivity must be > 0"},
      {"{place_button: 2.5}", "place_button must be a button number 0..63"},
      {"{place_button: 64}", "place_button must be a button number 0..63"},
      {"{next_button: 100}", "next_button must be a button number 0..63"},
      {"{tolerance: 0}", "tolerance must be > 0"},
      {"{map: 'tq:x'}", "unknown axis 'tq'"},
      {"{map: ''}", "the axis map is empty"},
      {"{speed: 3}", "speed"},
  };
  for (const auto& [params, reason] : cases) {
    const std::string m = config_error("operator", params);
    EXPECT_TRUE(contains(m, "agent 'operator'")) << params << ": " << m;
    EXPECT_TRUE(contains(m, reason)) << params << ": " << m;
  }
  EXPECT_EQ(params_of("operator", "{dead_zone: 0}").mapping.dead_zone, 0.0);
}

TEST_F(OperatorAgentTest, RecordingWritesEveryAppliedEventWithItsStateTick) {
  std::stringstream record;
  write_recording_header(record);
  auto agent = make("operator", "", &record);
  const std::vector<InputEvent> at3 = {motion(12.5, 0, -300, 0, 1, 0), press(1)};
  const std::vector<InputEvent> at7 = {release(1), press(0), motion(0, 0, 0, 0, 0, 0)};
  for (const auto& e : at3) input.push(e);
  compute(*agent, 3);
  compute(*agent, 4);  // nothing applied: nothing written
  compute(*agent, 5);
  for (const auto& e : at7) input.push(e);
  compute(*agent, 7);
  const auto read = parse_text(record.str(), "record");
  ASSERT_EQ(read.size(), at3.size() + at7.size());
  std::vector<std::uint64_t> ticks;
  for (std::size_t i = 0; i < read.size(); ++i) {
    ticks.push_back(read[i].tick);
    EXPECT_EQ(read[i].event, i < at3.size() ? at3[i] : at7[i - at3.size()]) << i;
    EXPECT_GE(read[i].time, 0.0);
  }
  EXPECT_EQ(ticks, (std::vector<std::uint64_t>{3, 3, 7, 7, 7}));
  // Replayed by tick into a fresh agent, the recording gives the same contributions.
  ReplayInput replay(read, ReplayInput::Clock::Ticks);
  OperatorAgent again(d, index("operator"), operator_params(d, index("operator")), replay);
  auto first = make();
  for (const auto& e : at3) input.push(e);
  for (const std::uint64_t tick : {std::uint64_t{3}, std::uint64_t{7}}) {
    if (tick == 7)
      for (const auto& e : at7) input.push(e);
    const Contribution original = compute(*first, tick);
    Contribution replayed;
    replayed.agent_id = "operator";
    again.compute(state(tick), replayed);
    EXPECT_EQ(replayed.deltas, original.deltas) << tick;
    EXPECT_EQ(replayed.waypoints, original.waypoints) << tick;
  }
  EXPECT_TRUE(replay.finished());
}

TEST_F(OperatorAgentTest, StatusMessageIsTheSourcesStatus) {
  auto agent = make();
  EXPECT_EQ(agent->status_message(), "");
  input.set_status("spacenavd: connected");
  EXPECT_EQ(agent->status_message(), "spacenavd: connected");
}

// ================================================================ input sources

std::vector<InputEvent> take(InputSource& s, std::uint64_t tick) {
  std::vector<InputEvent> out;
  s.take(tick, out);
  return out;
}

TEST(OperatorReplay, ByTicksEachEventComesOutOnceAtTheFirstTakeAtOrAfterItsTick) {
  const std::vector<RecordedEvent> events = {
      {0, 0.0, press(0)}, {2, 0.1, motion(1, 0, 0, 0, 0, 0)}, {2, 0.2, release(0)},
      {5, 0.3, press(3)}, {9, 0.4, motion(0, 2, 0, 0, 0, 0)}, {9, 0.5, release(3)},
  };
  ReplayInput r(events, ReplayInput::Clock::Ticks);
  EXPECT_FALSE(r.finished());
  EXPECT_EQ(take(r, 0), (std::vector<InputEvent>{press(0)}));
  EXPECT_TRUE(take(r, 1).empty());
  EXPECT_EQ(take(r, 2), (std::vector<InputEvent>{motion(1, 0, 0, 0, 0, 0), release(0)}));
  EXPECT_TRUE(take(r, 2).empty());  // each once
  EXPECT_TRUE(take(r, 4).empty());
  // A tick skipped (the agent did not run at 5): the event comes out at the next take.
  EXPECT_EQ(take(r, 6), (std::vector<InputEvent>{press(3)}));
  EXPECT_FALSE(r.finished());
  EXPECT_EQ(take(r, 100), (std::vector<InputEvent>{motion(0, 2, 0, 0, 0, 0), release(3)}));
  EXPECT_TRUE(r.finished());
  EXPECT_TRUE(take(r, 101).empty());
  // Out keeps what it held: take appends.
  ReplayInput again(events, ReplayInput::Clock::Ticks);
  std::vector<InputEvent> out = {press(42)};
  again.take(3, out);
  EXPECT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0], press(42));
}

TEST(OperatorReplay, AnEmptyRecordingIsFinishedAtOnce) {
  ReplayInput r({}, ReplayInput::Clock::Ticks);
  EXPECT_TRUE(r.finished());
  EXPECT_TRUE(take(r, 0).empty());
}

// By time: what is due at 0 s comes out at the first take, whatever its tick; nothing
// recorded for (much) later does.
TEST(OperatorReplay, ByTimeEventsDueAtTheStartComeAtOnceAndLaterOnesWait) {
  ReplayInput r({{50, 0.0, press(1)}, {60, 0.0, release(1)}, {70, 1e6, press(2)}},
                ReplayInput::Clock::Time);
  EXPECT_EQ(take(r, 0), (std::vector<InputEvent>{press(1), release(1)}));
  EXPECT_TRUE(take(r, 1000).empty());
  EXPECT_FALSE(r.finished());
}

TEST(OperatorLiveInput, TakeGivesThePushedEventsInOrderOnce) {
  LiveInput live;
  EXPECT_FALSE(live.finished());
  EXPECT_TRUE(take(live, 0).empty());
  live.push(motion(1, 2, 3, 4, 5, 6));
  live.push(press(2));
  live.push(release(2));
  EXPECT_EQ(take(live, 0),
            (std::vector<InputEvent>{motion(1, 2, 3, 4, 5, 6), press(2), release(2)}));
  EXPECT_TRUE(take(live, 1).empty());
  live.push(press(7));
  EXPECT_EQ(take(live, 0), (std::vector<InputEvent>{press(7)}));  // the tick does not matter
  EXPECT_EQ(live.status(), "");
}

TEST(OperatorLiveInput, ALostDeviceZeroesTheMotionAndSaysWhy) {
  LiveInput live;
  live.push(motion(100, 0, 0, 0, 0, 0));
  live.lost("spacenavd lost: input zeroed");
  EXPECT_EQ(live.status(), "spacenavd lost: input zeroed");
  // The zero replaces the motion not taken yet: only the latest motion counts.
  EXPECT_EQ(take(live, 0), (std::vector<InputEvent>{motion(0, 0, 0, 0, 0, 0)}));
  live.push(press(1));
  live.lost("again");
  EXPECT_EQ(take(live, 0), (std::vector<InputEvent>{press(1), motion(0, 0, 0, 0, 0, 0)}));
  live.set_status("");
  EXPECT_EQ(live.status(), "");
}

// Motions coalesce (only the latest counts), presses are kept in order between them, and the
// queue is bounded.
TEST(OperatorLiveInput, MotionsCoalesceAndTheQueueIsBounded) {
  LiveInput live;
  live.push(motion(1, 0, 0, 0, 0, 0));
  live.push(motion(2, 0, 0, 0, 0, 0));
  live.push(press(3));
  live.push(motion(4, 0, 0, 0, 0, 0));
  live.push(motion(5, 0, 0, 0, 0, 0));
  EXPECT_EQ(take(live, 0), (std::vector<InputEvent>{motion(2, 0, 0, 0, 0, 0), press(3),
                                                    motion(5, 0, 0, 0, 0, 0)}));
  for (int i = 0; i < 1000; ++i) live.push(press(i % 60));
  EXPECT_EQ(take(live, 0).size(), 256u);
}

// A little rotation while pushing (a SpaceMouse's crosstalk) does not turn the actor: the
// blackboard would normalise it to a full Δor step.
TEST_F(OperatorAgentTest, CrosstalkBelowTheRatioIsDropped) {
  auto agent = make();
  input.push(motion(300, 0, 0, 0, 45, 0));  // push right, twist a little (ry -> theta)
  auto c = compute(*agent, 0);
  EXPECT_GT(delta_of(c, "x"), 0.0);
  EXPECT_EQ(delta_of(c, "theta"), 0.0);
  input.push(motion(300, 0, 0, 0, 200, 0));  // a real twist as well: both
  c = compute(*agent, 1);
  EXPECT_GT(delta_of(c, "x"), 0.0);
  EXPECT_GT(delta_of(c, "theta"), 0.0);
  input.push(motion(30, 0, 0, 0, 300, 0));  // mostly a twist: the push is dropped
  c = compute(*agent, 2);
  EXPECT_EQ(delta_of(c, "x"), 0.0);
  EXPECT_GT(delta_of(c, "theta"), 0.0);
}

TEST_F(OperatorAgentTest, ALostDeviceStopsTheHeldDeflection) {
  auto agent = make();
  input.push(motion(200, 0, 0, 0, 0, 0));
  EXPECT_GT(delta_of(compute(*agent, 0), "x"), 0.0);
  input.lost("spacenavd lost");
  EXPECT_TRUE(compute(*agent, 1).deltas.empty());
  EXPECT_TRUE(compute(*agent, 2).deltas.empty());
  EXPECT_EQ(agent->status_message(), "spacenavd lost");
}

// ================================================================ waypoints in the blackboard

SceneModel waypoint_model() {
  SceneModel m;
  m.actors.push_back(Actor{"mobile",
                           {Dof{"x", DofKind::Translational, -10, 10, false},
                            Dof{"y", DofKind::Translational, -10, 10, false},
                            Dof{"theta", DofKind::Rotational, -3.2, 3.2, true}},
                           nullptr,
                           ""});
  m.actors.push_back(Actor{"part",
                           {Dof{"x", DofKind::Translational, -10, 10, false},
                            Dof{"y", DofKind::Translational, -10, 10, false},
                            Dof{"z", DofKind::Translational, -10, 10, false}},
                           nullptr,
                           ""});
  m.actors.push_back(Actor{"lift", {Dof{"z", DofKind::Translational, 0, 1, false}}, nullptr, ""});
  return m;
}

class WaypointTest : public ::testing::Test {
 protected:
  // delta_pos 0.1: a contribution {x: 1} moves the mobile 0.1 along x.
  Blackboard make(std::size_t max_waypoints = 64) {
    std::vector<AgentSpec> agents = {
        {"drive", "constant", "mobile", {"x", "y"}, 1, false, "{}"},
        {"carry", "constant", "part", {"x", "y", "z"}, 1, false, "{}"},
    };
    Limits limits;
    limits.max_waypoints = max_waypoints;
    Blackboard bb(waypoint_model(), {{0, 0, 0}, {0, 0, 1}, {0.5}}, std::move(agents),
                  BlackboardParams{"s1", 0.1, 0.05, limits, {}});
    for (std::size_t i = 0; i < bb.agents().size(); ++i) bb.set_alive(i, true);
    return bb;
  }
  static Waypoint at(std::string actor, double x, double y, double z = 0, double tol = 0.05,
                     std::string label = "test") {
    Waypoint w;
    w.actor = std::move(actor);
    w.x = x;
    w.y = y;
    w.z = z;
    w.tolerance = tol;
    w.label = std::move(label);
    return w;
  }
  static Contribution contrib(Blackboard& bb, std::string agent, std::string actor,
                              std::vector<std::pair<std::string, double>> deltas,
                              std::vector<Waypoint> waypoints = {}) {
    Contribution c;
    c.agent_id = std::move(agent);
    c.session_id = "s1";
    c.tick = bb.tick();
    c.actor = std::move(actor);
    c.deltas = std::move(deltas);
    c.waypoints = std::move(waypoints);
    return c;
  }
  // One tick with the mobile moved by `dx`, `dy` (in delta_pos steps: +-1, 0).
  static StepReport drive(Blackboard& bb, double dx, double dy = 0) {
    std::vector<std::pair<std::string, double>> deltas;
    if (dx != 0) deltas.emplace_back("x", dx);
    if (dy != 0) deltas.emplace_back("y", dy);
    if (!deltas.empty()) {
      const auto r = bb.submit(contrib(bb, "drive", "mobile", deltas));
      EXPECT_TRUE(r.accepted()) << r.detail;
    }
    return bb.step();
  }
  static std::string add_error(Blackboard& bb, const Waypoint& w) {
    return message_of<std::invalid_argument>([&] { bb.add_waypoint(w); });
  }
};

TEST_F(WaypointTest, AddWaypointRefusesWhatCannotBeAGoal) {
  auto bb = make(3);
  EXPECT_TRUE(contains(add_error(bb, at("ghost", 1, 1)), "unknown actor 'ghost'"));
  EXPECT_TRUE(contains(add_error(bb, at("lift", 1, 1)), "has no x and y"));
  EXPECT_TRUE(contains(add_error(bb, at("mobile", kNaN, 1)), "position must be finite"));
  EXPECT_TRUE(contains(add_error(bb, at("mobile", 1, kInf)), "position must be finite"));
  EXPECT_TRUE(contains(add_error(bb, at("part", 1, 1, -kInf)), "position must be finite"));
  for (double tol : {0.0, -0.1, kNaN, kInf})
    EXPECT_TRUE(contains(add_error(bb, at("mobile", 1, 1, 0, tol)), "tolerance")) << tol;
  EXPECT_TRUE(bb.waypoints().empty());
  bb.add_waypoint(at("mobile", 1, 1));
  bb.add_waypoint(at("part", 1, 1, 1));
  bb.add_waypoint(at("mobile", 2, 2));
  EXPECT_TRUE(contains(add_error(bb, at("mobile", 3, 3)), "already 3 intermediate targets"));
  ASSERT_EQ(bb.waypoints().size(), 3u);
  EXPECT_EQ(bb.waypoints()[0], at("mobile", 1, 1));  // kept as given, in order
  EXPECT_EQ(bb.waypoints()[2], at("mobile", 2, 2));
}

TEST_F(WaypointTest, AWaypointWhereTheActorStandsIsNotArmed) {
  auto bb = make();
  bb.add_waypoint(at("mobile", 0.03, -0.03, 0, 0.05));  // 4.2 cm away, tolerance 5 cm
  bb.add_waypoint(at("mobile", 0.06, 0, 0, 0.05));      // 6 cm away
  bb.add_waypoint(at("mobile", 0, 0, 7, 0.05));         // z does not count: the mobile has none
  bb.add_waypoint(at("part", 0, 0, 1.2, 0.1));          // z counts for the part
  ASSERT_EQ(bb.waypoints().size(), 4u);
  EXPECT_FALSE(bb.waypoints()[0].armed);
  EXPECT_TRUE(bb.waypoints()[1].armed);
  EXPECT_FALSE(bb.waypoints()[2].armed);
  EXPECT_TRUE(bb.waypoints()[3].armed);
  EXPECT_DOUBLE_EQ(bb.waypoint_distance(bb.waypoints()[0]), std::hypot(0.03, 0.03));
  EXPECT_EQ(bb.waypoint_distance(bb.waypoints()[2]), 0.0);
  EXPECT_DOUBLE_EQ(bb.waypoint_distance(bb.waypoints()[3]), 0.2);
  // armed is the blackboard's to set: a waypoint given as unarmed far away is armed.
  Waypoint far = at("mobile", 5, 5);
  far.armed = false;
  bb.add_waypoint(far);
  EXPECT_TRUE(bb.waypoints().back().armed);
}

TEST_F(WaypointTest, StepRemovesTheActorsFirstWaypointOnceWithinTolerance) {
  auto bb = make();
  bb.add_waypoint(at("mobile", 0.3, 0, 0, 0.05, "first"));
  bb.add_waypoint(at("mobile", 0.3, 0.2, 0, 0.05, "second"));
  bb.add_waypoint(at("part", 5, 5, 5, 0.05, "elsewhere"));
  EXPECT_TRUE(drive(bb, 1).waypoints_reached.empty());  // x 0.1
  EXPECT_TRUE(drive(bb, 1).waypoints_reached.empty());  // x 0.2
  const StepReport r = drive(bb, 1);                    // x 0.3: the first is reached
  ASSERT_EQ(r.waypoints_reached.size(), 1u);
  EXPECT_EQ(r.waypoints_reached[0].label, "first");
  EXPECT_EQ(r.tick, 2u);
  ASSERT_EQ(bb.waypoints().size(), 2u);
  EXPECT_EQ(bb.waypoints()[0].label, "second");
  EXPECT_EQ(bb.waypoints()[1].label, "elsewhere");
  // The second is now the mobile's active one: only it counts, not passing near another.
  EXPECT_TRUE(drive(bb, 0, 1).waypoints_reached.empty());  // y 0.1
  const StepReport s = drive(bb, 0, 1);                    // y 0.2
  ASSERT_EQ(s.waypoints_reached.size(), 1u);
  EXPECT_EQ(s.waypoints_reached[0].label, "second");
  ASSERT_EQ(bb.waypoints().size(), 1u);
  EXPECT_EQ(bb.waypoints()[0].label, "elsewhere");
}

TEST_F(WaypointTest, OnlyTheActiveWaypointCountsEvenWhenALaterOneIsWhereTheActorIs) {
  auto bb = make();
  bb.add_waypoint(at("mobile", 1, 0, 0, 0.05, "far"));
  bb.add_waypoint(at("mobile", 0.1, 0, 0, 0.05, "near"));
  const StepReport r = drive(bb, 1);  // x 0.1: at "near", but "far" is active
  EXPECT_TRUE(r.waypoints_reached.empty());
  EXPECT_EQ(bb.waypoints().size(), 2u);
}

TEST_F(WaypointTest, AWaypointPlacedWhereTheActorStandsIsReachedOnlyAfterLeavingAndComingBack) {
  auto bb = make();
  bb.add_waypoint(at("mobile", 0, 0, 0, 0.15, "here"));
  ASSERT_FALSE(bb.waypoints()[0].armed);
  EXPECT_TRUE(bb.step().waypoints_reached.empty());     // standing still
  EXPECT_TRUE(drive(bb, 1).waypoints_reached.empty());  // x 0.1: still within 0.15
  ASSERT_EQ(bb.waypoints().size(), 1u);
  EXPECT_FALSE(bb.waypoints()[0].armed);
  EXPECT_TRUE(drive(bb, 1).waypoints_reached.empty());  // x 0.2: away, armed
  ASSERT_EQ(bb.waypoints().size(), 1u);
  EXPECT_TRUE(bb.waypoints()[0].armed);
  const StepReport back = drive(bb, -1);  // x 0.1: back within the tolerance
  ASSERT_EQ(back.waypoints_reached.size(), 1u);
  EXPECT_EQ(back.waypoints_reached[0].label, "here");
  EXPECT_TRUE(bb.waypoints().empty());
}

TEST_F(WaypointTest, AContributionsWaypointsAreAddedAtStepForTheAgentsActor) {
  auto bb = make();
  Waypoint w = at("someone-else", 1, 2, 3, 0.2, "operator (first)");
  w.armed = false;
  const auto r = bb.submit(contrib(bb, "carry", "part", {}, {w, at("", 4, 5, 6, 0.1, "b")}));
  ASSERT_TRUE(r.accepted()) << r.detail;
  EXPECT_TRUE(bb.waypoints().empty());  // not before the step
  const StepReport s = bb.step();
  ASSERT_EQ(bb.waypoints().size(), 2u);
  EXPECT_EQ(bb.waypoints()[0].actor, "part");  // the agent's actor, not the message's
  EXPECT_EQ(bb.waypoints()[0].x, 1.0);
  EXPECT_EQ(bb.waypoints()[0].z, 3.0);
  EXPECT_EQ(bb.waypoints()[0].tolerance, 0.2);
  EXPECT_EQ(bb.waypoints()[0].label, "operator (first)");
  EXPECT_TRUE(bb.waypoints()[0].armed);  // far from the part: armed by the blackboard
  EXPECT_EQ(bb.waypoints()[1].actor, "part");
  EXPECT_EQ(s.waypoints_added, bb.waypoints());
  // A contribution with waypoints and no motion still counts as the agent's.
  EXPECT_EQ(s.contributors, (std::vector<std::size_t>{*bb.agent_index("carry")}));
  EXPECT_TRUE(s.waypoints_reached.empty());
}

TEST_F(WaypointTest, AWaypointContributedWhereTheActorEndsTheTickIsNotReachedOnTheSpot) {
  auto bb = make();
  // The mobile moves to x 0.1 in this tick and the waypoint is placed there.
  ASSERT_TRUE(
      bb.submit(contrib(bb, "drive", "mobile", {{"x", 1}}, {at("", 0.1, 0, 0, 0.05)})).accepted());
  const StepReport s = bb.step();
  EXPECT_TRUE(s.waypoints_reached.empty());
  ASSERT_EQ(s.waypoints_added.size(), 1u);
  EXPECT_FALSE(s.waypoints_added[0].armed);
  EXPECT_TRUE(bb.step().waypoints_reached.empty());
  EXPECT_EQ(bb.waypoints().size(), 1u);
}

TEST_F(WaypointTest, ARefusedContributionsWaypointsAreNotAdded) {
  auto bb = make();
  const std::vector<Waypoint> ws = {at("", 1, 1)};
  Contribution wrong_session = contrib(bb, "drive", "mobile", {}, ws);
  wrong_session.session_id = "other";
  EXPECT_EQ(bb.submit(wrong_session).refusal, Refusal::WrongSession);
  EXPECT_EQ(bb.submit(contrib(bb, "drive", "mobile", {{"theta", 1}}, ws)).refusal,
            Refusal::ForbiddenDof);
  EXPECT_EQ(bb.submit(contrib(bb, "drive", "part", {}, ws)).refusal, Refusal::WrongActor);
  Contribution stale = contrib(bb, "drive", "mobile", {}, ws);
  stale.tick = 5;
  EXPECT_EQ(bb.submit(stale).refusal, Refusal::FutureTick);
  const StepReport s = bb.step();
  EXPECT_TRUE(s.waypoints_added.empty());
  EXPECT_TRUE(s.contributors.empty());
  EXPECT_TRUE(bb.waypoints().empty());
  // Neither does a paused agent's accepted one (paused between submit and step).
  ASSERT_TRUE(bb.submit(contrib(bb, "drive", "mobile", {}, ws)).accepted());
  bb.set_paused("drive", true);
  EXPECT_TRUE(bb.step().waypoints_added.empty());
  EXPECT_TRUE(bb.waypoints().empty());
}

TEST_F(WaypointTest, ANonFiniteWaypointInAContributionIsRefusedAsNonFinite) {
  auto bb = make();
  for (const Waypoint& w : {at("", kNaN, 0), at("", 0, kInf), at("", 0, 0, -kInf),
                            at("", 0, 0, 0, kNaN), at("", 0, 0, 0, kInf)}) {
    const auto r = bb.submit(contrib(bb, "drive", "mobile", {{"x", 1}}, {at("", 1, 1), w}));
    EXPECT_EQ(r.refusal, Refusal::NonFinite);
    EXPECT_TRUE(contains(r.detail, "waypoint")) << r.detail;
  }
  EXPECT_EQ(bb.refusal_count(Refusal::NonFinite), 5u);
  const StepReport s = bb.step();
  EXPECT_TRUE(s.waypoints_added.empty());
  EXPECT_EQ(bb.configuration()[0][0], 0.0);  // the motion went with it
}

// A placement the database cannot take (a full list, no tolerance) is dropped with its reason
// and the contribution's motion applies: refusing it all would cost the operator the motion.
TEST_F(WaypointTest, AContributedWaypointThatCannotBeAddedIsDroppedWithItsReason) {
  auto bb = make(1);
  bb.add_waypoint(at("part", 5, 5, 5));
  ASSERT_TRUE(bb.submit(contrib(bb, "drive", "mobile", {{"x", 1}}, {at("", 1, 1)})).accepted());
  const StepReport full = bb.step();
  EXPECT_TRUE(full.waypoints_added.empty());
  ASSERT_EQ(full.waypoints_dropped.size(), 1u);
  EXPECT_EQ(full.waypoints_dropped[0].first, "drive");
  EXPECT_NE(full.waypoints_dropped[0].second.find("already 1 intermediate targets"),
            std::string::npos)
      << full.waypoints_dropped[0].second;
  EXPECT_EQ(bb.waypoints().size(), 1u);
  EXPECT_DOUBLE_EQ(bb.configuration()[0][0], 0.1);

  auto other = make();
  ASSERT_TRUE(other.submit(contrib(other, "drive", "mobile", {{"x", 1}}, {at("", 1, 1, 0, 0.0)}))
                  .accepted());
  const StepReport untoleranced = other.step();
  ASSERT_EQ(untoleranced.waypoints_dropped.size(), 1u);
  EXPECT_NE(untoleranced.waypoints_dropped[0].second.find("tolerance"), std::string::npos);
  EXPECT_TRUE(other.waypoints().empty());
  EXPECT_DOUBLE_EQ(other.configuration()[0][0], 0.1);
}

TEST_F(WaypointTest, RemoveWaypointsByActorIndexOrAll) {
  auto bb = make();
  bb.add_waypoint(at("mobile", 1, 0, 0, 0.05, "m0"));
  bb.add_waypoint(at("part", 1, 0, 0, 0.05, "p0"));
  bb.add_waypoint(at("mobile", 2, 0, 0, 0.05, "m1"));
  bb.add_waypoint(at("mobile", 3, 0, 0, 0.05, "m2"));
  bb.add_waypoint(at("part", 2, 0, 0, 0.05, "p1"));
  auto labels = [&] {
    std::vector<std::string> out;
    for (const auto& w : bb.waypoints()) out.push_back(w.label);
    return out;
  };
  // The index counts in the actor's own order.
  EXPECT_EQ(bb.remove_waypoints("mobile", 1), 1u);
  EXPECT_EQ(labels(), (std::vector<std::string>{"m0", "p0", "m2", "p1"}));
  EXPECT_EQ(bb.remove_waypoints("mobile", 2), 0u);
  EXPECT_EQ(bb.remove_waypoints("ghost", std::nullopt), 0u);
  EXPECT_EQ(bb.remove_waypoints("part", std::nullopt), 2u);
  EXPECT_EQ(labels(), (std::vector<std::string>{"m0", "m2"}));
  bb.add_waypoint(at("part", 1, 0, 0, 0.05, "p2"));
  EXPECT_EQ(bb.remove_waypoints("", std::nullopt), 3u);
  EXPECT_TRUE(bb.waypoints().empty());
  EXPECT_EQ(bb.remove_waypoints("", std::nullopt), 0u);
}

// ================================================================ attraction and waypoints

class AttractionWaypointTest : public ::testing::Test {
 protected:
  SessionDescription d = describe(parse_scenario(kOperatorScene, "test"), "s");
  std::unique_ptr<AgentAlgorithm> agent = make_agent(d, index("attraction"));

  std::size_t index(const std::string& id) const {
    for (std::size_t i = 0; i < d.agents.size(); ++i)
      if (d.agents[i].id == id) return i;
    return 999;
  }
  static StateData state(double x, double y, std::vector<Waypoint> waypoints = {}) {
    StateData st;
    st.session_id = "s";
    st.q = {{x, y, 0}, {0, 0, 1, 0, 0, 0}};
    st.delta_pos = 0.02;
    st.delta_or = 0.05;
    st.waypoints = std::move(waypoints);
    return st;
  }
  static Waypoint at(std::string actor, double x, double y) {
    Waypoint w;
    w.actor = std::move(actor);
    w.x = x;
    w.y = y;
    return w;
  }
  Contribution compute(const StateData& st) {
    Contribution c;
    c.agent_id = "attraction";
    agent->compute(st, c);
    return c;
  }
  static std::optional<double> diagnostic(const Contribution& c, std::string_view name) {
    for (const auto& [n, v] : c.diagnostics)
      if (n == name) return v;
    return std::nullopt;
  }
};

TEST_F(AttractionWaypointTest, GoesToItsActorsWaypointWithoutTheStandOff) {
  // Target (4, 3), stand-off 1 m; the waypoint (0, 2) is straight ahead along +y.
  const Contribution far = compute(state(0, 0, {at("mobile", 0, 2)}));
  EXPECT_EQ(delta_of(far, "x"), 0.0);
  EXPECT_GT(delta_of(far, "y"), 0.0);
  EXPECT_EQ(diagnostic(far, diagnostic_keys::waypoint), 1.0);
  EXPECT_DOUBLE_EQ(*diagnostic(far, diagnostic_keys::distance), 2.0);
  EXPECT_EQ(delta_of(far, "theta"), 0.0);  // already facing +y
  // Half a metre from it, well inside the stand-off: still toward it.
  const Contribution near = compute(state(0, 1.5, {at("mobile", 0, 2)}));
  EXPECT_GT(delta_of(near, "y"), 0.0);
  // At it (within the dead band): nothing.
  EXPECT_TRUE(compute(state(0, 1.995, {at("mobile", 0, 2)})).deltas.empty());
  // The actor's first waypoint is the goal, not the later ones.
  const Contribution first = compute(state(0, 0, {at("mobile", -3, 0), at("mobile", 0, 2)}));
  EXPECT_LT(delta_of(first, "x"), 0.0);
  EXPECT_EQ(delta_of(first, "y"), 0.0);
}

TEST_F(AttractionWaypointTest, IgnoresOtherActorsWaypoints) {
  const Contribution alone = compute(state(0, 0));
  const Contribution other = compute(state(0, 0, {at("part", -3, -3)}));
  EXPECT_EQ(other.deltas, alone.deltas);
  EXPECT_FALSE(diagnostic(other, diagnostic_keys::waypoint));
  // Toward the target (4, 3).
  EXPECT_GT(delta_of(other, "x"), 0.0);
  EXPECT_GT(delta_of(other, "y"), 0.0);
  EXPECT_DOUBLE_EQ(*diagnostic(other, diagnostic_keys::distance), 5.0);
  // The mobile's waypoint after another actor's is still the mobile's active one.
  const Contribution mine = compute(state(0, 0, {at("part", -3, -3), at("mobile", 0, 2)}));
  EXPECT_EQ(delta_of(mine, "x"), 0.0);
  EXPECT_GT(delta_of(mine, "y"), 0.0);
}

TEST_F(AttractionWaypointTest, GoesBackToItsTargetWithTheStandOffWhenTheWaypointIsGone) {
  const Contribution to_waypoint = compute(state(3.5, 3, {at("mobile", 3.5, 5)}));
  EXPECT_GT(delta_of(to_waypoint, "y"), 0.0);
  // Without waypoints, 0.5 m from the target is inside the stand-off: it backs off (-x).
  const Contribution back = compute(state(3.5, 3));
  EXPECT_LT(delta_of(back, "x"), 0.0);
  EXPECT_FALSE(diagnostic(back, diagnostic_keys::waypoint));
  // And 1 m from it, it stays.
  const Contribution stay = compute(state(3, 3));
  EXPECT_EQ(delta_of(stay, "x"), 0.0);
  EXPECT_EQ(delta_of(stay, "y"), 0.0);
}

// ================================================================ sessions

// The operator agent on a thread of the test, over the in-process bus, fed by a replay.
struct OperatorThread {
  InProcessBus::Agent bus;
  ReplayInput input;
  std::atomic<bool> stop{false};
  int code = -1;
  std::thread thread;
  OperatorThread(InProcessBus& b, const std::string& id, std::vector<RecordedEvent> events)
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
      code = run_agent(bus, o, stop);
    });
  }
  OperatorThread(const OperatorThread&) = delete;
  OperatorThread& operator=(const OperatorThread&) = delete;
  ~OperatorThread() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

struct OperatorRun {
  SessionResult result;
  std::vector<EventData> events;
  std::string trajectory;  // trajectory.csv
  int operator_code = -1;
  std::size_t of_kind(EventKind k) const {
    std::size_t n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// Runs `s` lockstep to its end: its operator agent (id "operator") replays `events` by tick,
// every other agent runs on its own thread as dmu-agent would.
OperatorRun run_with_operator(const Scenario& s, const std::string& name,
                              std::vector<RecordedEvent> events) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  SessionOptions o;
  o.session_id = name;
  o.results_dir =
      fs::temp_directory_path() / ("dmu-operator-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(o.results_dir);
  OperatorRun run;
  {
    Session session(s, server, o);
    std::vector<std::unique_ptr<test::AgentThread>> agents;
    std::unique_ptr<OperatorThread> op;
    for (const auto& a : s.agents) {
      if (a.kind == "operator")
        op = std::make_unique<OperatorThread>(bus, a.id, std::move(events));
      else
        agents.push_back(std::make_unique<test::AgentThread>(bus, a.id, a.kind));
    }
    std::atomic<bool> stop{false};
    run.result = session.run(stop);
    if (op) {
      op->thread.join();  // it leaves on its own when the session stops
      run.operator_code = op->code;
    }
  }
  run.events = bus.events();
  run.trajectory = read_file(o.results_dir / "trajectory.csv");
  fs::remove_all(o.results_dir);
  return run;
}

class OperatorSessionTest : public ::testing::Test {
 protected:
  Scenario scenario = load_scenario(DMU_TEST_SCENARIOS "/minimum-planar-operator.yaml");
  std::vector<RecordedEvent> recording = load_recording(DMU_TEST_SCENARIOS "/operator-minimum.rec");
};

TEST_F(OperatorSessionTest, TheReplayedOperatorGetsTheMobileOutOfTheLocalMinimum) {
  const OperatorRun run = run_with_operator(scenario, "op-replay", recording);
  EXPECT_EQ(run.result.reason, StopReason::TargetReached);
  ASSERT_TRUE(run.result.goal_distance);
  EXPECT_LE(*run.result.goal_distance, scenario.goal->tolerance);
  EXPECT_EQ(run.result.waypoints_reached, 2u);
  EXPECT_EQ(run.of_kind(EventKind::WaypointReached), 2u);
  EXPECT_EQ(run.of_kind(EventKind::WaypointAdded), 2u);
  // Both placed by the contributions of tick 150, where the recording presses the button: the
  // event carries the tick of the first state that holds them (151), its text the tick 150.
  std::vector<std::string> placed;
  for (const auto& e : run.events)
    if (e.kind == EventKind::WaypointAdded) {
      EXPECT_EQ(e.tick, 151u) << e.text;
      EXPECT_EQ(e.text.rfind("tick 150: ", 0), 0u) << e.text;
      placed.push_back(e.text.substr(e.text.find("placed by ")));
    }
  EXPECT_EQ(placed, (std::vector<std::string>{"placed by operator (back-out)",
                                              "placed by operator (beside)"}));
  EXPECT_EQ(run.operator_code, 0);
  EXPECT_EQ(run.result.refusals, (std::array<std::uint64_t, kRefusalCount>{}));
}

TEST_F(OperatorSessionTest, WithoutOperatorInputTheMobileStalls) {
  // The local agents alone, without the guide a scenario gets (it would take the mobile out).
  Scenario alone = scenario;
  std::erase_if(alone.agents, [](const AgentSpec& a) { return a.kind == "guide"; });
  alone.guide = {};
  const OperatorRun run = run_with_operator(alone, "op-none", {});
  EXPECT_EQ(run.result.reason, StopReason::Stall);
  EXPECT_EQ(run.result.waypoints_reached, 0u);
  EXPECT_EQ(run.of_kind(EventKind::WaypointAdded), 0u);
  ASSERT_TRUE(run.result.goal_distance);
  EXPECT_GT(*run.result.goal_distance, 1.0);  // pressed against the U's back wall
}

TEST_F(OperatorSessionTest, TwoReplaysGiveTheSameTrajectory) {
  const OperatorRun a = run_with_operator(scenario, "op-same-a", recording);
  const OperatorRun b = run_with_operator(scenario, "op-same-b", recording);
  EXPECT_EQ(a.result.reason, StopReason::TargetReached);
  EXPECT_EQ(a.result.reason, b.result.reason);
  EXPECT_EQ(a.result.ticks, b.result.ticks);
  EXPECT_EQ(a.result.final_configuration, b.result.final_configuration);  // bit for bit
  EXPECT_FALSE(a.trajectory.empty());
  EXPECT_EQ(a.trajectory, b.trajectory);
}

// A mobile between its goal (1, 0) and an intermediate target the operator places at tick 0
// behind it (-1, 0): the way there takes about 50 ticks, each farther from the goal, longer
// than stall_ticks (20). The stall window measures the way to the intermediate target, so the
// detour is no stall and the goal is reached after it.
const char* kDetour = R"(name: detour
delta_pos: 0.02
delta_or: 0.05
stop: {max_ticks: 1000, stall_ticks: 20, stall_epsilon: 0.001}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -4, upper: 4}
      - {name: y, type: translational, lower: -4, upper: 4}
    start: {x: 0, y: 0}
targets:
  - {name: goal, position: [1, 0]}
  - {name: behind, position: [-1, 0]}
goal: {actor: mobile, target: goal, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y]}
  - {id: operator, kind: operator, actor: mobile, dofs: [x, y],
     params: {targets: [behind], tolerance: 0.02}}
)";

struct CsvRow {
  std::uint64_t tick = 0;
  double x = 0;
};

std::vector<CsvRow> rows_of(const std::string& csv) {
  std::vector<CsvRow> rows;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header: tick,mobile.x,mobile.y,contributors
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string tick, x;
    std::getline(fields, tick, ',');
    std::getline(fields, x, ',');
    rows.push_back({std::stoull(tick), std::stod(x)});
  }
  return rows;
}

TEST(OperatorSession, ADetourToAnIntermediateTargetLongerThanTheStallWindowIsNoStall) {
  const Scenario s = parse_scenario(kDetour, "detour");
  const OperatorRun run = run_with_operator(s, "op-detour", {{0, 0.0, press(1)}});
  EXPECT_EQ(run.result.reason, StopReason::TargetReached);
  EXPECT_EQ(run.result.waypoints_reached, 1u);
  std::uint64_t reached_at = 0;
  for (const auto& e : run.events)
    if (e.kind == EventKind::WaypointReached) reached_at = e.tick;
  // The detour: from tick 1 to the intermediate target the goal distance only grew, for more
  // ticks than the stall window.
  const auto rows = rows_of(run.trajectory);
  ASSERT_GT(rows.size(), reached_at + 1);
  EXPECT_GT(reached_at, s.stop.stall_ticks + 1);
  for (std::uint64_t k = 2; k <= reached_at; ++k) {
    ASSERT_EQ(rows[k].tick, k);
    EXPECT_GT(1.0 - rows[k].x, 1.0 - rows[k - 1].x) << "tick " << k;
  }
  EXPECT_NEAR(rows[reached_at].x, -1.0, 0.02 + 1e-9);
  EXPECT_GT(run.result.ticks, 2 * s.stop.stall_ticks + reached_at);
}

}  // namespace
}  // namespace dmu

namespace dmu {
namespace {

// The scenario's own intermediate targets start in the database, and a reset brings them back.
TEST(ScenarioWaypoints, StartInTheDatabaseAndNameWhatIsWrong) {
  const std::string base = R"(
name: w
mode: lockstep
delta_pos: 0.1
delta_or: 0.1
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
    start: {x: 0, y: 0}
targets:
  - {name: goal, position: [5, 0]}
  - {name: side, position: [1, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.1}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y]}
)";
  const Scenario s = parse_scenario(base + "waypoints:\n  - {actor: mobile, target: side}\n", "w");
  ASSERT_EQ(s.waypoints.size(), 1u);
  EXPECT_EQ(s.waypoints[0].x, 1.0);
  EXPECT_EQ(s.waypoints[0].y, 2.0);
  EXPECT_EQ(s.waypoints[0].tolerance, 0.05);
  auto error = [&](const std::string& extra) {
    try {
      parse_scenario(base + extra, "w");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("waypoints:\n  - {actor: ghost, target: side}\n").find("unknown actor 'ghost'"),
            std::string::npos);
  EXPECT_NE(
      error("waypoints:\n  - {actor: mobile, target: nowhere}\n").find("unknown target 'nowhere'"),
      std::string::npos);
  EXPECT_NE(
      error("waypoints:\n  - {actor: mobile, target: side, tolerance: -1}\n").find("tolerance"),
      std::string::npos);
  EXPECT_NE(error("waypoints: 3\n").find("waypoints must be a list"), std::string::npos);
}

}  // namespace
}  // namespace dmu
