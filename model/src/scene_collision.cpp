#include "dmu/model/scene_collision.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>

#include "dmu/model/kinematics.hpp"

namespace dmu {

std::size_t body_frame(const Actor& actor, const Body& body) {
  if (!actor.kinematics || body.link.empty()) return 0;
  const auto link = actor.kinematics->link_index(body.link);
  if (!link)
    throw GeometryError("body '" + body.name + "' hangs from unknown link '" + body.link +
                        "' of actor '" + actor.name + "'");
  return *link;
}

int BodyRanges::body_of(std::uint32_t triangle) const {
  auto it = std::upper_bound(ranges_.begin(), ranges_.end(), triangle,
                             [](std::uint32_t t, const auto& r) { return t < r.first; });
  return it == ranges_.begin() ? -1 : std::prev(it)->second;
}

ActorCollision::ActorCollision(const SceneModel& model, std::size_t actor)
    : actors_(model.actors), actor_(actor) {
  assert(actor < model.actors.size());
  struct Merged {
    Mesh mesh;
    std::vector<const Body*> bodies;
    BodyRanges ranges;
    void add(const Body& body, int index) {
      ranges.add(static_cast<std::uint32_t>(mesh.triangles.size()), index);
      append(mesh, *body.mesh);
      bodies.push_back(&body);
    }
  };
  Merged statics;
  // (actor, frame) -> its bodies merged
  std::map<std::pair<std::size_t, std::size_t>, Merged> by_frame;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const Body& body = model.bodies[b];
    if (body.actor.empty())
      statics.add(body, static_cast<int>(b));
    else if (const auto a = model.actor_index(body.actor))
      by_frame[{*a, body_frame(model.actors[*a], body)}].add(body, static_cast<int>(b));
  }
  std::vector<std::vector<const Body*>> part_bodies, obstacle_bodies;  // during construction
  for (auto& [key, entry] : by_frame) {
    if (key.first == actor) {
      parts_.push_back(Part{CollisionModel(std::move(entry.mesh)), key.second, entry.ranges});
      part_bodies.push_back(entry.bodies);
    } else {
      obstacles_.push_back(
          Obstacle{CollisionModel(std::move(entry.mesh)), key.first, key.second, entry.ranges});
      obstacle_bodies.push_back(entry.bodies);
    }
  }
  if (!statics.mesh.triangles.empty()) {
    obstacles_.push_back(Obstacle{CollisionModel(std::move(statics.mesh)), {}, 0, statics.ranges});
    obstacle_bodies.push_back(statics.bodies);
  }
  // A part and an obstacle may touch when every body of one may touch every body of the other.
  auto names = [](const Body* b, const Body* other) {
    for (const auto& n : b->may_touch)
      if (n == other->name || n == other->actor) return true;
    return false;
  };
  allowed_.assign(parts_.size() * obstacles_.size(), 0);
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      bool all = !part_bodies[p].empty() && !obstacle_bodies[i].empty();
      for (const Body* a : part_bodies[p])
        for (const Body* b : obstacle_bodies[i]) all = all && (names(a, b) || names(b, a));
      allowed_[i * parts_.size() + p] = all;
    }
  levers_.resize(model.actors.size());
  for (std::size_t a = 0; a < model.actors.size(); ++a) {
    std::vector<const Mesh*> meshes;
    std::vector<std::size_t> frames;
    for (const Body& body : model.bodies)
      if (body.actor == model.actors[a].name) {
        meshes.push_back(body.mesh.get());
        frames.push_back(body_frame(model.actors[a], body));
      }
    if (!meshes.empty()) levers_[a] = levers_of(model.actors[a], meshes, frames);
  }
  if (!parts_.empty()) {
    std::vector<double> neutral(actors_[actor].dofs.size(), 0.0);
    std::vector<Eigen::Isometry3d> frames;
    frame_poses(actors_[actor], neutral, frames);
    size_ = std::max(2.0 * reach(frames), 1e-9);
  }
}

std::size_t ActorCollision::obstacle_triangles() const {
  std::size_t n = 0;
  for (const auto& o : obstacles_) n += o.model.mesh().triangle_count();
  return n;
}

Eigen::Isometry3d ActorCollision::obstacle_pose(const Obstacle& o, const Configuration& q) const {
  if (!o.actor) return Eigen::Isometry3d::Identity();
  thread_local std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[*o.actor], q[*o.actor], frames);
  return frames[o.frame];
}

