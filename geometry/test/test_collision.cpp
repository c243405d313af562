#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "dmu/geometry/collision.hpp"

namespace dmu {
namespace {

using V3 = Eigen::Vector3d;

Eigen::Isometry3d at(const V3& t, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = R;
  p.translation() = t;
  return p;
}

Eigen::Isometry3d random_pose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  return at(V3(u(rng), u(rng), u(rng)) * 3.0, q.toRotationMatrix());
}

TEST(TriangleIntersection, CrossingTrianglesGiveTheirCommonSegment) {
  // Triangle in z = 0 and a vertical one through it along x in [0, 1] at y = 0.25.
  const auto r = intersect_triangles(V3(-1, -1, 0), V3(3, -1, 0), V3(-1, 3, 0),  //
                                     V3(0, 0.25, -1), V3(1, 0.25, -1), V3(0.5, 0.25, 1));
  ASSERT_EQ(r.kind, ContactKind::Crossing);
  // The vertical triangle's section at z = 0 runs from x = 0.25 to x = 0.75.
  EXPECT_NEAR(r.length(), 0.5, 1e-12);
  EXPECT_NEAR(std::min(r.a.x(), r.b.x()), 0.25, 1e-12);
}

TEST(TriangleIntersection, SeparatedTouchingCoplanarAndDegenerate) {
  const V3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_EQ(intersect_triangles(a, b, c, V3(0, 0, 1), V3(1, 0, 1), V3(0, 1, 2)).kind,
            ContactKind::None);
  // A vertex touching the face from above.
  EXPECT_EQ(intersect_triangles(a, b, c, V3(0.2, 0.2, 0), V3(0.2, 0.5, 1), V3(0.5, 0.2, 1)).kind,
            ContactKind::Touching);
  EXPECT_EQ(intersect_triangles(a, b, c, V3(0.1, 0.1, 0), V3(2, 0.1, 0), V3(0.1, 2, 0)).kind,
            ContactKind::Coplanar);
  // Zero-area triangle (collinear points): never a contact, never NaN.
  const auto d = intersect_triangles(a, b, c, V3(0.2, 0.2, -1), V3(0.2, 0.2, 0), V3(0.2, 0.2, 1));
  EXPECT_EQ(d.kind, ContactKind::None);
  // An edge lying in the other surface: a touch, not a crossing (a box standing on a floor).
  const auto e = intersect_triangles(a, b, c, V3(0.1, 0.1, 0), V3(0.6, 0.1, 0), V3(0.3, 0.1, 1));
  EXPECT_EQ(e.kind, ContactKind::Touching);
  EXPECT_EQ(e.length(), 0.0);
  // A vertex in the plane while the other two straddle it still crosses.
  const auto f = intersect_triangles(a, b, c, V3(0.2, 0.2, 0), V3(0.6, 0.1, -1), V3(0.3, 0.1, 1));
  EXPECT_EQ(f.kind, ContactKind::Crossing);
  EXPECT_GT(f.length(), 0.0);
}

TEST(TriangleIntersection, IsSymmetric) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int crossings = 0;
  for (int i = 0; i < 5000; ++i) {
    V3 p[3], q[3];
    for (auto& v : p) v = V3(u(rng), u(rng), u(rng));
    for (auto& v : q) v = V3(u(rng), u(rng), u(rng));
    const auto r1 = intersect_triangles(p[0], p[1], p[2], q[0], q[1], q[2]);
    const auto r2 = intersect_triangles(q[0], q[1], q[2], p[0], p[1], p[2]);
    ASSERT_EQ(r1.kind, r2.kind) << i;
    EXPECT_NEAR(r1.length(), r2.length(), 1e-12) << i;
    crossings += r1.kind == ContactKind::Crossing;
  }
  EXPECT_GT(crossings, 100);  // the sample exercises crossings, not only misses
}

class CollisionLength : public ::testing::Test {
 protected:
  CollisionModel cube{make_box(V3(1, 1, 1))};
};

