// The visibility verdict against brute-force ray casting, over seeded random scenes: boxes,
// cylinders and thin plates placed at random near and on the sight line, a good part of them
// within 1 cm of the target, the target on a body's face or in the air. The oracle is written
// here, independently of core/: many rays from the eye to points of the disc (a grid finer than
// the stated tolerance), each tested against every triangle, each ending where it enters the
// target's body, a hit counting where it lies at least the end tolerance in front of the
// target's face (or of the disc).
//
// Tolerance: an obstacle is compared only when the verdict does not change between the cone
// 0.1 mm narrower and shorter (its end 0.1 mm higher) and the cone 0.1 mm wider and longer
// (its end 0.1 mm lower), i.e. obstacles within about 0.1 mm of the region's boundary do not
// count; for the segment, when five rays 0.1 mm apart and ends 0.1 mm either side agree. The
// oracle's rays are 0.04 mm apart at the disc, so that any obstacle that reaches 0.1 mm into
// the region holds one of them (a box's corner inside a ball of radius ρ holds a ball of
// 0.37 ρ). Zero disagreements are allowed.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>

#include "dmu/scenario/scenario.hpp"
#include "dmu/tasks/visibility_check.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;
using V3 = Eigen::Vector3d;

constexpr double kDelta = 1e-4;    // the tolerance, metres
constexpr double kSpacing = 4e-5;  // the oracle's rays at the disc, metres

struct Triangle {
  V3 a, b, c;
};

struct Obstacle {
  std::string name;
  Mesh mesh;
  std::vector<Triangle> triangles;
  V3 lo, hi;  // bounding box
};

Obstacle obstacle(std::string name, Mesh mesh) {
  Obstacle o{std::move(name), std::move(mesh), {}, V3::Constant(1e300), V3::Constant(-1e300)};
  for (const auto& t : o.mesh.triangles)
    o.triangles.push_back({o.mesh.vertices[t[0]], o.mesh.vertices[t[1]], o.mesh.vertices[t[2]]});
  for (const auto& v : o.mesh.vertices) {
    o.lo = o.lo.cwiseMin(v);
    o.hi = o.hi.cwiseMax(v);
  }
  return o;
}

// The oracle's own ray–triangle test: the parameter t in [0, 1] of p + t d on the closed
// triangle, if any.
std::optional<double> ray_triangle(const V3& p, const V3& d, const Triangle& tri) {
  const V3 e1 = tri.b - tri.a, e2 = tri.c - tri.a;
  const V3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return std::nullopt;
  const V3 s = p - tri.a;
  const double u = s.dot(h) / det;
  if (u < 0 || u > 1) return std::nullopt;
  const V3 q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0 || u + v > 1) return std::nullopt;
  const double t = e2.dot(q) / det;
  if (t < 0 || t > 1) return std::nullopt;
  return t;
}

// Whether p + t d, t in [0, t_max], meets the box (slabs): only to skip triangles that it
// cannot meet.
bool ray_box(const V3& p, const V3& d, double t_max, const V3& lo, const V3& hi) {
  double t0 = 0, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-300) {
      if (p[k] < lo[k] || p[k] > hi[k]) return false;
      continue;
    }
    double a = (lo[k] - p[k]) / d[k], b = (hi[k] - p[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1 + 1e-12) return false;
  }
  return true;
}

struct Scene {
  V3 eye, target;
  double radius = 0;
  bool on_body = false;  // the target on the top face (z = 0) of the ground box
  Obstacle ground;       // the target's body, when on_body
  std::vector<Obstacle> obstacles;
};

// The unit normal of the plane the oracle's rays end at, toward the eye.
V3 end_normal(const Scene& s) {
  return s.on_body ? V3::UnitZ() : V3((s.eye - s.target).normalized());
}

