// dmu-bench-collision: time of the collision criterion (l, the length of the intersection line
// between a mobile and its environment), of its 3-DOF finite-difference gradient, and of FCL's
// own all-contacts query on the same pair, for environments of ~10k, ~100k and ~1M triangles
// against mobiles of ~1k and ~20k triangles, each at a pose where about 1,000 triangle pairs
// cross. A small harness rather than Google Benchmark: the variants of one configuration run
// interleaved, round after round, and the report gives medians over the rounds.
//
//   dmu-bench-collision [--markdown FILE] [--targets FILE] [--tsv FILE] [--budget S]
//                       [--min-reps N] [--max-reps N] [--builds N] [--target-pairs N]
//                       [--envs 10k,100k,1M] [--mobiles 1k,20k] [--quick]
//     --markdown: the two tables of docs/benchmarks.md; --targets: the targets met or missed
//     (list items); --tsv: every figure; none of them: both markdown parts on stdout.
//     --budget: seconds of timed rounds per configuration (default 2; at least --min-reps 15
//     rounds, at most --max-reps 400); --builds: constructions of each environment's model
//     timed (default 5, 3 for 1M); --quick: --budget 0.3 --min-reps 5. Progress on stderr.
//   dmu-bench-collision --memory       sizes and RSS of the tests/scenarios/million-triangles.yaml
//                                      scene as an agent holds it (key=value lines)
//
// The scene (all generated, deterministic):
// - environment: a bumpy square terrain, 2 x 2, z = h(x, y) with bumps of ~0.17 wavelength
//   and ~0.04 height, an n x n grid of cells split in two triangles (2 n^2 triangles);
// - mobile: a box 0.8 x 0.8 x 0.3 whose six faces are m x m grids (12 m^2 triangles), carried
//   by an actor with DOFs x, y, theta, lowered onto the terrain: its bottom face meets the tops
//   of the bumps. The depth is searched (scan, then bisection on the height of the box) so
//   that about --target-pairs triangle pairs cross; the count reached is reported.

#include <fcl/math/bv/OBB.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "dmu/geometry/collision.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/model.hpp"
#include "dmu/model/scene_collision.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using V3 = Eigen::Vector3d;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// CPU time of this process: below the wall time when other work took the CPU from it.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// ------------------------------------------------------------------------------ geometry

constexpr double kSide = 2.0;  // terrain: [-1, 1]^2
constexpr double kBoxW = 0.8, kBoxH = 0.3;

double terrain_height(double x, double y) {
  constexpr double k = 2.0 * std::numbers::pi * 12.0 / kSide;  // 12 bumps across
  constexpr double k2 = 2.0 * std::numbers::pi * 3.3 / kSide;
  constexpr double k3 = 2.0 * std::numbers::pi * 2.1 / kSide;
  return 0.03 * std::sin(k * x + 0.3) * std::sin(k * y + 0.1) +
         0.01 * std::sin(k2 * x + 0.7) * std::cos(k3 * y + 0.2);
}

// An n x n grid over the terrain, 2 n^2 triangles, normals up.
dmu::Mesh make_terrain(int n) {
  dmu::Mesh m;
  m.vertices.reserve(static_cast<std::size_t>(n + 1) * (n + 1));
  m.triangles.reserve(2 * static_cast<std::size_t>(n) * n);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -0.5 * kSide + kSide * i / n, y = -0.5 * kSide + kSide * j / n;
      m.vertices.emplace_back(x, y, terrain_height(x, y));
    }
  const auto at = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

