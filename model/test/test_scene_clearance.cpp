#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "dmu/geometry/geometry.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/model/scene_clearance.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/scenario.hpp"
#include "manikin.hpp"

namespace dmu {
namespace {

using V3 = Eigen::Vector3d;

Eigen::Isometry3d at(const V3& t, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = R;
  p.translation() = t;
  return p;
}

Body body(std::string name, std::string actor, Mesh mesh,
          const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  transform(mesh, pose);
  Body b;
  b.name = std::move(name);
  b.actor = std::move(actor);
  b.mesh = std::make_shared<const Mesh>(std::move(mesh));
  return b;
}

Actor rigid(std::string name) {
  Actor a;
  a.name = std::move(name);
  for (const char* n : {"x", "y", "z"}) a.dofs.push_back({n, DofKind::Translational, -50, 50});
  for (const char* n : {"roll", "pitch", "yaw"})
    a.dofs.push_back({n, DofKind::Rotational, 0, 0, true});
  return a;
}

// q for one rigid actor (and zeros for the others): x, y, z, roll, pitch, yaw.
Configuration pose_q(const SceneModel& m, std::array<double, 6> v, std::size_t actor = 0) {
  Configuration q;
  for (const auto& a : m.actors) q.emplace_back(a.dofs.size(), 0.0);
  for (std::size_t i = 0; i < 6; ++i) q[actor][i] = v[i];
  return q;
}

// A part (unit cube) and a static unit cube at the origin.
SceneModel two_boxes() {
  SceneModel m;
  m.actors.push_back(rigid("part"));
  m.bodies.push_back(body("cube", "part", make_box(V3(1, 1, 1))));
  m.bodies.push_back(body("block", "", make_box(V3(1, 1, 1))));
  return m;
}

TEST(SceneClearance, AxisAlignedBoxesMatchTheirGaps) {
  const SceneModel m = two_boxes();
  const ActorClearance c(m, 0);
  ASSERT_TRUE(c.has_geometry());
  EXPECT_EQ(c.pair_count(), 1u);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-4, 4);
  int separated = 0;
  for (int i = 0; i < 200; ++i) {
    const V3 t(u(rng), u(rng), u(rng));
    const V3 gap = (t.cwiseAbs() - V3(1, 1, 1)).cwiseMax(0.0);
    if (gap.norm() < 1e-3) continue;  // overlapping or touching: other tests
    ++separated;
    const auto r = c.evaluate(pose_q(m, {t.x(), t.y(), t.z(), 0, 0, 0}));
    EXPECT_NEAR(r.distance, gap.norm(), 1e-9) << t.transpose();
    EXPECT_FALSE(r.colliding);
    EXPECT_EQ(r.body_a, 0);
    EXPECT_EQ(r.body_b, 1);
    EXPECT_NEAR((r.point_a - r.point_b).norm(), r.distance, 1e-9);
    // The nearest points lie on the boxes' surfaces, in the world frame.
    const V3 la = r.point_a - t;
    EXPECT_NEAR(la.cwiseAbs().maxCoeff(), 0.5, 1e-9) << la.transpose();
    EXPECT_NEAR(r.point_b.cwiseAbs().maxCoeff(), 0.5, 1e-9) << r.point_b.transpose();
  }
  EXPECT_GT(separated, 150);
}

// A rotated box above a slab: its lowest vertex is the nearest feature, whatever the rotation.
TEST(SceneClearance, RotatedBoxAboveASlabIsItsLowestVertex) {
  SceneModel m;
  m.actors.push_back(rigid("part"));
  const V3 size(0.4, 0.3, 0.2);
  m.bodies.push_back(body("brick", "part", make_box(size)));
  m.bodies.push_back(body("slab", "", make_box(V3(20, 20, 1)), at(V3(0, 0, -0.5))));
  const ActorClearance c(m, 0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), h(0.3, 2.0), ang(-3.1, 3.1);
  for (int i = 0; i < 100; ++i) {
    const std::array<double, 6> v = {u(rng), u(rng), h(rng), ang(rng), ang(rng), ang(rng)};
    const Configuration q = pose_q(m, v);
    const Eigen::Isometry3d pose = root_pose(m.actors[0], q[0]);
    double lowest = 1e9;
    for (int k = 0; k < 8; ++k) {
      const V3 corner(k & 1 ? 0.2 : -0.2, k & 2 ? 0.15 : -0.15, k & 4 ? 0.1 : -0.1);
      lowest = std::min(lowest, (pose * corner).z());
    }
    if (lowest < 1e-3) continue;
    const auto r = c.evaluate(q);
    EXPECT_NEAR(r.distance, lowest, 1e-9);
    EXPECT_NEAR(r.point_b.z(), 0.0, 1e-9);
    EXPECT_NEAR(r.point_a.z(), lowest, 1e-9);
  }
  // A cube turned 45 degrees about z shows its edge to a wall: 2 - sqrt(2)/2.
  SceneModel w = two_boxes();
  w.bodies[1] = body("wall", "", make_box(V3(1, 4, 4)), at(V3(2.5, 0, 0)));
  const ActorClearance cw(w, 0);
  EXPECT_NEAR(cw.evaluate(pose_q(w, {0, 0, 0, 0, 0, std::numbers::pi / 4})).distance,
              2.0 - std::sqrt(0.5), 1e-9);
}

TEST(SceneClearance, SphereMeshesWithinTheirFacetting) {
  SceneModel m;
  m.actors.push_back(rigid("ball"));
  const double r = 0.25;
  const int segments = 32;
  m.bodies.push_back(body("ball", "ball", make_sphere(r, segments)));
  m.bodies.push_back(body("other", "", make_sphere(r, segments), at(V3(0, 0, 0))));
  const ActorClearance c(m, 0);
  // A facetted sphere lies between the radius (its vertices) and r cos(pi / segments) or so.
  const double facet = r * (1 - std::cos(2 * std::numbers::pi / segments));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 50; ++i) {
    V3 dir(u(rng), u(rng), u(rng));
    dir.normalize();
    const double centres = 0.6 + 0.5 * (u(rng) + 1);
    const V3 t = centres * dir;
    const auto res = c.evaluate(pose_q(m, {t.x(), t.y(), t.z(), 0, 0, 0}));
    EXPECT_LE(res.distance, centres - 2 * r + 2 * facet + 1e-9);
    EXPECT_GE(res.distance, centres - 2 * r - 1e-9);
    // The nearest points face each other along the line of centres.
    EXPECT_GT((res.point_a - res.point_b).normalized().dot(dir), 0.99);
  }
}

