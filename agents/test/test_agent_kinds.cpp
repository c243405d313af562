// The agent kinds' registry: every kind's schema is well formed, the parser refuses what breaks
// it with its place in the file, and one contract every kind that runs in dmu-agent passes —
// enumerated from the registry, so that a kind added later is covered without touching this
// file (the idea of OMPL's PlannerTest).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string_view>

#include "dmu/agents/registry.hpp"
#include "dmu/agents/repulsion.hpp"
#include "dmu/agents/visibility.hpp"
#include "dmu/blackboard/blackboard.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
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

std::filesystem::path scene_dir() {
  static const std::filesystem::path dir = [] {
    auto d =
        std::filesystem::temp_directory_path() / ("dmu-agent-kinds-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::ofstream(d / "robot.urdf") << kRobot;
    return d;
  }();
  return dir;
}

std::string flow_list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return "[" + s + "]";
}

// The DOFs an agent of the kind is given: all it may take.
std::vector<std::string> dofs_for(const AgentKind& kind) {
  std::vector<std::string> dofs = kind.dofs == DofUse::Any ? kRootDofs : std::vector<std::string>{};
  dofs.insert(dofs.end(), kJoints.begin(), kJoints.end());
  return dofs;
}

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
         "\n";
}

Scenario scene_for(const AgentKind& kind) {
  return parse_scenario(scene_text("{id: k, kind: " + kind.name +
                                   ", actor: robot, dofs: " + flow_list(dofs_for(kind)) +
                                   ", params: " + default_params(kind) + "}"),
                        "contract.yaml", scene_dir());
}

std::vector<std::string> kinds_in_dmu_agent() {
  std::vector<std::string> names;
  for (const auto& k : agent_registry())
    if (k.make) names.push_back(k.name);
  return names;
}

TEST(AgentRegistry, EveryKindIsWellFormedAndItsDefaultsPassItsOwnSchema) {
  std::set<std::string> names;
  ASSERT_FALSE(agent_registry().empty());
  for (const auto& k : agent_registry()) {
    SCOPED_TRACE(k.name);
    EXPECT_TRUE(names.insert(k.name).second) << "two kinds named " << k.name;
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
  EXPECT_EQ(kinds_in_dmu_agent(), agent_kinds());
}

// Every shipped scenario parses, so every kind they name is registered (the registry is an
// explicit list; a kind that went missing from it fails here), and their params fit.
TEST(AgentRegistry, EveryShippedScenarioPassesTheSchemas) {
  std::size_t agents = 0;
  for (const auto& e : std::filesystem::directory_iterator(DMU_SCENARIOS_DIR)) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(e.path()));
    for (const auto& a : s.agents) EXPECT_TRUE(find_agent_kind(a.kind)) << a.kind;
    agents += s.agents.size();
  }
  EXPECT_GT(agents, 10u);
}

TEST(AgentRegistry, DefaultsAreTheAlgorithmsOwn) {
  // The schema's numbers are what an agent built without params uses.
  const AgentKind& repulsion = *find_agent_kind("repulsion");
  const Scenario s = scene_for(repulsion);
  auto agent = make_agent(describe(s, "s"), 0);
  const auto& r = dynamic_cast<const RepulsionAgent&>(*agent).params();
  EXPECT_EQ(r.gain, *find_param(repulsion, "gain")->default_value);
  EXPECT_EQ(r.max_weight, *find_param(repulsion, "max_weight")->default_value);
  EXPECT_EQ(r.mode, RepulsionParams::Mode::Clearance);
  EXPECT_EQ(find_param(repulsion, "mode")->default_text, "clearance");
  const AgentKind& visibility = *find_agent_kind("visibility");
  auto v = make_agent(describe(scene_for(visibility), "s"), 0);
  EXPECT_EQ(dynamic_cast<const VisibilityAgent&>(*v).cone_radius(),
            *find_param(visibility, "cone_min")->default_value);
}

