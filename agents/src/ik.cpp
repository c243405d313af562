#include "dmu/agents/ik.hpp"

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

std::unique_ptr<AgentAlgorithm> make_ik(const SessionDescription& d, const AgentSpec& spec) {
  using namespace agent_params;
  const YAML::Node params = checked_params(spec);
  const std::size_t ai = articulated_actor_index(d, spec);
  const Actor& actor = d.model.actors[ai];
  IkAgentParams p;
  p.actor = ai;
  p.target.link = link_index(spec, actor, name_or(params, "link", "tool"));
  if (params["point"]) p.target.point = vector3(spec, params, "point");
  if (params["axis"] || params["direction"]) {
    if (!(params["axis"] && params["direction"]))
      throw AgentConfigError("agent '" + spec.id + "': axis and direction go together");
    const Eigen::Vector3d axis = vector3(spec, params, "axis"),
                          direction = vector3(spec, params, "direction");
    if (!(axis.norm() > 0 && direction.norm() > 0))
      throw AgentConfigError("agent '" + spec.id + "': axis and direction must not be zero");
    p.target.link_axis = axis.normalized();
    p.target.direction = direction.normalized();
  }
  if (params["on"]) {
    if (params["target"])
      throw AgentConfigError("agent '" + spec.id + "': give target or on, not both");
    const auto name = params["on"].as<std::string>();
    const auto oi = d.model.actor_index(name);
    if (!oi || *oi == ai)
      throw AgentConfigError("agent '" + spec.id + "': on names no other actor ('" + name + "')");
    p.on_actor = *oi;
    if (params["on_point"]) p.on_point = vector3(spec, params, "on_point");
  } else {
    p.target.position = target_position(d, spec, params);
  }
  p.tolerance = optional_number(spec, params, "tolerance");
  if (const auto degrees = optional_number(spec, params, "orientation_tolerance")) {
    p.orientation_tolerance = *degrees * std::numbers::pi / 180;
    p.has_orientation_tolerance = true;
  }
  p.reach = optional_number(spec, params, "reach");
  p.options.damping = optional_number(spec, params, "damping").value_or(p.options.damping);
  for (const auto& name : spec.dofs) {
    const std::size_t di = joint_index(spec, actor, name);
    if (actor.dofs[di].kind != DofKind::Rotational)
      throw AgentConfigError("agent '" + spec.id + "' (ik): joint '" + name +
                             "' is not revolute (the step is normalised to delta_or)");
    p.dofs.push_back(di);
  }
  if (p.dofs.empty()) throw AgentConfigError("agent '" + spec.id + "' (ik): drives no joint");
  return std::make_unique<IkAgent>(d, std::move(p));
}

}  // namespace

AgentKind ik_kind() {
  return {
      .name = "ik",
      .summary =
          "takes a point of a link (the tool tip) to the target by damped least squares "
          "on its joints, keeping the chain's aspect",
      .dofs = DofUse::RevoluteJoints,
      .params =
          {
              {.name = "target",
               .type = ParamType::Name,
               .default_text = "the goal's target",
               .help = "the target the point goes to"},
              {.name = "link",
               .type = ParamType::Name,
               .default_text = "tool",
               .help = "the link that carries the point"},
              {.name = "point",
               .type = ParamType::Vector3,
               .unit = "m",
               .default_text = "[0, 0, 0]",
               .help = "the point, in the link's frame"},
              {.name = "axis",
               .type = ParamType::Vector3,
               .help = "an axis of the link that must point along direction (with direction)"},
              {.name = "direction",
               .type = ParamType::Vector3,
               .help = "the world direction for axis (with axis)"},
              {.name = "tolerance",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "delta_pos / 2",
               .help = "quiet within this distance"},
              {.name = "orientation_tolerance",
               .type = ParamType::Number,
               .unit = "deg",
               .min = 0.0,
               .min_open = true,
               .default_text = "delta_or",
               .help = "quiet within this angle between axis and direction"},
              {.name = "damping",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .default_value = IkOptions{}.damping,
               .help = "the damped least squares' lambda"},
              {.name = "reach",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "the sum of the chain's joint offsets",
               .help = "waits while the target is farther than this from the first joint"},
              {.name = "on",
               .type = ParamType::Name,
               .help = "another actor that carries the goal (instead of target)"},
              {.name = "on_point",
               .type = ParamType::Vector3,
               .unit = "m",
               .default_text = "[0, 0, 0]",
               .help = "with on: the goal, in that actor's root frame"},
          },
      .make = make_ik,
  };
}

