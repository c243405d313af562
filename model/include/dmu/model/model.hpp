#pragma once
// The scene model: what a session is about. Immutable once a session starts.

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dmu {

enum class DofKind { Translational, Rotational };

struct Dof {
  std::string name;
  DofKind kind = DofKind::Translational;
  double lower = 0.0;
  double upper = 0.0;
  // A rotational DOF without limits; its value is wrapped to (-pi, pi].
  bool continuous = false;
};

class KinematicModel;

struct Actor {
  std::string name;
  // Root DOFs first (x, y, z, roll, pitch, yaw / theta: the actor frame), then, for an
  // articulated actor, one DOF per movable URDF joint in the kinematic model's DOF order.
  std::vector<Dof> dofs;
  std::shared_ptr<const KinematicModel> kinematics;  // empty: a rigid actor
  std::string urdf;                                  // the URDF text it came from

  std::optional<std::size_t> dof_index(std::string_view dof) const;
  std::size_t root_dof_count() const;
};

struct Target {
  std::string name;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double tolerance = 0.0;
  // The static body the target lies on (empty: none): the sight lines end at its face.
  std::string body = {};
  // roll, pitch, yaw (radians, R = Rz(yaw) Ry(pitch) Rx(roll)): a goal at this target is
  // reached only with the actor's root rotation within the goal's orientation tolerance.
  std::optional<std::array<double, 3>> orientation = {};
};

// Success criterion of the skeleton's tasks: the actor's position DOFs (those named x, y, z)
// within `tolerance` of the target, and, when the target has an orientation, the actor's root
// rotation within `orientation_tolerance` of it (orientation.hpp).
// The orientation tolerance of a goal or intermediate target when none is given.
inline constexpr double kDefaultOrientationTolerance = 5.0 * std::numbers::pi / 180.0;

struct Goal {
  std::string actor;
  std::string target;
  double tolerance = 0.0;
  double orientation_tolerance = kDefaultOrientationTolerance;  // radians
};

struct Mesh;

// A rigid triangulated body: static environment (no actor), or carried by an actor, its mesh
// then in the actor's frame. The mesh is immutable and shared by every copy of the model.
struct Body {
  std::string name;
  std::string actor;  // empty: static, mesh in the world frame
  std::shared_ptr<const Mesh> mesh;
  bool allow_non_manifold = false;
  std::string link = {};  // articulated actor: the link it hangs from (mesh in the link frame)
  // Bodies (by name) or actors this body may intersect without it counting as a collision:
  // the hands on a carried part. Either side naming the other is enough.
  std::vector<std::string> may_touch = {};
};

struct SceneModel {
  std::vector<Actor> actors;
  std::vector<Target> targets;
  std::vector<Body> bodies;

  std::optional<std::size_t> actor_index(std::string_view actor) const;
  std::optional<std::size_t> target_index(std::string_view target) const;
  std::size_t dof_count() const;
};

// Links of an actor that must stand on something at every tick (a manikin's feet, or knees
// when kneeling): below the centre of each link's sole — its bodies' lowest vertices — a
// static body within `tolerance` (path_check.hpp judges it).
struct SupportSpec {
  std::string actor;
  std::vector<std::string> links;
  double tolerance = 0.01;  // metres
};

// Joint values per actor, each in the order of Actor::dofs.
using Configuration = std::vector<std::vector<double>>;

struct AgentSpec {
  std::string id;
  std::string kind;
  std::string actor;
  std::vector<std::string> dofs;  // the DOFs this agent may drive
  std::uint32_t rate = 1;         // activity period in ticks (paper Fig. 6): 1 = every tick
  bool paused = false;
  std::string params;  // kind-specific parameters as YAML flow text ("{}" when none)
};

// The pose of an actor's frame from its root DOFs: translation from those named x, y, z,
// rotation R = Rz(yaw) Ry(pitch) Rx(roll) from roll, pitch, yaw (theta is another name for
// yaw). DOFs the actor does not have count as zero.
Eigen::Isometry3d root_pose(const Actor& actor, const std::vector<double>& q);

// World poses of the frames an actor's bodies hang from: for an articulated actor one per
// link of its kinematic model (forward kinematics from the root pose), else the root pose.
void frame_poses(const Actor& actor, const std::vector<double>& q,
                 std::vector<Eigen::Isometry3d>& out);

// Wraps an angle to (-pi, pi].
double wrap_angle(double radians);

// Distance between the actor's position DOFs (x, y, z where present) and the target.
// Missing DOFs do not count, so a planar mobile is measured in the floor plane.
double goal_distance(const SceneModel& model, const Configuration& q, const Goal& goal);

}  // namespace dmu
