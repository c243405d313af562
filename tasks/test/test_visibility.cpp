#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "contributions.hpp"
#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/visibility.hpp"
#include "dmu/geometry/collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/tasks/visibility_check.hpp"
#include "manikin.hpp"

namespace dmu {
namespace {

using test::delta;
using test::diagnostic;

using V3 = Eigen::Vector3d;
namespace fs = std::filesystem;

// Sight lines toward a target that lies on no body.
SightRegion towards(const V3& eye, const V3& target, double radius) {
  return TargetSurface().region(eye, target, radius);
}

TEST(ViewCone, IsAClosedConeOfTheRightSize) {
  const V3 apex(0, 0, 1.6), target(0, 3, 1.0);
  Mesh cone = make_view_cone(apex, target, 0.1, 16);
  const auto report = validate_mesh(cone, "cone");
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(cone.triangle_count(), 32u);
  // The base is the disc around the target itself, not short of it.
  for (std::size_t i = 2; i < cone.vertices.size(); ++i) {
    EXPECT_NEAR((cone.vertices[i] - target).norm(), 0.1, 1e-12);
    EXPECT_NEAR((cone.vertices[i] - target).dot(target - apex), 0.0, 1e-12);  // orthogonal to u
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
  EXPECT_GT(diagnostic(c, diagnostic_keys::cone_length), 0.0);
  EXPECT_GT(delta(c, "x"), 0.0);
  // Far to the side the view is clear: nothing to do.
  st.q[0][0] = 1.0;
  Contribution clear;
  agent->compute(st, clear);
  EXPECT_EQ(diagnostic(clear, diagnostic_keys::cone_length), 0.0);
  EXPECT_EQ(diagnostic(clear, diagnostic_keys::segment_blocked), 0.0);
  EXPECT_TRUE(clear.deltas.empty());
  // Behind the middle of the panel the segment itself is blocked.
  st.q[0][0] = -0.5;
  Contribution hidden;
  agent->compute(st, hidden);
  EXPECT_EQ(diagnostic(hidden, diagnostic_keys::segment_blocked), 1.0);
}

// A viewer of its own: an eye inside a head, and an arm whose hand swings in front of it about
// a vertical shoulder axis (at 41.8° the hand's middle crosses the line of sight).
const char* kViewerUrdf = R"(<robot name="viewer">
  <link name="base"/>
  <link name="head"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="eye"/>
  <link name="arm"><collision><origin xyz="0 0.3 0"/><geometry><box size="0.08 0.02 0.3"/></geometry></collision></link>
  <joint name="neck" type="fixed"><parent link="base"/><child link="head"/><origin xyz="0 0 1.6"/></joint>
  <joint name="eyes" type="fixed"><parent link="head"/><child link="eye"/><origin xyz="0 0.06 0"/></joint>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0.2 0 1.6"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
)";

// The viewer before a board; the target on the board's face (y = 2), 0.4 m below the eye;
// `extra` goes into the environment, `actors` after the viewer, `body` is the target's key.
Scenario viewer_scene(const std::string& extra, const std::string& actors = "",
                      const std::string& body = ", body: board",
                      const std::string& urdf = kViewerUrdf) {
  const fs::path file = fs::path(::testing::TempDir()) /
                        ("viewer-" + std::to_string(::getpid()) + ".urdf");  // one per process
  std::ofstream(file) << urdf;
  return parse_scenario(R"(name: viewer
delta_pos: 0.01
delta_or: 1
environment:
  - {name: board, box: {size: [1.0, 0.05, 1.0]}, pose: {xyz: [0, 2.025, 1.2]}}
)" + extra + R"(actors:
  - name: viewer
    urdf: )" + file.string() +
                            R"(
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
)" + actors + R"(targets:
  - {name: spot, position: [0, 2, 1.2])" +
                            body + R"(}
task: {kind: visibility, actor: viewer, target: spot, cone_min: 0.02}
guide: {when: off}
agents:
  - {id: visual, kind: visibility, actor: viewer, dofs: [x, y, theta],
     params: {target: spot, cone_min: 0.02, cone_max: 0.05}}
)",
                        "viewer.yaml");
}

