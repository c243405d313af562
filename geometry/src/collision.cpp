#include "dmu/geometry/collision.hpp"

#include <algorithm>
#include <cmath>

namespace dmu {

namespace {

using V3 = Eigen::Vector3d;

// Signed distances (scaled by |n|) of three points to a plane, with values that are zero up
// to rounding snapped to exactly zero, so that touching configurations are recognised.
std::array<double, 3> plane_distances(const V3& n, const V3& origin, const V3& x0, const V3& x1,
                                      const V3& x2) {
  std::array<double, 3> d = {n.dot(x0 - origin), n.dot(x1 - origin), n.dot(x2 - origin)};
  const V3* x[3] = {&x0, &x1, &x2};
  for (int i = 0; i < 3; ++i) {
    const double scale = n.norm() * (x[i]->cwiseAbs().maxCoeff() + origin.cwiseAbs().maxCoeff());
    if (std::abs(d[i]) <= 1e-12 * scale) d[i] = 0.0;
  }
  return d;
}

bool one_side(const std::array<double, 3>& d) {
  return (d[0] > 0 && d[1] > 0 && d[2] > 0) || (d[0] < 0 && d[1] < 0 && d[2] < 0);
}

bool straddles(const std::array<double, 3>& d) {
  const bool pos = d[0] > 0 || d[1] > 0 || d[2] > 0;
  const bool neg = d[0] < 0 || d[1] < 0 || d[2] < 0;
  return pos && neg;
}

// The segment where triangle x (strictly on both sides of the plane) crosses it: through the
// vertex lying in the plane, if any, and the crossing points of the edges that straddle it.
std::array<V3, 2> cross_plane(const V3* x, const std::array<double, 3>& d) {
  std::array<V3, 2> p;
  int count = 0;
  for (int i = 0; i < 3; ++i)
    if (d[i] == 0.0) p[count++] = x[i];
  for (int i = 0; i < 3 && count < 2; ++i) {
    const int j = (i + 1) % 3;
    if ((d[i] < 0 && d[j] > 0) || (d[i] > 0 && d[j] < 0))
      p[count++] = x[i] + (d[i] / (d[i] - d[j])) * (x[j] - x[i]);
  }
  return p;
}

}  // namespace

TriangleIntersection intersect_triangles(const V3& p0, const V3& p1, const V3& p2, const V3& q0,
                                         const V3& q1, const V3& q2) {
  TriangleIntersection r;
  const V3 nq = (q1 - q0).cross(q2 - q0);
  const V3 np = (p1 - p0).cross(p2 - p0);
  if (nq.squaredNorm() == 0.0 || np.squaredNorm() == 0.0) return r;  // degenerate
  const auto dp = plane_distances(nq, q0, p0, p1, p2);
  if (one_side(dp)) return r;
  const auto dq = plane_distances(np, p0, q0, q1, q2);
  if (one_side(dq)) return r;
  if (dp[0] == 0 && dp[1] == 0 && dp[2] == 0) {
    // Coplanar: the surfaces lie on each other and do not cross. Whether they overlap at all
    // is left to the bounding volumes; it is reported as a touch.
    r.kind = ContactKind::Coplanar;
    return r;
  }
  // The surfaces cross only where each triangle has vertices strictly on both sides of the
  // other's plane. Otherwise they touch: at a vertex, or along an edge lying in the other
  // surface (a box standing on a floor) — no line length, whatever the neighbours do.
  if (!straddles(dp) || !straddles(dq)) {
    r.kind = ContactKind::Touching;
    return r;
  }
  const V3 P[3] = {p0, p1, p2}, Q[3] = {q0, q1, q2};
  const auto cp = cross_plane(P, dp);
  const auto cq = cross_plane(Q, dq);
  // Both segments lie on the line common to the two planes: intersect their intervals on it.
  const V3 dir = np.cross(nq);
  auto interval = [&](const std::array<V3, 2>& c, double& lo, double& hi, V3& plo, V3& phi) {
    const double t0 = dir.dot(c[0]), t1 = dir.dot(c[1]);
    const bool forward = t0 <= t1;
    lo = forward ? t0 : t1;
    hi = forward ? t1 : t0;
    plo = forward ? c[0] : c[1];
    phi = forward ? c[1] : c[0];
  };
  double plo, phi, qlo, qhi;
  V3 pa, pb, qa, qb;
  interval(cp, plo, phi, pa, pb);
  interval(cq, qlo, qhi, qa, qb);
  const double lo = std::max(plo, qlo), hi = std::min(phi, qhi);
  if (hi < lo) return r;  // the two sections miss each other on the line
  r.a = plo >= qlo ? pa : qa;
  r.b = phi <= qhi ? pb : qb;
  r.kind = hi > lo ? ContactKind::Crossing : ContactKind::Touching;
  return r;
}

CollisionModel::CollisionModel(Mesh mesh) : mesh_(std::move(mesh)), bvh_(std::make_shared<Bvh>()) {
  std::vector<fcl::Vector3d> vertices(mesh_.vertices.begin(), mesh_.vertices.end());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh_.triangles.size());
  for (const auto& t : mesh_.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  if (bvh_->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size())) !=
          fcl::BVH_OK ||
      bvh_->addSubModel(vertices, triangles) != fcl::BVH_OK || bvh_->endModel() != fcl::BVH_OK)
    throw GeometryError("cannot build the bounding-volume hierarchy of a mesh of " +
                        std::to_string(mesh_.triangle_count()) + " triangles");
  radius_ = mesh_.radius();
}

