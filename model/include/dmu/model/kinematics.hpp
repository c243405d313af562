#pragma once
// Kinematic trees from URDF (read with urdfdom): forward kinematics and point Jacobians for any
// actor, manikin or robot, in the Model/Data style — an immutable model, a reusable workspace.

#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dmu {

enum class JointType { Fixed, Revolute, Continuous, Prismatic };

struct KinematicJoint {
  std::string name;
  JointType type = JointType::Fixed;
  std::size_t parent_link = 0;
  std::size_t child_link = 0;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent link -> joint frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // unit, in the joint frame
  double lower = 0.0, upper = 0.0;                           // radians or metres
  std::optional<std::size_t> dof;                            // index in q, movable joints
};

// A collision shape of a link, as the URDF gives it (cylinders along z, centred).
struct LinkShape {
  enum class Kind { Box, Sphere, Cylinder, Mesh } kind = Kind::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: sides; sphere: radius in x;
                                                   // cylinder: radius in x, length in y
  std::string mesh_file;                           // mesh: the file as written in the URDF
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
};

struct KinematicLink {
  std::string name;
  std::optional<std::size_t> parent_joint;  // empty for the root
  std::vector<LinkShape> collision;
};

class KinematicModel {
 public:
  // Throws std::invalid_argument with a message naming `source` for XML that is not a URDF
  // tree this code can drive (parse errors, floating or planar joints, non-finite numbers,
  // zero axes, lower > upper).
  static KinematicModel from_urdf(const std::string& xml, const std::string& source);
  static KinematicModel from_urdf_file(const std::filesystem::path& file);

  const std::string& name() const { return name_; }
  const std::vector<KinematicLink>& links() const { return links_; }
  // Parents before children, so one pass computes every pose.
  const std::vector<KinematicJoint>& joints() const { return joints_; }
  std::size_t dof_count() const { return dof_joints_.size(); }
  const KinematicJoint& dof_joint(std::size_t dof) const { return joints_[dof_joints_[dof]]; }
  std::optional<std::size_t> link_index(std::string_view link) const;
  std::optional<std::size_t> dof_index(std::string_view joint) const;

 private:
  std::string name_;
  std::vector<KinematicLink> links_;
  std::vector<KinematicJoint> joints_;
  std::vector<std::size_t> dof_joints_;
};

struct KinematicData {
  std::vector<Eigen::Isometry3d> link_pose;   // world frame
  std::vector<Eigen::Isometry3d> joint_pose;  // world frame of each joint, before its motion
};

// Poses of every link for joint values q (one per DOF, in DOF order) with the root link at
// `base`.
void forward_kinematics(const KinematicModel& model, const Eigen::Isometry3d& base,
                        const std::vector<double>& q, KinematicData& data);

// The 6 x n Jacobian, world frame, of a point fixed in `link`: rows 0-2 the point's linear
// velocity, rows 3-5 the link's angular velocity, per unit rate of each DOF. Needs the data of
// forward_kinematics at the same q.
Eigen::Matrix<double, 6, Eigen::Dynamic> point_jacobian(const KinematicModel& model,
                                                        const KinematicData& data, std::size_t link,
                                                        const Eigen::Vector3d& point_in_link);

}  // namespace dmu
