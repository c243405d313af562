#include <gtest/gtest.h>

#include <cmath>

#include "contributions.hpp"
#include "dmu/core/agents.hpp"
#include "dmu/core/collision.hpp"
#include "dmu/core/scenario.hpp"
#include "dmu/core/visibility.hpp"
#include "manikin.hpp"

namespace dmu {
namespace {

using test::delta;
using test::diagnostic;

using V3 = Eigen::Vector3d;

TEST(ViewCone, IsAClosedConeOfTheRightSize) {
  const V3 apex(0, 0, 1.6), target(0, 3, 1.0);
  Mesh cone = make_view_cone(apex, target, 0.1, 16, 0.95);
  const auto report = validate_mesh(cone, "cone");
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(cone.triangle_count(), 32u);
  const V3 centre = apex + 0.95 * (target - apex);
  for (std::size_t i = 2; i < cone.vertices.size(); ++i) {
    EXPECT_NEAR((cone.vertices[i] - centre).norm(), 0.095, 1e-12);
    EXPECT_NEAR((cone.vertices[i] - centre).dot(target - apex), 0.0, 1e-12);  // orthogonal to u
  }
  EXPECT_THROW(make_view_cone(apex, apex, 0.1), GeometryError);
}

TEST(ViewCone, AxisInsideAndTheWidthRule) {
  const V3 apex(0, 0, 0), target(0, 2, 0);
  EXPECT_TRUE(axis_inside_cone(V3(0, 1, 0), apex, target, 0.1));
  EXPECT_TRUE(axis_inside_cone(V3(0.04, 1, 0), apex, target, 0.1));  // 1.1° < atan(0.05)
  EXPECT_FALSE(axis_inside_cone(V3(0.1, 1, 0), apex, target, 0.1));  // 5.7° > 2.9°
  // Widens while inside, up to the maximum; shrinks while outside, down to the minimum.
  double r = 0.02;
  for (int k = 0; k < 100; ++k) r = adapt_cone_radius(r, true, 0.02, 0.1);
  EXPECT_DOUBLE_EQ(r, 0.1);
  r = adapt_cone_radius(r, false, 0.02, 0.1);
  EXPECT_NEAR(r, 0.1 / 1.1, 1e-15);
  for (int k = 0; k < 100; ++k) r = adapt_cone_radius(r, false, 0.02, 0.1);
  EXPECT_DOUBLE_EQ(r, 0.02);
}

const char* kScene = R"(name: see
delta_pos: 0.01
delta_or: 1
environment:
  - {name: panel, box: {size: [1.0, 0.05, 2.0]}, pose: {xyz: [-0.46, 1.5, 1.0]}}
actors:
)";

Scenario scene() {
  return parse_scenario(std::string(kScene) + test::manikin_actor() + R"(targets:
  - {name: thing, position: [0, 3, 1.5]}
agents:
  - {id: visual, kind: visibility, actor: manikin, dofs: [x, y, theta],
     params: {target: thing, cone_min: 0.05, cone_max: 0.2}}
)",
                        "see.yaml");
}

// A panel's edge cuts the line of sight: the cone crosses it, and -∇l moves the manikin
// sideways, away from the panel (+x).
TEST(VisibilityAgent, PushesTheTrunkOutOfTheOcclusion) {
  const Scenario s = scene();
  auto agent = make_agent(describe(s, "s"), 0);
  StateData st{"s", 0, s.start, {0}, s.delta_pos, s.delta_or, true};
  Contribution c;
  agent->compute(st, c);
  EXPECT_GT(diagnostic(c, "cone_length"), 0.0);
  EXPECT_GT(delta(c, "x"), 0.0);
  // Far to the side the view is clear: nothing to do.
  st.q[0][0] = 1.0;
  Contribution clear;
  agent->compute(st, clear);
  EXPECT_EQ(diagnostic(clear, "cone_length"), 0.0);
  EXPECT_EQ(diagnostic(clear, "segment_blocked"), 0.0);
  EXPECT_TRUE(clear.deltas.empty());
  // Behind the middle of the panel the segment itself is blocked.
  st.q[0][0] = -0.5;
  Contribution hidden;
  agent->compute(st, hidden);
  EXPECT_EQ(diagnostic(hidden, "segment_blocked"), 1.0);
}

// The generated trap scene loads: the floor around the opening, the manikin and its agents.
TEST(TrapScenario, Loads) {
  const Scenario s = load_scenario(DMU_MODELS_DIR "/../scenarios/trap-visibility.yaml");
  EXPECT_EQ(s.agents.size(), 4u);
  EXPECT_TRUE(s.model.actors[0].kinematics);
  int floor = 0;
  for (const auto& b : s.model.bodies) floor += b.name.rfind("floor-", 0) == 0;
  EXPECT_EQ(floor, 4);
}

// The task's verdict names what blocks the view; through the opening the target is visible;
// with the trap closed it is not, from anywhere.
TEST(TrapScenario, VerdictNamesWhatBlocksTheView) {
  Scenario s = load_scenario(DMU_MODELS_DIR "/../scenarios/trap-visibility.yaml");
  ASSERT_TRUE(s.visibility);
  VisibilityCheck check(s.model, *s.visibility);
  const auto blocked = check.evaluate(s.start);  // the generated start: behind the right panel
  EXPECT_FALSE(blocked.visible());
  EXPECT_FALSE(blocked.segment_free);
  ASSERT_EQ(blocked.blockers.size(), 1u);
  EXPECT_EQ(blocked.blockers[0], "floor-right");
  Configuration q = s.start;
  q[0][0] = -1.0;  // looking down through the opening
  const auto seen = check.evaluate(q);
  EXPECT_TRUE(seen.visible());
  EXPECT_TRUE(seen.blockers.empty());
  // Close the trap: a lid over the opening.
  Body lid;
  lid.name = "lid";
  Mesh m = make_box(Eigen::Vector3d(0.6, 0.7, 0.03));
  transform(m, Eigen::Isometry3d(Eigen::Translation3d(0.3, 0.8, -0.015)));
  lid.mesh = std::make_shared<const Mesh>(m);
  s.model.bodies.push_back(lid);
  VisibilityCheck closed(s.model, *s.visibility);
  const auto shut = closed.evaluate(q);
  EXPECT_FALSE(shut.visible());
  EXPECT_EQ(shut.blockers, std::vector<std::string>{"lid"});
}

}  // namespace
}  // namespace dmu
