// The contract every agent kind passes (agent_contract.hpp). Nothing here names a kind: the
// suite is instantiated over the registry (test_agent_kinds.cpp) and over the walk-through's
// example (docs/examples/hold).

#include "agent_contract.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <string_view>

#include "dmu/blackboard/blackboard.hpp"

namespace dmu::contract {
namespace {

// A small robot with what every kind needs: root DOFs x, y, theta and bodies (attraction,
// repulsion, constant), a head that turns (neck, tilt) around an eye link (head, visibility),
// and a three-joint arm with a tool link (ik); a table the target lies on and a wall beside the
// way, static bodies for the view and the clearance.
const char* kRobot = R"(<robot name="robot">
  <link name="base"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.4 0.4 0.4"/></geometry></collision></link>
  <link name="neck"><collision><origin xyz="0 0 0.08"/><geometry><sphere radius="0.08"/></geometry></collision></link>
  <link name="eye"/>
  <link name="swing"><collision><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0 0 0.15"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <link name="fore"><collision><origin xyz="0 0 0.15"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <link name="tool"/>
  <joint name="neck" type="revolute"><parent link="base"/><child link="neck"/>
    <origin xyz="0 0 0.45"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="tilt" type="revolute"><parent link="neck"/><child link="eye"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/><limit lower="-1.2" upper="1.2" effort="1" velocity="1"/></joint>
  <joint name="swing" type="revolute"><parent link="base"/><child link="swing"/>
    <origin xyz="0.25 0 0.35"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="swing"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="fore"/><child link="tool"/><origin xyz="0 0 0.3"/></joint>
</robot>)";

const std::vector<std::string> kRootDofs = {"x", "y", "theta"};
const std::vector<std::string> kJoints = {"neck", "tilt", "swing", "shoulder", "elbow"};

}  // namespace

std::filesystem::path scene_dir() {
  // The process's own folder, removed when the process ends (every test is a process of its
  // own under ctest: a folder left by each filled the temporary directory).
  struct SceneDir {
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("dmu-agent-kinds-" + std::to_string(::getpid()));
    SceneDir() {
      std::filesystem::create_directories(dir);
      std::ofstream(dir / "robot.urdf") << kRobot;
    }
    ~SceneDir() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  };
  static const SceneDir scene;
  return scene.dir;
}

namespace {

std::string flow_list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return "[" + s + "]";
}

// The DOFs an agent of the kind is given: all it may take.
std::vector<std::string> dofs_for(const AgentKind& kind) {
  if (kind.dofs == DofUse::Root) return kRootDofs;
  std::vector<std::string> dofs = kind.dofs == DofUse::Any ? kRootDofs : std::vector<std::string>{};
  dofs.insert(dofs.end(), kJoints.begin(), kJoints.end());
  return dofs;
}

}  // namespace

// The kind's defaults: only its required parameters, from their examples.
std::string default_params(const AgentKind& kind) {
  std::string s;
  for (const auto& p : kind.params)
    if (p.required) s += (s.empty() ? "" : ", ") + p.name + ": " + p.example;
  return "{" + s + "}";
}

std::string scene_text(const std::string& agent) {
  return R"(name: contract
delta_pos: 0.01
delta_or: 2
environment:
  - {name: table, box: {size: [0.6, 0.6, 0.5]}, pose: {xyz: [1.5, 0, 0.25]}}
  - {name: wall, box: {size: [0.05, 1, 1.2]}, pose: {xyz: [0.8, 0.4, 0.6]}}
actors:
  - name: robot
    urdf: robot.urdf
    dofs:
      - {name: x, type: translational, lower: -2, upper: 2}
      - {name: y, type: translational, lower: -2, upper: 2}
      - {name: theta, type: rotational, continuous: true}
targets:
  - {name: spot, position: [1.5, 0, 0.5], body: table}
goal: {actor: robot, target: spot, tolerance: 0.05}
agents:
  - )" + agent +
         "\n"
         // One agent of the kind, alone: no guide added for the goal (a guide kind is the
         // listed agent itself, never asked).
         "guide: {when: off}\n";
}