TEST(SceneClearance, IntersectingPairsCollideAtDistanceZero) {
  const SceneModel m = two_boxes();
  const ActorClearance c(m, 0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.9, 0.9), ang(-3, 3);
  for (int i = 0; i < 50; ++i) {
    // Surfaces cross (not one inside the other): the centre off by more than the inner box.
    V3 t(u(rng), u(rng), u(rng));
    t.x() = 0.6 + 0.3 * std::abs(u(rng));
    const Configuration q = pose_q(m, {t.x(), t.y(), t.z(), ang(rng), ang(rng), ang(rng)});
    const auto r = c.evaluate(q);
    EXPECT_TRUE(r.colliding) << t.transpose();
    EXPECT_EQ(r.distance, 0.0);
    EXPECT_EQ(r.body_a, 0);
    EXPECT_EQ(r.body_b, 1);
    EXPECT_EQ(r.point_a, r.point_b);
    // The contact point lies on both cubes (world frame), within rounding.
    EXPECT_NEAR(r.point_b.cwiseAbs().maxCoeff(), 0.5, 1e-9) << r.point_b.transpose();
    const V3 local = root_pose(m.actors[0], q[0]).inverse() * r.point_a;
    EXPECT_NEAR(local.cwiseAbs().maxCoeff(), 0.5, 1e-9) << local.transpose();
  }
  // The collision line agrees that these cross.
  const ActorCollision line(m, 0);
  EXPECT_GT(line.evaluate(pose_q(m, {0.7, 0.1, 0.2, 0.3, 0.2, 0.1})).length, 0.0);
  // One box wholly inside the other: surfaces do not meet (documented: no collision, the
  // distance between the surfaces), as the collision line has it too.
  SceneModel inner = two_boxes();
  inner.bodies[0] = body("pea", "part", make_box(V3(0.2, 0.2, 0.2)));
  const ActorClearance ci(inner, 0);
  const auto r = ci.evaluate(pose_q(inner, {0, 0, 0, 0, 0, 0}));
  EXPECT_FALSE(r.colliding);
  EXPECT_NEAR(r.distance, 0.4, 1e-9);
  EXPECT_EQ(ActorCollision(inner, 0).evaluate(pose_q(inner, {0, 0, 0, 0, 0, 0})).length, 0.0);
}

// What FCL does with faces that only touch (a box standing on another): distance 0, and
// fcl::collide calls it a collision, where the collision line sees a touch without length.
TEST(SceneClearance, TouchingFacesAreDistanceZeroAndCollideForFcl) {
  const SceneModel m = two_boxes();
  const ActorClearance c(m, 0);
  const auto q = pose_q(m, {0.2, 0.1, 1.0, 0, 0, 0});
  const auto r = c.evaluate(q);
  EXPECT_NEAR(r.distance, 0.0, 1e-12);
  EXPECT_TRUE(r.colliding);
  EXPECT_EQ(ActorCollision(m, 0).evaluate(q).crossing_pairs, 0u);
  // A hair above: clear, by that hair.
  const auto above = c.evaluate(pose_q(m, {0.2, 0.1, 1.0 + 1e-6, 0, 0, 0}));
  EXPECT_FALSE(above.colliding);
  EXPECT_NEAR(above.distance, 1e-6, 1e-12);
}