// A plate 2 mm thick, 4 cm square, parallel to the board, its back `gap` in front of the face.
std::string plate(double gap) {
  std::ostringstream os;
  os << "  - {name: plate, box: {size: [0.04, 0.002, 0.04]}, pose: {xyz: [0, " << 2.0 - gap - 0.001
     << ", 1.2]}}\n";
  return os.str();
}

// An obstacle 5 mm, or 1 mm, in front of the target hides it: the sight lines run to the
// target's face, kSightEndTolerance short, not 95 % of the way.
TEST(SightLines, AnObstacleFiveOrOneMillimetreInFrontOfTheTargetHidesIt) {
  const Configuration q{{0, 0, 0, 0}};
  for (double gap : {0.005, 0.001}) {
    const Scenario s = viewer_scene(plate(gap));
    const VisibilityVerdict v = VisibilityCheck(s.model, *s.visibility).evaluate(q);
    EXPECT_FALSE(v.segment_free) << gap;
    EXPECT_FALSE(v.cone_free) << gap;
    EXPECT_EQ(v.blockers, std::vector<std::string>{"plate"}) << gap;
    // The visibility agent sees it too, and acts.
    auto agent = make_agent(describe(s, "s"), 0);
    StateData st{"s", 0, q, {0}, s.delta_pos, s.delta_or, true, {}};
    Contribution c;
    agent->compute(st, c);
    EXPECT_EQ(diagnostic(c, diagnostic_keys::segment_blocked), 1.0) << gap;
    EXPECT_EQ(diagnostic(c, diagnostic_keys::cone_blocked), 1.0) << gap;
    EXPECT_GT(diagnostic(c, diagnostic_keys::sightline_length), 0.0) << gap;
    EXPECT_FALSE(c.deltas.empty()) << gap;
  }
  // Moved 5 cm aside, the plate hides nothing; nor does the board the target lies on.
  std::string aside = plate(0.005);
  aside.replace(aside.find("xyz: [0,"), 8, "xyz: [0.07,");
  const Scenario clear = viewer_scene(aside);
  const VisibilityVerdict v = VisibilityCheck(clear.model, *clear.visibility).evaluate(q);
  EXPECT_TRUE(v.segment_free && v.cone_free) << v.cone_length;
  EXPECT_TRUE(v.blockers.empty());
  auto agent = make_agent(describe(clear, "s"), 0);
  StateData st{"s", 0, q, {0}, clear.delta_pos, clear.delta_or, true, {}};
  Contribution c;
  agent->compute(st, c);
  EXPECT_EQ(diagnostic(c, diagnostic_keys::cone_blocked), 0.0);
  EXPECT_TRUE(c.deltas.empty());
  // Without `body:`, the disc, seen obliquely, dips into the board: the board blocks.
  const Scenario no_body = viewer_scene("", "", "");
  const VisibilityVerdict dipped = VisibilityCheck(no_body.model, *no_body.visibility).evaluate(q);
  EXPECT_TRUE(dipped.segment_free);
  EXPECT_FALSE(dipped.cone_free);
  EXPECT_EQ(dipped.blockers, std::vector<std::string>{"board"});
  // From behind the board's face, the board itself hides the target.
  const Configuration behind{{0, 3, 0, 0}};
  const VisibilityVerdict back = VisibilityCheck(clear.model, *clear.visibility).evaluate(behind);
  EXPECT_FALSE(back.segment_free || back.cone_free);
  EXPECT_EQ(back.blockers, std::vector<std::string>{"board"});
}

