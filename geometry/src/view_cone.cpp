#include "dmu/geometry/view_cone.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

namespace dmu {

namespace {

using V3 = Eigen::Vector3d;

// Two unit vectors orthogonal to w (unit) and to each other.
std::pair<V3, V3> orthogonal_pair(const V3& w) {
  const V3 a = (std::abs(w.x()) < 0.9 ? V3::UnitX() : V3::UnitY()).cross(w).normalized();
  return {a, w.cross(a)};
}

// The point of triangle (a, b, c) nearest p (Ericson, Real-Time Collision Detection, 5.1.5).
V3 closest_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c) {
  const V3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const V3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const V3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Whether the segment p + t d, t in [0, 1], meets the closed triangle (a, b, c). Möller–Trumbore;
// a segment in the triangle's plane counts as missing it (it meets the neighbouring faces).
bool segment_meets(const V3& p, const V3& d, const V3& a, const V3& b, const V3& c) {
  const V3 e1 = b - a, e2 = c - a;
  const V3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const V3 s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return false;
  const V3 qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = inv * e2.dot(qv);
  return t >= 0.0 && t <= 1.0;
}

// Where the segment p + t d, t in (0, t_max), crosses the triangle (a, b, c), and whether it
// enters (against the triangle's normal). Möller–Trumbore.
std::optional<std::pair<double, bool>> segment_crossing(const V3& p, const V3& d, const V3& a,
                                                        const V3& b, const V3& c, double t_max) {
  const V3 e1 = b - a, e2 = c - a;
  const V3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return std::nullopt;  // parallel to the triangle's plane
  const double inv = 1.0 / det;
  const V3 s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const V3 qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = inv * e2.dot(qv);
  if (t <= 0.0 || t >= t_max) return std::nullopt;
  return std::pair{t, e1.cross(e2).dot(d) < 0.0};
}

// The solid cone of a region, without its end plane: apex, unit axis, length, tan² of the
// half-angle.
struct Cone {
  V3 apex, w;
  double length, k2;
  explicit Cone(const SightRegion& r)
      : apex(r.apex),
        w((r.target - r.apex).normalized()),
        length((r.target - r.apex).norm()),
        k2((r.radius / length) * (r.radius / length)) {}
  bool contains(const V3& p) const {
    const V3 e = p - apex;
    const double s = w.dot(e);
    return s >= 0.0 && s <= length && e.squaredNorm() - s * s <= k2 * s * s;
  }
  // Whether the segment p0 -> p1 meets the cone: the largest value on it of
  // f = (1 + k²) s² - |x - apex|² (>= 0 inside the double cone), where 0 <= s <= length.
  bool meets_segment(const V3& p0, const V3& p1) const {
    const V3 e = p0 - apex, d = p1 - p0;
    const double s0 = w.dot(e), sd = w.dot(d);
    double lo = 0.0, hi = 1.0;
    if (sd == 0.0) {
      if (s0 < 0.0 || s0 > length) return false;
    } else {
      double l0 = -s0 / sd, l1 = (length - s0) / sd;
      if (l0 > l1) std::swap(l0, l1);
      lo = std::max(lo, l0);
      hi = std::min(hi, l1);
      if (lo > hi) return false;
    }
    const double q = 1.0 + k2;
    const double A = q * sd * sd - d.squaredNorm();
    const double B = 2.0 * (q * s0 * sd - e.dot(d));
    const double C = q * s0 * s0 - e.squaredNorm();
    auto f = [&](double x) { return (A * x + B) * x + C; };
    if (f(lo) >= 0.0 || f(hi) >= 0.0) return true;
    if (A < 0.0) {
      const double x = -B / (2.0 * A);
      if (x > lo && x < hi && f(x) >= 0.0) return true;
    }
    return false;
  }
};

// Signed height of a point above the region's end plane, less the tolerance: >= 0 is judged.
double height(const SightRegion& r, const V3& x) {
  return r.end_normal.dot(x - r.target) - r.end_tolerance;
}

}  // namespace

SightRegion transformed(const SightRegion& region, const Eigen::Isometry3d& pose) {
  SightRegion t = region;
  t.apex = pose * region.apex;
  t.target = pose * region.target;
  t.end_normal = pose.linear() * region.end_normal;
  return t;
}

TargetSurface::TargetSurface(const Mesh& body, const Eigen::Vector3d& target) {
  std::vector<std::pair<double, V3>> faces;
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& t : body.triangles) {
    const V3 &a = body.vertices[t[0]], &b = body.vertices[t[1]], &c = body.vertices[t[2]];
    const V3 n = (b - a).cross(c - a);
    if (n.squaredNorm() == 0.0) continue;
    const double d = (closest_on_triangle(target, a, b, c) - target).norm();
    faces.emplace_back(d, n.normalized());
    nearest = std::min(nearest, d);
  }
  if (faces.empty()) throw GeometryError("a target's body has no triangles");
  // The faces that meet at the target's edge or corner, each plane once: within a micrometre.
  for (const auto& [d, n] : faces) {
    if (d > nearest + 1e-6) continue;
    bool known = false;
    for (const auto& m : normals_) known = known || std::abs(m.dot(n)) > 1.0 - 1e-9;
    if (!known) normals_.push_back(n);
  }
}

