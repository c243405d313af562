#include "dmu/model/path_check.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <memory>

#include "dmu/geometry/collision.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/kinematics.hpp"

namespace dmu {

struct PathMonitor::Support {
  std::size_t actor = 0;
  std::string link;
  std::size_t frame = 0;
  std::vector<std::shared_ptr<const Mesh>> meshes;
  double tolerance = 0.01;
};

namespace {

// Whether the segment p -> p + d, parameter in [0, 1], meets triangle (a, b, c). Möller–Trumbore.
bool segment_meets(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                   const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return false;
  const Eigen::Vector3d qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = inv * e2.dot(qv);
  return t >= 0.0 && t <= 1.0;
}

}  // namespace

PathMonitor::PathMonitor(const SceneModel& model, std::vector<SupportSpec> supports,
                         double resolution)
    : actors_(model.actors), resolution_(resolution) {
  assert(resolution > 0);
  report_.resolution = resolution;
  for (const auto& b : model.bodies) {
    body_names_.push_back(b.name);
    static_body_.push_back(b.actor.empty());
    bool support = false;
    for (const auto& spec : supports)
      for (const auto& link : spec.links)
        support = support || (b.actor == spec.actor && b.link == link);
    support_body_.push_back(support);
  }
  for (std::size_t a = 0; a < model.actors.size(); ++a) {
    ActorCollision c(model, a);
    if (!c.has_geometry()) continue;
    collisions_.emplace_back(a, std::move(c));
    clearances_.emplace_back(a, ActorClearance(model, a));
  }
  Mesh statics;
  for (const auto& b : model.bodies)
    if (b.actor.empty()) append(statics, *b.mesh);
  if (!statics.triangles.empty()) statics_.emplace(std::move(statics));
  for (const SupportSpec& spec : supports) {
    const auto a = model.actor_index(spec.actor);
    if (!a) throw GeometryError("support: unknown actor '" + spec.actor + "'");
    const Actor& actor = model.actors[*a];
    for (const auto& link : spec.links) {
      Support s;
      s.actor = *a;
      s.link = link;
      s.tolerance = spec.tolerance;
      if (!actor.kinematics)
        throw GeometryError("support: actor '" + actor.name +
                            "' has no links to stand on (give it a urdf)");
      const auto li = actor.kinematics->link_index(link);
      if (!li)
        throw GeometryError("support: actor '" + actor.name + "' has no link '" + link + "'");
      s.frame = *li;
      for (const auto& b : model.bodies)
        if (b.actor == actor.name && b.link == link) s.meshes.push_back(b.mesh);
      if (s.meshes.empty())
        throw GeometryError("support: link '" + link + "' of actor '" + actor.name +
                            "' has no body to stand on (give it a collision shape)");
      supports_.push_back(std::move(s));
    }
  }
}

PathMonitor::PathMonitor(PathMonitor&&) noexcept = default;
PathMonitor::~PathMonitor() = default;

bool PathMonitor::supported(const Configuration& q) const {
  for (const Support& s : supports_)
    if (!supported(s, q)) return false;
  return true;
}

bool PathMonitor::supported(const Support& s, const Configuration& q) const {
  if (!statics_) return false;
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[s.actor], q[s.actor], frames);
  const Eigen::Isometry3d& pose = frames[s.frame];
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& m : s.meshes)
    for (const auto& v : m->vertices) lowest = std::min(lowest, (pose * v).z());
  // The sole: the vertices within a millimetre of the lowest; its centre stands on something.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& m : s.meshes)
    for (const auto& v : m->vertices)
      if (const Eigen::Vector3d w = pose * v; w.z() <= lowest + 1e-3) {
        centre += w;
        ++n;
      }
  centre /= static_cast<double>(n);
  const Eigen::Vector3d top = centre + Eigen::Vector3d(0, 0, s.tolerance);
  const Eigen::Vector3d down(0, 0, -2.0 * s.tolerance);
  Mesh needle = make_box(Eigen::Vector3d(1e-4, 1e-4, 2.0 * s.tolerance));
  Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  at.translation() = centre;
  transform(needle, at);
  const CollisionModel probe(std::move(needle));
  std::vector<TrianglePair> pairs;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  find_candidate_pairs(probe, I, *statics_, I, 0.0, pairs);
  const Mesh& env = statics_->mesh();
  for (const auto& [unused, t] : pairs) {
    (void)unused;
    const auto& tri = env.triangles[t];
    if (segment_meets(top, down, env.vertices[tri[0]], env.vertices[tri[1]], env.vertices[tri[2]]))
      return true;
  }
  return false;
}