double ActorCollision::reach(const std::vector<Eigen::Isometry3d>& frames) const {
  const Eigen::Vector3d origin = frames[0].translation();
  double r = 0.0;
  for (const auto& p : parts_)
    r = std::max(r, (frames[p.frame].translation() - origin).norm() + p.model.radius());
  return r;
}

template <class Visit>
void ActorCollision::for_each_pair(const Configuration& q, bool want_segments,
                                   Visit&& visit) const {
  if (parts_.empty()) return;
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[actor_], q[actor_], frames);
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    const Eigen::Isometry3d opose = obstacle_pose(o, q);
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (allowed(p, i)) continue;
      const Part& part = parts_[p];
      visit(part, frames[part.frame], o, opose,
            collision_length(part.model, frames[part.frame], o.model, opose, want_segments));
    }
  }
}

CollisionResult ActorCollision::evaluate(const Configuration& q, bool want_segments) const {
  CollisionResult total;
  for_each_pair(q, want_segments,
                [&](const Part&, const Eigen::Isometry3d&, const Obstacle&,
                    const Eigen::Isometry3d&, CollisionResult r) {
                  total.length += r.length;
                  total.crossing_pairs += r.crossing_pairs;
                  total.touching_pairs += r.touching_pairs;
                  for (auto& s : r.segments) total.segments.push_back(s);
                });
  return total;
}

std::vector<ContactSegment> ActorCollision::contact_lines(const Configuration& q) const {
  std::vector<ContactSegment> lines;
  for_each_pair(q, /*want_segments=*/true,
                [&](const Part& part, const Eigen::Isometry3d&, const Obstacle& o,
                    const Eigen::Isometry3d&, const CollisionResult& r) {
                  for (const auto& s : r.segments)
                    lines.push_back(ContactSegment{s.a, s.b, part.bodies.body_of(s.triangle_a),
                                                   o.bodies.body_of(s.triangle_b)});
                });
  return lines;
}

ActorCollision::Levers ActorCollision::levers_of(const Actor& actor,
                                                 const std::vector<const Mesh*>& meshes,
                                                 const std::vector<std::size_t>& frames) {
  Levers levers;
  levers.per_dof.assign(actor.dofs.size(), 0.0);
  const std::size_t root = actor.root_dof_count();
  // The farthest a body's point can be from a joint's frame origin (or the root's) whatever the
  // joints between: the offsets of the joints on the way, the prismatic joints' full travel,
  // and the mesh's radius about its link frame.
  auto farthest_below = [&](std::optional<std::size_t> joint) {
    double far = 0.0;
    for (std::size_t m = 0; m < meshes.size(); ++m) {
      double r = meshes[m]->radius();
      bool below = !joint;
      if (actor.kinematics) {
        const KinematicModel& kin = *actor.kinematics;
        for (auto j = kin.links()[frames[m]].parent_joint; j;
             j = kin.links()[kin.joints()[*j].parent_link].parent_joint) {
          if (joint && *j == *joint) {
            below = true;
            break;
          }
          const KinematicJoint& kj = kin.joints()[*j];
          r += kj.origin.translation().norm();
          if (kj.type == JointType::Prismatic)
            r += std::max(std::abs(kj.lower), std::abs(kj.upper));
        }
      }
      if (below) far = std::max(far, r);
    }
    return far;
  };
  const double root_far = farthest_below(std::nullopt);
  for (std::size_t d = 0; d < root; ++d)
    levers.per_dof[d] = actor.dofs[d].kind == DofKind::Translational ? 1.0 : root_far;
  if (actor.kinematics) {
    const KinematicModel& kin = *actor.kinematics;
    for (std::size_t j = 0; j < kin.joints().size(); ++j) {
      const KinematicJoint& kj = kin.joints()[j];
      if (!kj.dof) continue;
      levers.per_dof[root + *kj.dof] =
          kj.type == JointType::Prismatic ? 1.0 : farthest_below(std::optional<std::size_t>(j));
    }
  }
  return levers;
}

double ActorCollision::bound(const Actor& actor, const Levers& levers,
                             const std::vector<double>& q0, const std::vector<double>& q1) {
  if (levers.per_dof.empty()) return 0.0;
  double b = 0.0;
  for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
    const double delta = actor.dofs[d].continuous ? wrap_angle(q1[d] - q0[d]) : q1[d] - q0[d];
    b += std::abs(delta) * levers.per_dof[d];
  }
  return b;
}

