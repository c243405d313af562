#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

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
  StateData st{"s", 0, s.start, {0}, s.delta_pos, s.delta_or, true, {}};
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
  Configuration q = s.start;
  q[0][0] = 1.2;  // behind the right panel
  q[0][1] = -0.8;
  const auto blocked = check.evaluate(q);
  EXPECT_FALSE(blocked.visible());
  EXPECT_FALSE(blocked.segment_free);
  ASSERT_EQ(blocked.blockers.size(), 1u);
  EXPECT_EQ(blocked.blockers[0], "floor-right");
  // Looking down through the opening, from 0.75 m, with the head turned to the target.
  const Actor& a = s.model.actors[0];
  q[0][0] = -0.2;
  q[0][1] = 0.3;
  q[0][*a.dof_index("theta")] = std::atan2(-(0.45 + 0.2), 0.95 - 0.3);
  q[0][*a.dof_index("lumbar_flexion")] = 30 * std::numbers::pi / 180;
  q[0][*a.dof_index("head_flexion")] = 35 * std::numbers::pi / 180;
  const auto seen = check.evaluate(q);
  EXPECT_TRUE(seen.segment_free && seen.cone_free && seen.collision_free) << seen.cone_length;
  EXPECT_TRUE(seen.in_view) << seen.gaze_angle;
  EXPECT_TRUE(seen.within_reach) << seen.eye_distance;
  EXPECT_TRUE(seen.visible());
  EXPECT_TRUE(seen.blockers.empty());
  // Upright, the target is out of the field of view; from the far end of the bay, out of reach.
  Configuration upright = q;
  upright[0][*a.dof_index("lumbar_flexion")] = 0;
  upright[0][*a.dof_index("head_flexion")] = 0;
  EXPECT_FALSE(check.evaluate(upright).in_view);
  EXPECT_FALSE(check.evaluate(upright).visible());
  Configuration far = q;
  far[0][0] = -1.4;
  far[0][1] = -1.1;
  EXPECT_FALSE(check.evaluate(far).within_reach);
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

// A slab square to the axis: each sight line holds its thickness divided by the cosine of its
// angle to the slab's normal.
TEST(SightLines, ThroughASlabEachLineCountsItsThickness) {
  const V3 apex(0, 0, 2), target(0, 0, 0);
  const double t = 0.03, r = 0.1;
  Mesh slab = make_box(V3(2, 2, t));
  transform(slab, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1)));
  const CollisionModel env(slab);
  const double fraction = 0.95;
  // The rim lines end on a circle of radius 0.95 r at 0.95 of the height.
  const double cos_rim = 1.9 / std::hypot(1.9, fraction * r);
  const double expected = t + 16 * t / cos_rim;
  EXPECT_NEAR(sightline_inside_length(env, apex, target, r), expected, 1e-12);
  // Nothing in the way: nothing inside.
  Mesh aside = make_box(V3(0.1, 0.1, 0.1));
  transform(aside, Eigen::Isometry3d(Eigen::Translation3d(1, 1, 1)));
  EXPECT_EQ(sightline_inside_length(CollisionModel(aside), apex, target, r), 0.0);
  // The eye inside a box: each line counts from the eye to where it leaves.
  Mesh room = make_box(V3(1, 1, 1));
  transform(room, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 2)));
  const double inside = sightline_inside_length(CollisionModel(room), apex, target, r);
  EXPECT_NEAR(inside, 0.5 + 16 * 0.5 / cos_rim, 1e-12);
}

// Sliding the cone off a thin panel's edge, the sight lines' length falls steadily while the
// surface's intersection-line length first rises (the panel's edge face adds to it): the
// reason the visibility agent descends the former (docs/architecture.md).
TEST(SightLines, FallSteadilyOffAnEdgeWhereTheSurfaceLineRisesFirst) {
  const V3 target(0, 0, -0.45);
  Mesh panel = make_box(V3(1, 2, 0.03));
  transform(panel, Eigen::Isometry3d(Eigen::Translation3d(0.6, 0, -0.015)));  // edge at x=0.1
  const CollisionModel env(panel);
  double previous = 1e9, surface_max = 0.0, surface_start = -1.0;
  for (double x = 1.2; x >= -0.2; x -= 0.01) {
    const V3 eye(x, 0, 1.6);
    const double lines = sightline_inside_length(env, eye, target, 0.02);
    EXPECT_LE(lines, previous + 1e-12) << "at x = " << x;
    previous = lines;
    const CollisionModel cone(make_view_cone(eye, target, 0.02));
    const double surface =
        collision_length(cone, Eigen::Isometry3d::Identity(), env, Eigen::Isometry3d::Identity())
            .length;
    if (surface_start < 0) surface_start = surface;
    surface_max = std::max(surface_max, surface);
  }
  EXPECT_EQ(previous, 0.0);                      // clear at the end
  EXPECT_GT(surface_max, surface_start * 1.01);  // the bump
}

}  // namespace
}  // namespace dmu