void PathMonitor::measure_clearance(std::uint64_t tick, const Configuration& q) {
  for (const auto& [actor, c] : clearances_) {
    // Only what could be a new minimum (FCL prunes against a finite limit).
    const double cutoff = report_.min_clearance.value_or(std::numeric_limits<double>::max());
    c.near_pairs(q, cutoff, near_);
    for (const ClearanceResult& r : near_) {
      const auto a = static_cast<std::size_t>(r.body_a), b = static_cast<std::size_t>(r.body_b);
      if (support_body_[a] && static_body_[b]) continue;  // standing on it
      if (report_.min_clearance && r.distance >= *report_.min_clearance) continue;
      report_.min_clearance = r.distance;
      report_.min_clearance_tick = tick;
      report_.clearance_actor = actors_[actor].name;
      report_.clearance_body_a = body_names_[a];
      report_.clearance_body_b = body_names_[b];
    }
  }
}

void PathMonitor::judge_tick(std::uint64_t tick, const Configuration& q, bool crossed, double depth,
                             std::size_t actor, int body_a, int body_b) {
  ++report_.ticks;
  measure_clearance(tick, q);
  if (crossed) {
    if (report_.colliding_ticks++ == 0) report_.first_collision = tick;
    report_.last_collision = tick;
    if (depth > report_.deepest || report_.deepest_actor.empty()) {
      report_.deepest = std::max(report_.deepest, depth);
      report_.deepest_actor = actors_[actor].name;
      report_.deepest_body_a = body_a >= 0 ? body_names_[static_cast<std::size_t>(body_a)] : "";
      report_.deepest_body_b = body_b >= 0 ? body_names_[static_cast<std::size_t>(body_b)] : "";
    }
  }
  for (const Support& s : supports_) {
    if (supported(s, q)) continue;
    if (report_.unsupported_ticks++ == 0) {
      report_.first_unsupported = tick;
      report_.unsupported_actor = actors_[s.actor].name;
      report_.unsupported_link = s.link;
    }
    report_.last_unsupported = tick;
    break;
  }
}

void PathMonitor::begin(std::uint64_t tick, const Configuration& q) {
  if (last_) ++report_.jumps;
  bool crossed = false;
  double deepest = 0.0;
  std::size_t deepest_actor = 0;
  int a = -1, b = -1;
  for (const auto& [actor, c] : collisions_) {
    ++report_.evaluations;
    if (!c.evaluate(q).colliding()) continue;
    int ba = -1, bb = -1;
    const double d = c.depth(q, &ba, &bb);
    if (!crossed || d > deepest) {
      deepest = d;
      deepest_actor = actor;
      a = ba;
      b = bb;
    }
    crossed = true;
  }
  judge_tick(tick, q, crossed, deepest, deepest_actor, a, b);
  last_ = q;
}

void PathMonitor::advance(std::uint64_t tick, const Configuration& q) {
  if (!last_) return begin(tick, q);
  bool crossed = false;
  double deepest = 0.0;
  std::size_t deepest_actor = 0;
  int a = -1, b = -1;
  for (const auto& [actor, c] : collisions_) {
    const SweepResult r = c.sweep(*last_, q, resolution_);
    report_.evaluations += r.evaluations;
    if (!r.colliding) continue;
    if (!crossed || r.depth > deepest) {
      deepest = r.depth;
      deepest_actor = actor;
      a = r.body_a;
      b = r.body_b;
    }
    crossed = true;
  }
  judge_tick(tick, q, crossed, deepest, deepest_actor, a, b);
  last_ = q;
}

}  // namespace dmu