double ActorCollision::motion_bound(const std::vector<double>& q0,
                                    const std::vector<double>& q1) const {
  return bound(actors_[actor_], levers_[actor_], q0, q1);
}

namespace {

// The point of triangle (a, b, c) closest to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// The deepest of triangle t's vertices behind triangle u's plane, as its distance to u.
double behind(const std::array<Eigen::Vector3d, 3>& t, const std::array<Eigen::Vector3d, 3>& u) {
  const Eigen::Vector3d n = (u[1] - u[0]).cross(u[2] - u[0]);
  if (!(n.norm() > 0)) return 0.0;
  double deepest = 0.0;
  for (const auto& v : t)
    if ((v - u[0]).dot(n) < 0)
      deepest = std::max(deepest, (v - closest_on_triangle(v, u[0], u[1], u[2])).norm());
  return deepest;
}

std::array<Eigen::Vector3d, 3> posed_triangle(const Mesh& m, std::uint32_t t,
                                              const Eigen::Isometry3d& pose) {
  const auto& i = m.triangles[t];
  return {pose * m.vertices[i[0]], pose * m.vertices[i[1]], pose * m.vertices[i[2]]};
}

}  // namespace

double ActorCollision::depth(const Configuration& q, int* body_a, int* body_b) const {
  double deepest = 0.0;
  for_each_pair(q, /*want_segments=*/true,
                [&](const Part& part, const Eigen::Isometry3d& pose, const Obstacle& o,
                    const Eigen::Isometry3d& opose, const CollisionResult& r) {
                  for (const auto& s : r.segments) {
                    if (s.kind != ContactKind::Crossing) continue;
                    const auto ta = posed_triangle(part.model.mesh(), s.triangle_a, pose);
                    const auto tb = posed_triangle(o.model.mesh(), s.triangle_b, opose);
                    const double d = std::min(behind(ta, tb), behind(tb, ta));
                    if (d > deepest || (body_a && *body_a < 0)) {
                      deepest = std::max(deepest, d);
                      if (body_a) *body_a = part.bodies.body_of(s.triangle_a);
                      if (body_b) *body_b = o.bodies.body_of(s.triangle_b);
                    }
                  }
                });
  return deepest;
}

SweepResult ActorCollision::sweep(const Configuration& q0, const Configuration& q1,
                                  double resolution, bool all) const {
  assert(resolution > 0);
  SweepResult out;
  if (parts_.empty()) return out;
  std::vector<double> moved(actors_.size(), 0.0);
  double others = 0.0;
  for (std::size_t a = 0; a < actors_.size(); ++a) {
    moved[a] = bound(actors_[a], levers_[a], q0[a], q1[a]);
    if (a != actor_) others = std::max(others, moved[a]);
  }
  out.bound = moved[actor_];
  const double relative = moved[actor_] + others;
  const auto steps =
      static_cast<std::size_t>(std::max(1.0, std::ceil(relative / resolution - 1e-9)));
  // One traversal per part and obstacle for the whole motion.
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[actor_], q0[actor_], frames);
  std::vector<std::vector<TrianglePair>> pairs(parts_.size() * obstacles_.size());
  bool any = false;
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    const double margin =
        moved[actor_] + (o.actor ? moved[*o.actor] : 0.0) + 1e-9 * (1.0 + relative);
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (allowed(p, i)) continue;
      find_candidate_pairs(parts_[p].model, frames[parts_[p].frame], o.model, obstacle_pose(o, q0),
                           margin, pairs[i * parts_.size() + p]);
      any = any || !pairs[i * parts_.size() + p].empty();
    }
  }
  Configuration q = q1;
  for (std::size_t k = 1; k <= steps; ++k) {
    ++out.evaluations;
    if (!any) continue;  // nothing comes near on the whole way
    const double s = static_cast<double>(k) / static_cast<double>(steps);
    for (std::size_t a = 0; a < actors_.size(); ++a)
      for (std::size_t d = 0; d < actors_[a].dofs.size(); ++d) {
        const double delta =
            actors_[a].dofs[d].continuous ? wrap_angle(q1[a][d] - q0[a][d]) : q1[a][d] - q0[a][d];
        q[a][d] = k == steps ? q1[a][d] : q0[a][d] + s * delta;
      }
    frame_poses(actors_[actor_], q[actor_], frames);
    bool crossing = false;
    for (std::size_t i = 0; i < obstacles_.size() && !crossing; ++i) {
      const Eigen::Isometry3d opose = obstacle_pose(obstacles_[i], q);
      for (std::size_t p = 0; p < parts_.size() && !crossing; ++p) {
        const auto& candidates = pairs[i * parts_.size() + p];
        if (candidates.empty()) continue;
        crossing = evaluate_pairs(parts_[p].model, frames[parts_[p].frame], obstacles_[i].model,
                                  opose, candidates)
                       .colliding();
      }
    }
    if (!crossing) continue;
    if (!out.colliding) {
      out.colliding = true;
      out.first = s;
    }
    int a = -1, b = -1;
    const double d = depth(q, &a, &b);
    if (d >= out.depth || out.body_a < 0) {
      out.depth = std::max(out.depth, d);
      out.body_a = a;
      out.body_b = b;
    }
    if (!all) break;
  }
  return out;
}

