#pragma once
// The scene as dmu-verify sees it: every body with its own FCL hierarchy (built on first use)
// and ray tree, the frame it hangs from, and the pairs that are checked for collision.

#include <fcl/fcl.h>

#include <memory>
#include <string>
#include <vector>

#include "dmu/scenario/scenario.hpp"
#include "dmu/verify/frames.hpp"
#include "dmu/verify/raycast.hpp"

namespace dmu::verify {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

struct SceneBody {
  std::string name;
  std::string actor_name;  // empty: static
  int actor = -1;          // index into the scenario's actors; -1: static, world frame
  std::size_t frame = 0;   // into ActorFrames of the actor
  std::shared_ptr<const Mesh> mesh;
  std::vector<std::string> may_touch;
  // A body of a support link (actors[].support): standing on a static body is no lack of
  // clearance, as the session measures it.
  bool support = false;
  Eigen::AlignedBox3d box;  // of the mesh, in its own frame
  double radius = 0.0;      // largest distance of a vertex from the frame's origin

  const Bvh& bvh() const;
  const RayTree& rays() const;
  // Every edge of exactly two triangles: the mesh has an inside.
  bool closed() const;

 private:
  mutable std::shared_ptr<Bvh> bvh_;
  mutable std::shared_ptr<RayTree> rays_;
  mutable int closed_ = -1;
};

// A body of an actor and anything else it could collide with: a static body or a body of
// another actor (each such pair once), unless one names the other in may_touch.
struct BodyPair {
  std::size_t a = 0, b = 0;  // into Scene::bodies; a belongs to an actor
};

class Scene {
 public:
  explicit Scene(const Scenario& scenario);

  const Scenario& scenario() const { return scenario_; }
  const std::vector<ActorFrames>& frames() const { return frames_; }
  const std::vector<SceneBody>& bodies() const { return bodies_; }
  const std::vector<BodyPair>& pairs() const { return pairs_; }

  // World transform of every body at q.
  void pose(const Configuration& q, std::vector<Eigen::Isometry3d>& body_poses) const;

 private:
  const Scenario& scenario_;
  std::vector<ActorFrames> frames_;
  std::vector<SceneBody> bodies_;
  std::vector<BodyPair> pairs_;
};

// The axis-aligned box of a body's mesh box placed at `pose`.
Eigen::AlignedBox3d world_box(const SceneBody& body, const Eigen::Isometry3d& pose);
// Distance between two boxes (0 when they overlap).
double box_distance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b);

// What FCL finds for two posed bodies.
bool bodies_collide(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
                    const Eigen::Isometry3d& tb);
// How far above the true distance bodies_distance() may answer (metres).
inline constexpr double kDistanceSlack = 1e-5;
// The smallest distance between their surfaces, up to kDistanceSlack above it; 0 or less than
// the slack when they may cross (bodies_collide decides).
double bodies_distance(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
                       const Eigen::Isometry3d& tb);
// How deep crossing surfaces go: over the crossing triangle pairs FCL reports (up to
// max_pairs), the largest of min(d(A about B's plane), d(B about A's plane)), where d of a
// triangle about a plane is the smaller of its farthest reaches on either side. Grazing
// contact gives about 0, a corner pushed 5 mm in about 5 mm, a body through a thin plate the
// size of its triangles.
double crossing_depth(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
                      const Eigen::Isometry3d& tb, std::size_t max_pairs = 2000);
// Whether one closed body lies inside the other without their surfaces crossing (a vertex of
// one inside the other).
bool contained(const SceneBody& a, const Eigen::Isometry3d& ta, const SceneBody& b,
               const Eigen::Isometry3d& tb);

}  // namespace dmu::verify