namespace {

std::string agent_entry(const std::string& kind, const std::vector<std::string>& dofs,
                        const std::string& params) {
  return "{id: k, kind: " + kind + ", actor: robot, dofs: " + flow_list(dofs) +
         ", params: " + params + "}";
}

bool registered(const AgentKind& kind) {
  return find_agent_kind(kind.name) == &kind;
}

// A registered kind through the registry (what dmu-agent does), another through its own factory.
std::unique_ptr<AgentAlgorithm> build(const AgentKind& kind, const SessionDescription& d) {
  if (registered(kind)) return make_agent(d, 0);
  return kind.make(d, d.agents.at(0));
}

}  // namespace

Scenario scene_for(const AgentKind& kind) {
  const std::vector<std::string> dofs = dofs_for(kind);
  if (registered(kind))
    return parse_scenario(scene_text(agent_entry(kind.name, dofs, default_params(kind))),
                          "contract.yaml", scene_dir());
  // The parser knows the registry's kinds only: the same scene with the first of them, then this
  // kind's spec in its place. What the parser would check of it is checked here: its DOFs are
  // those its DofUse allows (dofs_for), its params pass its schema.
  const AgentKind& stand_in = *kinds_in_dmu_agent().front();
  Scenario s = parse_scenario(
      scene_text(agent_entry(stand_in.name, dofs_for(stand_in), default_params(stand_in))),
      "contract.yaml", scene_dir());
  AgentSpec& spec = s.agents.at(0);
  spec.kind = kind.name;
  spec.dofs = dofs;
  spec.params = default_params(kind);
  const auto problem = check_params(kind, YAML::Load(spec.params));
  if (problem)
    ADD_FAILURE() << kind.name << ": its defaults break its schema: " << problem->message;
  return s;
}

std::vector<const AgentKind*> kinds_in_dmu_agent() {
  std::vector<const AgentKind*> kinds;
  for (const auto& k : agent_registry())
    if (k.make) kinds.push_back(&k);
  return kinds;
}

std::string kind_name(const ::testing::TestParamInfo<const AgentKind*>& info) {
  return info.param->name;
}

void expect_well_formed_kind(const AgentKind& k) {
  SCOPED_TRACE(k.name);
  EXPECT_FALSE(k.summary.empty());
  EXPECT_TRUE(k.make || !k.runs_in.empty()) << "a kind runs somewhere";
  std::set<std::string> params;
  for (const auto& p : k.params) {
    SCOPED_TRACE(p.name);
    EXPECT_TRUE(params.insert(p.name).second);
    EXPECT_FALSE(p.help.empty());
    if (p.default_value) {
      EXPECT_TRUE(std::isfinite(*p.default_value));
      // The default is a value the schema accepts.
      const YAML::Node one =
          YAML::Load("{" + p.name + ": " + std::to_string(*p.default_value) + "}");
      EXPECT_FALSE(check_params(k, one)) << check_params(k, one)->message;
    }
    if (p.required) {
      EXPECT_FALSE(p.example.empty());
    }
    if (p.type == ParamType::Choice) {
      EXPECT_FALSE(p.choices.empty());
    }
  }
  const YAML::Node defaults = YAML::Load(default_params(k));
  const auto problem = check_params(k, defaults);
  EXPECT_FALSE(problem) << problem->message;
  EXPECT_FALSE(describe_kind(k).empty());
  // What the viewer draws of it: colours it can send, plots it has, a cone to size.
  EXPECT_LE(k.display.line_color, 0xffffffu) << "0xRRGGBB";
  std::set<std::string_view> plots;
  for (const auto& m : k.display.metrics) {
    SCOPED_TRACE(m.metric);
    EXPECT_FALSE(m.diagnostic.empty());
    EXPECT_NE(std::find(viewer_metrics::fed.begin(), viewer_metrics::fed.end(), m.metric),
              viewer_metrics::fed.end())
        << "not a plot of the viewer";
    EXPECT_TRUE(plots.insert(m.metric).second) << "fed twice";
  }
  if (!k.display.cone_radius.empty()) {
    EXPECT_TRUE(k.display.view_cone) << "sizes a cone it has not";
  }
}