// A box centred on the origin whose faces are m x m grids: 12 m^2 triangles, outward normals.
dmu::Mesh make_tessellated_box(const V3& size, int m) {
  dmu::Mesh mesh;
  const V3 h = 0.5 * size;
  // Each face: its centre, and two in-plane axes u, v with u x v pointing outwards.
  struct Face {
    V3 c, u, v;
  };
  const Face faces[6] = {
      {V3(0, 0, h.z()), V3(h.x(), 0, 0), V3(0, h.y(), 0)},
      {V3(0, 0, -h.z()), V3(0, h.y(), 0), V3(h.x(), 0, 0)},
      {V3(h.x(), 0, 0), V3(0, h.y(), 0), V3(0, 0, h.z())},
      {V3(-h.x(), 0, 0), V3(0, 0, h.z()), V3(0, h.y(), 0)},
      {V3(0, h.y(), 0), V3(0, 0, h.z()), V3(h.x(), 0, 0)},
      {V3(0, -h.y(), 0), V3(h.x(), 0, 0), V3(0, 0, h.z())},
  };
  for (const auto& f : faces) {
    const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
    for (int j = 0; j <= m; ++j)
      for (int i = 0; i <= m; ++i)
        mesh.vertices.push_back(f.c + (2.0 * i / m - 1.0) * f.u + (2.0 * j / m - 1.0) * f.v);
    const auto at = [&](int i, int j) {
      return base + static_cast<std::uint32_t>(j * (m + 1) + i);
    };
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
        mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      }
  }
  return mesh;
}

struct EnvSpec {
  std::string label;
  int n;
};
struct MobileSpec {
  std::string label;
  int m;
};
const std::vector<EnvSpec> kEnvs = {{"10k", 71}, {"100k", 224}, {"1M", 707}};
const std::vector<MobileSpec> kMobiles = {{"1k", 9}, {"20k", 41}};

// The mobile's pose in the plane (the DOFs x, y, theta); its height is searched.
constexpr double kX0 = 0.0123, kY0 = -0.0071, kTheta0 = 0.1;

Eigen::Isometry3d planar_pose(double x, double y, double z, double theta) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = V3(x, y, z);
  p.linear() = Eigen::AngleAxisd(theta, V3::UnitZ()).toRotationMatrix();
  return p;
}

// The height of the box's centre at which about `target` pairs cross: scan down from the
// first touch, then bisect between the last level below the target and the first at or above
// it. Deterministic. Returns the height and the count there.
std::pair<double, std::size_t> search_height(const dmu::CollisionModel& mobile,
                                             const dmu::CollisionModel& env, std::size_t target) {
  double top = -1e9, bottom = 1e9;
  for (const auto& v : env.mesh().vertices) {
    top = std::max(top, v.z());
    bottom = std::min(bottom, v.z());
  }
  const auto count = [&](double z) {
    return dmu::collision_length(mobile, planar_pose(kX0, kY0, z, kTheta0), env,
                                 Eigen::Isometry3d::Identity())
        .crossing_pairs;
  };
  const int steps = 40;
  double above = top + 0.5 * kBoxH + 1e-6;  // bottom face above every vertex: no crossing
  double best_z = above;
  std::size_t best = 0;
  double below = above;
  bool bracketed = false;
  for (int k = 1; k <= steps; ++k) {
    const double z = top + 0.5 * kBoxH - (top - bottom) * k / steps;
    const std::size_t c = count(z);
    if (c > best) best = c, best_z = z;
    if (c >= target) {
      below = z;
      bracketed = true;
      break;
    }
    above = z;
  }
  if (!bracketed) return {best_z, best};  // the target is out of reach: the most there is
  std::size_t c_best = count(below);
  double z_best = below;
  for (int it = 0; it < 50; ++it) {
    const double z = 0.5 * (above + below);
    const std::size_t c = count(z);
    const auto dist = [&](std::size_t x) { return x > target ? x - target : target - x; };
    if (dist(c) < dist(c_best)) c_best = c, z_best = z;
    if (c >= target)
      below = z;
    else
      above = z;
    if (dist(c_best) * 100 <= target) break;  // within 1 %
  }
  return {z_best, c_best};
}

// Scene parts by field name, whatever fields the structures gain.
dmu::Dof make_dof(const char* name, dmu::DofKind kind) {
  dmu::Dof d;
  d.name = name;
  d.kind = kind;
  d.lower = -10;
  d.upper = 10;
  d.continuous = kind == dmu::DofKind::Rotational;
  return d;
}

dmu::Body make_body(const char* name, const char* actor, dmu::Mesh mesh) {
  dmu::Body b;
  b.name = name;
  b.actor = actor;
  b.mesh = std::make_shared<const dmu::Mesh>(std::move(mesh));
  return b;
}

