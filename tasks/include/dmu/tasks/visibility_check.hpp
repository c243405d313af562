#pragma once
// The success test of a visibility task (paper §III-IV): the view cone (view_cone.hpp) judged
// against every body of the scene, the field of view, the eye's distance, the actor's
// collisions and, for a robot's tool, the reach.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "dmu/geometry/collision.hpp"
#include "dmu/geometry/view_cone.hpp"
#include "dmu/model/ik.hpp"
#include "dmu/model/model.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/tasks/visibility_task.hpp"

namespace dmu {

struct VisibilityVerdict {
  bool segment_free = false;
  bool cone_free = false;
  bool collision_free = false;
  bool in_view = false;               // the target within the field of view of y_s
  bool within_reach = true;           // the eye within the task's max_distance of the target
  double cone_length = 0.0;           // the minimum cone surface's collision-line length
  double collision_length = 0.0;      // the actor's against the scene
  double gaze_angle = 0.0;            // radians between y_s and eye → target
  double eye_distance = 0.0;          // metres, eye → target across the floor (x, y)
  std::vector<std::string> blockers;  // bodies the segment or the cone meets
  // With a reach task: whether the link's point is at the target within the tolerances.
  bool reached = true;
  double reach_position_error = 0.0;     // metres
  double reach_orientation_error = 0.0;  // radians
  bool visible() const {
    return segment_free && cone_free && collision_free && in_view && within_reach;
  }
  bool success() const { return visible() && reached; }
};

// The success test of a visibility task. The view is judged against every body (so that a
// failure can say which one blocks): the static ones, the target's own included (only what of
// it lies in front of the face the target is on counts), the other actors', and the viewing
// actor's own (a hand or a tool in front of the eye), except the bodies the eye is mounted
// on — those of the eye's link, or, when it has none, of its nearest ancestor link that has
// some (the manikin's head, the robot's camera housing): the eye sits inside them.
class VisibilityCheck {
 public:
  VisibilityCheck(const SceneModel& model, const VisibilityTask& task);
  VisibilityVerdict evaluate(const Configuration& q) const;
  // The link whose bodies are not judged (empty: none of the eye's chain has a body).
  const std::string& mount_link() const { return mount_link_; }

 private:
  struct Occluder {
    std::string name;
    CollisionModel model;
    std::optional<std::size_t> actor;  // empty: static, world frame
    std::size_t frame = 0;             // into frame_poses() of the actor
  };
  std::vector<Actor> actors_;
  std::size_t actor_;
  std::size_t eye_link_;
  Eigen::Vector3d target_;
  TargetSurface surface_;
  std::string target_body_;
  std::string mount_link_;
  double cone_min_;
  double field_of_view_;
  std::optional<double> max_distance_;
  std::optional<ReachTask> reach_;
  IkTarget reach_target_;
  std::vector<Occluder> occluders_;
  ActorCollision collision_;
};

}  // namespace dmu