// Which obstacles the ray from the eye to `end` hits in front of the end plane (raised by
// `tolerance`), before it enters the target's body.
void cast(const Scene& s, const V3& end, double tolerance, std::vector<char>& hit) {
  const V3 d = end - s.eye;
  double t_end = 1.0;
  if (s.on_body)
    for (const auto& tri : s.ground.triangles)
      if (auto t = ray_triangle(s.eye, d, tri)) t_end = std::min(t_end, *t);
  const V3 m = end_normal(s);
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    if (hit[i]) continue;
    const Obstacle& o = s.obstacles[i];
    if (!ray_box(s.eye, d, t_end, o.lo, o.hi)) continue;
    for (const auto& tri : o.triangles) {
      const auto t = ray_triangle(s.eye, d, tri);
      if (t && *t <= t_end && m.dot(s.eye + *t * d - s.target) >= tolerance) {
        hit[i] = 1;
        break;
      }
    }
  }
}

std::pair<V3, V3> across(const V3& w) {
  const V3 a = (std::abs(w.x()) < 0.9 ? V3::UnitX() : V3::UnitY()).cross(w).normalized();
  return {a, w.cross(a)};
}

// The obstacles some ray to the disc hits.
std::vector<char> oracle_cone(const Scene& s) {
  std::vector<char> hit(s.obstacles.size(), 0);
  const auto [a, b] = across((s.target - s.eye).normalized());
  const int n = static_cast<int>(std::ceil(s.radius / kSpacing));
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) {
      const double x = i * kSpacing, y = j * kSpacing;
      if (x * x + y * y <= s.radius * s.radius)
        cast(s, s.target + x * a + y * b, kSightEndTolerance, hit);
    }
  const int rim = static_cast<int>(std::ceil(2 * std::numbers::pi * s.radius / kSpacing));
  for (int k = 0; k < rim; ++k) {
    const double t = 2 * std::numbers::pi * k / rim;
    cast(s, s.target + s.radius * (std::cos(t) * a + std::sin(t) * b), kSightEndTolerance, hit);
  }
  return hit;
}

// The obstacles the segment hits, and whether that holds for rays kDelta beside it and ends
// kDelta either side of the tolerance.
std::pair<std::vector<char>, std::vector<char>> oracle_segment(const Scene& s) {
  const std::size_t n = s.obstacles.size();
  std::vector<char> centre(n, 0);
  cast(s, s.target, kSightEndTolerance, centre);
  std::vector<char> decisive(n, 1);
  const auto [a, b] = across((s.target - s.eye).normalized());
  auto agree = [&](const V3& end, double tolerance) {
    std::vector<char> h(n, 0);
    cast(s, end, tolerance, h);
    for (std::size_t i = 0; i < n; ++i)
      if (h[i] != centre[i]) decisive[i] = 0;
  };
  for (const V3& off : {V3(kDelta * a), V3(-kDelta * a), V3(kDelta * b), V3(-kDelta * b)})
    agree(s.target + off, kSightEndTolerance);
  agree(s.target, kSightEndTolerance - kDelta);
  agree(s.target, kSightEndTolerance + kDelta);
  return {centre, decisive};
}

// The verdict's region `grown` by kDelta: a wider, longer cone with its end lower (or, for
// grown = -1, the narrower, shorter one, its end higher).
SightRegion grown(const SightRegion& r, double sign) {
  const V3 axis = r.target - r.apex;
  const double length = axis.norm();
  const V3 w = axis / length;
  const double d = sign * kDelta;
  SightRegion g = r;
  g.target = r.apex + (length + d) * w;
  g.radius = (r.radius + d) * (length + d) / length;
  // The plane end_normal · (x - target) >= tolerance - d, through the moved target.
  g.end_tolerance = r.end_tolerance - d - d * r.end_normal.dot(w);
  return g;
}