// ---- The contract ----

namespace {

// The blackboard of the session, with the agent joined (alive): its validator is the one that
// judges every contribution.
std::unique_ptr<Blackboard> board(const Scenario& s, const std::string& session) {
  BlackboardParams p;
  p.session_id = session;
  p.delta_pos = s.delta_pos;
  p.delta_or = s.delta_or;
  auto bb = std::make_unique<Blackboard>(s.model, s.start, s.agents, p);
  bb->set_alive(0, true);
  return bb;
}

StateData state_of(const Blackboard& bb, const Scenario& s, const std::string& session) {
  StateData st;
  st.session_id = session;
  st.tick = bb.tick();
  st.q = bb.configuration();
  st.due = {0};
  st.delta_pos = s.delta_pos;
  st.delta_or = s.delta_or;
  st.incarnation = 1;
  return st;
}

// A finite answer on the agent's own DOFs only.
void expect_well_formed(const Contribution& c, const AgentSpec& spec) {
  std::set<std::string> seen;
  for (const auto& [dof, v] : c.deltas) {
    EXPECT_TRUE(std::isfinite(v)) << dof;
    EXPECT_TRUE(std::find(spec.dofs.begin(), spec.dofs.end(), dof) != spec.dofs.end())
        << "drives " << dof << ", which it was not given";
    EXPECT_TRUE(seen.insert(dof).second) << dof << " twice";
  }
  for (const auto& [name, v] : c.diagnostics) EXPECT_TRUE(std::isfinite(v)) << name;
  EXPECT_TRUE(std::isfinite(c.weight) && c.weight > 0) << c.weight;
}

Contribution answer(AgentAlgorithm& agent, const StateData& st, const AgentSpec& spec) {
  Contribution c;
  c.agent_id = spec.id;
  c.session_id = st.session_id;
  c.tick = st.tick;
  c.actor = spec.actor;
  agent.compute(st, c);
  return c;
}

// Seeded configurations within the limits (continuous DOFs over a turn), never NaN.
std::vector<Configuration> random_states(const Scenario& s, std::size_t n) {
  std::mt19937_64 rng(20261220);
  std::vector<Configuration> out;
  for (std::size_t i = 0; i < n; ++i) {
    Configuration q;
    for (const auto& a : s.model.actors) {
      std::vector<double> v;
      for (const auto& d : a.dofs) {
        const double lo = d.continuous ? -3.14159 : d.lower, hi = d.continuous ? 3.14159 : d.upper;
        v.push_back(std::uniform_real_distribution<double>(lo, hi)(rng));
      }
      q.push_back(std::move(v));
    }
    out.push_back(std::move(q));
  }
  return out;
}

TEST_P(AgentContract, ItsSchemaAndDisplayAreWellFormed) {
  ASSERT_TRUE(kind().make) << "the contract is for kinds that run in dmu-agent";
  expect_well_formed_kind(kind());
}

TEST_P(AgentContract, ConstructsFromItsDefaultsAndAnswersAtTheStart) {
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  std::unique_ptr<AgentAlgorithm> agent;
  ASSERT_NO_THROW(agent = build(kind(), d));
  ASSERT_TRUE(agent);
  auto board_ = board(s, "contract");
  Blackboard& bb = *board_;
  const Contribution c = answer(*agent, state_of(bb, s, "contract"), d.agents[0]);
  expect_well_formed(c, d.agents[0]);
  const SubmitResult r = bb.submit(c);
  EXPECT_TRUE(r.accepted()) << r.detail;
}

TEST_P(AgentContract, EveryAnswerToRandomStatesIsFiniteAndAccepted) {
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  auto agent = build(kind(), d);
  auto board_ = board(s, "contract");
  Blackboard& bb = *board_;
  std::size_t moved = 0;
  for (const auto& q : random_states(s, 40)) {
    bb.set_configuration(q);
    const Contribution c = answer(*agent, state_of(bb, s, "contract"), d.agents[0]);
    expect_well_formed(c, d.agents[0]);
    const SubmitResult r = bb.submit(c);
    ASSERT_TRUE(r.accepted()) << r.detail;
    moved += c.deltas.empty() && c.waypoints.empty() ? 0 : 1;
    bb.step();
  }
  // Not a kind that never says anything: somewhere in the room it has something to do (a
  // kind that acts only when the session asks says nothing to states that do not ask; its own
  // tests ask it).
  if (!kind().on_request) {
    EXPECT_GT(moved, 0u);
  }
}

TEST_P(AgentContract, IsDeterministicForTheSameStates) {
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  auto a = build(kind(), d), b = build(kind(), d);
  auto board_ = board(s, "contract");
  Blackboard& bb = *board_;
  for (const auto& q : random_states(s, 15)) {
    bb.set_configuration(q);
    const StateData st = state_of(bb, s, "contract");
    const Contribution ca = answer(*a, st, d.agents[0]), cb = answer(*b, st, d.agents[0]);
    EXPECT_EQ(ca.deltas, cb.deltas);
    EXPECT_EQ(ca.diagnostics, cb.diagnostics);
    EXPECT_EQ(ca.weight, cb.weight);
    bb.step();
  }
}

TEST_P(AgentContract, SurvivesTheSameTickTwiceAndANewSession) {
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  auto agent = build(kind(), d);
  auto board_ = board(s, "contract");
  Blackboard& bb = *board_;
  const auto states = random_states(s, 3);
  bb.set_configuration(states[0]);
  const StateData st = state_of(bb, s, "contract");
  const Contribution first = answer(*agent, st, d.agents[0]);
  const Contribution again = answer(*agent, st, d.agents[0]);
  expect_well_formed(again, d.agents[0]);
  EXPECT_TRUE(bb.submit(again).accepted());
  EXPECT_FALSE(bb.submit(first).accepted()) << "the blackboard takes one answer a tick";
  // The next session: another id, its tick 0 again, the same algorithm still asked.
  auto next_board = board(s, "contract-2");
  Blackboard& next = *next_board;
  next.set_configuration(states[1]);
  const Contribution c = answer(*agent, state_of(next, s, "contract-2"), d.agents[0]);
  expect_well_formed(c, d.agents[0]);
  const SubmitResult r = next.submit(c);
  EXPECT_TRUE(r.accepted()) << r.detail;
}

// The diagnostics its display names (the plots it feeds, its cone's radius) are ones it writes:
// over the start and random states each appears, finite.
TEST_P(AgentContract, WritesTheDiagnosticsItsDisplayNames) {
  std::vector<std::string_view> named;
  for (const auto& m : kind().display.metrics) named.push_back(m.diagnostic);
  if (!kind().display.cone_radius.empty()) named.push_back(kind().display.cone_radius);
  if (named.empty()) GTEST_SKIP() << kind().name << " names no diagnostic for the viewer";
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  auto agent = build(kind(), d);
  auto board_ = board(s, "contract");
  Blackboard& bb = *board_;
  std::set<std::string, std::less<>> written;
  std::vector<Configuration> states = random_states(s, 40);
  states.insert(states.begin(), bb.configuration());
  for (const auto& q : states) {
    bb.set_configuration(q);
    const Contribution c = answer(*agent, state_of(bb, s, "contract"), d.agents[0]);
    for (const auto& [name, v] : c.diagnostics)
      if (std::isfinite(v)) written.insert(name);
    ASSERT_TRUE(bb.submit(c).accepted());
    bb.step();
  }
  for (const auto name : named) EXPECT_TRUE(written.contains(name)) << name << " never written";
}

}  // namespace
}  // namespace dmu::contract
