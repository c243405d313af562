#pragma once
// Segments against a triangle mesh: a bounding-volume tree of axis-aligned boxes over the
// triangles and Möller–Trumbore per triangle. The sight lines of dmu-verify and its inside
// test (parity of crossings) use it; it shares nothing with core's visibility code.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "dmu/geometry/geometry.hpp"

namespace dmu::verify {

struct SegmentHit {
  std::optional<double> first;  // smallest t in [0, 1] where p + t d crosses a triangle
  // A triangle edge passes within the margin of the segment: moving the segment sideways by
  // that much could change whether it is blocked.
  bool near_edge = false;
};

// Where the segment p + t d, t in [0, 1], crosses triangle (a, b, c): t, or empty.
std::optional<double> segment_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                       const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

// Distance between the segments [p0, p1] and [q0, q1].
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                        const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

class RayTree {
 public:
  // The mesh is copied: the tree stands alone. Vertices in the mesh's own frame.
  explicit RayTree(const Mesh& mesh);

  const Eigen::AlignedBox3d& box() const { return nodes_.front().box; }
  std::size_t triangle_count() const { return triangles_.size(); }

  // The segment p + t d, t in [0, 1]. With margin > 0, also whether an edge is that near.
  SegmentHit cast(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double margin = 0.0) const;

  // Whether p lies inside the (closed) mesh: the parity of the crossings of three rays in
  // fixed, skewed directions, the majority of them (a ray through an edge counts wrongly).
  bool contains(const Eigen::Vector3d& p) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::uint32_t first = 0, count = 0;  // leaf: triangles [first, first + count)
    std::uint32_t left = 0, right = 0;   // inner node (count == 0)
  };
  std::uint32_t build(std::uint32_t first, std::uint32_t count,
                      std::vector<Eigen::Vector3d>& centroids);
  template <typename Visit>
  void traverse(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double margin,
                Visit&& visit) const;
  std::size_t crossings(const Eigen::Vector3d& p, const Eigen::Vector3d& d) const;

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<std::uint32_t, 3>> triangles_;  // reordered by the tree
  std::vector<Node> nodes_;
};

}  // namespace dmu::verify