// The viewer's own hand in front of its eye blocks the view; its head, which the eye sits in,
// does not; another actor's body does.
TEST(SightLines, TheViewersOwnHandBlocksItsHeadDoesNot) {
  const Scenario s = viewer_scene("", R"(  - name: drone
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
    start: {x: 3, y: 0}
    geometry:
      - {name: drone-body, box: {size: [0.1, 0.1, 0.1]}, pose: {xyz: [0, 0, 1.4]}}
)");
  const VisibilityCheck check(s.model, *s.visibility);
  EXPECT_EQ(check.mount_link(), "head");
  Configuration q = s.start;
  const auto shoulder = *s.model.actors[0].dof_index("shoulder");
  const VisibilityVerdict free = check.evaluate(q);  // the hand beside the head
  EXPECT_TRUE(free.segment_free && free.cone_free) << free.blockers.size();
  EXPECT_TRUE(free.blockers.empty());
  q[0][shoulder] = std::asin(2.0 / 3.0);  // the hand before the eye
  const VisibilityVerdict hand = check.evaluate(q);
  EXPECT_FALSE(hand.segment_free);
  EXPECT_FALSE(hand.cone_free);
  EXPECT_EQ(hand.blockers, std::vector<std::string>{"viewer.arm"});
  // The other actor flies into the line of sight, half way.
  q[0][shoulder] = 0;
  q[1] = {0, 1.0};
  const VisibilityVerdict drone = check.evaluate(q);
  EXPECT_FALSE(drone.segment_free);
  EXPECT_EQ(drone.blockers, std::vector<std::string>{"drone-body"});
  // An eye link with a body of its own (a camera housing) is mounted on that: the head it sits
  // in then blocks like any other body.
  std::string urdf = kViewerUrdf;
  urdf.replace(urdf.find("<link name=\"eye\"/>"), 18,
               "<link name=\"eye\"><collision><origin xyz=\"0 -0.01 0\"/><geometry><box "
               "size=\"0.02 0.02 0.02\"/></geometry></collision></link>");
  const Scenario camera = viewer_scene("", "", ", body: board", urdf);
  const VisibilityCheck housed(camera.model, *camera.visibility);
  EXPECT_EQ(housed.mount_link(), "eye");
  EXPECT_EQ(housed.evaluate(camera.start).blockers, std::vector<std::string>{"viewer.head"});
}

// The generated trap scene loads: the floor around the opening, the manikin and its agents.
TEST(TrapScenario, Loads) {
  const Scenario s = load_scenario(DMU_MODELS_DIR "/../scenarios/trap-visibility.yaml");
  EXPECT_EQ(s.agents.size(), 5u);  // its four and the guide it gets
  EXPECT_EQ(s.guide.when, GuideWhen::OnStall);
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
// angle to the slab's normal — the axis, 16 lines to the rim and 8 to half the radius.
TEST(SightLines, ThroughASlabEachLineCountsItsThickness) {
  const V3 apex(0, 0, 2), target(0, 0, 0);
  const double t = 0.03, r = 0.1;
  Mesh slab = make_box(V3(2, 2, t));
  transform(slab, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1)));
  const CollisionModel env(slab);
  const double cos_rim = 2 / std::hypot(2, r), cos_half = 2 / std::hypot(2, r / 2);
  const double expected = t + 16 * t / cos_rim + 8 * t / cos_half;
  EXPECT_NEAR(sightline_inside_length(env, towards(apex, target, r)), expected, 1e-12);
  // Nothing in the way: nothing inside.
  Mesh aside = make_box(V3(0.1, 0.1, 0.1));
  transform(aside, Eigen::Isometry3d(Eigen::Translation3d(1, 1, 1)));
  EXPECT_EQ(sightline_inside_length(CollisionModel(aside), towards(apex, target, r)), 0.0);
  // The eye inside a box: each line counts from the eye to where it leaves.
  Mesh room = make_box(V3(1, 1, 1));
  transform(room, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 2)));
  const double inside = sightline_inside_length(CollisionModel(room), towards(apex, target, r));
  EXPECT_NEAR(inside, 0.5 + 16 * 0.5 / cos_rim + 8 * 0.5 / cos_half, 1e-12);
  // A slab just above the target counts too, up to the end tolerance short of the disc.
  Mesh low = make_box(V3(2, 2, t));
  transform(low, Eigen::Isometry3d(Eigen::Translation3d(0, 0, t / 2)));
  const double last = t - kSightEndTolerance;
  EXPECT_NEAR(sightline_inside_length(CollisionModel(low), towards(apex, target, r)),
              last + 16 * last / cos_rim + 8 * last / cos_half, 1e-12);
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
    const double lines = sightline_inside_length(env, towards(eye, target, 0.02));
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
