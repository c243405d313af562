#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "agent_thread.hpp"
#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/repulsion.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/scenario/scenario.hpp"
#include "manikin.hpp"
#include "path_clearance.hpp"

namespace dmu {
namespace {

const char* kScene = R"(name: box-out
delta_pos: 0.01
delta_or: 1
environment:
  - {name: obstacle, box: {size: [1, 1, 1]}}
  - {name: pillar, cylinder: {radius: 0.2, length: 2, segments: 24}, pose: {xyz: [3, 0, 0]}}
actors:
  - name: part
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: z, type: translational, lower: -5, upper: 5}
      - {name: roll, type: rotational, continuous: true}
      - {name: pitch, type: rotational, continuous: true}
      - {name: yaw, type: rotational, continuous: true}
    start: {x: 0.6, y: 0.55, z: 0.05, yaw: 10}
    geometry:
      - {box: {size: [0.4, 0.3, 0.35]}}
targets:
  - {name: goal, position: [2, 0, 0]}
goal: {actor: part, target: goal, tolerance: 0.01}
agents:
  - {id: repulsion, kind: repulsion, actor: part, dofs: [x, y, z, roll, pitch, yaw]}
  - {id: attraction, kind: attraction, actor: part, dofs: [x, y, z]}
guide: {when: off}
)";

double diagnostic(const Contribution& c, std::string_view name) {
  for (const auto& [n, v] : c.diagnostics)
    if (n == name) return v;
  ADD_FAILURE() << "no diagnostic " << name;
  return std::nan("");
}

class Repulsion : public ::testing::Test {
 protected:
  Scenario s = parse_scenario(kScene, "box-out.yaml");
  ActorCollision collision{s.model, 0};
  std::vector<std::size_t> all = {0, 1, 2, 3, 4, 5};
  std::vector<double> steps(double h_t, double h_r) const { return {h_t, h_t, h_t, h_r, h_r, h_r}; }
};

TEST_F(Repulsion, ScenarioGeometryIsLoaded) {
  ASSERT_EQ(s.model.bodies.size(), 3u);
  EXPECT_EQ(s.model.bodies[0].actor, "part");  // actors' bodies first, then the environment
  EXPECT_EQ(s.model.bodies[1].name, "obstacle");
  EXPECT_EQ(s.model.bodies[1].mesh->triangle_count(), 12u);
  EXPECT_EQ(collision.obstacle_triangles(), 12u + s.model.bodies[2].mesh->triangle_count());
  EXPECT_TRUE(collision.has_geometry());
  EXPECT_GT(collision.evaluate(s.start).length, 0.0);
}

TEST_F(Repulsion, GradientPointsOutOfTheCollision) {
  CollisionWorkspace ws;
  const auto g = collision.gradient(s.start, all, steps(1e-4, 1e-4), ws);
  ASSERT_GT(g.length, 0.0);
  EXPECT_EQ(g.evaluations, 13u);
  // The part sits on the obstacle's edge at x = y = 0.5: -∇l pushes it out along +x and +y.
  // (Deep inside a face, l of a prism would not change with depth: the criterion sees the
  // line, not the volume.)
  EXPECT_GT(-g.gradient[0], 0.0);
  EXPECT_GT(-g.gradient[1], 0.0);
  // Moving a small step along -∇l lowers l.
  Configuration q = s.start;
  double norm = 0;
  for (int k = 0; k < 3; ++k) norm += g.gradient[k] * g.gradient[k];
  for (int k = 0; k < 3; ++k) q[0][k] -= 0.01 * g.gradient[k] / std::sqrt(norm);
  EXPECT_LT(collision.evaluate(q).length, g.length);
}

// The pairs gathered once within the margin give exactly what full queries at the perturbed
// poses give; and the step matters little: h and h/10 agree.
TEST_F(Repulsion, GradientMatchesFullQueriesAndAFinerDifference) {
  CollisionWorkspace ws;
  const double h = 1e-3;
  const auto g = collision.gradient(s.start, all, steps(h, h), ws);
  for (std::size_t k = 0; k < 6; ++k) {
    Configuration plus = s.start, minus = s.start;
    plus[0][k] += h;
    minus[0][k] -= h;
    const double full =
        (collision.evaluate(plus).length - collision.evaluate(minus).length) / (2 * h);
    EXPECT_NEAR(g.gradient[k], full, 1e-9 * (1 + std::abs(full))) << "DOF " << k;
  }
  const auto fine = collision.gradient(s.start, all, steps(h / 10, h / 10), ws);
  for (std::size_t k = 0; k < 6; ++k)
    EXPECT_NEAR(g.gradient[k], fine.gradient[k], 0.02 * (1 + std::abs(fine.gradient[k])))
        << "DOF " << k;
}

