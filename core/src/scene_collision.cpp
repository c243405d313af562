#include "dmu/core/scene_collision.hpp"

#include <algorithm>
#include <cassert>

namespace dmu {

ActorCollision::ActorCollision(const SceneModel& model, std::size_t actor)
    : actors_(model.actors), actor_(actor) {
  assert(actor < model.actors.size());
  Mesh mine, statics;
  std::vector<Mesh> others(model.actors.size());
  for (const auto& body : model.bodies) {
    if (body.actor.empty()) {
      append(statics, *body.mesh);
    } else if (const auto a = model.actor_index(body.actor)) {
      append(*a == actor ? mine : others[*a], *body.mesh);
    }
  }
  if (mine.triangles.empty()) return;
  mobile_.emplace(std::move(mine));
  if (!statics.triangles.empty())
    obstacles_.push_back(Obstacle{CollisionModel(std::move(statics)), {}});
  for (std::size_t a = 0; a < others.size(); ++a)
    if (!others[a].triangles.empty())
      obstacles_.push_back(Obstacle{CollisionModel(std::move(others[a])), a});
}

std::size_t ActorCollision::obstacle_triangles() const {
  std::size_t n = 0;
  for (const auto& o : obstacles_) n += o.model.mesh().triangle_count();
  return n;
}

Eigen::Isometry3d ActorCollision::obstacle_pose(const Obstacle& o, const Configuration& q) const {
  if (!o.actor) return Eigen::Isometry3d::Identity();
  return root_pose(actors_[*o.actor], q[*o.actor]);
}

CollisionResult ActorCollision::evaluate(const Configuration& q, bool want_segments) const {
  CollisionResult total;
  if (!mobile_) return total;
  const Eigen::Isometry3d pose = root_pose(actors_[actor_], q[actor_]);
  for (const auto& o : obstacles_) {
    auto r = collision_length(*mobile_, pose, o.model, obstacle_pose(o, q), want_segments);
    total.length += r.length;
    total.crossing_pairs += r.crossing_pairs;
    total.touching_pairs += r.touching_pairs;
    for (auto& s : r.segments) total.segments.push_back(s);
  }
  return total;
}

double ActorCollision::default_step(std::size_t dof) const {
  const double size = mobile_ ? std::max(mobile_->mesh().extent(), 1e-9) : 1.0;
  const double h = 1e-3 * size;
  if (actors_[actor_].dofs[dof].kind == DofKind::Translational) return h;
  return h / std::max(mobile_ ? mobile_->radius() : 1.0, 1e-9);
}

CollisionGradient ActorCollision::gradient(const Configuration& q,
                                           const std::vector<std::size_t>& dofs,
                                           const std::vector<double>& steps,
                                           CollisionWorkspace& ws) const {
  assert(dofs.size() == steps.size());
  CollisionGradient g;
  g.gradient.assign(dofs.size(), 0.0);
  if (!mobile_) return g;
  const Actor& actor = actors_[actor_];
  // The largest displacement of any point of the mobile over the perturbations.
  double margin = 0.0;
  for (std::size_t k = 0; k < dofs.size(); ++k)
    margin = std::max(margin, actor.dofs[dofs[k]].kind == DofKind::Translational
                                  ? steps[k]
                                  : steps[k] * mobile_->radius());
  margin *= 1.0 + 1e-9;
  const Eigen::Isometry3d pose = root_pose(actor, q[actor_]);
  ws.pairs.resize(obstacles_.size());
  std::vector<Eigen::Isometry3d> poses(obstacles_.size());
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    poses[i] = obstacle_pose(obstacles_[i], q);
    find_candidate_pairs(*mobile_, pose, obstacles_[i].model, poses[i], margin, ws.pairs[i]);
    g.candidate_pairs += ws.pairs[i].size();
  }
  auto length_at = [&](const Eigen::Isometry3d& p, std::size_t* crossing) {
    double l = 0.0;
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      const auto r = evaluate_pairs(*mobile_, p, obstacles_[i].model, poses[i], ws.pairs[i]);
      l += r.length;
      if (crossing) *crossing += r.crossing_pairs;
    }
    ++g.evaluations;
    return l;
  };
  g.length = length_at(pose, &g.crossing_pairs);
  if (g.length == 0.0) return g;
  ws.q = q[actor_];
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    const std::size_t d = dofs[k];
    const double q0 = ws.q[d];
    ws.q[d] = q0 + steps[k];
    const double plus = length_at(root_pose(actor, ws.q), nullptr);
    ws.q[d] = q0 - steps[k];
    const double minus = length_at(root_pose(actor, ws.q), nullptr);
    ws.q[d] = q0;
    g.gradient[k] = (plus - minus) / (2.0 * steps[k]);
  }
  return g;
}

}  // namespace dmu
