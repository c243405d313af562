// Segments against meshes (the library's own Möller–Trumbore and box tree), and the inside
// test, against answers that follow from the geometry.

#include <gtest/gtest.h>

#include <random>

#include "dmu/geometry/geometry.hpp"
#include "dmu/verify/raycast.hpp"

namespace dmu::verify {
namespace {

TEST(VerifyRaycast, SegmentMeetsABoxWhereItsFaceIs) {
  const RayTree tree(make_box(Eigen::Vector3d(1, 1, 1)));  // [-0.5, 0.5]^3
  const auto h = tree.cast(Eigen::Vector3d(-2, 0.1, 0.2), Eigen::Vector3d(4, 0, 0));
  ASSERT_TRUE(h.first);
  EXPECT_NEAR(*h.first, 1.5 / 4.0, 1e-12);  // enters at x = -0.5
  EXPECT_FALSE(tree.cast(Eigen::Vector3d(-2, 0.6, 0), Eigen::Vector3d(4, 0, 0)).first);
  // Stops short of the box.
  EXPECT_FALSE(tree.cast(Eigen::Vector3d(-2, 0, 0), Eigen::Vector3d(1.49, 0, 0)).first);
}

TEST(VerifyRaycast, AnEdgeWithinTheMarginIsReported) {
  const RayTree tree(make_box(Eigen::Vector3d(1, 1, 1)));
  // Passing 0.05 mm above the top face's edge, outside: clear but near.
  const auto h = tree.cast(Eigen::Vector3d(-2, 0, 0.50005), Eigen::Vector3d(4, 0, 0), 1e-4);
  EXPECT_FALSE(h.first);
  EXPECT_TRUE(h.near_edge);
  // 1 mm above: clear and not near.
  EXPECT_FALSE(tree.cast(Eigen::Vector3d(-2, 0, 0.501), Eigen::Vector3d(4, 0, 0), 1e-4).near_edge);
}

TEST(VerifyRaycast, SegmentDistanceOfSkewLines) {
  EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {0.5, -1, 2}, {0.5, 1, 2}), 2.0, 1e-12);
  EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {4, 0, 0}), 2.0, 1e-12);
  EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {0.5, 0, 0}, {0.5, 0, 0}), 0.0, 1e-12);
}

// Property: against a sphere, a segment is blocked exactly when its line comes nearer the
// centre than the radius (up to the facets' depth), the tree agreeing with brute force.
TEST(VerifyRaycast, TreeAgreesWithEveryTriangleTriedInTurn) {
  const Mesh sphere = make_sphere(0.3, 32);
  const RayTree tree(sphere);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng)), d(u(rng), u(rng), u(rng));
    std::optional<double> brute;
    for (const auto& t : sphere.triangles)
      if (auto x = segment_triangle(p, d, sphere.vertices[t[0]], sphere.vertices[t[1]],
                                    sphere.vertices[t[2]]))
        if (!brute || *x < *brute) brute = x;
    const auto h = tree.cast(p, d);
    ASSERT_EQ(h.first.has_value(), brute.has_value()) << k;
    if (brute) {
      EXPECT_DOUBLE_EQ(*h.first, *brute);
      ++hits;
    }
  }
  EXPECT_GT(hits, 50);
}

TEST(VerifyRaycast, InsideAClosedMeshAndOutside) {
  const RayTree tree(make_cylinder(0.2, 1.0, 24));
  EXPECT_TRUE(tree.contains(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(tree.contains(Eigen::Vector3d(0.1, -0.05, 0.45)));
  EXPECT_FALSE(tree.contains(Eigen::Vector3d(0, 0, 0.55)));
  EXPECT_FALSE(tree.contains(Eigen::Vector3d(0.25, 0, 0)));
}

}  // namespace
}  // namespace dmu::verify