SightRegion TargetSurface::region(const Eigen::Vector3d& apex, const Eigen::Vector3d& target,
                                  double radius) const {
  const V3 axis = target - apex;
  if (!(axis.norm() > 0.0) || !(radius >= 0.0))
    throw GeometryError("sight region: the eye is on the target, or the radius is negative");
  SightRegion r;
  r.apex = apex;
  r.target = target;
  r.radius = radius;
  r.end_normal = -axis.normalized();
  double best = -1.0;
  for (const auto& n : normals_) {
    const double c = n.dot(apex - target);
    if (std::abs(c) > best) {
      best = std::abs(c);
      r.end_normal = c >= 0.0 ? n : V3(-n);
    }
  }
  return r;
}

bool region_meets_triangle(const SightRegion& r, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c) {
  const V3 normal = (b - a).cross(c - a);
  if (normal.squaredNorm() == 0.0 || r.empty()) return false;
  // The triangle's part in the judged half-space (one Sutherland–Hodgman step): the region
  // meets the triangle where it meets that part.
  const V3 in[3] = {a, b, c};
  const double h[3] = {height(r, a), height(r, b), height(r, c)};
  std::array<V3, 4> poly;
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (h[i] >= 0.0) poly[n++] = in[i];
    if ((h[i] >= 0.0) != (h[j] >= 0.0))
      poly[n++] = in[i] + (h[i] / (h[i] - h[j])) * (in[j] - in[i]);
  }
  if (n == 0) return false;
  if (!(r.radius > 0.0)) {
    const V3 d = r.target - r.apex;
    for (int k = 1; k + 1 < n; ++k)
      if (segment_meets(r.apex, d, poly[0], poly[k], poly[k + 1])) return true;
    return false;
  }
  const Cone cone(r);
  for (int i = 0; i < n; ++i)
    if (cone.contains(poly[i])) return true;
  for (int i = 0; i < n; ++i)
    if (cone.meets_segment(poly[i], poly[(i + 1) % n])) return true;
  if (n < 3) return false;
  // No vertex inside and no edge through it: the cone meets the polygon only if it passes
  // through its inside, and then the whole convex section of the cone by the polygon's plane
  // lies inside it. A point of that section: on a segment between two of the apex and the
  // disc's points farthest either side of the plane.
  auto g = [&](const V3& x) { return normal.dot(x - poly[0]); };
  const V3 across = normal - normal.dot(cone.w) * cone.w;
  const V3 offset = across.norm() > 0.0 ? V3(r.radius * across.normalized()) : V3::Zero();
  const V3 points[3] = {r.apex, r.target + offset, r.target - offset};
  const double gv[3] = {g(points[0]), g(points[1]), g(points[2])};
  std::optional<V3> x;
  for (auto [i, j] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}}) {
    if (gv[i] * gv[j] > 0.0) continue;
    x = gv[i] == gv[j] ? points[i]
                       : V3(points[i] + (gv[i] / (gv[i] - gv[j])) * (points[j] - points[i]));
    break;
  }
  if (!x) return false;
  for (int i = 0; i < n; ++i)
    if ((poly[(i + 1) % n] - poly[i]).cross(*x - poly[i]).dot(normal) < 0.0) return false;
  return true;
}

