#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "dmu/core/agents.hpp"
#include "dmu/core/scenario.hpp"
#include "dmu/core/scene_collision.hpp"
#include "manikin.hpp"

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
)";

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
  EXPECT_EQ(none.diagnostics[0].second, 0.0);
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
  std::ofstream(dir / "dmu-nan.obj") << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n";
  expect_error(with("box: {size: [1, 1, 1]}", "mesh: {file: dmu-nan.obj}"), "dmu-nan.obj");
}

TEST_F(Repulsion, MeshBodiesTakeUnitScaleAndPose) {
  const auto dir = std::filesystem::temp_directory_path();
  std::ofstream(dir / "dmu-tet.obj") << "v 0 0 0\nv 1000 0 0\nv 0 1000 0\nv 0 0 1000\n"
                                        "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
  std::string text = kScene;
  const std::string from = "box: {size: [1, 1, 1]}}";
  text.replace(
      text.find(from), from.size(),
      "mesh: {file: dmu-tet.obj, unit: mm, scale: 2}, pose: {xyz: [5, 0, 0], rpy: [0, 0, 90]}}");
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

}  // namespace
}  // namespace dmu