// Unit cubes, one shifted by (0.5, 0.4, 0.3): the surfaces cross along six segments of
// lengths 0.7, 0.6, 0.7, 0.5, 0.6, 0.5.
TEST_F(CollisionLength, InterpenetratingBoxes) {
  const auto r = collision_length(cube, at(V3::Zero()), cube, at(V3(0.5, 0.4, 0.3)), true);
  EXPECT_NEAR(r.length, 3.6, 1e-9);
  EXPECT_TRUE(r.colliding());
  EXPECT_GT(r.crossing_pairs, 6u);
  const auto far = collision_length(cube, at(V3::Zero()), cube, at(V3(1.5, 0, 0)));
  EXPECT_EQ(far.length, 0.0);
  EXPECT_FALSE(far.colliding());
  // Fully inside: the surfaces do not meet, so l = 0 (the criterion sees crossings only).
  CollisionModel big{make_box(V3(3, 3, 3))};
  EXPECT_EQ(collision_length(cube, at(V3::Zero()), big, at(V3::Zero())).length, 0.0);
}

TEST_F(CollisionLength, BoxRestingOnAFloorOnlyTouches) {
  CollisionModel floor{make_box(V3(4, 4, 1))};
  const auto r = collision_length(cube, at(V3(0.3, 0.2, 1.0)), floor, at(V3::Zero()));
  EXPECT_EQ(r.length, 0.0);
  EXPECT_GT(r.touching_pairs, 0u);
}

// A plane through a sphere: the line is a circle, 2πr in the limit of fine tessellation.
TEST_F(CollisionLength, PlaneThroughSphereConvergesToTheCircle) {
  const double radius = 0.8, height = 0.3;
  const double circle = 2 * std::numbers::pi * std::sqrt(radius * radius - height * height);
  CollisionModel plate{make_box(V3(4, 4, 0.001))};
  const auto tilt = at(V3(0.013, -0.007, height), rotation_rpy(0.0, 0.0, 0.1));
  double previous_error = 1e9;
  for (int segments : {16, 64, 256}) {
    CollisionModel sphere{make_sphere(radius, segments)};
    // The plate is thin: its two faces cut the sphere twice, 1 mm apart.
    const auto r = collision_length(sphere, at(V3::Zero()), plate, tilt);
    const double error = std::abs(r.length / 2 - circle);
    EXPECT_LT(error, previous_error) << segments << " segments";
    previous_error = error;
  }
  EXPECT_LT(previous_error / circle, 1e-3);
}

TEST_F(CollisionLength, SymmetricAndInvariantUnderRigidMotion) {
  CollisionModel sphere{make_sphere(0.7, 48)};
  CollisionModel capsule{make_capsule(0.3, 1.2, 40)};
  std::mt19937_64 rng(42);
  for (int i = 0; i < 20; ++i) {
    const auto pa = random_pose(rng);
    Eigen::Isometry3d pb = pa * at(V3(0.4, 0.2, -0.3), rotation_rpy(0.3, -0.2, 0.9));
    const auto ab = collision_length(sphere, pa, capsule, pb);
    const auto ba = collision_length(capsule, pb, sphere, pa);
    EXPECT_NEAR(ab.length, ba.length, 1e-9 * (1 + ab.length));
    EXPECT_EQ(ab.crossing_pairs, ba.crossing_pairs);
    const auto g = random_pose(rng);
    const auto moved = collision_length(sphere, g * pa, capsule, g * pb);
    EXPECT_NEAR(moved.length, ab.length, 1e-9 * (1 + ab.length));
    EXPECT_GT(ab.length, 0.0);
  }
}

TEST_F(CollisionLength, CandidatesWithAMarginCoverEveryPerturbedPose) {
  CollisionModel sphere{make_sphere(0.7, 64)};
  const auto base = at(V3(0.9, 0.1, 0.2));
  const double step = 0.01;
  std::vector<TrianglePair> wide;
  find_candidate_pairs(sphere, base, cube, at(V3::Zero()), step * (1 + sphere.radius()), wide);
  for (const V3& d : {V3(step, 0, 0), V3(0, -step, 0), V3(0, 0, step)}) {
    const auto pose = at(base.translation() + d);
    const auto full = collision_length(sphere, pose, cube, at(V3::Zero()));
    const auto reused = evaluate_pairs(sphere, pose, cube, at(V3::Zero()), wide);
    EXPECT_DOUBLE_EQ(reused.length, full.length);
  }
}

}  // namespace
}  // namespace dmu