// ------------------------------------------------------------------------------ timing

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

struct Variant {
  std::string name;
  std::function<void()> run;
  std::vector<double> ms;
};

struct Options {
  double budget = 2.0;  // seconds of timed rounds per configuration
  int min_reps = 15;
  int max_reps = 400;
  int builds = 0;  // constructions of each environment's model timed (0: 5, 3 for 1M)
  std::size_t target_pairs = 1000;
  std::vector<std::string> envs, mobiles;
  std::string markdown, targets, tsv;
};

// Rounds of every variant once, the order rotating each round, until min_reps rounds and the
// budget are both reached (or max_reps). Two warm-up rounds first.
int run_rounds(std::vector<Variant>& vs, const Options& o) {
  for (int w = 0; w < 2; ++w)
    for (auto& v : vs) v.run();
  const auto t0 = Clock::now();
  int rounds = 0;
  while (rounds < o.max_reps && (rounds < o.min_reps || seconds_since(t0) < o.budget)) {
    for (std::size_t k = 0; k < vs.size(); ++k) {
      auto& v = vs[(k + static_cast<std::size_t>(rounds)) % vs.size()];
      const auto s = Clock::now();
      v.run();
      v.ms.push_back(1e3 * seconds_since(s));
    }
    ++rounds;
  }
  return rounds;
}

// ------------------------------------------------------------------------------ memory

struct Rss {
  long rss_kb = -1, hwm_kb = -1;
};

Rss read_rss() {
  Rss r;
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) r.rss_kb = std::atol(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) r.hwm_kb = std::atol(line.c_str() + 6);
  }
  return r;
}

// Resets VmHWM to the current RSS (Linux >= 4.0); false if refused.
bool reset_peak() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

using BvNode = std::remove_cvref_t<decltype(std::declval<const dmu::Bvh&>().getBV(0))>;

std::size_t bvh_bytes(const dmu::Bvh& b) {
  return static_cast<std::size_t>(b.num_vertices) * sizeof(fcl::Vector3d) +
         static_cast<std::size_t>(b.num_tris) * sizeof(fcl::Triangle) +
         static_cast<std::size_t>(b.getNumBVs()) * sizeof(BvNode) +
         static_cast<std::size_t>(b.num_tris) * sizeof(unsigned int);  // primitive_indices
}

std::size_t mesh_bytes(const dmu::Mesh& m) {
  return m.vertices.size() * sizeof(V3) + m.triangles.size() * sizeof(m.triangles[0]);
}