TEST_F(Repulsion, AgentPushesOutAndIsSilentWithoutCollision) {
  const auto d = describe(s, "s");
  ASSERT_EQ(d.agents[1].id, "repulsion");  // sorted by id
  auto agent = make_agent(d, 1);
  StateData st;
  st.session_id = "s";
  st.q = s.start;
  st.delta_pos = s.delta_pos;
  st.delta_or = s.delta_or;
  Contribution c;
  agent->compute(st, c);
  ASSERT_FALSE(c.deltas.empty());
  double dx = 0, dy = 0;
  for (const auto& [n, v] : c.deltas) {
    if (n == "x") dx = v;
    if (n == "y") dy = v;
  }
  EXPECT_GT(dx, 0.0);
  EXPECT_GT(dy, 0.0);
  st.q[0][0] = 1.5;  // clear of the obstacle
  Contribution none;
  agent->compute(st, none);
  EXPECT_TRUE(none.deltas.empty());
  ASSERT_FALSE(none.diagnostics.empty());
  EXPECT_EQ(diagnostic(none, diagnostic_keys::collision_length), 0.0);
  // About 0.8 m from the obstacle's face (x = 0.5 to the part's, turned 10 degrees, at about
  // 1.3): far beyond the safety distance.
  EXPECT_EQ(diagnostic(none, diagnostic_keys::clearance),
            ActorClearance(s.model, 0).evaluate(st.q).distance);
  EXPECT_NEAR(diagnostic(none, diagnostic_keys::clearance), 0.8, 0.01);
}

TEST_F(Repulsion, GeometryErrorsNameTheFile) {
  auto expect_error = [](const std::string& text, const std::string& part) {
    try {
      parse_scenario(text, "g.yaml", std::filesystem::temp_directory_path());
      FAIL() << "accepted";
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  std::string base = kScene;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    return t.replace(t.find(from), from.size(), to);
  };
  expect_error(with("box: {size: [1, 1, 1]}", "mesh: {file: no-such.stl}"), "no-such.stl");
  expect_error(with("box: {size: [1, 1, 1]}", "mesh: {file: a.stl, unit: furlong}"),
               "unit must be");
  expect_error(with("box: {size: [1, 1, 1]}", "box: {size: [1, 0, 1]}"), "box");
  expect_error(with("box: {size: [1, 1, 1]}", "box: {size: [1, 1, 1]}, sphere: {radius: 1}"),
               "exactly one of");
  expect_error(with("{name: obstacle,", "{name: obstacle, torus: 1,"), "unknown key 'torus'");
  const auto dir = std::filesystem::temp_directory_path();
  // One file per process: test processes run at once share the temporary directory.
  const std::string nan_obj = "dmu-nan-" + std::to_string(::getpid()) + ".obj";
  std::ofstream(dir / nan_obj) << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n";
  expect_error(with("box: {size: [1, 1, 1]}", "mesh: {file: " + nan_obj + "}"), nan_obj);
}

TEST_F(Repulsion, MeshBodiesTakeUnitScaleAndPose) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tet_obj = "dmu-tet-" + std::to_string(::getpid()) + ".obj";
  std::ofstream(dir / tet_obj) << "v 0 0 0\nv 1000 0 0\nv 0 1000 0\nv 0 0 1000\n"
                                  "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
  std::string text = kScene;
  const std::string from = "box: {size: [1, 1, 1]}}";
  text.replace(text.find(from), from.size(),
               "mesh: {file: " + tet_obj +
                   ", unit: mm, scale: 2}, pose: {xyz: [5, 0, 0], rpy: [0, 0, 90]}}");
  const Scenario t = parse_scenario(text, "t.yaml", dir);
  const Mesh& m = *t.model.bodies[1].mesh;
  // 1000 mm * 2 = 2 m edges; yaw 90° turns +x into +y and +y into -x; then moved to x = 5.
  Eigen::Vector3d lo = m.vertices[0], hi = m.vertices[0];
  for (const auto& v : m.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_TRUE(lo.isApprox(Eigen::Vector3d(3, 0, 0), 1e-12)) << lo.transpose();
  EXPECT_TRUE(hi.isApprox(Eigen::Vector3d(5, 2, 2), 1e-12)) << hi.transpose();
}

// An articulated actor: the manikin's links carry their URDF collision shapes, and the
// gradient over joint DOFs from one traversal equals full queries at the perturbed poses.
TEST(ArticulatedRepulsion, ManikinArmAgainstAnObstacle) {
  const std::string text = std::string(R"(name: arm
delta_pos: 0.01
delta_or: 1
environment:
  - {name: shelf, box: {size: [0.3, 0.6, 0.05]}, pose: {xyz: [0.2, 0.41, 0.95]}}
actors:
)") + test::manikin_actor("{right_shoulder_flexion: 10, right_elbow: 20}") +
                           R"(agents:
  - {id: repulsion, kind: repulsion, actor: manikin, dofs: [x, y, right_shoulder_flexion, right_elbow]}
)";
  const Scenario s = parse_scenario(text, "arm.yaml");
  const Actor& m = s.model.actors[0];
  ASSERT_TRUE(m.kinematics);
  EXPECT_EQ(m.root_dof_count(), 3u);
  EXPECT_EQ(m.dofs.size(), 3u + 24u);
  EXPECT_EQ(s.model.bodies.size(), 16u);  // 15 links with shapes + the shelf
  ActorCollision c(s.model, 0);
  EXPECT_EQ(c.part_count(), 15u);
  const auto l0 = c.evaluate(s.start);
  ASSERT_GT(l0.length, 0.0) << "the right forearm should cross the shelf";
  const std::vector<std::size_t> dofs = {0, 1, *m.dof_index("right_shoulder_flexion"),
                                         *m.dof_index("right_elbow")};
  const std::vector<double> steps = {1e-3, 1e-3, 1e-3, 1e-3};
  CollisionWorkspace ws;
  const auto g = c.gradient(s.start, dofs, steps, ws);
  EXPECT_DOUBLE_EQ(g.length, l0.length);
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    Configuration plus = s.start, minus = s.start;
    plus[0][dofs[k]] += steps[k];
    minus[0][dofs[k]] -= steps[k];
    const double full = (c.evaluate(plus).length - c.evaluate(minus).length) / (2 * steps[k]);
    EXPECT_NEAR(g.gradient[k], full, 1e-9 * (1 + std::abs(full))) << "DOF " << dofs[k];
  }
  EXPECT_NE(g.gradient[3], 0.0);  // bending the elbow changes the crossing
}