namespace {

// The separating-axis test of two boxes, B and T giving b's box in a's box frame, a and b the
// half extents: FCL's obbDisjoint (same 15 axes, same 1e-6 slack; BSD licence), inlined here
// because libfcl instantiates its own copy out of line and the traversal calls it per node.
inline bool boxes_disjoint(const Eigen::Matrix3d& B, const V3& T, const V3& a, const V3& b) {
  Eigen::Matrix3d Bf = B.cwiseAbs();
  Bf.array() += 1e-6;
  for (int i = 0; i < 3; ++i)
    if (std::abs(T[i]) > a[i] + Bf.row(i).dot(b)) return true;
  for (int j = 0; j < 3; ++j)
    if (std::abs(B.col(j).dot(T)) > b[j] + Bf.col(j).dot(a)) return true;
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double s = T[i2] * B(i1, j) - T[i1] * B(i2, j);
      if (std::abs(s) >
          a[i1] * Bf(i2, j) + a[i2] * Bf(i1, j) + b[j1] * Bf(i, j2) + b[j2] * Bf(i, j1))
        return true;
    }
  }
  return false;
}

template <class Grow>
void traverse(const CollisionModel& a, const Eigen::Isometry3d& pose_a, const CollisionModel& b,
              const Eigen::Isometry3d& pose_b, const Grow& grow, std::vector<TrianglePair>& out) {
  out.clear();
  const Bvh& ta = *a.bvh();
  const Bvh& tb = *b.bvh();
  // b's frame expressed in a's frame: the traversal runs in a's frame.
  const Eigen::Isometry3d ab = pose_a.inverse() * pose_b;
  const Eigen::Matrix3d R0 = ab.linear();
  const V3 T0 = ab.translation();
  thread_local std::vector<std::pair<int, int>> stack;
  // Per node of a, computed on its first test of this traversal: b's frame seen from the box
  // (M = axisᵀ R0, c = axisᵀ (T0 - To), so a test costs one 3 x 3 product) and the grown extent.
  struct NodeFrame {
    Eigen::Matrix3d M;
    V3 c, extent;
    std::uint64_t stamp = 0;
  };
  thread_local std::vector<NodeFrame> frames;
  thread_local std::uint64_t generation = 0;
  ++generation;
  if (frames.size() < static_cast<std::size_t>(ta.getNumBVs())) frames.resize(ta.getNumBVs());
  stack.clear();
  stack.emplace_back(0, 0);
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    const auto& na = ta.getBV(i);
    const auto& nb = tb.getBV(j);
    const fcl::OBBd& oa = na.bv.obb;
    const fcl::OBBd& ob = nb.bv.obb;
    NodeFrame& f = frames[static_cast<std::size_t>(i)];
    if (f.stamp != generation) {
      f.M = oa.axis.transpose() * R0;
      f.c = oa.axis.transpose() * (T0 - oa.To);
      f.extent = grow(oa);
      f.stamp = generation;
    }
    const Eigen::Matrix3d R = f.M * ob.axis;
    const V3 T = f.M * ob.To + f.c;
    if (boxes_disjoint(R, T, f.extent, ob.extent)) continue;
    // A leaf holds one triangle: first_child = -(triangle + 1).
    const bool leaf_a = na.first_child < 0, leaf_b = nb.first_child < 0;
    if (leaf_a && leaf_b) {
      out.emplace_back(static_cast<std::uint32_t>(-(na.first_child + 1)),
                       static_cast<std::uint32_t>(-(nb.first_child + 1)));
    } else if (leaf_b || (!leaf_a && oa.extent.squaredNorm() > ob.extent.squaredNorm())) {
      stack.emplace_back(na.first_child, j);
      stack.emplace_back(na.first_child + 1, j);
    } else {
      stack.emplace_back(i, nb.first_child);
      stack.emplace_back(i, nb.first_child + 1);
    }
  }
}

}  // namespace