// The scene of tests/scenarios/million-triangles.yaml as a repulsion agent holds it: the
// session description's meshes, then the ActorCollision built from them.
int memory_report() {
  const bool can_reset = reset_peak();
  const Rss r0 = read_rss();
  dmu::SceneModel s;
  s.bodies.push_back(make_body("dome", "", dmu::make_sphere(1.0, 1002)));
  s.bodies.push_back(make_body("part", "part", dmu::make_box(V3(0.2, 0.2, 0.2))));
  const auto& dome = s.bodies[0].mesh;
  const auto& part = s.bodies[1].mesh;
  const Rss r1 = read_rss();
  dmu::Actor a;
  a.name = "part";
  a.dofs = {make_dof("x", dmu::DofKind::Translational), make_dof("y", dmu::DofKind::Translational)};
  s.actors.push_back(a);
  if (can_reset) reset_peak();
  const auto t0 = Clock::now();
  dmu::ActorCollision ac(s, 0);
  const double build_s = seconds_since(t0);
  const Rss r2 = read_rss();
  // The obstacle model is private to ActorCollision; a model of the same mesh has the same sizes.
  const dmu::CollisionModel same(*dome);
  const std::size_t triangles = dome->triangle_count() + part->triangle_count();
  std::printf("triangles=%zu\n", triangles);
  std::printf("vertices=%zu\n", dome->vertices.size() + part->vertices.size());
  std::printf("mesh_bytes=%zu\n", mesh_bytes(*dome) + mesh_bytes(*part));
  std::printf("fcl_bvh_bytes=%zu\n", bvh_bytes(*same.bvh()));
  std::printf("fcl_bv_nodes=%d\n", same.bvh()->getNumBVs());
  std::printf("fcl_bv_node_size=%zu\n", sizeof(BvNode));
  std::printf("fcl_bv=%s\n", std::is_same_v<dmu::Bvh, fcl::BVHModel<fcl::OBBRSSd>> ? "OBBRSS"
                             : std::is_same_v<dmu::Bvh, fcl::BVHModel<fcl::OBBd>>  ? "OBB"
                                                                                   : "other");
  std::printf("fcl_triangle_size=%zu\n", sizeof(fcl::Triangle));
  std::printf("rss_description_kb=%ld\n", r1.rss_kb - r0.rss_kb);
  std::printf("rss_actor_collision_kb=%ld\n", r2.rss_kb - r1.rss_kb);
  std::printf("peak_actor_collision_kb=%ld\n", can_reset ? r2.hwm_kb - r1.rss_kb : -1L);
  std::printf("actor_collision_build_s=%.3f\n", build_s);
  // Geometry samples: what the blackboard sends (see dds/src/convert.cpp, 512 KiB chunks).
  const std::size_t payload = (dome->vertices.size() + part->vertices.size()) * 3 * sizeof(double) +
                              triangles * 3 * sizeof(std::uint32_t);
  std::printf("geometry_payload_bytes=%zu\n", payload);
  std::printf("geometry_chunks=%zu\n", (payload + (1u << 19) - 1) / (1u << 19));
  return ac.has_geometry() ? 0 : 1;
}

// ------------------------------------------------------------------------------ the benchmark

