#include "dmu/verify/frames.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <numbers>
#include <set>

namespace dmu::verify {

Eigen::Matrix3d rpy_matrix(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

namespace {

double wrap(double a) {
  double r = std::remainder(a, 2.0 * std::numbers::pi);
  if (r <= -std::numbers::pi) r += 2.0 * std::numbers::pi;
  return r;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  return t;
}

}  // namespace

ActorFrames::ActorFrames(const Actor& actor) {
  continuous_.resize(actor.dofs.size());
  for (std::size_t d = 0; d < actor.dofs.size(); ++d) continuous_[d] = actor.dofs[d].continuous;
  std::set<std::string> movable;  // URDF joints that are DOFs
  if (actor.urdf.empty()) {
    frames_.push_back(Frame{"", std::nullopt});
  } else {
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(actor.urdf);
    if (!model || !model->getRoot())
      throw InputError("actor '" + actor.name + "': its URDF text does not parse");
    // Breadth first from the root: parents before children.
    std::deque<urdf::LinkConstSharedPtr> todo{model->getRoot()};
    std::map<std::string, std::size_t> index;
    while (!todo.empty()) {
      const urdf::LinkConstSharedPtr link = todo.front();
      todo.pop_front();
      const std::size_t f = frames_.size();
      index[link->name] = f;
      Frame frame{link->name, std::nullopt};
      if (const urdf::JointConstSharedPtr j = link->parent_joint) {
        Joint joint;
        joint.parent = index.at(j->parent_link_name);
        joint.origin = to_isometry(j->parent_to_joint_origin_transform);
        switch (j->type) {
          case urdf::Joint::FIXED:
            joint.type = Type::Fixed;
            break;
          case urdf::Joint::REVOLUTE:
          case urdf::Joint::CONTINUOUS:
            joint.type = Type::Revolute;
            break;
          case urdf::Joint::PRISMATIC:
            joint.type = Type::Prismatic;
            break;
          default:
            throw InputError("actor '" + actor.name + "': URDF joint '" + j->name +
                             "' is neither fixed, revolute, continuous nor prismatic");
        }
        if (joint.type != Type::Fixed) {
          const Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
          if (!(axis.norm() > 0))
            throw InputError("actor '" + actor.name + "': URDF joint '" + j->name +
                             "' has a zero axis");
          joint.axis = axis.normalized();
          movable.insert(j->name);
        }
        frame.joint = joints_.size();
        joints_.push_back(joint);
      }
      frames_.push_back(frame);
      for (const auto& child : link->child_links) todo.push_back(child);
    }
    // Movable joints by name, to DOFs by name.
    for (std::size_t f = 1; f < frames_.size(); ++f) {
      const auto j = model->getLink(frames_[f].name)->parent_joint;
      Joint& joint = joints_[*frames_[f].joint];
      if (joint.type == Type::Fixed) continue;
      const auto d = actor.dof_index(j->name);
      if (!d)
        throw InputError("actor '" + actor.name + "': URDF joint '" + j->name +
                         "' is not one of its DOFs");
      joint.dof = *d;
    }
  }
  // Root DOFs: every DOF that is no movable joint, by name.
  static const char* names[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
    const std::string& n = actor.dofs[d].name;
    if (movable.count(n)) continue;
    for (int k = 0; k < 6; ++k)
      if (n == names[k]) root_dof_[k] = static_cast<int>(d);
    if (n == "theta") root_dof_[5] = static_cast<int>(d);
  }
}

std::optional<std::size_t> ActorFrames::frame(std::string_view link) const {
  if (link.empty()) return 0;
  for (std::size_t f = 0; f < frames_.size(); ++f)
    if (frames_[f].name == link) return f;
  return std::nullopt;
}

std::optional<std::size_t> ActorFrames::parent(std::size_t f) const {
  if (!frames_[f].joint) return std::nullopt;
  return joints_[*frames_[f].joint].parent;
}

void ActorFrames::pose(const std::vector<double>& q, std::vector<Eigen::Isometry3d>& out) const {
  out.resize(frames_.size());
  out[0] = root_pose(q);
  for (std::size_t f = 1; f < frames_.size(); ++f) {
    const Joint& j = joints_[*frames_[f].joint];
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (j.type == Type::Revolute)
      motion.linear() = Eigen::AngleAxisd(q[*j.dof], j.axis).toRotationMatrix();
    else if (j.type == Type::Prismatic)
      motion.translation() = q[*j.dof] * j.axis;
    out[f] = out[j.parent] * j.origin * motion;
  }
}

double ActorFrames::delta(const std::vector<double>& q0, const std::vector<double>& q1,
                          std::size_t dof) const {
  const double d = q1[dof] - q0[dof];
  return continuous_[dof] ? wrap(d) : d;
}

void ActorFrames::interpolate(const std::vector<double>& q0, const std::vector<double>& q1,
                              double t, std::vector<double>& out) const {
  out.resize(q0.size());
  for (std::size_t d = 0; d < q0.size(); ++d) out[d] = q0[d] + t * delta(q0, q1, d);
}

Eigen::Isometry3d ActorFrames::root_pose(const std::vector<double>& q) const {
  double v[6];
  for (int k = 0; k < 6; ++k)
    v[k] = root_dof_[k] >= 0 ? q[static_cast<std::size_t>(root_dof_[k])] : 0.0;
  Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
  root.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  root.linear() = rpy_matrix(v[3], v[4], v[5]);
  return root;
}

double ActorFrames::motion_bound(std::size_t f, double radius, const std::vector<double>& q0,
                                 const std::vector<double>& q1, const Eigen::Isometry3d& pose0,
                                 const Eigen::Isometry3d& pose1) const {
  // Walking from the frame up to the root, `lever` is the longest distance a point of the
  // body can have from the current joint's axis: offsets below it plus the radius.
  double inner = 0.0;  // the joints', roll's and pitch's share: what changes the body's shape
  double lever = radius;
  for (std::size_t g = f; frames_[g].joint;) {
    const Joint& j = joints_[*frames_[g].joint];
    if (j.type == Type::Prismatic) {
      const double travel = delta(q0, q1, *j.dof);
      inner += std::abs(travel);
      lever += std::max(std::abs(q0[*j.dof]), std::abs(q0[*j.dof] + travel));
    } else if (j.type == Type::Revolute) {
      inner += std::abs(delta(q0, q1, *j.dof)) * lever;
    }
    lever += j.origin.translation().norm();
    g = j.parent;
  }
  auto turn = [&](int k) {
    return root_dof_[k] >= 0 ? std::abs(delta(q0, q1, static_cast<std::size_t>(root_dof_[k])))
                             : 0.0;
  };
  // |omega| <= |roll'| + |pitch'| + |yaw'|: each turns about a unit axis.
  inner += (turn(3) + turn(4)) * lever;
  const Eigen::Vector3d o0 = root_pose(q0).translation(), o1 = root_pose(q1).translation();
  const double off_axis = std::max((pose0.translation() - o0).head<2>().norm(),
                                   (pose1.translation() - o1).head<2>().norm()) +
                          radius + inner;
  return (o1 - o0).norm() + inner + turn(5) * std::min(lever, off_axis);
}

}  // namespace dmu::verify
