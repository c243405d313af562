#include "dmu/model/ik.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dmu/model/kinematics.hpp"

namespace dmu {
namespace {

struct ChainState {
  Eigen::Vector3d point;  // the target point, world
  Eigen::Vector3d axis;   // the link axis, world (when the target has one)
  Eigen::MatrixXd J;      // 6 x dofs: point velocity, link angular velocity
};

ChainState chain_state(const Actor& actor, const std::vector<double>& q,
                       const std::vector<std::size_t>& dofs, const IkTarget& target) {
  if (!actor.kinematics)
    throw std::invalid_argument("inverse kinematics: actor '" + actor.name + "' has no URDF");
  const KinematicModel& kin = *actor.kinematics;
  const std::size_t root = actor.root_dof_count();
  thread_local KinematicData data;
  thread_local std::vector<double> joints;
  joints.assign(q.begin() + static_cast<std::ptrdiff_t>(root), q.end());
  forward_kinematics(kin, root_pose(actor, q), joints, data);
  const Eigen::Isometry3d& pose = data.link_pose.at(target.link);
  ChainState s;
  s.point = pose * target.point;
  s.axis = target.link_axis ? Eigen::Vector3d(pose.linear() * *target.link_axis)
                            : Eigen::Vector3d::Zero();
  const auto J6 = point_jacobian(kin, data, target.link, target.point);
  s.J.resize(6, static_cast<Eigen::Index>(dofs.size()));
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    if (dofs[k] < root)
      throw std::invalid_argument("inverse kinematics: DOF '" + actor.dofs[dofs[k]].name +
                                  "' is a root DOF, not a joint");
    s.J.col(static_cast<Eigen::Index>(k)) = J6.col(static_cast<Eigen::Index>(dofs[k] - root));
  }
  return s;
}

// The rows the determinant is taken over: position, plus orientation with an axis.
Eigen::MatrixXd task_rows(const ChainState& s, const IkTarget& target) {
  return target.link_axis ? s.J : Eigen::MatrixXd(s.J.topRows(3));
}

// The error the step closes: position, and the rotation taking the link axis onto the
// direction (weighted into metres).
Eigen::VectorXd task_error(const ChainState& s, const IkTarget& target, double weight) {
  Eigen::VectorXd e(target.link_axis ? 6 : 3);
  e.head<3>() = target.position - s.point;
  if (target.link_axis) {
    const Eigen::Vector3d cross = s.axis.cross(target.direction);
    const double angle = std::atan2(cross.norm(), s.axis.dot(target.direction));
    Eigen::Vector3d rot = Eigen::Vector3d::Zero();
    if (cross.norm() > 1e-12)
      rot = angle * cross.normalized();
    else if (angle > 1.0)
      rot = angle * s.axis.unitOrthogonal();  // opposite: any normal
    e.tail<3>() = weight * rot;
  }
  return e;
}

}  // namespace

double chain_manipulability(const Actor& actor, const std::vector<double>& q,
                            const std::vector<std::size_t>& dofs, const IkTarget& target) {
  const Eigen::MatrixXd J = task_rows(chain_state(actor, q, dofs, target), target);
  if (J.rows() == J.cols()) return std::abs(J.determinant());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  return svd.singularValues().minCoeff();
}