struct Row {
  std::string env, mobile;
  std::size_t env_triangles = 0, mobile_triangles = 0;
  double env_build_ms = 0, depth = 0;
  std::size_t crossing = 0, touching = 0, fcl_contacts = 0, candidates0 = 0, candidates_margin = 0;
  std::size_t candidates_gradient = 0;  // CollisionGradient::candidate_pairs
  double cpu_share = 0;                 // process CPU time / wall time over the timed rounds
  double length = 0, margin = 0;
  int rounds = 0;
  double crit = 0, grad = 0, naive = 0, fcl = 0, trav0 = 0, travm = 0, eval7 = 0;
  double crit_p90 = 0, grad_p90 = 0, naive_p90 = 0, fcl_p90 = 0;
  double grad_diff = 0;  // largest |gradient - naive gradient| / |naive gradient|
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

bool wanted(const std::vector<std::string>& list, const std::string& x) {
  return list.empty() || std::find(list.begin(), list.end(), x) != list.end();
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string thousands(std::size_t n) {
  std::string s = std::to_string(n), out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i > 0 && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return out;
}

// Three significant digits (four from 1000 on).
std::string ms(double v) {
  return v < 1     ? fmt("%.3f", v)
         : v < 10  ? fmt("%.2f", v)
         : v < 100 ? fmt("%.1f", v)
                   : fmt("%.0f", v);
}

volatile double g_sink = 0;  // keeps the results alive

Row bench_pair(const EnvSpec& es, const dmu::CollisionModel& env, double env_build_ms,
               const MobileSpec& ms_, const Options& o) {
  Row row;
  row.env = es.label;
  row.mobile = ms_.label;
  row.env_triangles = env.mesh().triangle_count();
  row.env_build_ms = env_build_ms;

  // The height where about target_pairs pairs cross, found on an upright box model...
  const dmu::Mesh box = make_tessellated_box(V3(kBoxW, kBoxW, kBoxH), ms_.m);
  row.mobile_triangles = box.triangle_count();
  const auto [z, found] = search_height(dmu::CollisionModel(box), env, o.target_pairs);
  row.depth = z;
  if (found * 10 < o.target_pairs * 9 || found * 10 > o.target_pairs * 11)
    std::cerr << "dmu-bench-collision: warning: " << found << " crossing pairs at best (target "
              << o.target_pairs << ")\n";
  // ... then baked into the body, so that the actor's DOFs are x, y, theta only.
  dmu::Mesh body = box;
  dmu::transform(body, planar_pose(0, 0, z, 0));
  const dmu::CollisionModel mobile(body);

  dmu::SceneModel scene;
  dmu::Actor actor;
  actor.name = "mobile";
  actor.dofs = {make_dof("x", dmu::DofKind::Translational),
                make_dof("y", dmu::DofKind::Translational),
                make_dof("theta", dmu::DofKind::Rotational)};
  scene.actors.push_back(actor);
  scene.bodies.push_back(make_body("terrain", "", env.mesh()));
  scene.bodies.push_back(make_body("box", "mobile", body));
  const dmu::ActorCollision ac(scene, 0);
  const dmu::Configuration q = {{kX0, kY0, kTheta0}};
  const std::vector<std::size_t> dofs = {0, 1, 2};
  const std::vector<double> steps = {ac.default_step(0), ac.default_step(1), ac.default_step(2)};
  dmu::CollisionWorkspace ws;

  const Eigen::Isometry3d pose = dmu::root_pose(actor, q[0]);
  const Eigen::Isometry3d id = Eigen::Isometry3d::Identity();
  // The 7 poses of the central differences, as ActorCollision::gradient makes them.
  std::vector<Eigen::Isometry3d> poses = {pose};
  for (std::size_t k = 0; k < dofs.size(); ++k)
    for (double sgn : {+1.0, -1.0}) {
      auto qq = q[0];
      qq[dofs[k]] += sgn * steps[k];
      poses.push_back(dmu::root_pose(actor, qq));
    }
  double margin = 0;
  for (std::size_t k = 0; k < dofs.size(); ++k)
    margin = std::max(margin, actor.dofs[dofs[k]].kind == dmu::DofKind::Translational
                                  ? steps[k]
                                  : steps[k] * ac.mobile().radius());
  margin *= 1.0 + 1e-9;
  row.margin = margin;

  // FCL on the very same hierarchies.
  fcl::CollisionObjectd fcl_mobile(std::shared_ptr<fcl::CollisionGeometryd>(mobile.bvh()));
  fcl::CollisionObjectd fcl_env(std::shared_ptr<fcl::CollisionGeometryd>(env.bvh()));
  fcl_mobile.setTransform(pose);
  fcl_env.setTransform(id);
  fcl_mobile.computeAABB();
  fcl_env.computeAABB();
  const fcl::CollisionRequestd request(std::numeric_limits<std::uint32_t>::max(), false);

  // Reference values, and the checks that every variant computes what it should.
  const auto ref = dmu::collision_length(mobile, pose, env, id);
  row.crossing = ref.crossing_pairs;
  row.touching = ref.touching_pairs;
  row.length = ref.length;
  {
    fcl::CollisionResultd res;
    fcl::collide(&fcl_mobile, &fcl_env, request, res);
    row.fcl_contacts = res.numContacts();
  }
  std::vector<dmu::TrianglePair> pairs0, pairsm;
  dmu::find_candidate_pairs(mobile, pose, env, id, 0.0, pairs0);
  dmu::find_candidate_pairs(mobile, pose, env, id, margin, pairsm);
  row.candidates0 = pairs0.size();
  row.candidates_margin = pairsm.size();
  const auto g = ac.gradient(q, dofs, steps, ws);
  row.candidates_gradient = g.candidate_pairs;
  {
    std::vector<double> naive(dofs.size());
    for (std::size_t k = 0; k < dofs.size(); ++k)
      naive[k] = (dmu::collision_length(mobile, poses[1 + 2 * k], env, id).length -
                  dmu::collision_length(mobile, poses[2 + 2 * k], env, id).length) /
                 (2 * steps[k]);
    for (std::size_t k = 0; k < dofs.size(); ++k)
      row.grad_diff = std::max(
          row.grad_diff, std::abs(g.gradient[k] - naive[k]) / std::max(std::abs(naive[k]), 1e-300));
    if (g.crossing_pairs != ref.crossing_pairs || g.evaluations != 7)
      std::cerr << "dmu-bench-collision: warning: the gradient saw " << g.crossing_pairs
                << " crossing pairs in " << g.evaluations << " evaluations\n";
  }

  std::vector<dmu::TrianglePair> scratch;
  std::vector<Variant> vs = {
      {"criterion",
       [&] { g_sink = g_sink + dmu::collision_length(mobile, pose, env, id).length; },
       {}},
      {"gradient", [&] { g_sink = g_sink + ac.gradient(q, dofs, steps, ws).gradient[0]; }, {}},
      {"naive",
       [&] {
         double s = 0;
         for (const auto& p : poses) s += dmu::collision_length(mobile, p, env, id).length;
         g_sink = g_sink + s;
       },
       {}},
      {"fcl",
       [&] {
         fcl::CollisionResultd res;
         fcl::collide(&fcl_mobile, &fcl_env, request, res);
         g_sink = g_sink + static_cast<double>(res.numContacts());
       },
       {}},
      {"traversal0",
       [&] {
         dmu::find_candidate_pairs(mobile, pose, env, id, 0.0, scratch);
         g_sink = g_sink + static_cast<double>(scratch.size());
       },
       {}},
      {"traversal_margin",
       [&] {
         dmu::find_candidate_pairs(mobile, pose, env, id, margin, scratch);
         g_sink = g_sink + static_cast<double>(scratch.size());
       },
       {}},
      {"eval7",
       [&] {
         double s = 0;
         for (const auto& p : poses) s += dmu::evaluate_pairs(mobile, p, env, id, pairsm).length;
         g_sink = g_sink + s;
       },
       {}},
  };
  const double cpu0 = cpu_seconds();
  const auto wall0 = Clock::now();
  row.rounds = run_rounds(vs, o);
  row.cpu_share = (cpu_seconds() - cpu0) / seconds_since(wall0);
  row.crit = median(vs[0].ms);
  row.grad = median(vs[1].ms);
  row.naive = median(vs[2].ms);
  row.fcl = median(vs[3].ms);
  row.trav0 = median(vs[4].ms);
  row.travm = median(vs[5].ms);
  row.eval7 = median(vs[6].ms);
  row.crit_p90 = quantile(vs[0].ms, 0.9);
  row.grad_p90 = quantile(vs[1].ms, 0.9);
  row.naive_p90 = quantile(vs[2].ms, 0.9);
  row.fcl_p90 = quantile(vs[3].ms, 0.9);
  std::cerr << "  env " << es.label << " x mobile " << ms_.label << ": " << row.crossing
            << " crossing pairs, " << row.rounds << " rounds; criterion " << ms(row.crit)
            << " ms, FCL " << ms(row.fcl) << " ms, gradient " << ms(row.grad) << " ms, naive "
            << ms(row.naive) << " ms\n";
  return row;
}

void write_tsv(const std::string& file, const std::vector<Row>& rows) {
  std::ofstream out(file);
  out << "env\tmobile\tenv_triangles\tmobile_triangles\tenv_build_ms\tdepth\tcrossing_pairs\t"
         "touching_pairs\tfcl_contacts\tcandidates_margin0\tcandidates_margin\tcandidates_"
         "gradient\t"
         "margin\tlength\t"
         "rounds\tcriterion_ms\tgradient_ms\tnaive_ms\tfcl_ms\ttraversal0_ms\ttraversal_margin_ms\t"
         "eval7_ms\tcriterion_p90_ms\tgradient_p90_ms\tnaive_p90_ms\tfcl_p90_ms\tgradient_vs_"
         "naive\t"
         "cpu_share\n";
  out.precision(6);
  for (const auto& r : rows)
    out << r.env << '\t' << r.mobile << '\t' << r.env_triangles << '\t' << r.mobile_triangles
        << '\t' << r.env_build_ms << '\t' << r.depth << '\t' << r.crossing << '\t' << r.touching
        << '\t' << r.fcl_contacts << '\t' << r.candidates0 << '\t' << r.candidates_margin << '\t'
        << r.candidates_gradient << '\t' << r.margin << '\t' << r.length << '\t' << r.rounds << '\t'
        << r.crit << '\t' << r.grad << '\t' << r.naive << '\t' << r.fcl << '\t' << r.trav0 << '\t'
        << r.travm << '\t' << r.eval7 << '\t' << r.crit_p90 << '\t' << r.grad_p90 << '\t'
        << r.naive_p90 << '\t' << r.fcl_p90 << '\t' << r.grad_diff << '\t' << r.cpu_share << '\n';
}

constexpr double kGradientTargetMs = 5.0;
constexpr double kCriterionTargetRatio = 1.5;

// The two tables.
void write_markdown(std::ostream& out, const std::vector<Row>& rows) {
  out << "| environment | mobile | crossing pairs (FCL contacts) | BVH build | criterion | FCL "
         "all contacts | criterion / FCL | gradient, 7 eval. | naive, 7 × criterion | gradient / "
         "naive |\n";
  out << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const double cr = r.crit / r.fcl, gr = r.grad / r.naive;
    const bool big = r.env == "1M" && r.mobile == "20k";
    out << "| " << thousands(r.env_triangles) << " | " << thousands(r.mobile_triangles) << " | "
        << thousands(r.crossing) << " (" << thousands(r.fcl_contacts) << ") | "
        << ms(r.env_build_ms) << " ms | " << ms(r.crit) << " ms | " << ms(r.fcl) << " ms | "
        << (cr > kCriterionTargetRatio ? "**" : "") << fmt("%.2f", cr)
        << (cr > kCriterionTargetRatio ? "**" : "") << " | "
        << (big && r.grad >= kGradientTargetMs ? "**" : "") << ms(r.grad)
        << (big && r.grad >= kGradientTargetMs ? "**" : "") << " ms | " << ms(r.naive) << " ms | "
        << fmt("%.2f", gr) << " |\n";
  }
  out << "\nWhere the time goes (medians of the same rounds): the traversal of the two hierarchies "
         "alone, with margin 0 (as in one criterion) and with the margin of the gradient's steps "
         "(the largest displacement they cause), and the 7 evaluations alone over the margin's "
         "candidate pairs. Candidates in the gradient: `CollisionGradient::candidate_pairs`. CPU "
         "share: the process's CPU time / wall time over the rounds (below 1: other work took the "
         "CPU).\n\n";
  out << "| environment | mobile | candidates: margin 0 / margin / in the gradient | traversal, "
         "margin 0 | traversal, margin | 7 evaluations | p90: criterion / FCL / gradient / naive | "
         "rounds (CPU share) | gradient vs naive |\n";
  out << "|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows)
    out << "| " << thousands(r.env_triangles) << " | " << thousands(r.mobile_triangles) << " | "
        << thousands(r.candidates0) << " / " << thousands(r.candidates_margin) << " / "
        << thousands(r.candidates_gradient) << " | " << ms(r.trav0) << " ms | " << ms(r.travm)
        << " ms | " << ms(r.eval7) << " ms | " << ms(r.crit_p90) << " / " << ms(r.fcl_p90) << " / "
        << ms(r.grad_p90) << " / " << ms(r.naive_p90) << " ms | " << r.rounds << " ("
        << fmt("%.2f", r.cpu_share) << ") | " << fmt("%.1e", r.grad_diff) << " |\n";
}

// The targets, one list item each.
void write_targets(std::ostream& out, const std::vector<Row>& rows) {
  bool found = false;
  for (const auto& r : rows)
    if (r.env == "1M" && r.mobile == "20k") {
      found = true;
      out << "- Gradient (3 DOFs, 7 evaluations) of the " << thousands(r.mobile_triangles)
          << "-triangle mobile against the " << thousands(r.env_triangles)
          << "-triangle environment under " << kGradientTargetMs << " ms median: **"
          << (r.grad < kGradientTargetMs ? "met" : "missed") << "**, " << ms(r.grad)
          << " ms (naive loop of 7 criteria: " << ms(r.naive) << " ms, "
          << fmt("%.1f", r.naive / r.grad) << "× more).\n";
    }
  if (!found) out << "- Gradient target: not measured (the 1M x 20k configuration was not run).\n";
  std::vector<std::string> over;
  double worst = 0;
  for (const auto& r : rows) {
    worst = std::max(worst, r.crit / r.fcl);
    if (r.crit / r.fcl > kCriterionTargetRatio)
      over.push_back(thousands(r.env_triangles) + " × " + thousands(r.mobile_triangles) + ": " +
                     fmt("%.2f", r.crit / r.fcl));
  }
  out << "- One criterion evaluation within " << kCriterionTargetRatio
      << "× of FCL's all-contacts query: **"
      << (over.empty()                 ? "met"
          : over.size() == rows.size() ? "missed"
                                       : "partly met")
      << "** (largest ratio " << fmt("%.2f", worst) << ")";
  if (!over.empty()) {
    out << "; over it: ";
    for (std::size_t i = 0; i < over.size(); ++i) out << (i ? "; " : "") << over[i];
  }
  out << ".\n";
}

int usage(const char* why) {
  if (why) std::cerr << "dmu-bench-collision: " << why << "\n";
  std::cerr
      << "usage: dmu-bench-collision [--markdown FILE] [--targets FILE] [--tsv FILE] [--budget S] "
         "[--min-reps N] [--max-reps N] [--builds N] [--target-pairs N] [--envs 10k,100k,1M] "
         "[--mobiles 1k,20k] [--quick]\n"
         "       dmu-bench-collision --memory\n";
  return why ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--memory")
        return memory_report();
      else if (a == "--markdown")
        o.markdown = value();
      else if (a == "--targets")
        o.targets = value();
      else if (a == "--tsv")
        o.tsv = value();
      else if (a == "--budget")
        o.budget = std::stod(value());
      else if (a == "--min-reps")
        o.min_reps = std::stoi(value());
      else if (a == "--max-reps")
        o.max_reps = std::stoi(value());
      else if (a == "--builds")
        o.builds = std::stoi(value());
      else if (a == "--target-pairs")
        o.target_pairs = std::stoul(value());
      else if (a == "--envs")
        o.envs = split(value());
      else if (a == "--mobiles")
        o.mobiles = split(value());
      else if (a == "--quick")
        o.budget = 0.3, o.min_reps = 5;
      else if (a == "-h" || a == "--help")
        return usage(nullptr);
      else
        return usage(("unknown argument " + a).c_str());
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  std::vector<Row> rows;
  const auto t0 = Clock::now();
  for (const auto& es : kEnvs) {
    if (!wanted(o.envs, es.label)) continue;
    const dmu::Mesh terrain = make_terrain(es.n);
    // BVH build: median of a few constructions of the model (mesh copy included).
    std::vector<double> build_ms;
    const int builds = o.builds > 0 ? o.builds : es.n > 500 ? 3 : 5;
    std::unique_ptr<dmu::CollisionModel> env;
    for (int b = 0; b < builds; ++b) {
      env.reset();
      const auto s = Clock::now();
      env = std::make_unique<dmu::CollisionModel>(terrain);
      build_ms.push_back(1e3 * seconds_since(s));
    }
    std::cerr << "dmu-bench-collision: environment " << es.label << ": "
              << thousands(terrain.triangle_count()) << " triangles, BVH built in "
              << ms(median(build_ms)) << " ms\n";
    for (const auto& mob : kMobiles)
      if (wanted(o.mobiles, mob.label))
        rows.push_back(bench_pair(es, *env, median(build_ms), mob, o));
  }
  std::cerr << "dmu-bench-collision: done in " << fmt("%.0f", seconds_since(t0)) << " s\n";
  if (!o.tsv.empty()) write_tsv(o.tsv, rows);
  if (!o.markdown.empty()) {
    std::ofstream out(o.markdown);
    write_markdown(out, rows);
  }
  if (!o.targets.empty()) {
    std::ofstream out(o.targets);
    write_targets(out, rows);
  }
  if (o.tsv.empty() && o.markdown.empty() && o.targets.empty()) {
    write_markdown(std::cout, rows);
    std::cout << "\n";
    write_targets(std::cout, rows);
  }
  return 0;
}
