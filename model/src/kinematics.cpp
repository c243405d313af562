#include "dmu/model/kinematics.hpp"

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <deque>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace dmu {

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::invalid_argument(source + ": " + what);
}

Eigen::Isometry3d to_isometry(const urdf::Pose& p, const std::string& source,
                              const std::string& where) {
  const double v[7] = {p.position.x, p.position.y, p.position.z, p.rotation.x,
                       p.rotation.y, p.rotation.z, p.rotation.w};
  for (double x : v)
    if (!std::isfinite(x)) fail(source, where + ": the origin has a non-finite number");
  Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  if (q.norm() == 0.0) fail(source, where + ": the origin's rotation is not a rotation");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

}  // namespace

namespace {

std::vector<LinkShape> collision_shapes(const urdf::Link& link, const std::string& source) {
  std::vector<LinkShape> shapes;
  std::vector<urdf::CollisionSharedPtr> all = link.collision_array;
  if (all.empty() && link.collision) all.push_back(link.collision);
  for (const auto& c : all) {
    if (!c || !c->geometry) continue;
    LinkShape s;
    s.origin = to_isometry(c->origin, source, "link '" + link.name + "' collision");
    switch (c->geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*c->geometry);
        s.kind = LinkShape::Kind::Box;
        s.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
        break;
      }
      case urdf::Geometry::SPHERE:
        s.kind = LinkShape::Kind::Sphere;
        s.size.x() = static_cast<const urdf::Sphere&>(*c->geometry).radius;
        break;
      case urdf::Geometry::CYLINDER: {
        const auto& y = static_cast<const urdf::Cylinder&>(*c->geometry);
        s.kind = LinkShape::Kind::Cylinder;
        s.size = Eigen::Vector3d(y.radius, y.length, 0);
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(*c->geometry);
        s.kind = LinkShape::Kind::Mesh;
        s.mesh_file = m.filename;
        s.mesh_scale = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
        break;
      }
      default:
        continue;
    }
    if (!s.size.allFinite() || !s.mesh_scale.allFinite())
      fail(source, "link '" + link.name + "': a collision shape has a non-finite size");
    shapes.push_back(std::move(s));
  }
  return shapes;
}

}  // namespace

KinematicModel KinematicModel::from_urdf(const std::string& xml, const std::string& source) {
  // urdfdom reports its errors through console_bridge and returns null.
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) fail(source, "not a valid URDF (see the parser's message above)");
  if (!urdf->getRoot()) fail(source, "the URDF has no root link");
  KinematicModel m;
  m.name_ = urdf->getName();
  // Breadth-first from the root: parents come before their children.
  std::deque<urdf::LinkConstSharedPtr> queue = {urdf->getRoot()};
  m.links_.push_back(KinematicLink{urdf->getRoot()->name, std::nullopt,
                                   collision_shapes(*urdf->getRoot(), source)});
  while (!queue.empty()) {
    const auto link = queue.front();
    queue.pop_front();
    const std::size_t parent = *m.link_index(link->name);
    for (const auto& j : link->child_joints) {
      const std::string where = "joint '" + j->name + "'";
      KinematicJoint joint;
      joint.name = j->name;
      joint.parent_link = parent;
      joint.origin = to_isometry(j->parent_to_joint_origin_transform, source, where);
      switch (j->type) {
        case urdf::Joint::FIXED:
          joint.type = JointType::Fixed;
          break;
        case urdf::Joint::REVOLUTE:
          joint.type = JointType::Revolute;
          break;
        case urdf::Joint::CONTINUOUS:
          joint.type = JointType::Continuous;
          break;
        case urdf::Joint::PRISMATIC:
          joint.type = JointType::Prismatic;
          break;
        default:
          fail(source, where +
                           ": floating and planar joints are not supported; give the actor "
                           "root DOFs (x, y, z, roll, pitch, yaw) instead");
      }
      if (joint.type != JointType::Fixed) {
        const Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
        if (!axis.allFinite() || axis.norm() == 0.0)
          fail(source, where + ": the axis must be a non-zero, finite vector");
        joint.axis = axis.normalized();
      }
      if (joint.type == JointType::Revolute || joint.type == JointType::Prismatic) {
        if (!j->limits) fail(source, where + ": a revolute or prismatic joint needs <limit>");
        joint.lower = j->limits->lower;
        joint.upper = j->limits->upper;
        if (!std::isfinite(joint.lower) || !std::isfinite(joint.upper) || joint.lower > joint.upper)
          fail(source, where + ": limits must be finite with lower <= upper");
      }
      const auto child = j->child_link_name;
      if (m.link_index(child)) fail(source, where + ": link '" + child + "' has two parents");
      joint.child_link = m.links_.size();
      m.links_.push_back(
          KinematicLink{child, m.joints_.size(), collision_shapes(*urdf->getLink(child), source)});
      if (joint.type != JointType::Fixed) {
        joint.dof = m.dof_joints_.size();
        m.dof_joints_.push_back(m.joints_.size());
      }
      m.joints_.push_back(joint);
      queue.push_back(urdf->getLink(child));
    }
  }
  return m;
}

KinematicModel KinematicModel::from_urdf_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open the URDF file");
  std::ostringstream text;
  text << in.rdbuf();
  return from_urdf(text.str(), file.string());
}

std::optional<std::size_t> KinematicModel::link_index(std::string_view link) const {
  for (std::size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == link) return i;
  return std::nullopt;
}

std::optional<std::size_t> KinematicModel::dof_index(std::string_view joint) const {
  for (std::size_t d = 0; d < dof_joints_.size(); ++d)
    if (joints_[dof_joints_[d]].name == joint) return d;
  return std::nullopt;
}

void forward_kinematics(const KinematicModel& model, const Eigen::Isometry3d& base,
                        const std::vector<double>& q, KinematicData& data) {
  data.link_pose.resize(model.links().size());
  data.joint_pose.resize(model.joints().size());
  data.link_pose[0] = base;
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const KinematicJoint& joint = model.joints()[j];
    const Eigen::Isometry3d frame = data.link_pose[joint.parent_link] * joint.origin;
    data.joint_pose[j] = frame;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (joint.dof) {
      const double v = q.at(*joint.dof);
      if (joint.type == JointType::Prismatic)
        motion.translation() = v * joint.axis;
      else
        motion.linear() = Eigen::AngleAxisd(v, joint.axis).toRotationMatrix();
    }
    data.link_pose[joint.child_link] = frame * motion;
  }
}

Eigen::Matrix<double, 6, Eigen::Dynamic> point_jacobian(const KinematicModel& model,
                                                        const KinematicData& data, std::size_t link,
                                                        const Eigen::Vector3d& point_in_link) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(
      6, static_cast<Eigen::Index>(model.dof_count()));
  const Eigen::Vector3d p = data.link_pose[link] * point_in_link;
  // Walk from the link up to the root: only the joints on that chain move the point.
  for (auto pj = model.links()[link].parent_joint; pj;
       pj = model.links()[model.joints()[*pj].parent_link].parent_joint) {
    const KinematicJoint& joint = model.joints()[*pj];
    if (!joint.dof) continue;
    const Eigen::Isometry3d& frame = data.joint_pose[*pj];
    const Eigen::Vector3d axis = frame.linear() * joint.axis;
    const auto c = static_cast<Eigen::Index>(*joint.dof);
    if (joint.type == JointType::Prismatic) {
      J.block<3, 1>(0, c) = axis;
    } else {
      J.block<3, 1>(0, c) = axis.cross(p - frame.translation());
      J.block<3, 1>(3, c) = axis;
    }
  }
  return J;
}

}  // namespace dmu