IkAgent::IkAgent(const SessionDescription& d, IkAgentParams p)
    : actors_(d.model.actors), p_(std::move(p)) {
  const Actor& actor = actors_[p_.actor];
  for (auto dof : p_.dofs) names_.push_back(actor.dofs[dof].name);
  // Walk from the tool's link up to the first driven joint, adding the offsets.
  const KinematicModel& kin = *actor.kinematics;
  const std::size_t root = actor.root_dof_count();
  std::vector<bool> driven(kin.joints().size(), false);
  for (auto dof : p_.dofs)
    for (std::size_t j = 0; j < kin.joints().size(); ++j)
      if (kin.joints()[j].dof == dof - root) driven[j] = true;
  reach_ = p_.target.point.norm();
  std::optional<std::size_t> first;
  for (auto joint = kin.links()[p_.target.link].parent_joint; joint;
       joint = kin.links()[kin.joints()[*joint].parent_link].parent_joint) {
    reach_ += kin.joints()[*joint].origin.translation().norm();
    if (driven[*joint]) first = *joint;
  }
  if (!first)
    throw AgentConfigError("ik: none of the driven joints moves link '" +
                           kin.links()[p_.target.link].name + "'");
  // The offset of the first joint itself lies before it.
  reach_ -= kin.joints()[*first].origin.translation().norm();
  if (p_.reach) reach_ = *p_.reach;
  first_joint_ = *first;
}

void IkAgent::compute(const StateData& state, Contribution& out) {
  const Actor& actor = actors_[p_.actor];
  const auto& q = state.q.at(p_.actor);
  if (p_.on_actor)
    p_.target.position = root_pose(actors_[*p_.on_actor], state.q.at(*p_.on_actor)) * p_.on_point;
  const IkError e = ik_error(actor, q, p_.target);
  const int aspect = chain_aspect(actor, q, p_.dofs, p_.target);
  if (state.moves != moves_) {  // a control moved the arm: its aspect is the new one's
    moves_ = state.moves;
    aspect_.reset();
  }
  if (!aspect_) aspect_ = aspect;
  out.diagnostics.emplace_back(diagnostic_keys::position_error, e.position);
  out.diagnostics.emplace_back(diagnostic_keys::orientation_error, e.orientation);
  out.diagnostics.emplace_back(diagnostic_keys::aspect, aspect);
  out.diagnostics.emplace_back(diagnostic_keys::manipulability,
                               chain_manipulability(actor, q, p_.dofs, p_.target));
  const double tolerance = p_.tolerance.value_or(0.5 * state.delta_pos);
  const double orientation_tolerance =
      p_.has_orientation_tolerance ? p_.orientation_tolerance : state.delta_or;
  if (e.position <= tolerance && e.orientation <= orientation_tolerance) return;
  thread_local std::vector<Eigen::Isometry3d> frames;
  frame_poses(actor, q, frames);
  const KinematicJoint& first = actor.kinematics->joints()[first_joint_];
  const Eigen::Vector3d shoulder = (frames[first.parent_link] * first.origin).translation();
  const double distance = (p_.target.position - shoulder).norm();
  out.diagnostics.emplace_back(diagnostic_keys::target_distance, distance);
  if (distance > reach_) {
    out.diagnostics.emplace_back(diagnostic_keys::out_of_reach, 1.0);
    return;
  }
  const Eigen::VectorXd dq = ik_direction(actor, q, p_.dofs, p_.target, p_.options);
  const double n = dq.norm();
  if (!(n > 1e-12)) return;
  // The step as the blackboard will apply it (normalised to Δor) must stay in the aspect the
  // agent started in.
  std::vector<double> next = q;
  for (std::size_t k = 0; k < p_.dofs.size(); ++k)
    next[p_.dofs[k]] += state.delta_or * dq[static_cast<Eigen::Index>(k)] / n;
  if (aspect == 0 || chain_aspect(actor, next, p_.dofs, p_.target) != *aspect_) {
    out.diagnostics.emplace_back(diagnostic_keys::aspect_blocked, 1.0);
    return;
  }
  for (std::size_t k = 0; k < p_.dofs.size(); ++k)
    out.deltas.emplace_back(names_[k], dq[static_cast<Eigen::Index>(k)]);
}

}  // namespace dmu
