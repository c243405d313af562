#include "scene.hpp"

#include <algorithm>
#include <unordered_map>

namespace dmu::verify {

const Bvh& SceneBody::bvh() const {
  if (!bvh_) {
    auto m = std::make_shared<Bvh>();
    std::vector<fcl::Vector3d> vertices(mesh->vertices.begin(), mesh->vertices.end());
    std::vector<fcl::Triangle> triangles;
    triangles.reserve(mesh->triangles.size());
    for (const auto& t : mesh->triangles) triangles.emplace_back(t[0], t[1], t[2]);
    m->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
    m->addSubModel(vertices, triangles);
    m->endModel();
    m->computeLocalAABB();
    bvh_ = std::move(m);
  }
  return *bvh_;
}

const RayTree& SceneBody::rays() const {
  if (!rays_) rays_ = std::make_shared<RayTree>(*mesh);
  return *rays_;
}

bool SceneBody::closed() const {
  if (closed_ < 0) {
    std::unordered_map<std::uint64_t, int> edges;
    edges.reserve(3 * mesh->triangles.size());
    for (const auto& t : mesh->triangles)
      for (int k = 0; k < 3; ++k) {
        const std::uint64_t a = std::min(t[k], t[(k + 1) % 3]), b = std::max(t[k], t[(k + 1) % 3]);
        ++edges[(a << 32) | b];
      }
    closed_ = std::all_of(edges.begin(), edges.end(), [](const auto& e) { return e.second == 2; });
  }
  return closed_ == 1;
}

Scene::Scene(const Scenario& scenario) : scenario_(scenario) {
  const SceneModel& model = scenario.model;
  for (const auto& actor : model.actors) frames_.emplace_back(actor);
  for (const auto& b : model.bodies) {
    SceneBody body;
    body.name = b.name;
    body.actor_name = b.actor;
    body.mesh = b.mesh;
    body.may_touch = b.may_touch;
    if (!b.actor.empty()) {
      const auto a = model.actor_index(b.actor);
      if (!a) throw InputError("body '" + b.name + "' belongs to unknown actor '" + b.actor + "'");
      body.actor = static_cast<int>(*a);
      const auto f = frames_[*a].frame(b.link);
      if (!f)
        throw InputError("body '" + b.name + "' hangs from link '" + b.link + "', which actor '" +
                         b.actor + "' does not have");
      body.frame = *f;
      for (const auto& spec : scenario.supports)
        for (const auto& link : spec.links)
          body.support = body.support || (spec.actor == b.actor && link == b.link);
    }
    for (const auto& v : b.mesh->vertices) {
      body.box.extend(v);
      body.radius = std::max(body.radius, v.norm());
    }
    bodies_.push_back(std::move(body));
  }
  auto names = [](const SceneBody& x, const SceneBody& y) {
    return std::any_of(x.may_touch.begin(), x.may_touch.end(), [&](const std::string& n) {
      return n == y.name || (!y.actor_name.empty() && n == y.actor_name);
    });
  };
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    if (bodies_[i].actor < 0) continue;
    for (std::size_t j = 0; j < bodies_.size(); ++j) {
      const SceneBody& a = bodies_[i];
      const SceneBody& b = bodies_[j];
      if (b.actor == a.actor) continue;     // no self-collision, as the task defines it
      if (b.actor >= 0 && j < i) continue;  // another actor's body: the pair once
      if (names(a, b) || names(b, a)) continue;
      pairs_.push_back(BodyPair{i, j});
    }
  }
}

void Scene::pose(const Configuration& q, std::vector<Eigen::Isometry3d>& body_poses) const {
  thread_local std::vector<std::vector<Eigen::Isometry3d>> frames;
  frames.resize(frames_.size());
  for (std::size_t a = 0; a < frames_.size(); ++a) frames_[a].pose(q[a], frames[a]);
  body_poses.resize(bodies_.size());
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const SceneBody& b = bodies_[i];
    body_poses[i] = b.actor < 0 ? Eigen::Isometry3d::Identity()
                                : frames[static_cast<std::size_t>(b.actor)][b.frame];
  }
}

