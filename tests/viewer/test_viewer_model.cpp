// The viewer's messages (viewer/PROTOCOL.md) from a real session description of the trap
// scenario, and the browser's controls, refused with a reason when malformed.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <numbers>

#include "dmu/geometry/geometry.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/viewer/viewer_model.hpp"

namespace dmu::viewer {
namespace {

class TrapScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    description_ = new SessionDescription(describe(
        load_scenario(std::filesystem::path(DMU_SCENARIOS_DIR) / "trap-visibility.yaml"), "s1"));
  }
  static void TearDownTestSuite() {
    delete description_;
    description_ = nullptr;
  }
  void SetUp() override { model.set_description(*description_); }

  StateData state_at(double x, double y, double theta) const {
    StateData s;
    s.session_id = "s1";
    s.tick = 7;
    s.q = {std::vector<double>(description_->model.actors[0].dofs.size(), 0.0)};
    s.q[0][0] = x;
    s.q[0][1] = y;
    s.q[0][2] = theta;
    return s;
  }
  std::size_t agent_index(const std::string& kind) const {
    for (std::size_t i = 0; i < description_->agents.size(); ++i)
      if (description_->agents[i].kind == kind) return i;
    ADD_FAILURE() << "no " << kind << " agent";
    return 0;
  }

  static SessionDescription* description_;
  ViewerModel model;
};
SessionDescription* TrapScene::description_ = nullptr;

