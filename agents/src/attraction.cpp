#include "dmu/agents/attraction.hpp"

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

std::unique_ptr<AgentAlgorithm> make_attraction(const SessionDescription& d,
                                                const AgentSpec& spec) {
  using namespace agent_params;
  const YAML::Node params = checked_params(spec);
  AttractionParams p;
  const std::size_t ai = actor_index(d, spec);
  p.actor = ai;
  p.actor_name = spec.actor;
  const Actor& actor = d.model.actors[ai];
  std::string target_name;
  if (params["follow"]) {
    if (params["target"] || params["via"])
      throw AgentConfigError("agent '" + spec.id + "': follow replaces target and via");
    const auto name = params["follow"].as<std::string>();
    const auto fi = d.model.actor_index(name);
    if (!fi || *fi == ai)
      throw AgentConfigError("agent '" + spec.id + "': follow names no other actor ('" + name +
                             "')");
    p.follow_actor = *fi;
    const Actor& f = d.model.actors[*fi];
    p.follow_x = f.dof_index("x");
    p.follow_y = f.dof_index("y");
    p.follow_z = f.dof_index("z");
    if (!p.follow_x || !p.follow_y)
      throw AgentConfigError("agent '" + spec.id + "': actor '" + name +
                             "' has no x and y to follow");
  } else if (params["target"]) {
    target_name = params["target"].as<std::string>();
  } else if (d.goal) {
    target_name = d.goal->target;
  } else {
    throw AgentConfigError("agent '" + spec.id + "': no params.target and no goal to attract to");
  }
  if (!p.follow_actor) {
    const auto ti = d.model.target_index(target_name);
    if (!ti)
      throw AgentConfigError("agent '" + spec.id + "': unknown target '" + target_name + "'");
    p.target_x = d.model.targets[*ti].x;
    p.target_y = d.model.targets[*ti].y;
    p.target_z = d.model.targets[*ti].z;
    p.target_orientation = d.model.targets[*ti].orientation;
  }
  for (const Target* t : target_list(d, spec, params, "via")) p.via.push_back({t->x, t->y, t->z});
  p.via_tolerance = optional_number(spec, params, "via_tolerance").value_or(p.via_tolerance);
  auto driven = [&](const char* name) -> std::optional<std::size_t> {
    for (const auto& dof : spec.dofs)
      if (dof == name) return actor.dof_index(name);
    return std::nullopt;
  };
  p.x = driven("x");
  p.y = driven("y");
  p.z = driven("z");
  p.theta = driven("theta");
  if (!p.theta && (p.theta = driven("yaw"))) p.heading = "yaw";
  const char* rpy_names[3] = {"roll", "pitch", "yaw"};
  for (std::size_t k = 0; k < 3; ++k) {
    p.rpy_dofs[k] = actor.dof_index(rpy_names[k]);
    if (k == 2 && !p.rpy_dofs[k]) p.rpy_dofs[k] = actor.dof_index("theta");
    if (p.rpy_dofs[k] && *p.rpy_dofs[k] >= actor.root_dof_count()) p.rpy_dofs[k].reset();
    if (p.rpy_dofs[k]) p.rpy_names[k] = actor.dofs[*p.rpy_dofs[k]].name;
    p.rpy_driven[k] = p.rpy_dofs[k] && (driven(rpy_names[k]) || (k == 2 && p.theta));
  }
  p.spatial = p.rpy_dofs[0] || p.rpy_dofs[1];
  if (!p.x && !p.y && !p.z && !p.theta && !p.rpy_driven[0] && !p.rpy_driven[1])
    throw AgentConfigError(
        "agent '" + spec.id +
        "' (attraction) drives none of the DOFs x, y, z, roll, pitch, theta/yaw of its actor");
  const bool has_position = actor.dof_index("x") || actor.dof_index("y") || actor.dof_index("z");
  if (!has_position || (p.theta && !(actor.dof_index("x") && actor.dof_index("y"))))
    throw AgentConfigError("agent '" + spec.id + "' (attraction): actor '" + actor.name +
                           "' needs DOFs x and y");
  if (p.theta && actor.dofs[*p.theta].kind != DofKind::Rotational)
    throw AgentConfigError("agent '" + spec.id + "': its heading DOF must be rotational");
  for (std::size_t k = 0; k < 3; ++k)
    if (p.rpy_driven[k] && actor.dofs[*p.rpy_dofs[k]].kind != DofKind::Rotational)
      throw AgentConfigError("agent '" + spec.id + "': DOF '" + actor.dofs[*p.rpy_dofs[k]].name +
                             "' must be rotational");
  p.standoff = optional_number(spec, params, "standoff").value_or(p.standoff);
  p.position_deadband = optional_number(spec, params, "position_deadband");
  if (const auto degrees = optional_number(spec, params, "heading_deadband"))
    p.heading_deadband = *degrees * std::numbers::pi / 180;
  return std::make_unique<AttractionAgent>(p);
}

}  // namespace