TEST(SceneClearance, NamesTheNearestOfManyBodiesAndListsTheNearOnes) {
  SceneModel m;
  m.actors.push_back(rigid("part"));
  m.actors.push_back(rigid("other"));
  m.bodies.push_back(body("cube", "part", make_box(V3(1, 1, 1))));
  m.bodies.push_back(body("near-static", "", make_box(V3(1, 1, 1)), at(V3(2.0, 0, 0))));
  m.bodies.push_back(body("far-static", "", make_box(V3(1, 1, 1)), at(V3(-4.0, 0, 0))));
  m.bodies.push_back(body("mover", "other", make_box(V3(1, 1, 1))));  // posed by actor 1
  // The actor's own second body overlaps its first: never checked against each other.
  m.bodies.push_back(body("cube-2", "part", make_box(V3(1, 1, 1)), at(V3(0.3, 0, 0))));
  const ActorClearance c(m, 0);
  EXPECT_EQ(c.pair_count(), 6u);
  Configuration q = pose_q(m, {0, 0, 0, 0, 0, 0});
  q[1][1] = 3.0;  // mover at y = 3: 2 from the cube
  auto r = c.evaluate(q);
  EXPECT_NEAR(r.distance, 0.7, 1e-9);  // cube-2 (reaching x = 0.8) to near-static (x = 1.5)
  EXPECT_EQ(r.body_a, 4);
  EXPECT_EQ(r.body_b, 1);
  q[1][1] = 1.5;  // the mover comes within 0.5
  r = c.evaluate(q);
  EXPECT_NEAR(r.distance, 0.5, 1e-9);
  EXPECT_EQ(r.body_b, 3);
  EXPECT_NEAR(r.point_b.y(), 1.0, 1e-9);  // posed by the other actor's configuration
  std::vector<ClearanceResult> near;
  c.near_pairs(q, 0.8, near);
  // cube-mover 0.5, cube-2-mover 0.5, cube-2-near 0.7 (cube-near 1.0 and the far ones left out).
  ASSERT_EQ(near.size(), 3u);
  std::vector<std::pair<int, int>> names;
  for (const auto& p : near) {
    EXPECT_LT(p.distance, 0.8);
    EXPECT_NEAR((p.point_a - p.point_b).norm(), p.distance, 1e-9);
    names.emplace_back(p.body_a, p.body_b);
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::pair<int, int>>{{0, 3}, {4, 1}, {4, 3}}));
  c.near_pairs(q, 0.4, near);
  EXPECT_TRUE(near.empty());
}

TEST(SceneClearance, MayTouchPairsAreLeftOut) {
  SceneModel m = two_boxes();
  m.bodies[1].may_touch = {"part"};  // by actor name, from the static side
  m.bodies.push_back(body("wall", "", make_box(V3(1, 1, 1)), at(V3(3, 0, 0))));
  const ActorClearance c(m, 0);
  EXPECT_EQ(c.pair_count(), 1u);
  const auto r = c.evaluate(pose_q(m, {0.3, 0, 0, 0, 0, 0}));  // deep in the block
  EXPECT_FALSE(r.colliding);
  EXPECT_NEAR(r.distance, 1.7, 1e-9);
  EXPECT_EQ(r.body_b, 2);
  // By body name, from the actor's side.
  SceneModel n = two_boxes();
  n.bodies[0].may_touch = {"block"};
  const ActorClearance cn(n, 0);
  EXPECT_EQ(cn.pair_count(), 0u);
  EXPECT_TRUE(std::isinf(cn.evaluate(pose_q(n, {0.3, 0, 0, 0, 0, 0})).distance));
}