int chain_aspect(const Actor& actor, const std::vector<double>& q,
                 const std::vector<std::size_t>& dofs, const IkTarget& target, double floor) {
  const Eigen::MatrixXd J = task_rows(chain_state(actor, q, dofs, target), target);
  if (J.rows() == J.cols()) {
    const double det = J.determinant();
    if (!(std::abs(det) > floor)) return 0;
    return det > 0 ? 1 : -1;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  return svd.singularValues().minCoeff() > floor ? 1 : 0;
}

IkError ik_error(const Actor& actor, const std::vector<double>& q, const IkTarget& target) {
  const ChainState s = chain_state(actor, q, {}, target);
  IkError e;
  e.position = (target.position - s.point).norm();
  if (target.link_axis)
    e.orientation = std::atan2(s.axis.cross(target.direction).norm(), s.axis.dot(target.direction));
  return e;
}

Eigen::VectorXd ik_direction(const Actor& actor, const std::vector<double>& q,
                             const std::vector<std::size_t>& dofs, const IkTarget& target,
                             const IkOptions& options) {
  const ChainState s = chain_state(actor, q, dofs, target);
  Eigen::MatrixXd J = task_rows(s, target);
  if (target.link_axis) J.bottomRows(3) *= options.orientation_weight;
  const Eigen::VectorXd e = task_error(s, target, options.orientation_weight);
  // Joints at a limit in the direction they would move are left out, re-solved until none is.
  std::vector<bool> free(dofs.size(), true);
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dofs.size()));
  for (std::size_t pass = 0; pass <= dofs.size(); ++pass) {
    Eigen::MatrixXd Jf = J;
    for (std::size_t k = 0; k < dofs.size(); ++k)
      if (!free[k]) Jf.col(static_cast<Eigen::Index>(k)).setZero();
    const double l2 = options.damping * options.damping;
    const Eigen::MatrixXd A =
        Jf * Jf.transpose() + l2 * Eigen::MatrixXd::Identity(Jf.rows(), Jf.rows());
    dq = Jf.transpose() * A.ldlt().solve(e);
    bool changed = false;
    for (std::size_t k = 0; k < dofs.size(); ++k) {
      const Dof& dof = actor.dofs[dofs[k]];
      const double v = q[dofs[k]], step = dq[static_cast<Eigen::Index>(k)];
      if (free[k] && !dof.continuous &&
          ((step > 0 && v >= dof.upper) || (step < 0 && v <= dof.lower))) {
        free[k] = false;
        changed = true;
      }
    }
    if (!changed) break;
  }
  return dq;
}

IkSolution solve_ik(const Actor& actor, std::vector<double> q, const std::vector<std::size_t>& dofs,
                    const IkTarget& target, double position_tolerance, double orientation_tolerance,
                    const IkOptions& options, int max_iterations, double max_step) {
  IkSolution out;
  const int aspect = chain_aspect(actor, q, dofs, target);
  double best = 1e300;
  int since_best = 0;
  auto cost = [&](const IkError& e) {
    return e.position + options.orientation_weight * e.orientation;
  };
  for (out.iterations = 0; out.iterations < max_iterations; ++out.iterations) {
    out.error = ik_error(actor, q, target);
    if (out.error.position <= position_tolerance &&
        out.error.orientation <= orientation_tolerance) {
      out.converged = true;
      break;
    }
    if (aspect == 0) {
      out.why = "the chain starts at a singular configuration";
      break;
    }
    const double c = cost(out.error);
    if (c < best - 1e-9) {
      best = c;
      since_best = 0;
    } else if (++since_best > 100) {
      out.why = "no progress: the target is out of reach from this aspect";
      break;
    }
    Eigen::VectorXd dq = ik_direction(actor, q, dofs, target, options);
    const double n = dq.norm();
    if (!(n > 1e-12)) {
      out.why = "no step helps: the target is out of reach (joint limits or arm length)";
      break;
    }
    if (n > max_step) dq *= max_step / n;
    bool stepped = false;
    for (int halving = 0; halving < 12 && !stepped; ++halving, dq *= 0.5) {
      std::vector<double> next = q;
      for (std::size_t k = 0; k < dofs.size(); ++k) {
        const Dof& dof = actor.dofs[dofs[k]];
        double v = next[dofs[k]] + dq[static_cast<Eigen::Index>(k)];
        if (!dof.continuous) v = std::clamp(v, dof.lower, dof.upper);
        next[dofs[k]] = v;
      }
      if (chain_aspect(actor, next, dofs, target) == aspect) {
        q = std::move(next);
        stepped = true;
      }
    }
    if (!stepped) {
      out.why = "every step toward the target leaves the aspect (a singularity is in the way)";
      break;
    }
  }
  if (!out.converged && out.why.empty()) out.why = "no convergence within the iterations";
  out.q = std::move(q);
  return out;
}

}  // namespace dmu
