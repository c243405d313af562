#include "dmu/verify/raycast.hpp"

#include <algorithm>
#include <cmath>

namespace dmu::verify {

std::optional<double> segment_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                       const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  // Parallel to the plane (or a degenerate triangle): no crossing point; an edge-on approach is
  // what the margin's near_edge reports.
  if (std::abs(det) <= 1e-14 * e1.norm() * e2.norm() * d.norm()) return std::nullopt;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const Eigen::Vector3d qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = inv * e2.dot(qv);
  if (t < 0.0 || t > 1.0) return std::nullopt;
  return t;
}

double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                        const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  // Ericson, Real-Time Collision Detection, 5.1.9.
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 1e-300 && e <= 1e-300) return r.norm();
  if (a <= 1e-300) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-300) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p0 + s * d1 - (q0 + t * d2)).norm();
}

namespace {

// Whether p + t d, t in [0, 1], meets the box grown by margin.
bool segment_meets_box(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                       const Eigen::AlignedBox3d& box, double margin) {
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double lo = box.min()[k] - margin, hi = box.max()[k] + margin;
    if (std::abs(d[k]) < 1e-300) {
      if (p[k] < lo || p[k] > hi) return false;
      continue;
    }
    double a = (lo - p[k]) / d[k], b = (hi - p[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

constexpr std::uint32_t kLeafSize = 4;

}  // namespace

RayTree::RayTree(const Mesh& mesh) : vertices_(mesh.vertices), triangles_(mesh.triangles) {
  std::vector<Eigen::Vector3d> centroids(triangles_.size());
  for (std::size_t i = 0; i < triangles_.size(); ++i) {
    const auto& t = triangles_[i];
    centroids[i] = (vertices_[t[0]] + vertices_[t[1]] + vertices_[t[2]]) / 3.0;
  }
  nodes_.reserve(2 * triangles_.size() / kLeafSize + 2);
  if (triangles_.empty())
    nodes_.emplace_back();  // an empty root
  else
    build(0, static_cast<std::uint32_t>(triangles_.size()), centroids);  // the root is node 0
}

std::uint32_t RayTree::build(std::uint32_t first, std::uint32_t count,
                             std::vector<Eigen::Vector3d>& centroids) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box;
  Eigen::AlignedBox3d centre_box;
  for (std::uint32_t i = first; i < first + count; ++i) {
    for (auto v : triangles_[i]) box.extend(vertices_[v]);
    centre_box.extend(centroids[i]);
  }
  nodes_[index].box = box;
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  centre_box.sizes().maxCoeff(&axis);
  const std::uint32_t half = count / 2;
  // Triangles and their centroids move together: sort an index range, then permute both.
  std::vector<std::uint32_t> order(count);
  for (std::uint32_t i = 0; i < count; ++i) order[i] = first + i;
  std::nth_element(
      order.begin(), order.begin() + half, order.end(),
      [&](std::uint32_t a, std::uint32_t b) { return centroids[a][axis] < centroids[b][axis]; });
  std::vector<std::array<std::uint32_t, 3>> tris(count);
  std::vector<Eigen::Vector3d> cents(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    tris[i] = triangles_[order[i]];
    cents[i] = centroids[order[i]];
  }
  std::copy(tris.begin(), tris.end(), triangles_.begin() + first);
  std::copy(cents.begin(), cents.end(), centroids.begin() + first);
  const std::uint32_t left = build(first, half, centroids);
  const std::uint32_t right = build(first + half, count - half, centroids);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

template <typename Visit>
void RayTree::traverse(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double margin,
                       Visit&& visit) const {
  if (triangles_.empty()) return;
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (!segment_meets_box(p, d, n.box, margin)) continue;
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) visit(triangles_[i]);
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
}

SegmentHit RayTree::cast(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double margin) const {
  SegmentHit hit;
  const Eigen::Vector3d q = p + d;
  traverse(p, d, margin, [&](const std::array<std::uint32_t, 3>& t) {
    const Eigen::Vector3d& a = vertices_[t[0]];
    const Eigen::Vector3d& b = vertices_[t[1]];
    const Eigen::Vector3d& c = vertices_[t[2]];
    if (const auto x = segment_triangle(p, d, a, b, c))
      if (!hit.first || *x < *hit.first) hit.first = *x;
    if (margin > 0.0 && !hit.near_edge)
      hit.near_edge = segment_distance(p, q, a, b) <= margin ||
                      segment_distance(p, q, b, c) <= margin ||
                      segment_distance(p, q, c, a) <= margin;
  });
  return hit;
}

std::size_t RayTree::crossings(const Eigen::Vector3d& p, const Eigen::Vector3d& d) const {
  std::size_t n = 0;
  traverse(p, d, 0.0, [&](const std::array<std::uint32_t, 3>& t) {
    if (segment_triangle(p, d, vertices_[t[0]], vertices_[t[1]], vertices_[t[2]])) ++n;
  });
  return n;
}

bool RayTree::contains(const Eigen::Vector3d& p) const {
  if (triangles_.empty() || !box().contains(p)) return false;
  // Long enough to leave the box from anywhere inside it.
  const double length = 2.0 * box().diagonal().norm() + 1.0;
  static const Eigen::Vector3d directions[3] = {
      Eigen::Vector3d(0.5773, 0.5774, 0.5775).normalized(),
      Eigen::Vector3d(-0.7071, 0.3003, 0.6402).normalized(),
      Eigen::Vector3d(0.2113, -0.9312, 0.2967).normalized()};
  int odd = 0;
  for (const auto& d : directions) odd += crossings(p, length * d) % 2;
  return odd >= 2;
}

}  // namespace dmu::verify