TEST(SceneClearance, CutoffSkipsFarPairs) {
  const SceneModel m = two_boxes();
  const ActorClearance c(m, 0);
  const auto q = pose_q(m, {3, 0, 0, 0, 0, 0});  // 2 m apart
  const auto full = c.evaluate(q);
  EXPECT_NEAR(full.distance, 2.0, 1e-9);
  const auto within = c.evaluate(q, 2.5);
  EXPECT_NEAR(within.distance, 2.0, 1e-9);
  EXPECT_EQ(within.body_b, 1);
  const auto beyond = c.evaluate(q, 1.5);
  EXPECT_TRUE(std::isinf(beyond.distance));
  EXPECT_EQ(beyond.body_a, -1);
  EXPECT_EQ(beyond.body_b, -1);
  // Turned 45 degrees: just below the distance nothing, just above it the pair.
  const auto turned = pose_q(m, {3, 0, 0, 0, 0, std::numbers::pi / 4});
  const double d = c.evaluate(turned).distance;
  EXPECT_NEAR(d, 2.5 - std::sqrt(0.5), 1e-9);
  EXPECT_TRUE(std::isinf(c.evaluate(turned, d - 1e-6).distance));
  EXPECT_NEAR(c.evaluate(turned, d + 1e-6).distance, d, 1e-9);
}

// An articulated actor: each link's body posed by forward kinematics.
TEST(SceneClearance, ArticulatedLinksArePosed) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("dmu-test-clearance-" + std::to_string(::getpid()));  // one per process
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "arm.urdf") << R"(<robot name="arm">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0.5 0 0"/><geometry><box size="1 0.1 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>)";
  const std::string yaml =
      "name: arm\ndelta_pos: 0.01\ndelta_or: 1\nenvironment:\n"
      "  - {name: wall, box: {size: [0.2, 4, 4]}, pose: {xyz: [1.5, 0, 0]}}\n"
      "actors:\n  - name: arm\n    urdf: " +
      (dir / "arm.urdf").string() +
      "\n    dofs:\n      - {name: x, type: translational, lower: -5, upper: "
      "5}\n    start: {}\n"
      "agents:\n  - {id: none, kind: constant, actor: arm, dofs: [x], "
      "params: {delta: {x: 0}}}\n";
  const Scenario s = parse_scenario(yaml, (dir / "arm.yaml").string());
  const ActorClearance c(s.model, 0);
  ASSERT_TRUE(c.has_geometry());
  const auto j1 = s.model.actors[0].dof_index("j1");
  ASSERT_TRUE(j1);
  Configuration q = s.start;
  // Straight along x: the link's end at x = 1, the wall's face at 1.4.
  auto r = c.evaluate(q);
  EXPECT_NEAR(r.distance, 0.4, 1e-9);
  EXPECT_EQ(s.model.bodies[r.body_a].link, "l1");
  EXPECT_EQ(c.frame_of(r.body_a), s.model.actors[0].kinematics->link_index("l1"));
  // Turned by a: the far corner at (cos a + 0.05 sin a) from the base.
  for (double a : {0.3, -0.6, 1.0}) {
    q[0][*j1] = a;
    r = c.evaluate(q);
    const double reach = std::cos(a) + 0.05 * std::abs(std::sin(a));
    EXPECT_NEAR(r.distance, 1.4 - reach, 1e-9) << a;
  }
  // The root DOF moves every link: 0.3 along x brings the base box no nearer than the link.
  q[0][*j1] = 0.0;
  q[0][0] = 0.3;
  EXPECT_NEAR(c.evaluate(q).distance, 0.1, 1e-9);
}

// The manikin standing in the trap scene: every body accounted for, clear of the walls.
TEST(SceneClearance, ManikinInAScene) {
  const std::string yaml =
      "name: m\ndelta_pos: 0.01\ndelta_or: 1\nenvironment:\n"
      "  - {name: wall, box: {size: [0.1, 4, 3]}, pose: {xyz: [1.0, 0, 1.5]}}\n"
      "actors:\n" +
      test::manikin_actor("{x: 0, y: 0}") +
      "agents:\n  - {id: none, kind: constant, actor: manikin, dofs: [x], "
      "params: {delta: {x: 0}}}\n";
  const Scenario s = parse_scenario(yaml, "manikin.yaml");
  const ActorClearance c(s.model, 0);
  ASSERT_TRUE(c.has_geometry());
  auto r = c.evaluate(s.start);
  ASSERT_TRUE(std::isfinite(r.distance));
  EXPECT_FALSE(r.colliding);
  EXPECT_EQ(s.model.bodies[r.body_b].name, "wall");
  EXPECT_EQ(s.model.bodies[r.body_a].actor, "manikin");
  EXPECT_NEAR(r.point_b.x(), 0.95, 1e-9);
  // Walking toward the wall by 5 cm takes 5 cm off the clearance.
  Configuration q = s.start;
  q[0][0] += 0.05;
  EXPECT_NEAR(c.evaluate(q).distance, r.distance - 0.05, 1e-9);
  // Into it: a collision, the collision line agrees.
  q[0][0] += r.distance + 0.02;
  EXPECT_TRUE(c.evaluate(q).colliding);
  EXPECT_GT(ActorCollision(s.model, 0).evaluate(q).length, 0.0);
}

}  // namespace
}  // namespace dmu