TEST_F(Repulsion, RepulsionNeedsGeometry) {
  auto d = describe(s, "s");
  std::erase_if(d.model.bodies, [](const Body& b) { return b.actor == "part"; });
  EXPECT_THROW(make_agent(d, 1), AgentConfigError);
}

// Khatib's potential over the near pairs, as the clearance mode defines it.
double potential(const ActorClearance& c, const Configuration& q, double d0, double gain) {
  std::vector<ClearanceResult> near;
  c.near_pairs(q, d0, near);
  double u = 0.0;
  for (const auto& p : near) u += 0.5 * gain * std::pow(1.0 / p.distance - 1.0 / d0, 2);
  return u;
}

// The push is -∇U: checked against central differences of U wherever U is differentiable
// (the nearest features do not switch within the step: both one-sided differences agree).
void expect_push_is_minus_gradient(const Scenario& s, const std::vector<std::string>& names,
                                   const std::vector<std::vector<double>>& poses, double d0,
                                   std::size_t at_least) {
  const auto d = describe(s, "s");
  const Actor& actor = s.model.actors[0];
  std::vector<std::size_t> dofs;
  for (const auto& n : names) dofs.push_back(*actor.dof_index(n));
  RepulsionParams params;
  params.safety_distance = d0;
  params.gain = 0.7;
  const RepulsionAgent agent(d, 0, dofs, std::vector<std::optional<double>>(dofs.size()), params);
  std::size_t checked = 0;
  std::vector<ClearanceResult> near;
  for (const auto& pose : poses) {
    Configuration q = s.start;
    for (std::size_t k = 0; k < dofs.size(); ++k) q[0][dofs[k]] = pose[k];
    const auto push = agent.clearance_push(q, d0, near);
    if (near.empty()) continue;
    bool usable = true;
    for (const auto& p : near) usable = usable && p.distance > 0.01 * d0;
    if (!usable) continue;
    const double h = 1e-6;
    std::vector<double> fd(dofs.size());
    for (std::size_t k = 0; k < dofs.size(); ++k) {
      Configuration plus = q, minus = q;
      plus[0][dofs[k]] += h;
      minus[0][dofs[k]] -= h;
      const double u = potential(agent.clearance(), q, d0, params.gain);
      const double up = potential(agent.clearance(), plus, d0, params.gain);
      const double down = potential(agent.clearance(), minus, d0, params.gain);
      if (std::abs((up - u) - (u - down)) > 1e-3 * (std::abs(up - u) + std::abs(u - down)) + 1e-12)
        usable = false;
      fd[k] = -(up - down) / (2 * h);
    }
    if (!usable) continue;
    double scale = 0.0;
    for (double v : fd) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < dofs.size(); ++k)
      EXPECT_NEAR(push.direction[k], fd[k], 1e-4 * scale + 1e-9) << names[k];
    ++checked;
  }
  EXPECT_GE(checked, at_least);
}