double ActorCollision::default_step(std::size_t dof) const {
  const double h = 1e-3 * size_;
  if (actors_[actor_].dofs[dof].kind == DofKind::Translational) return h;
  return h / (0.5 * size_);
}

CollisionGradient ActorCollision::gradient(const Configuration& q,
                                           const std::vector<std::size_t>& dofs,
                                           const std::vector<double>& steps,
                                           CollisionWorkspace& ws) const {
  assert(dofs.size() == steps.size());
  CollisionGradient g;
  g.gradient.assign(dofs.size(), 0.0);
  if (parts_.empty()) return g;
  const Actor& actor = actors_[actor_];
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actor, q[actor_], frames);
  // How each part moves, in its own frame, under each perturbation: the bound that lets one
  // traversal serve every perturbed pose (exact for any rigid or articulated motion).
  std::vector<std::vector<Eigen::Isometry3d>> perturbed(2 * dofs.size());
  ws.q = q[actor_];
  for (std::size_t k = 0; k < dofs.size(); ++k)
    for (int sign : {1, -1}) {
      const double q0 = ws.q[dofs[k]];
      ws.q[dofs[k]] = q0 + sign * steps[k];
      frame_poses(actor, ws.q, perturbed[2 * k + (sign < 0)]);
      ws.q[dofs[k]] = q0;
    }
  std::vector<MotionBound> bounds(parts_.size());
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    double largest = 0.0;
    for (const auto& f : perturbed) {
      const Eigen::Isometry3d m = frames[parts_[p].frame].inverse() * f[parts_[p].frame];
      const Eigen::AngleAxisd turn(m.linear());
      MotionBound::Motion motion{m.translation(), std::abs(turn.angle()) * parts_[p].model.radius(),
                                 turn.axis()};
      largest = std::max(largest, motion.dt.norm() + motion.reach);
      bounds[p].motions.push_back(motion);
    }
    bounds[p].margin = 1e-9 * largest + 1e-12;  // rounding
  }
  const std::size_t n = parts_.size() * obstacles_.size();
  ws.pairs.resize(n);
  std::vector<Eigen::Isometry3d> opose(obstacles_.size());
  for (std::size_t i = 0; i < obstacles_.size(); ++i) opose[i] = obstacle_pose(obstacles_[i], q);
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      auto& pairs = ws.pairs[i * parts_.size() + p];
      pairs.clear();
      if (allowed(p, i)) continue;
      find_candidate_pairs(parts_[p].model, frames[parts_[p].frame], obstacles_[i].model, opose[i],
                           bounds[p], pairs);
      g.candidate_pairs += pairs.size();
    }
  auto length_at = [&](const std::vector<Eigen::Isometry3d>& f, std::size_t* crossing) {
    double l = 0.0;
    for (std::size_t i = 0; i < obstacles_.size(); ++i)
      for (std::size_t p = 0; p < parts_.size(); ++p) {
        const auto& pairs = ws.pairs[i * parts_.size() + p];
        if (pairs.empty()) continue;
        const auto res = evaluate_pairs(parts_[p].model, f[parts_[p].frame], obstacles_[i].model,
                                        opose[i], pairs);
        l += res.length;
        if (crossing) *crossing += res.crossing_pairs;
      }
    ++g.evaluations;
    return l;
  };
  g.length = length_at(frames, &g.crossing_pairs);
  if (g.length == 0.0) return g;
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    const double plus = length_at(perturbed[2 * k], nullptr);
    const double minus = length_at(perturbed[2 * k + 1], nullptr);
    g.gradient[k] = (plus - minus) / (2.0 * steps[k]);
  }
  return g;
}

}  // namespace dmu