void region_candidates(const SightRegion& region, const CollisionModel& model,
                       std::vector<std::uint32_t>& out) {
  const V3 axis = region.target - region.apex;
  const double length = axis.norm();
  if (!(length > 0.0)) return;
  const V3 w = axis / length;
  const auto [a, b] = orthogonal_pair(w);
  // Boxes around slabs of the cone, each as wide as the cone at its far end: near the eye the
  // cone is narrow, and bodies beside the eye stay out.
  constexpr int kSlabs = 4;
  std::array<fcl::OBBd, kSlabs> boxes;
  for (int j = 0; j < kSlabs; ++j) {
    const double s0 = length * j / kSlabs, s1 = length * (j + 1) / kSlabs;
    const double rho = region.radius * s1 / length + 1e-9;
    fcl::OBBd& box = boxes[static_cast<std::size_t>(j)];
    box.axis.col(0) = a;
    box.axis.col(1) = b;
    box.axis.col(2) = w;
    box.To = region.apex + 0.5 * (s0 + s1) * w;
    box.extent = V3(rho, rho, 0.5 * (s1 - s0) + 1e-9);
  }
  const Bvh& bvh = *model.bvh();
  thread_local std::vector<int> stack;
  stack.clear();
  stack.push_back(0);
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const auto& node = bvh.getBV(i);
    bool overlaps = false;
    for (const auto& box : boxes) overlaps = overlaps || box.overlap(node.bv.obb);
    if (!overlaps) continue;
    if (node.first_child < 0) {  // a leaf holds one triangle: first_child = -(triangle + 1)
      out.push_back(static_cast<std::uint32_t>(-(node.first_child + 1)));
    } else {
      stack.push_back(node.first_child);
      stack.push_back(node.first_child + 1);
    }
  }
}

bool region_meets(const SightRegion& region, const CollisionModel& model,
                  const Eigen::Isometry3d& pose) {
  if (region.empty()) return false;
  const SightRegion local = transformed(region, pose.inverse());
  thread_local std::vector<std::uint32_t> candidates;
  candidates.clear();
  region_candidates(local, model, candidates);
  const Mesh& m = model.mesh();
  for (auto t : candidates) {
    const auto& tri = m.triangles[t];
    if (region_meets_triangle(local, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]))
      return true;
  }
  return false;
}

Mesh make_view_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& target, double radius,
                    int segments) {
  const V3 axis = target - apex;
  if (!(axis.norm() > 0.0) || !(radius > 0.0) || segments < 3)
    throw GeometryError("view cone: the eye is on the target, or the radius is not positive");
  const auto [a, b] = orthogonal_pair(axis.normalized());
  Mesh m;
  m.vertices.push_back(apex);
  m.vertices.push_back(target);
  for (int k = 0; k < segments; ++k) {
    const double t = 2.0 * std::numbers::pi * k / segments;
    m.vertices.push_back(target + radius * (std::cos(t) * a + std::sin(t) * b));
  }
  const auto n = static_cast<std::uint32_t>(segments);
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t p = 2 + k, q = 2 + (k + 1) % n;
    m.triangles.push_back({0, p, q});  // side
    m.triangles.push_back({1, q, p});  // base
  }
  return m;
}