Eigen::AlignedBox3d world_box(const SceneBody& body, const Eigen::Isometry3d& pose) {
  Eigen::AlignedBox3d out;
  for (int k = 0; k < 8; ++k)
    out.extend(pose * body.box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  return out;
}

double box_distance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  const Eigen::Vector3d gap =
      (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(Eigen::Vector3d::Zero());
  return gap.norm();
}

namespace {

fcl::Transform3d to_fcl(const Eigen::Isometry3d& t) {
  fcl::Transform3d out = fcl::Transform3d::Identity();
  out.linear() = t.linear();
  out.translation() = t.translation();
  return out;
}

// The smaller of the farthest reaches of the triangle on either side of the plane.
double reach_across(const Eigen::Vector3d v[3], const Eigen::Vector3d& n,
                    const Eigen::Vector3d& o) {
  double above = 0.0, below = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double s = n.dot(v[k] - o);
    above = std::max(above, s);
    below = std::max(below, -s);
  }
  return std::min(above, below);
}

}  // namespace

bool bodies_collide(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
                    const Eigen::Isometry3d& tb) {
  fcl::CollisionRequestd request(1, false);
  fcl::CollisionResultd result;
  fcl::collide(&a.bvh(), to_fcl(ta), &b.bvh(), to_fcl(tb), request, result);
  return result.isCollision();
}

double bodies_distance(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
                       const Eigen::Isometry3d& tb) {
  // FCL stops descending where a pair cannot come more than the slack nearer than the best
  // so far: the answer is at most kDistanceSlack above the true distance.
  fcl::DistanceRequestd request(false, false, 1.0, kDistanceSlack);
  fcl::DistanceResultd result;
  const double d = fcl::distance(&a.bvh(), to_fcl(ta), &b.bvh(), to_fcl(tb), request, result);
  return std::max(0.0, d);
}

double crossing_depth(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
                      const Eigen::Isometry3d& tb, std::size_t max_pairs) {
  fcl::CollisionRequestd request(max_pairs, true);
  fcl::CollisionResultd result;
  fcl::collide(&a.bvh(), to_fcl(ta), &b.bvh(), to_fcl(tb), request, result);
  double deepest = 0.0;
  for (std::size_t k = 0; k < result.numContacts(); ++k) {
    const auto& c = result.getContact(k);
    const SceneBody* bodies[2] = {&a, &b};
    const Eigen::Isometry3d* poses[2] = {&ta, &tb};
    const std::intptr_t ids[2] = {c.o1 == &a.bvh() ? c.b1 : c.b2, c.o1 == &a.bvh() ? c.b2 : c.b1};
    Eigen::Vector3d v[2][3];
    for (int s = 0; s < 2; ++s) {
      if (ids[s] < 0 || static_cast<std::size_t>(ids[s]) >= bodies[s]->mesh->triangles.size())
        return deepest;  // not a triangle pair (cannot happen for two meshes)
      const auto& t = bodies[s]->mesh->triangles[static_cast<std::size_t>(ids[s])];
      for (int k2 = 0; k2 < 3; ++k2) v[s][k2] = *poses[s] * bodies[s]->mesh->vertices[t[k2]];
    }
    double d[2];
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d* other = v[1 - s];
      Eigen::Vector3d n = (other[1] - other[0]).cross(other[2] - other[0]);
      if (!(n.norm() > 0)) {
        d[s] = 0.0;
        continue;
      }
      d[s] = reach_across(v[s], n.normalized(), other[0]);
    }
    deepest = std::max(deepest, std::min(d[0], d[1]));
  }
  return deepest;
}

bool contained(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
               const Eigen::Isometry3d& tb) {
  auto inside = [](const SceneBody& x, const Eigen::Isometry3d& tx, const SceneBody& y,
                   const Eigen::Isometry3d& ty) {
    if (!y.closed()) return false;
    // One vertex decides: the surfaces do not cross, so x is wholly inside y or wholly not.
    const Eigen::Vector3d p = ty.inverse() * (tx * x.mesh->vertices.front());
    return y.rays().contains(p);
  };
  return inside(a, ta, b, tb) || inside(b, tb, a, ta);
}

}  // namespace dmu::verify