TEST_F(Repulsion, ClearancePushIsMinusTheGradientOfThePotential) {
  // The part (0.4 x 0.3 x 0.35) turned at random near the obstacle cube and the pillar.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1), ang(-3.1, 3.1);
  std::vector<std::vector<double>> poses;
  for (int i = 0; i < 300; ++i) {
    const double side = u(rng) < 0 ? 0.85 : 2.55;  // beside the cube, or before the pillar
    poses.push_back(
        {side + 0.15 * u(rng), 0.3 * u(rng), 0.2 * u(rng), ang(rng), ang(rng), ang(rng)});
  }
  expect_push_is_minus_gradient(s, {"x", "y", "z", "roll", "pitch", "yaw"}, poses, 0.3, 40);
}

TEST(ArticulatedRepulsion, ClearancePushOverJointsIsMinusTheGradient) {
  const std::string text = std::string(R"(name: arm
delta_pos: 0.01
delta_or: 1
environment:
  # Upright, beside the right arm: no body is wholly above or below it, so every near pair
  # pushes (the planar filter would leave some out).
  - {name: post, box: {size: [0.1, 0.1, 2.0]}, pose: {xyz: [0.33, 0.25, 1.0]}}
actors:
)") + test::manikin_actor("{}") +
                           R"(agents:
  - {id: repulsion, kind: repulsion, actor: manikin, dofs: [x, y, theta, right_shoulder_flexion, right_elbow]}
)";
  const Scenario s = parse_scenario(text, "arm.yaml");
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1, 1), joint(0, 1.4);
  std::vector<std::vector<double>> poses;
  for (int i = 0; i < 200; ++i)
    poses.push_back({0.05 * u(rng), 0.05 * u(rng), 0.2 * u(rng), joint(rng), joint(rng)});
  expect_push_is_minus_gradient(s, {"x", "y", "theta", "right_shoulder_flexion", "right_elbow"},
                                poses, 0.2, 20);
}

// A floor under a planar mobile is near but cannot be moved away from: it pushes nothing.
TEST_F(Repulsion, ASupportTheDofsCannotLeavePushesNothing) {
  const std::string text = R"(name: floor
delta_pos: 0.01
delta_or: 1
environment:
  - {name: floor, box: {size: [10, 10, 0.1]}, pose: {xyz: [0, 0, -0.05]}}
actors:
  - name: cart
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    start: {}
    geometry:
      - {box: {size: [0.6, 0.4, 0.5]}, pose: {xyz: [0, 0, 0.25003]}}
agents:
  - {id: repulsion, kind: repulsion, actor: cart, dofs: [x, y, theta]}
)";
  const Scenario f = parse_scenario(text, "floor.yaml");
  const auto d = describe(f, "s");
  auto agent = make_agent(d, 0);
  StateData st;
  st.session_id = "s";
  st.q = f.start;
  st.delta_pos = f.delta_pos;
  st.delta_or = f.delta_or;
  Contribution c;
  agent->compute(st, c);
  EXPECT_TRUE(c.deltas.empty());
  EXPECT_NEAR(diagnostic(c, diagnostic_keys::clearance), 3e-5, 1e-9);
}

