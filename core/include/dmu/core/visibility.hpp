#pragma once
// The visibility criterion (paper §III.B, Fig. 10): the cone C from the eye to a disc of
// radius ε_c around the target, orthogonal to u (eye → target), must not cross the
// environment; its collision-line length and that length's gradient drive the visibility
// agent ("Visual"). ε_c widens while the vision axis lies inside the cone and shrinks
// otherwise, between a minimum (its start) and a maximum given by the task.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "dmu/core/collision.hpp"
#include "dmu/core/geometry.hpp"
#include "dmu/core/ik.hpp"
#include "dmu/core/scenario.hpp"
#include "dmu/core/scene_collision.hpp"

namespace dmu {

// The cone as a closed triangle mesh, world frame: apex at `apex`, base disc of `radius`
// centred on apex + fraction * (target - apex), orthogonal to the axis. A fraction below 1
// keeps the base off the surface the target lies on. Throws GeometryError if apex == target.
Mesh make_view_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& target, double radius,
                    int segments = 16, double fraction = 0.95);

// The sight lines of the cone: its axis, and `generators` lines from the apex to the rim of its
// base (the base of make_view_cone(apex, target, radius, generators, fraction)). For each, the
// length of it that lies inside the environment's solids, summed: a thin panel in the way
// counts its thickness along each line, and the sum falls steadily while the cone slides off an
// edge — where the length of the cone surface's intersection line rises first (the panel's edge
// face adds to it). Closed environment surfaces with outward normals give exact lengths; an
// open one counts from where a line enters it to where it leaves or ends.
double sightline_inside_length(const CollisionModel& environment, const Eigen::Vector3d& apex,
                               const Eigen::Vector3d& target, double radius, int generators = 16,
                               double fraction = 0.95);

// Whether the vision axis y_s lies inside the cone of base radius `radius` at the target.
bool axis_inside_cone(const Eigen::Vector3d& ys, const Eigen::Vector3d& apex,
                      const Eigen::Vector3d& target, double radius);

// The ε_c rule: widen by `factor` while the axis is inside, shrink by it otherwise, within
// [minimum, maximum].
double adapt_cone_radius(double radius, bool axis_inside, double minimum, double maximum,
                         double factor = 1.1);

struct VisibilityVerdict {
  bool segment_free = false;
  bool cone_free = false;
  bool collision_free = false;
  bool in_view = false;               // the target within the field of view of y_s
  bool within_reach = true;           // the eye within the task's max_distance of the target
  double cone_length = 0.0;           // the minimum cone's collision-line length
  double collision_length = 0.0;      // the actor's against the scene
  double gaze_angle = 0.0;            // radians between y_s and eye → target
  double eye_distance = 0.0;          // metres, eye → target across the floor (x, y)
  std::vector<std::string> blockers;  // static bodies the segment or the cone crosses
  // With a reach task: whether the link's point is at the target within the tolerances.
  bool reached = true;
  double reach_position_error = 0.0;     // metres
  double reach_orientation_error = 0.0;  // radians
  bool visible() const {
    return segment_free && cone_free && collision_free && in_view && within_reach;
  }
  bool success() const { return visible() && reached; }
};

// The success test of a visibility task, against each static body (so that a failure can say
// which one blocks).
class VisibilityCheck {
 public:
  VisibilityCheck(const SceneModel& model, const VisibilityTask& task);
  VisibilityVerdict evaluate(const Configuration& q) const;

 private:
  struct Named {
    std::string name;
    CollisionModel model;
  };
  std::vector<Actor> actors_;
  std::size_t actor_;
  std::size_t eye_link_;
  Eigen::Vector3d target_;
  double cone_min_;
  double field_of_view_;
  std::optional<double> max_distance_;
  std::optional<ReachTask> reach_;
  IkTarget reach_target_;
  std::vector<Named> bodies_;
  ActorCollision collision_;
};

}  // namespace dmu