Mesh random_mesh(std::mt19937& rng, int& kind) {
  std::uniform_real_distribution<double> u(0, 1);
  auto between = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  kind = static_cast<int>(3 * u(rng));
  if (kind == 0)
    return make_box(V3(between(0.002, 0.04), between(0.002, 0.04), between(0.002, 0.04)));
  if (kind == 1)
    return make_box(V3(between(0.005, 0.05), between(0.005, 0.05), between(0.0005, 0.002)));
  return make_cylinder(between(0.001, 0.015), between(0.003, 0.05), 16);
}

Scene random_scene(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto between = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  Scene s;
  s.on_body = u(rng) < 0.7;
  s.target = V3(between(-0.1, 0.1), between(-0.1, 0.1), 0);
  const double elevation = between(20, 85) * std::numbers::pi / 180;
  const double azimuth = between(0, 2 * std::numbers::pi);
  const double distance = between(0.3, 1.5);
  s.eye = s.target + distance * V3(std::cos(elevation) * std::cos(azimuth),
                                   std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  s.radius = between(0.002, 0.01);
  Mesh ground = make_box(V3(1, 1, 0.2));
  transform(ground, Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.1)));
  s.ground = obstacle("ground", ground);
  const V3 w = (s.target - s.eye).normalized();
  const auto [a, b] = across(w);
  while (s.obstacles.size() < 10) {
    int kind = 0;
    Mesh m = random_mesh(rng, kind);
    const double half = 0.5 * m.extent();
    // Before the target along the axis: within 1 cm of it half the time (a little past it too),
    // else anywhere up to the eye.
    const double back = u(rng) < 0.5 ? between(-0.005, 0.01) : between(0.01, 0.9 * distance);
    const double cone_there = s.radius * (distance - back) / distance;
    const double lateral = u(rng) < 0.2 ? 0.0 : between(0, 1.5) * (cone_there + half);
    const double phi = between(0, 2 * std::numbers::pi);
    const V3 centre = s.target - back * w + lateral * (std::cos(phi) * a + std::sin(phi) * b);
    if ((centre - s.eye).norm() < half + 0.01) continue;  // not around the eye
    Eigen::Quaterniond q(between(-1, 1), between(-1, 1), between(-1, 1), between(-1, 1));
    if (q.norm() < 1e-3) continue;
    q.normalize();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.toRotationMatrix();
    pose.translation() = centre;
    transform(m, pose);
    s.obstacles.push_back(obstacle(std::string(kind == 0   ? "box-"
                                               : kind == 1 ? "plate-"
                                                           : "cylinder-") +
                                       std::to_string(s.obstacles.size()),
                                   std::move(m)));
  }
  return s;
}

// A scene with an eye that moves freely (x, y, z) and the target, to which the scene's bodies
// are added.
Scenario rig() {
  const fs::path urdf =
      fs::path(::testing::TempDir()) /
      ("sightline-rig-" + std::to_string(::getpid()) + ".urdf");  // one per process
  std::ofstream(urdf) << "<robot name=\"rig\"><link name=\"eye\"/></robot>\n";
  return parse_scenario(R"(name: rig
delta_pos: 0.01
delta_or: 1
actors:
  - name: rig
    urdf: )" + urdf.string() +
                            R"(
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: z, type: translational, lower: -10, upper: 10}
targets:
  - {name: t, position: [0, 0, 0]}
task: {kind: visibility, actor: rig, target: t, eye: eye}
agents:
  - {id: still, kind: constant, actor: rig, dofs: [x], params: {delta: {x: 0}}}
)",
                        "rig.yaml");
}