AgentKind attraction_kind() {
  return {
      .name = "attraction",
      .summary =
          "moves its actor to a target (or along intermediate targets, or after another "
          "actor) and turns its forward axis to it",
      .dofs = DofUse::Any,
      .params =
          {
              {.name = "target",
               .type = ParamType::Name,
               .default_text = "the goal's target",
               .help = "the target to reach (its orientation too, when it has one)"},
              {.name = "follow",
               .type = ParamType::Name,
               .help = "an actor to follow (its x, y, z) instead of a target; replaces target "
                       "and via"},
              {.name = "via",
               .type = ParamType::Names,
               .help = "intermediate targets, passed in order before the target"},
              {.name = "via_tolerance",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_value = AttractionParams{}.via_tolerance,
               .help = "an intermediate target counts as passed within this distance"},
              {.name = "standoff",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .default_value = AttractionParams{}.standoff,
               .help = "stop this far from the target (backs off when nearer)"},
              {.name = "position_deadband",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .default_text = "delta_pos / 2",
               .help = "no translation once this near"},
              {.name = "heading_deadband",
               .type = ParamType::Number,
               .unit = "deg",
               .min = 0.0,
               .default_text = "delta_or / 2",
               .help = "no turn once the heading is this near"},
          },
      // Without a goal (a visibility task), the viewer plots the first attraction agent's
      // distance.
      .display = {.metrics = {{.diagnostic = diagnostic_keys::distance,
                               .metric = viewer_metrics::distance,
                               .combine = PlottedMetric::Combine::First}}},
      .make = make_attraction,
  };
}

