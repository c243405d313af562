#include "dmu/agents/head.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "dmu/agents/params.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/geometry/view_cone.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/model/orientation.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"

namespace dmu {

namespace {

HeadParams read_head(const SessionDescription& d, const AgentSpec& spec) {
  using namespace agent_params;
  const YAML::Node params = checked_params(spec);
  const Viewer v = find_viewer(d, spec, params);
  const Actor& actor = d.model.actors[v.actor];
  HeadParams p;
  p.actor = v.actor;
  p.eye_link = v.eye_link;
  p.target = v.target;
  const YAML::Node comfort = params["comfort"];
  for (const auto& name : spec.dofs) {
    const std::size_t di = joint_index(spec, actor, name);
    p.dofs.push_back(di);
    const Dof& dof = actor.dofs[di];
    std::pair<double, double> range{dof.lower, dof.upper};
    if (comfort && comfort[name]) {
      const YAML::Node r = comfort[name];
      if (!r.IsSequence() || r.size() != 2)
        throw AgentConfigError("agent '" + spec.id + "': comfort." + name + " must be [low, high]");
      range = {param_number(spec, r[0], "comfort") * std::numbers::pi / 180,
               param_number(spec, r[1], "comfort") * std::numbers::pi / 180};
    }
    p.comfort.push_back(range);
  }
  return p;
}

std::unique_ptr<AgentAlgorithm> make_head(const SessionDescription& d, const AgentSpec& spec) {
  return std::make_unique<HeadAgent>(d, read_head(d, spec));
}

}  // namespace

HeadParams head_params(const SessionDescription& description, std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  if (spec.kind != "head") throw AgentConfigError("agent '" + spec.id + "' is not a head agent");
  return read_head(description, spec);
}

AgentKind head_kind() {
  return {
      .name = "head",
      .summary = "turns the head joints so that the eye's y axis points at the target",
      .dofs = DofUse::Joints,
      .params =
          {
              {.name = "target",
               .type = ParamType::Name,
               .default_text = "the goal's target",
               .help = "the target to look at"},
              {.name = "eye",
               .type = ParamType::Name,
               .default_text = "eye",
               .help = "the link whose y axis is the line of sight"},
              {.name = "comfort",
               .type = ParamType::RangeMap,
               .unit = "deg",
               .default_text = "the joint's limits",
               .help = "per joint, the comfortable range [low, high] a third joint is pulled "
                       "into"},
          },
      .display = {.comfort =
                      [](const SessionDescription& d, std::size_t agent) {
                        const HeadParams p = head_params(d, agent);
                        std::vector<ComfortView> out;
                        for (std::size_t k = 0; k < p.dofs.size(); ++k)
                          out.push_back(ComfortView{p.actor, p.dofs[k], p.comfort[k].first,
                                                    p.comfort[k].second});
                        return out;
                      }},
      .make = make_head,
  };
}

HeadAgent::HeadAgent(const SessionDescription& d, HeadParams p)
    : actors_(d.model.actors), p_(std::move(p)) {
  actor_ = &actors_[p_.actor];
  for (auto dof : p_.dofs) names_.push_back(actor_->dofs[dof].name);
}

void HeadAgent::compute(const StateData& state, Contribution& out) {
  const auto& q = state.q.at(p_.actor);
  const KinematicModel& kin = *actor_->kinematics;
  thread_local KinematicData data;
  thread_local std::vector<double> joints;
  joints.assign(q.begin() + static_cast<std::ptrdiff_t>(actor_->root_dof_count()), q.end());
  forward_kinematics(kin, root_pose(*actor_, q), joints, data);
  const Eigen::Isometry3d& eye = data.link_pose[p_.eye_link];
  const Eigen::Vector3d ys = eye.linear().col(1);
  const Eigen::Vector3d u = p_.target - eye.translation();
  if (u.norm() == 0.0) return;
  // The rotation that takes y_s onto u, as axis * angle (orthogonal to y_s).
  const Eigen::Vector3d cross = ys.cross(u.normalized());
  const double angle = std::atan2(cross.norm(), ys.dot(u.normalized()));
  out.diagnostics.emplace_back(diagnostic_keys::gaze_error, angle);
  if (angle < 0.5 * state.delta_or) return;
  const Eigen::Vector3d axis =
      cross.norm() > 1e-12 ? Eigen::Vector3d(cross.normalized()) : eye.linear().col(0);  // behind
  const Eigen::Vector3d error = angle * axis;
  const auto J6 = point_jacobian(kin, data, p_.eye_link, Eigen::Vector3d::Zero());
  const std::size_t root = actor_->root_dof_count();
  // Columns of the driven DOFs, without those blocked by a limit in the direction they would
  // move (re-solved until none is left blocked).
  std::vector<bool> free(p_.dofs.size(), true);
  Eigen::VectorXd dq;
  for (std::size_t pass = 0; pass <= p_.dofs.size(); ++pass) {
    Eigen::MatrixXd J(3, static_cast<Eigen::Index>(p_.dofs.size()));
    for (std::size_t k = 0; k < p_.dofs.size(); ++k)
      J.col(static_cast<Eigen::Index>(k)) =
          free[k] ? Eigen::Vector3d(J6.block<3, 1>(3, static_cast<Eigen::Index>(p_.dofs[k] - root)))
                  : Eigen::Vector3d::Zero();
    const double damping = 1e-2;
    const Eigen::Matrix3d JJt = J * J.transpose() + damping * damping * Eigen::Matrix3d::Identity();
    const Eigen::MatrixXd pinv = J.transpose() * JJt.inverse();
    dq = pinv * error;
    // Spare motion toward the middle of the comfort range.
    Eigen::VectorXd toward(static_cast<Eigen::Index>(p_.dofs.size()));
    for (std::size_t k = 0; k < p_.dofs.size(); ++k)
      toward[static_cast<Eigen::Index>(k)] =
          free[k] ? 0.5 * (p_.comfort[k].first + p_.comfort[k].second) - q[p_.dofs[k]] : 0.0;
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(J.cols(), J.cols());
    dq += 0.1 * (I - pinv * J) * toward;
    bool changed = false;
    for (std::size_t k = 0; k < p_.dofs.size(); ++k) {
      const Dof& dof = actor_->dofs[p_.dofs[k]];
      const double v = q[p_.dofs[k]], step = dq[static_cast<Eigen::Index>(k)];
      if (free[k] && !dof.continuous &&
          ((step > 0 && v >= dof.upper) || (step < 0 && v <= dof.lower))) {
        free[k] = false;
        changed = true;
      }
    }
    if (!changed) break;
  }
  for (std::size_t k = 0; k < p_.dofs.size(); ++k) {
    const double step = dq[static_cast<Eigen::Index>(k)];
    if (free[k] && std::abs(step) > 1e-12) out.deltas.emplace_back(names_[k], step);
  }
}

}  // namespace dmu
