#pragma once
// An actor's frames posed from its DOF values by this library's own reading of the actor's
// URDF text (urdfdom), independent of core's kinematics: the re-check must not share the code
// it checks.

#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/model/model.hpp"

namespace dmu::verify {

// Input dmu-verify cannot use (a missing or malformed file, a scenario that does not fit the
// results): the message names the file and what is wrong. The program exits with 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Frame 0 is the actor's root (the URDF root link of an articulated actor); an articulated
// actor has one frame per URDF link, parents before children.
class ActorFrames {
 public:
  // Reads Actor::urdf when it is not empty. The DOFs after the root ones must be the URDF's
  // movable joints, by name (InputError otherwise).
  explicit ActorFrames(const Actor& actor);

  std::size_t frame_count() const { return frames_.size(); }
  const std::string& frame_name(std::size_t f) const { return frames_[f].name; }
  // "" is the root. Empty for an unknown link.
  std::optional<std::size_t> frame(std::string_view link) const;
  std::optional<std::size_t> parent(std::size_t f) const;

  // World poses of every frame at q (one value per Actor::dofs).
  void pose(const std::vector<double>& q, std::vector<Eigen::Isometry3d>& out) const;

  // q0 + t (q1 - q0), continuous angles the short way round.
  void interpolate(const std::vector<double>& q0, const std::vector<double>& q1, double t,
                   std::vector<double>& out) const;

  // An upper bound of the path length of any point within `radius` of frame f's origin while
  // the DOFs go from q0 to q1 as interpolate() does, with f at pose0 and pose1 at the ends:
  // the root's translation; each joint's and the root's roll and pitch angle times the
  // longest lever arm it can have to such a point (link offsets along the chain plus
  // prismatic extents plus the radius), each prismatic joint's travel; the root's yaw angle
  // times the point's largest distance from the vertical through the root (yaw turns about
  // it, and only the other motions change that distance).
  double motion_bound(std::size_t f, double radius, const std::vector<double>& q0,
                      const std::vector<double>& q1, const Eigen::Isometry3d& pose0,
                      const Eigen::Isometry3d& pose1) const;
  // The root frame's pose at q.
  Eigen::Isometry3d root_pose(const std::vector<double>& q) const;

 private:
  enum class Type { Fixed, Revolute, Prismatic };
  struct Joint {
    Type type = Type::Fixed;
    std::size_t parent = 0;  // frame
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    std::optional<std::size_t> dof;  // index into Actor::dofs
  };
  struct Frame {
    std::string name;
    std::optional<std::size_t> joint;  // the joint whose child it is; empty for the root
  };
  double delta(const std::vector<double>& q0, const std::vector<double>& q1, std::size_t dof) const;

  std::vector<Frame> frames_;
  std::vector<Joint> joints_;                   // joints_[k] is the joint of frame k + 1
  int root_dof_[6] = {-1, -1, -1, -1, -1, -1};  // x y z roll pitch yaw
  std::vector<bool> continuous_;                // per DOF
};

// R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rpy_matrix(double roll, double pitch, double yaw);

}  // namespace dmu::verify