TEST_F(Repulsion, ModesAndParameters) {
  // Near (3 cm from the obstacle) but clear: the clearance mode pushes away, the line mode
  // waits for a collision.
  auto with_params = [&](const std::string& params) {
    std::string text = kScene;
    const std::string from = "dofs: [x, y, z, roll, pitch, yaw]}";
    text.replace(text.find(from), from.size(),
                 "dofs: [x, y, z, roll, pitch, yaw], params: " + params + "}");
    return describe(parse_scenario(text, "p.yaml"), "s");
  };
  StateData st;
  st.session_id = "s";
  st.q = s.start;
  st.q[0] = {0.73, 0.0, 0.0, 0.0, 0.0, 0.0};  // the part's face at x = 0.53
  st.delta_pos = s.delta_pos;
  st.delta_or = s.delta_or;
  Contribution clear, line, far;
  make_agent(with_params("{}"), 1)->compute(st, clear);
  ASSERT_FALSE(clear.deltas.empty());
  EXPECT_EQ(clear.deltas[0].first, "x");
  EXPECT_GT(clear.deltas[0].second, 0.0);
  EXPECT_NEAR(diagnostic(clear, diagnostic_keys::clearance), 0.03, 1e-9);
  make_agent(with_params("{mode: line}"), 1)->compute(st, line);
  EXPECT_TRUE(line.deltas.empty());
  EXPECT_EQ(diagnostic(line, diagnostic_keys::collision_length), 0.0);
  // A safety distance below the clearance: nothing to do.
  make_agent(with_params("{safety_distance: 0.02}"), 1)->compute(st, far);
  EXPECT_TRUE(far.deltas.empty());
  // Colliding: both modes send the same -∇l.
  st.q = s.start;
  Contribution a, b;
  make_agent(with_params("{}"), 1)->compute(st, a);
  make_agent(with_params("{mode: line}"), 1)->compute(st, b);
  EXPECT_EQ(a.deltas, b.deltas);
  EXPECT_FALSE(a.deltas.empty());
  EXPECT_EQ(diagnostic(a, diagnostic_keys::clearance), 0.0);
  for (const char* bad : {"{mode: sideways}", "{safety_distance: -1}", "{safety_distance: .nan}",
                          "{gain: 0}", "{d0: 1}"})
    EXPECT_THROW(with_params(bad), ScenarioError) << bad;  // the parser checks the schema
}

// A part pushed at a wall by a constant agent: in clearance mode the repulsion stops it before
// contact, at every tick and between ticks; in line mode it goes in first (the paper's way).
TEST(ClearanceSession, APushedPartStopsBeforeTheWall) {
  auto scenario = [](const std::string& params) {
    return parse_scenario(R"(name: wall
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 200, stall_ticks: 60, stall_epsilon: 0.001}
environment:
  - {name: wall, box: {size: [0.2, 3, 3]}, pose: {xyz: [1.1, 0, 0]}}
actors:
  - name: part
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: yaw, type: rotational, continuous: true}
    start: {x: 0, y: 0, yaw: 20}
    geometry:
      - {box: {size: [0.4, 0.3, 0.3]}}
targets:
  - {name: behind, position: [3, 0.4, 0]}
goal: {actor: part, target: behind, tolerance: 0.01}
agents:
  - {id: pull, kind: attraction, actor: part, dofs: [x, y], params: {target: behind}}
  - {id: push, kind: constant, actor: part, dofs: [x], rate: 2, params: {delta: {x: 1}}}
  - {id: repulsion, kind: repulsion, actor: part, dofs: [x, y, yaw], params: )" +
                              params + "}\n",
                          "wall.yaml");
  };
  const Scenario clear = scenario("{}");
  const auto run = test::run_in_process(clear, "wall-clearance", ::testing::TempDir());
  const auto path =
      test::judge_path(clear, test::read_trajectory(clear, run.results / "trajectory.csv"));
  EXPECT_GT(path.rows, 50u);
  EXPECT_TRUE(path.clear()) << path.first_colliding << " " << path.first_pair;
  EXPECT_GT(path.min_clearance, 0.01);
  // It ends near the wall, within the safety distance (5 Δpos) — pressed, not repelled far.
  const double end =
      ActorClearance(clear.model, 0).evaluate(run.result.final_configuration).distance;
  EXPECT_LT(end, 0.05);
  EXPECT_GT(end, 0.01);

  const Scenario line = scenario("{mode: line}");
  const auto lrun = test::run_in_process(line, "wall-line", ::testing::TempDir());
  const auto lpath =
      test::judge_path(line, test::read_trajectory(line, lrun.results / "trajectory.csv"));
  EXPECT_FALSE(lpath.clear());
  EXPECT_EQ(lpath.min_clearance, 0.0);
}

}  // namespace
}  // namespace dmu