TEST(AgentRegistry, DidYouMeanFindsMisspellingsOnly) {
  EXPECT_EQ(edit_distance("safty_distance", "safety_distance"), 1u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  const std::vector<std::string> names = {"cone_min", "cone_max", "eye"};
  EXPECT_EQ(did_you_mean("cone_mni", names), " (did you mean 'cone_min'?)");
  EXPECT_EQ(did_you_mean("radius", names), "");
}

// The parser refuses what breaks a schema, at its line and column.
std::string parse_error(const std::string& agent) {
  try {
    parse_scenario(scene_text(agent), "bad.yaml", scene_dir());
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(AgentRegistry, TheParserRefusesWhatBreaksASchemaWithItsPlace) {
  // The agent entry starts on line 18 (scene_text), column 5.
  const std::string misspelt =
      parse_error("{id: r, kind: repulsion, actor: robot, dofs: [x], params: {safty_distance: 1}}");
  EXPECT_NE(misspelt.find("bad.yaml:18:"), std::string::npos) << misspelt;
  EXPECT_NE(misspelt.find("unknown parameter 'safty_distance'"), std::string::npos) << misspelt;
  EXPECT_NE(misspelt.find("did you mean 'safety_distance'"), std::string::npos) << misspelt;

  const std::string kind = parse_error("{id: r, kind: repulsoin, actor: robot, dofs: [x]}");
  EXPECT_NE(kind.find("bad.yaml:18:19: agent 'r': unknown kind 'repulsoin'"), std::string::npos)
      << kind;
  EXPECT_NE(kind.find("did you mean 'repulsion'"), std::string::npos) << kind;

  for (const auto& [params, expected] : std::vector<std::pair<std::string, std::string>>{
           {"{gain: fast}", "gain must be a number, not 'fast'"},
           {"{gain: .inf}", "gain must be finite"},
           {"{gain: .nan}", "gain must be finite"},
           {"{gain: 0}", "gain must be > 0"},
           {"{max_weight: 11}", "max_weight must be >= 1 and <= 10"},
           {"{mode: lines}", "did you mean 'line'"},
           {"{step_rotation: [1, 2]}", "step_rotation must be a number"},
       }) {
    const std::string e =
        parse_error("{id: r, kind: repulsion, actor: robot, dofs: [x], params: " + params + "}");
    EXPECT_NE(e.find("bad.yaml:18:"), std::string::npos) << params << ": " << e;
    EXPECT_NE(e.find(expected), std::string::npos) << params << ": " << e;
  }
  EXPECT_NE(parse_error("{id: c, kind: constant, actor: robot, dofs: [x]}")
                .find("kind constant needs the parameter 'delta'"),
            std::string::npos);
  EXPECT_NE(parse_error("{id: h, kind: head, actor: robot, dofs: [x, neck]}")
                .find("bad.yaml:18:46: agent 'h' (head) drives joints only"),
            std::string::npos)
      << parse_error("{id: h, kind: head, actor: robot, dofs: [x, neck]}");
  EXPECT_NE(parse_error("{id: h, kind: head, actor: robot, dofs: [neck], params: {comfort: "
                        "{neck: [0, x]}}}")
                .find("comfort neck: each must be a number"),
            std::string::npos);
  EXPECT_NE(parse_error("{id: a, kind: attraction, actor: robot, dofs: [x], params: {via: spot}}")
                .find("via must be a list of names"),
            std::string::npos);
  EXPECT_EQ(
      parse_error("{id: a, kind: attraction, actor: robot, dofs: [x], params: {via: [spot]}}"),
      "accepted");
}

// ---- The contract ----

class AgentContract : public ::testing::TestWithParam<std::string> {
 protected:
  const AgentKind& kind() const { return *find_agent_kind(GetParam()); }
};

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

TEST_P(AgentContract, ConstructsFromItsDefaultsAndAnswersAtTheStart) {
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  std::unique_ptr<AgentAlgorithm> agent;
  ASSERT_NO_THROW(agent = make_agent(d, 0));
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
  auto agent = make_agent(d, 0);
  auto board_ = board(s, "contract");
  Blackboard& bb = *board_;
  std::size_t moved = 0;
  for (const auto& q : random_states(s, 40)) {
    bb.set_configuration(q);
    const Contribution c = answer(*agent, state_of(bb, s, "contract"), d.agents[0]);
    expect_well_formed(c, d.agents[0]);
    const SubmitResult r = bb.submit(c);
    ASSERT_TRUE(r.accepted()) << r.detail;
    moved += c.deltas.empty() ? 0 : 1;
    bb.step();
  }
  // Not a kind that never says anything: somewhere in the room it has something to do.
  EXPECT_GT(moved, 0u);
}

TEST_P(AgentContract, IsDeterministicForTheSameStates) {
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  auto a = make_agent(d, 0), b = make_agent(d, 0);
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
  auto agent = make_agent(d, 0);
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
  if (named.empty()) GTEST_SKIP() << GetParam() << " names no diagnostic for the viewer";
  const Scenario s = scene_for(kind());
  const SessionDescription d = describe(s, "contract");
  auto agent = make_agent(d, 0);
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

INSTANTIATE_TEST_SUITE_P(EveryKind, AgentContract, ::testing::ValuesIn(kinds_in_dmu_agent()),
                         [](const auto& info) { return info.param; });

// A kind that runs elsewhere (the operator, in dmu-operator) is refused by dmu-agent's factory
// with where it runs.
TEST(AgentRegistry, AKindThatRunsElsewhereSaysWhere) {
  for (const auto& k : agent_registry()) {
    if (k.make) continue;
    SCOPED_TRACE(k.name);
    const Scenario s = parse_scenario(
        scene_text("{id: o, kind: " + k.name + ", actor: robot, dofs: [x, y, theta]}"), "o.yaml",
        scene_dir());
    try {
      make_agent(describe(s, "s"), 0);
      ADD_FAILURE() << "built";
    } catch (const AgentConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(k.runs_in), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dmu