double length_in_front(const SightRegion& region, const std::vector<TriangleIntersection>& segments,
                       std::vector<TriangleIntersection>* kept) {
  double total = 0.0;
  for (TriangleIntersection s : segments) {
    const double ha = height(region, s.a), hb = height(region, s.b);
    if (ha < 0.0 && hb < 0.0) continue;
    if (ha < 0.0) s.a = s.a + (ha / (ha - hb)) * (s.b - s.a);
    if (hb < 0.0) s.b = s.b + (hb / (hb - ha)) * (s.a - s.b);
    total += (s.b - s.a).norm();
    if (kept) kept->push_back(s);
  }
  return total;
}

double sightline_inside_length(const CollisionModel& environment, const SightRegion& region,
                               int generators) {
  if (region.empty()) return 0.0;
  thread_local std::vector<std::uint32_t> near;
  near.clear();
  region_candidates(region, environment, near);
  if (near.empty()) return 0.0;
  // The lines' ends: the target, the rim, the circle of half the radius.
  thread_local std::vector<V3> ends;
  ends.clear();
  ends.push_back(region.target);
  if (region.radius > 0.0) {
    const auto [a, b] = orthogonal_pair((region.target - region.apex).normalized());
    for (auto [count, r] :
         {std::pair{generators, region.radius}, std::pair{generators / 2, 0.5 * region.radius}})
      for (int k = 0; k < count; ++k) {
        const double t = 2.0 * std::numbers::pi * k / count;
        ends.push_back(region.target + r * (std::cos(t) * a + std::sin(t) * b));
      }
  }
  const Mesh& env = environment.mesh();
  thread_local std::vector<std::pair<double, bool>> events;
  const V3& apex = region.apex;
  const double h0 = height(region, apex);
  double total = 0.0;
  for (const V3& end : ends) {
    const V3 d = end - apex;
    // Each line stops where it leaves the judged half-space, or at its end.
    const double falls = -region.end_normal.dot(d);
    const double t_end = falls > 0.0 ? std::min(1.0, h0 / falls) : 1.0;
    events.clear();
    for (auto tri : near) {
      const auto& t = env.triangles[tri];
      if (auto e = segment_crossing(apex, d, env.vertices[t[0]], env.vertices[t[1]],
                                    env.vertices[t[2]], t_end))
        events.push_back(*e);
    }
    if (events.empty()) continue;
    std::sort(events.begin(), events.end());
    // A line through an edge or a vertex crosses each triangle there: count the crossing once.
    const double merge = 1e-9;
    int depth = 0;
    double from = 0.0, last_t = -1.0;
    bool last_enter = false;
    for (const auto& [t, enter] : events) {
      if (t - last_t < merge && enter == last_enter) continue;
      last_t = t;
      last_enter = enter;
      if (enter) {
        if (depth++ == 0) from = t;
      } else if (depth > 0) {
        if (--depth == 0) {
          total += (t - from) * d.norm();
          from = t;
        }
      } else {
        total +=
            (t - from) * d.norm();  // the line started inside: from its start (or the last exit)
        from = t;
      }
    }
    if (depth > 0) total += (t_end - from) * d.norm();  // ends inside (or an open surface)
  }
  return total;
}

bool axis_inside_cone(const Eigen::Vector3d& ys, const Eigen::Vector3d& apex,
                      const Eigen::Vector3d& target, double radius) {
  const Eigen::Vector3d u = target - apex;
  const double half_angle = std::atan2(radius, u.norm());
  const double angle =
      std::atan2(ys.normalized().cross(u.normalized()).norm(), ys.normalized().dot(u.normalized()));
  return angle <= half_angle;
}

double adapt_cone_radius(double radius, bool axis_inside, double minimum, double maximum,
                         double factor) {
  return std::clamp(axis_inside ? radius * factor : radius / factor, minimum, maximum);
}

}  // namespace dmu