TEST(SightLineProperty, TheVerdictAgreesWithBruteForceRayCasting) {
  std::mt19937 rng(20240614);
  const Scenario base = rig();
  std::size_t compared = 0, skipped = 0, blocked = 0, clear = 0, disagreements = 0;
  std::size_t segment_compared = 0, segment_blocked = 0, scenes_compared = 0;
  for (int n = 0; n < 150; ++n) {
    const Scene s = random_scene(rng);
    SceneModel model = base.model;
    Target& t = model.targets[0];
    t.x = s.target.x();
    t.y = s.target.y();
    t.z = s.target.z();
    t.body = s.on_body ? "ground" : "";
    auto add = [&](const Obstacle& o) {
      Body b;
      b.name = o.name;
      b.mesh = std::make_shared<const Mesh>(o.mesh);
      model.bodies.push_back(b);
    };
    if (s.on_body) add(s.ground);
    for (const auto& o : s.obstacles) add(o);
    VisibilityTask task = *base.visibility;
    task.cone_min = s.radius;
    const VisibilityCheck check(model, task);
    const VisibilityVerdict v = check.evaluate(Configuration{{s.eye.x(), s.eye.y(), s.eye.z()}});

    const SightRegion region =
        (s.on_body ? TargetSurface(s.ground.mesh, s.target) : TargetSurface())
            .region(s.eye, s.target, s.radius);
    ASSERT_TRUE(region.end_normal.isApprox(end_normal(s), 1e-12));
    const SightRegion narrow = grown(region, -1), wide = grown(region, +1);
    SightRegion segment = region;
    segment.radius = 0;
    const auto cone_hits = oracle_cone(s);
    const auto [segment_hits, segment_decisive] = oracle_segment(s);
    bool all_decisive = true, all_segment_decisive = true, any = false, any_segment = false;
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
      const Obstacle& o = s.obstacles[i];
      const CollisionModel cm(o.mesh);
      const bool named =
          std::find(v.blockers.begin(), v.blockers.end(), o.name) != v.blockers.end();
      any = any || cone_hits[i];
      any_segment = any_segment || segment_hits[i];
      if (region_meets(narrow, cm) == region_meets(wide, cm)) {
        ++compared;
        (cone_hits[i] ? blocked : clear) += 1;
        // The cone alone, without the segment the verdict also judges.
        EXPECT_EQ(region_meets(region, cm), static_cast<bool>(cone_hits[i]))
            << "scene " << n << ", " << o.name << ": the cone";
        if (named != static_cast<bool>(cone_hits[i])) {
          ++disagreements;
          ADD_FAILURE() << "scene " << n << ", " << o.name << ": the verdict says "
                        << (named ? "blocks" : "clear") << ", the rays "
                        << (cone_hits[i] ? "hit it" : "miss it") << " (eye " << s.eye.transpose()
                        << ", target " << s.target.transpose() << ", radius " << s.radius
                        << (s.on_body ? ", on the ground" : ", in the air") << ")";
        }
      } else {
        ++skipped;
        all_decisive = false;
      }
      if (segment_decisive[i]) {
        ++segment_compared;
        segment_blocked += segment_hits[i];
        EXPECT_EQ(region_meets(segment, cm), static_cast<bool>(segment_hits[i]))
            << "scene " << n << ", " << o.name << ": the segment";
      } else {
        all_segment_decisive = false;
      }
    }
    if (all_decisive && all_segment_decisive) {
      ++scenes_compared;
      EXPECT_EQ(v.cone_free, !any) << "scene " << n;
      EXPECT_EQ(v.segment_free, !any_segment) << "scene " << n;
    }
  }
  EXPECT_EQ(disagreements, 0u);
  // The comparison means something: most obstacles decided, many of either kind.
  EXPECT_GT(compared, 10 * skipped) << compared << " compared, " << skipped << " skipped";
  EXPECT_GT(blocked, compared / 5) << blocked << " blocking of " << compared;
  EXPECT_GT(clear, compared / 5) << clear << " clear of " << compared;
  EXPECT_GT(segment_blocked, segment_compared / 20)
      << segment_blocked << " of " << segment_compared;
  EXPECT_GT(scenes_compared, 50u);
  std::cout << "[ property ] " << compared << " obstacles compared (" << blocked << " blocking, "
            << clear << " clear), " << skipped
            << " within the tolerance; segment: " << segment_compared << " compared, "
            << segment_blocked << " blocking; " << scenes_compared << " whole scenes\n";
}

}  // namespace
}  // namespace dmu