void find_candidate_pairs(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                          const CollisionModel& b, const Eigen::Isometry3d& pose_b, double margin,
                          std::vector<TrianglePair>& out) {
  const V3 inflate = V3::Constant(margin);
  traverse(
      a, pose_a, b, pose_b, [&](const fcl::OBBd& o) { return V3(o.extent + inflate); }, out);
}

void find_candidate_pairs(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                          const CollisionModel& b, const Eigen::Isometry3d& pose_b,
                          const MotionBound& bound, std::vector<TrianglePair>& out) {
  traverse(
      a, pose_a, b, pose_b,
      [&](const fcl::OBBd& o) {
        V3 e = o.extent.array() + bound.margin;
        for (int k = 0; k < 3; ++k) {
          const V3 u = o.axis.col(k);
          double most = 0.0;
          for (const auto& m : bound.motions)
            most = std::max(most, std::abs(u.dot(m.dt)) + m.reach * u.cross(m.axis).norm());
          e[k] += most;
        }
        return e;
      },
      out);
}

CollisionResult evaluate_pairs(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                               const CollisionModel& b, const Eigen::Isometry3d& pose_b,
                               const std::vector<TrianglePair>& pairs, bool want_segments) {
  CollisionResult r;
  const auto& va = a.mesh().vertices;
  const auto& vb = b.mesh().vertices;
  const auto& fa = a.mesh().triangles;
  const auto& fb = b.mesh().triangles;
  for (const auto& [ia, ib] : pairs) {
    const auto& ta = fa[ia];
    const auto& tb = fb[ib];
    auto hit = intersect_triangles(pose_a * va[ta[0]], pose_a * va[ta[1]], pose_a * va[ta[2]],
                                   pose_b * vb[tb[0]], pose_b * vb[tb[1]], pose_b * vb[tb[2]]);
    if (hit.kind == ContactKind::None) continue;
    if (hit.kind == ContactKind::Crossing) {
      ++r.crossing_pairs;
      r.length += hit.length();
    } else {
      ++r.touching_pairs;
    }
    if (want_segments && hit.kind == ContactKind::Crossing) {
      hit.triangle_a = ia;
      hit.triangle_b = ib;
      r.segments.push_back(hit);
    }
  }
  return r;
}

CollisionResult collision_length(const CollisionModel& a, const Eigen::Isometry3d& pose_a,
                                 const CollisionModel& b, const Eigen::Isometry3d& pose_b,
                                 bool want_segments) {
  std::vector<TrianglePair> pairs;
  find_candidate_pairs(a, pose_a, b, pose_b, 0.0, pairs);
  return evaluate_pairs(a, pose_a, b, pose_b, pairs, want_segments);
}

}  // namespace dmu