TEST_F(TrapScene, TheSceneListsEveryBodyWithItsMeshAddressAndTheHeadsComfortBands) {
  const json m = model.scene_message();
  EXPECT_EQ(m["type"], "scene");
  EXPECT_EQ(m["session_id"], "s1");
  EXPECT_EQ(m["scenario"], "trap-visibility");
  EXPECT_EQ(m["main_actor"], "manikin");
  ASSERT_EQ(m["bodies"].size(), description_->model.bodies.size());
  for (std::size_t b = 0; b < description_->model.bodies.size(); ++b) {
    EXPECT_EQ(m["bodies"][b]["name"], description_->model.bodies[b].name);
    EXPECT_EQ(m["bodies"][b]["mesh"], "/api/mesh/s1/" + std::to_string(b));
    EXPECT_EQ(m["bodies"][b]["triangle_count"],
              description_->model.bodies[b].mesh->triangles.size());
  }
  ASSERT_EQ(m["agents"].size(), 5u);  // and the guide the scenario gets
  EXPECT_EQ(m["agents"][agent_index("guide")]["display"]["lines"], "#40e070");
  // How each agent's lines are drawn, as its kind says (the page's colours of today).
  EXPECT_EQ(m["agents"][agent_index("repulsion")]["display"]["lines"], "#ff3030");
  EXPECT_EQ(m["agents"][agent_index("visibility")]["display"]["lines"], "#ffe14a");
  EXPECT_TRUE(m["agents"][agent_index("attraction")]["display"]["lines"].is_null());
  // The cone agent drives lumbar_flexion, head_flexion, head_rotation with these bands (deg).
  ASSERT_EQ(m["comfort"].size(), 3u);
  EXPECT_EQ(m["comfort"][1]["dof"], "head_flexion");
  EXPECT_NEAR(m["comfort"][1]["lower"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(m["comfort"][1]["upper"].get<double>(), 25 * std::numbers::pi / 180, 1e-12);
  EXPECT_EQ(m["targets"][0]["name"], "element");
}

TEST_F(TrapScene, MeshesComeBackAsTheFloatsAndIndicesOfTheBody) {
  EXPECT_FALSE(model.mesh_bytes("other-session", 0));
  EXPECT_FALSE(model.mesh_bytes("s1", description_->model.bodies.size()));
  for (std::size_t b : {std::size_t{0}, description_->model.bodies.size() - 1}) {
    const Mesh& mesh = *description_->model.bodies[b].mesh;
    const auto bytes = model.mesh_bytes("s1", b);
    ASSERT_TRUE(bytes);
    ASSERT_EQ(bytes->size(), 12 * (mesh.vertices.size() + mesh.triangles.size()));
    float v[3];
    std::memcpy(v, bytes->data() + 12 * (mesh.vertices.size() - 1), 12);
    EXPECT_FLOAT_EQ(v[2], static_cast<float>(mesh.vertices.back().z()));
    std::uint32_t t[3];
    std::memcpy(t, bytes->data() + bytes->size() - 12, 12);
    EXPECT_EQ(t[0], mesh.triangles.back()[0]);
    EXPECT_EQ(t[2], mesh.triangles.back()[2]);
  }
}

TEST_F(TrapScene, TheStatePosesEveryBodyAndGivesTheConeAndTheMetrics) {
  EXPECT_FALSE(model.state_message());  // no state yet
  StateData other = state_at(0, 0, 0);
  other.session_id = "s0";
  EXPECT_FALSE(model.set_state(other));
  StateData wrong = state_at(0, 0, 0);
  wrong.q[0].pop_back();
  EXPECT_FALSE(model.set_state(wrong));  // would index past the actor's DOFs

  StateData s = state_at(-1.2, -0.9, 0.3);
  const std::size_t flexion = *description_->model.actors[0].dof_index("head_flexion");
  s.q[0][flexion] = 0.2;
  ASSERT_TRUE(model.set_state(s));
  const json m = *model.state_message();
  EXPECT_EQ(m["tick"], 7);
  ASSERT_EQ(m["poses"].size(), description_->model.bodies.size());
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(description_->model.actors[0], s.q[0], frames);
  const auto& kin = *description_->model.actors[0].kinematics;
  for (std::size_t b = 0; b < description_->model.bodies.size(); ++b) {
    const Body& body = description_->model.bodies[b];
    const auto& p = m["poses"][b];
    ASSERT_EQ(p.size(), 16u);
    Eigen::Matrix4d expected = Eigen::Matrix4d::Identity();
    if (!body.actor.empty()) expected = frames[*kin.link_index(body.link)].matrix();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        EXPECT_NEAR(p[static_cast<std::size_t>(4 * c + r)].get<double>(), expected(r, c), 1e-6)
            << body.name;
  }
  // The cone: from the eye to the element, cone_min wide until the agent says otherwise.
  ASSERT_EQ(m["cones"].size(), 1u);
  const auto eye = frames[*kin.link_index("eye")].translation();
  EXPECT_NEAR(m["cones"][0]["apex"][2].get<double>(), eye.z(), 1e-9);
  EXPECT_NEAR(m["cones"][0]["target"][2].get<double>(), -0.45, 1e-12);
  EXPECT_NEAR(m["cones"][0]["radius"].get<double>(), 0.02, 1e-12);
  EXPECT_TRUE(m["metrics"]["collision_length"].is_null());  // no display yet
  EXPECT_NEAR(m["metrics"]["cone_radius"].get<double>(), 0.02, 1e-12);
  // A visibility task has no goal: the distance is the attraction agent's, once it shows it.
  ASSERT_FALSE(description_->goal);
  EXPECT_TRUE(m["metrics"]["distance"].is_null());
  ASSERT_EQ(m["metrics"]["head"].size(), 3u);
  EXPECT_EQ(m["metrics"]["head"][1]["dof"], "head_flexion");
  EXPECT_NEAR(m["metrics"]["head"][1]["value"].get<double>(), 0.2, 1e-12);
}

TEST_F(TrapScene, DisplaysGiveTheLinesTheCollidingBodiesTheConeWidthAndTheCollisionLength) {
  ASSERT_TRUE(model.set_state(state_at(0, 0, 0)));
  const auto now = Clock::now();
  AgentDisplayData rep;
  rep.agent_id = description_->agents[agent_index("repulsion")].id;
  rep.session_id = "s1";
  rep.tick = 5;
  rep.diagnostics = {{std::string(diagnostic_keys::collision_length), 0.25},
                     {std::string(diagnostic_keys::crossing_pairs), 3}};
  rep.lines = {DisplaySegment{{0, 0, 0}, {0.1, 0, 0}, 12, 2},
               DisplaySegment{{0, 0, 0}, {NAN, 0, 0}, 12, 2},      // dropped: not finite
               DisplaySegment{{0, 0, 0}, {0, 0.1, 0}, 5000, -7}};  // unknown bodies: none
  ASSERT_TRUE(model.add_display(rep, now));
  AgentDisplayData vis;
  vis.agent_id = description_->agents[agent_index("visibility")].id;
  vis.session_id = "s1";
  vis.diagnostics = {{std::string(diagnostic_keys::cone_radius), 0.05},
                     {std::string(diagnostic_keys::cone_length), INFINITY}};
  vis.lines = {DisplaySegment{{1, 1, 1}, {1, 1, 2}, -1, 3}};
  ASSERT_TRUE(model.add_display(vis, now));

  AgentDisplayData attraction;
  attraction.agent_id = description_->agents[agent_index("attraction")].id;
  attraction.session_id = "s1";
  attraction.diagnostics = {{std::string(diagnostic_keys::distance), 1.5}};
  ASSERT_TRUE(model.add_display(attraction, now));

  AgentDisplayData foreign = vis;
  foreign.session_id = "s0";
  EXPECT_FALSE(model.add_display(foreign, now));
  AgentDisplayData stranger = vis;
  stranger.agent_id = "nobody";
  EXPECT_FALSE(model.add_display(stranger, now));

  const json m = *model.state_message(now);
  EXPECT_NEAR(m["metrics"]["collision_length"].get<double>(), 0.25, 1e-12);
  EXPECT_NEAR(m["metrics"]["cone_radius"].get<double>(), 0.05, 1e-12);
  EXPECT_NEAR(m["metrics"]["distance"].get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(m["cones"][0]["radius"].get<double>(), 0.05, 1e-12);
  ASSERT_EQ(m["lines"].size(), 2u);
  EXPECT_EQ(m["lines"][0]["kind"], "repulsion");
  EXPECT_EQ(m["lines"][0]["segments"].size(), 12u);  // two segments kept
  EXPECT_EQ(m["lines"][1]["kind"], "visibility");
  EXPECT_EQ(m["colliding"], json::array({2, 3, 12}));

  // Displays of an agent that went quiet stop showing.
  const json later = *model.state_message(now + std::chrono::seconds(5));
  EXPECT_TRUE(later["lines"].empty());
  EXPECT_TRUE(later["colliding"].empty());
  EXPECT_TRUE(later["metrics"]["collision_length"].is_null());
}

TEST_F(TrapScene, AStateThatCameBeforeItsDescriptionIsShownOnceTheDescriptionIsHere) {
  // A late viewer of a held session: the one state published arrives before the geometry.
  ViewerModel late;
  StateData s = state_at(-1.2, -0.9, 0);
  s.session_id = "s1";
  EXPECT_FALSE(late.set_state(s));
  EXPECT_FALSE(late.state_message());
  late.set_description(*description_);
  const auto m = late.state_message();
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)["session_id"], "s1");
  EXPECT_EQ((*m)["tick"], 7);
}

TEST_F(TrapScene, ANewSessionForgetsTheOldState) {
  ASSERT_TRUE(model.set_state(state_at(0, 0, 0)));
  SessionDescription next = *description_;
  next.session_id = "s2";
  model.set_description(next);
  EXPECT_EQ(model.session_id(), "s2");
  EXPECT_FALSE(model.state_message());
}

TEST(StatusAndEvents, CarryTheAgentTableAndTheEventKinds) {
  SessionStatusData st;
  st.session_id = "s";
  st.phase = SessionPhase::WaitingForStart;
  st.agents.push_back(
      AgentRow{"visual", "visibility", "manikin", "h1", 3, true, true, 10, 9, 0.5, 1, "msg"});
  const json m = status_message(st);
  EXPECT_EQ(m["phase"], "waiting_for_start");
  EXPECT_EQ(m["agents"][0]["id"], "visual");
  EXPECT_EQ(m["agents"][0]["rate"], 3);
  EXPECT_EQ(m["agents"][0]["paused"], true);
  EXPECT_EQ(m["agents"][0]["last_size"], 0.5);

  EventData e;
  e.kind = EventKind::AgentLost;
  e.agent_id = "visual";
  e.value = NAN;
  const json ev = event_message(e);
  EXPECT_EQ(ev["kind"], "agent-lost");
  EXPECT_TRUE(ev["value"].is_null());
  EXPECT_NO_THROW(ev.dump());
}

TEST(BrowserControls, EachCommandBecomesItsControl) {
  auto parse = [](const char* text) {
    const BrowserControl b = parse_control(text, "viewer@h:1", 42);
    EXPECT_TRUE(b.control) << text << ": " << b.error;
    return b.control.value_or(ControlData{});
  };
  ControlData c = parse(R"({"type":"control","id":3,"command":"pause","agent":"visual"})");
  EXPECT_EQ(c.command, ControlCommand::PauseAgent);
  EXPECT_EQ(c.agent_id, "visual");
  EXPECT_EQ(c.issuer, "viewer@h:1");
  EXPECT_EQ(c.command_id, 42u);
  EXPECT_EQ(parse(R"({"type":"control","command":"work","agent":"a"})").command,
            ControlCommand::WorkAgent);
  c = parse(R"({"type":"control","command":"rate","agent":"a","rate":4})");
  EXPECT_EQ(c.command, ControlCommand::SetRate);
  EXPECT_EQ(c.rate, 4u);
  c = parse(R"({"type":"control","command":"deltas","delta_pos":0.02,"delta_or":0.03})");
  EXPECT_EQ(c.command, ControlCommand::SetDeltas);
  EXPECT_DOUBLE_EQ(c.delta_pos, 0.02);
  EXPECT_DOUBLE_EQ(c.delta_or, 0.03);
  c = parse(R"({"type":"control","command":"add_waypoint","actor":"m","position":[1,2]})");
  EXPECT_EQ(c.command, ControlCommand::AddWaypoint);
  EXPECT_EQ(c.values, (std::vector<double>{1, 2}));
  EXPECT_EQ(c.tolerance, 0.0);
  c = parse(
      R"({"type":"control","command":"add_waypoint","actor":"m","position":[1,2,3],"tolerance":0.1})");
  EXPECT_EQ(c.values.size(), 3u);
  EXPECT_DOUBLE_EQ(c.tolerance, 0.1);
  c = parse(R"({"type":"control","command":"remove_waypoint","actor":"m","index":2})");
  EXPECT_EQ(c.command, ControlCommand::RemoveWaypoint);
  EXPECT_EQ(c.index, 2);
  EXPECT_EQ(parse(R"({"type":"control","command":"remove_waypoint"})").index, -1);
  EXPECT_EQ(parse(R"({"type":"control","command":"start"})").command, ControlCommand::Start);
  EXPECT_EQ(parse(R"({"type":"control","command":"stop"})").command, ControlCommand::Stop);
  EXPECT_EQ(parse(R"({"type":"control","command":"reset"})").command, ControlCommand::Reset);
}

TEST(BrowserControls, MalformedOnesAreRefusedWithAReason) {
  struct Case {
    const char* text;
    const char* reason;
  };
  const Case cases[] = {
      {"", "not valid JSON"},
      {"{\"type\":", "not valid JSON"},
      {"[1,2]", "not a JSON object"},
      {R"({"type":"control","command":"pause"})", "missing \"agent\""},
      {R"({"type":"hello"})", "unknown message type"},
      {R"({"command":"stop"})", "missing \"type\""},
      {R"({"type":"control","command":"fly"})", "unknown command \"fly\""},
      {R"({"type":"control","command":"pause","agent":""})", "1 to 256 characters"},
      {R"({"type":"control","command":"pause","agent":7})", "must be a string"},
      {R"({"type":"control","command":"rate","agent":"a","rate":0})", "\"rate\" must be in 1.."},
      {R"({"type":"control","command":"rate","agent":"a","rate":"4"})", "must be an integer"},
      {R"({"type":"control","command":"rate","agent":"a","rate":2.5})", "must be an integer"},
      {R"({"type":"control","command":"rate","agent":"a","rate":18446744073709551615})",
       "\"rate\" must be in"},
      {R"({"type":"control","command":"deltas","delta_pos":0,"delta_or":1})", "must be > 0"},
      {R"({"type":"control","command":"deltas","delta_pos":1})", "missing \"delta_or\""},
      {R"({"type":"control","command":"deltas","delta_pos":1e400,"delta_or":1})", "out of range"},
      {R"({"type":"control","command":"add_waypoint","actor":"m","position":[1]})", "[x, y]"},
      {R"({"type":"control","command":"add_waypoint","actor":"m","position":[1,"a"]})",
       "finite numbers"},
      {R"({"type":"control","command":"add_waypoint","actor":"m","position":[1,2],"tolerance":-1})",
       ">= 0"},
      {R"({"type":"control","id":-4,"command":"stop"})", "\"id\" must be in"},
      {R"({"type":"control","id":"x","command":"stop"})", "\"id\" must be an integer"},
      {R"({"type":"control","id":18446744073709551615,"command":"stop"})", "\"id\" must be in"},
  };
  for (const auto& c : cases) {
    const BrowserControl b = parse_control(c.text, "v", 1);
    EXPECT_FALSE(b.control) << c.text;
    EXPECT_NE(b.error.find(c.reason), std::string::npos) << c.text << " -> " << b.error;
  }
  // The id comes back with the refusal when it was readable.
  EXPECT_EQ(parse_control(R"({"type":"control","id":9,"command":"fly"})", "v", 1).id, 9);
  const json a = answer_message(std::nullopt, false, "why");
  EXPECT_TRUE(a["id"].is_null());
  EXPECT_EQ(a["ok"], false);
}

}  // namespace
}  // namespace dmu::viewer