void AttractionAgent::compute(const StateData& state, Contribution& out) {
  const auto& q = state.q.at(p_.actor);
  const double px = p_.x ? q[*p_.x] : 0.0;
  const double py = p_.y ? q[*p_.y] : 0.0;
  const double pz = p_.z ? q[*p_.z] : 0.0;
  auto offset = [&](double tx, double ty, double tz) {
    return Eigen::Vector3d(p_.x ? tx - px : 0.0, p_.y ? ty - py : 0.0, p_.z ? tz - pz : 0.0);
  };
  if (state.resets != resets_) {  // back at the start: the via list too
    resets_ = state.resets;
    next_via_ = 0;
  }
  // Intermediate targets first, in order, each passed once within via_tolerance.
  while (next_via_ < p_.via.size()) {
    const auto& v = p_.via[next_via_];
    if (offset(v[0], v[1], v[2]).norm() > p_.via_tolerance) break;
    ++next_via_;
  }
  // The database's intermediate targets (the operator's) come before the agent's own: the
  // actor's first one is the goal until the blackboard has seen it reached.
  const auto waypoint = std::find_if(state.waypoints.begin(), state.waypoints.end(),
                                     [&](const Waypoint& w) { return w.actor == p_.actor_name; });
  const bool via = waypoint != state.waypoints.end() || next_via_ < p_.via.size();
  double tx = p_.target_x, ty = p_.target_y, tz = p_.target_z;
  if (p_.follow_actor) {
    const auto& f = state.q.at(*p_.follow_actor);
    tx = f[*p_.follow_x];
    ty = f[*p_.follow_y];
    tz = p_.follow_z ? f[*p_.follow_z] : 0.0;
  }
  const Eigen::Vector3d u =
      waypoint != state.waypoints.end() ? offset(waypoint->x, waypoint->y, waypoint->z)
      : via ? offset(p_.via[next_via_][0], p_.via[next_via_][1], p_.via[next_via_][2])
            : offset(tx, ty, tz);
  // The orientation to end in: the waypoint's, or the target's (the agent's own via targets
  // and a followed actor have none).
  Rpy goal_rpy{0.0, 0.0, 0.0};
  bool oriented = false;
  const std::optional<Rpy>& wanted_rpy = waypoint != state.waypoints.end() ? waypoint->orientation
                                         : via || p_.follow_actor          ? std::optional<Rpy>()
                                                                           : p_.target_orientation;
  if (wanted_rpy) {
    goal_rpy = *wanted_rpy;
    oriented = true;
  }
  if (waypoint != state.waypoints.end())
    out.diagnostics.emplace_back(diagnostic_keys::waypoint, 1.0);
  const double ux = u.x(), uy = u.y(), uz = u.z();
  const double distance = u.norm();
  const double pos_band = p_.position_deadband.value_or(0.5 * state.delta_pos);
  out.diagnostics.emplace_back(diagnostic_keys::distance, distance);
  if (!p_.via.empty())
    out.diagnostics.emplace_back(diagnostic_keys::via_passed, static_cast<double>(next_via_));
  // Toward the target until `standoff` from it; back off if closer. Intermediate targets
  // are passed through.
  const double error = distance - (via ? 0.0 : p_.standoff);
  const bool arrived = !(std::abs(error) > pos_band && distance > 0.0);
  if (!arrived) {
    const double sign = error > 0 ? 1.0 : -1.0;
    if (p_.x) out.deltas.emplace_back("x", sign * ux);
    if (p_.y) out.deltas.emplace_back("y", sign * uy);
    if (p_.z) out.deltas.emplace_back("z", sign * uz);
  }
  const double heading_band = p_.heading_deadband.value_or(0.5 * state.delta_or);
  if (oriented && p_.spatial) {
    // The shortest rotation to the goal orientation, as roll/pitch/yaw rates; the blackboard
    // scales the rotational part to Δor.
    Rpy now{0.0, 0.0, 0.0};
    for (std::size_t k = 0; k < 3; ++k)
      if (p_.rpy_dofs[k]) now[k] = q[*p_.rpy_dofs[k]];
    out.diagnostics.emplace_back(
        diagnostic_keys::orientation_error,
        rotation_angle(rotation_rpy(now[0], now[1], now[2]),
                       rotation_rpy(goal_rpy[0], goal_rpy[1], goal_rpy[2])));
    if (state.moves != moves_) {  // a control moved it: the shortest rotation from there
      moves_ = state.moves;
      turner_.reset();
    }
    if (const auto rates =
            turner_.direction(now, goal_rpy, state.delta_or, heading_band, p_.rpy_driven)) {
      // Relative to the largest: what is left at rounding level is no direction.
      const double largest = rates->cwiseAbs().maxCoeff();
      for (std::size_t k = 0; k < 3; ++k) {
        const double r = (*rates)[static_cast<Eigen::Index>(k)];
        if (p_.rpy_driven[k] && std::abs(r) > 1e-12 * largest)
          out.deltas.emplace_back(p_.rpy_names[k], r);
      }
    }
    return;
  }
  std::optional<double> wanted;
  if (oriented && arrived) {
    wanted = goal_rpy[2];  // planar and there: the target's own heading
  } else if (std::hypot(ux, uy) > pos_band) {
    // Heading that makes y_m = (-sin θ, cos θ) collinear with u.
    wanted = std::atan2(-ux, uy);
  }
  if (p_.theta && wanted) {
    const double error = wrap_angle(*wanted - q[*p_.theta]);
    out.diagnostics.emplace_back(diagnostic_keys::heading_error, error);
    if (std::abs(error) > heading_band) out.deltas.emplace_back(p_.heading, error);
  }
}

}  // namespace dmu
