#include "dmu/core/agents.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "agent_params.hpp"
#include "dmu/core/geometry.hpp"
#include "dmu/core/kinematics.hpp"
#include "dmu/core/orientation.hpp"
#include "dmu/core/visibility.hpp"

namespace dmu {

const std::vector<std::string>& agent_kinds() {
  static const std::vector<std::string> kinds = {"attraction", "constant",  "head",
                                                 "ik",         "repulsion", "visibility"};
  return kinds;
}

namespace agent_params {

YAML::Node parse_params(const AgentSpec& spec) {
  try {
    YAML::Node n = YAML::Load(spec.params.empty() ? "{}" : spec.params);
    if (!n.IsMap()) throw AgentConfigError("agent '" + spec.id + "': params must be a mapping");
    return n;
  } catch (const YAML::Exception& e) {
    throw AgentConfigError("agent '" + spec.id + "': params are not valid YAML: " + e.msg);
  }
}

double param_number(const AgentSpec& spec, const YAML::Node& n, const std::string& key) {
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw AgentConfigError("agent '" + spec.id + "': " + key + " must be a number");
  }
  if (!std::isfinite(v))
    throw AgentConfigError("agent '" + spec.id + "': " + key + " must be finite");
  return v;
}

void check_keys(const AgentSpec& spec, const YAML::Node& params,
                std::initializer_list<std::string_view> allowed) {
  for (const auto& kv : params) {
    const auto key = kv.first.as<std::string>();
    bool ok = false;
    for (auto a : allowed) ok = ok || key == a;
    if (!ok)
      throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): unknown parameter '" +
                             key + "'");
  }
}

}  // namespace agent_params

namespace {

using agent_params::check_keys;
using agent_params::param_number;
using agent_params::parse_params;

std::unique_ptr<AgentAlgorithm> make_attraction(const SessionDescription& d,
                                                const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params,
             {"target", "position_deadband", "heading_deadband", "standoff", "via", "via_tolerance",
              "follow"});
  AttractionParams p;
  const auto ai = d.model.actor_index(spec.actor);
  if (!ai) throw AgentConfigError("agent '" + spec.id + "': unknown actor '" + spec.actor + "'");
  p.actor = *ai;
  p.actor_name = spec.actor;
  const Actor& actor = d.model.actors[*ai];
  std::string target_name;
  if (params["follow"]) {
    if (params["target"] || params["via"])
      throw AgentConfigError("agent '" + spec.id + "': follow replaces target and via");
    const auto name = params["follow"].as<std::string>();
    const auto fi = d.model.actor_index(name);
    if (!fi || *fi == *ai)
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
  if (const auto via = params["via"]) {
    if (!via.IsSequence())
      throw AgentConfigError("agent '" + spec.id + "': via must be a list of target names");
    for (const auto& v : via) {
      const auto name = v.IsScalar() ? v.as<std::string>() : std::string();
      const auto vi = d.model.target_index(name);
      if (!vi)
        throw AgentConfigError("agent '" + spec.id + "': via names unknown target '" + name + "'");
      const Target& t = d.model.targets[*vi];
      p.via.push_back({t.x, t.y, t.z});
    }
  }
  if (params["via_tolerance"]) {
    p.via_tolerance = param_number(spec, params["via_tolerance"], "via_tolerance");
    if (p.via_tolerance <= 0)
      throw AgentConfigError("agent '" + spec.id + "': via_tolerance must be > 0");
  }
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
  if (params["standoff"]) {
    p.standoff = param_number(spec, params["standoff"], "standoff");
    if (p.standoff < 0) throw AgentConfigError("agent '" + spec.id + "': standoff must be >= 0");
  }
  if (params["position_deadband"])
    p.position_deadband = param_number(spec, params["position_deadband"], "position_deadband");
  if (params["heading_deadband"])
    p.heading_deadband =
        param_number(spec, params["heading_deadband"], "heading_deadband") * std::numbers::pi / 180;
  return std::make_unique<AttractionAgent>(p);
}

std::unique_ptr<AgentAlgorithm> make_repulsion(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(
      spec, params,
      {"step_translation", "step_rotation", "mode", "safety_distance", "gain", "max_weight"});
  const auto ai = d.model.actor_index(spec.actor);
  if (!ai) throw AgentConfigError("agent '" + spec.id + "': unknown actor '" + spec.actor + "'");
  const Actor& actor = d.model.actors[*ai];
  RepulsionParams rp;
  if (params["mode"]) {
    const auto mode = params["mode"].as<std::string>();
    if (mode == "clearance")
      rp.mode = RepulsionParams::Mode::Clearance;
    else if (mode == "line")
      rp.mode = RepulsionParams::Mode::Line;
    else
      throw AgentConfigError("agent '" + spec.id + "': mode must be clearance or line, not '" +
                             mode + "'");
  }
  if (params["safety_distance"]) {
    rp.safety_distance = param_number(spec, params["safety_distance"], "safety_distance");
    if (*rp.safety_distance <= 0)
      throw AgentConfigError("agent '" + spec.id + "': safety_distance must be > 0 (metres)");
  }
  if (params["gain"]) {
    rp.gain = param_number(spec, params["gain"], "gain");
    if (rp.gain <= 0) throw AgentConfigError("agent '" + spec.id + "': gain must be > 0");
  }
  if (params["max_weight"]) {
    rp.max_weight = param_number(spec, params["max_weight"], "max_weight");
    if (rp.max_weight < 1 || rp.max_weight > Limits{}.max_weight)
      throw AgentConfigError("agent '" + spec.id + "': max_weight must be in [1, " +
                             std::to_string(Limits{}.max_weight) + "]");
  }
  std::optional<double> step_t, step_r;
  if (params["step_translation"]) {
    step_t = param_number(spec, params["step_translation"], "step_translation");
    if (*step_t <= 0)
      throw AgentConfigError("agent '" + spec.id + "': step_translation must be > 0");
  }
  if (params["step_rotation"]) {
    step_r = param_number(spec, params["step_rotation"], "step_rotation") * std::numbers::pi / 180;
    if (*step_r <= 0) throw AgentConfigError("agent '" + spec.id + "': step_rotation must be > 0");
  }
  std::vector<std::size_t> dofs;
  std::vector<std::optional<double>> steps;
  for (const auto& name : spec.dofs) {
    const auto di = actor.dof_index(name);
    if (!di) throw AgentConfigError("agent '" + spec.id + "': unknown DOF '" + name + "'");
    dofs.push_back(*di);
    steps.push_back(actor.dofs[*di].kind == DofKind::Translational ? step_t : step_r);
  }
  auto agent = std::make_unique<RepulsionAgent>(d, *ai, std::move(dofs), std::move(steps), rp);
  if (!agent->collision().has_geometry())
    throw AgentConfigError("agent '" + spec.id + "' (repulsion): actor '" + actor.name +
                           "' has no geometry to keep out of collision");
  return agent;
}

// What the head and visibility agents share: an articulated actor, its eye link and a target.
// The position of params.target, or of the goal's target when the params name none.
const Target& named_target(const SessionDescription& d, const AgentSpec& spec,
                           const YAML::Node& params) {
  const std::string target_name = params["target"] ? params["target"].as<std::string>()
                                  : d.goal         ? d.goal->target
                                                   : std::string();
  const auto ti = d.model.target_index(target_name);
  if (!ti) throw AgentConfigError("agent '" + spec.id + "': no target ('" + target_name + "')");
  return d.model.targets[*ti];
}

Eigen::Vector3d target_position(const SessionDescription& d, const AgentSpec& spec,
                                const YAML::Node& params) {
  const Target& t = named_target(d, spec, params);
  return Eigen::Vector3d(t.x, t.y, t.z);
}

struct Viewer {
  std::size_t actor;
  std::size_t eye_link;
  Eigen::Vector3d target;
};

Viewer find_viewer(const SessionDescription& d, const AgentSpec& spec, const YAML::Node& params) {
  const auto ai = d.model.actor_index(spec.actor);
  if (!ai) throw AgentConfigError("agent '" + spec.id + "': unknown actor '" + spec.actor + "'");
  const Actor& actor = d.model.actors[*ai];
  if (!actor.kinematics)
    throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): actor '" + actor.name +
                           "' has no kinematic model (give it a urdf)");
  const std::string eye = params["eye"] ? params["eye"].as<std::string>() : "eye";
  const auto link = actor.kinematics->link_index(eye);
  if (!link)
    throw AgentConfigError("agent '" + spec.id + "': actor '" + actor.name + "' has no link '" +
                           eye + "'");
  return Viewer{*ai, *link, target_position(d, spec, params)};
}

HeadParams read_head(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params, {"target", "eye", "comfort"});
  const Viewer v = find_viewer(d, spec, params);
  const Actor& actor = d.model.actors[v.actor];
  HeadParams p;
  p.actor = v.actor;
  p.eye_link = v.eye_link;
  p.target = v.target;
  const YAML::Node comfort = params["comfort"];
  for (const auto& name : spec.dofs) {
    const auto di = actor.dof_index(name);
    if (!di || *di < actor.root_dof_count())
      throw AgentConfigError("agent '" + spec.id + "' (head): '" + name + "' is not a joint of '" +
                             actor.name + "'");
    p.dofs.push_back(*di);
    const Dof& dof = actor.dofs[*di];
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

VisibilityParams read_visibility(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params,
             {"target", "eye", "cone_min", "cone_max", "step_translation", "step_rotation"});
  const Viewer v = find_viewer(d, spec, params);
  const Actor& actor = d.model.actors[v.actor];
  VisibilityParams p;
  p.actor = v.actor;
  p.eye_link = v.eye_link;
  p.target = v.target;
  p.target_body = named_target(d, spec, params).body;
  if (params["cone_min"]) p.cone_min = param_number(spec, params["cone_min"], "cone_min");
  if (params["cone_max"]) p.cone_max = param_number(spec, params["cone_max"], "cone_max");
  if (!(p.cone_min > 0 && p.cone_min <= p.cone_max))
    throw AgentConfigError("agent '" + spec.id + "': need 0 < cone_min <= cone_max");
  // Differences at the cone's scale: a step far below it follows the triangulation and the
  // sight lines' discrete crossings, not the view.
  const double step_t = params["step_translation"]
                            ? param_number(spec, params["step_translation"], "step_translation")
                            : p.cone_min;
  const double step_r =
      (params["step_rotation"] ? param_number(spec, params["step_rotation"], "step_rotation")
                               : 3.0) *
      std::numbers::pi / 180;
  if (!(step_t > 0 && step_r > 0))
    throw AgentConfigError("agent '" + spec.id + "': steps must be > 0");
  for (const auto& name : spec.dofs) {
    const auto di = actor.dof_index(name);
    if (!di) throw AgentConfigError("agent '" + spec.id + "': unknown DOF '" + name + "'");
    p.dofs.push_back(*di);
    p.steps.push_back(actor.dofs[*di].kind == DofKind::Translational ? step_t : step_r);
  }
  return p;
}

std::unique_ptr<AgentAlgorithm> make_visibility(const SessionDescription& d,
                                                const AgentSpec& spec) {
  auto agent = std::make_unique<VisibilityAgent>(d, read_visibility(d, spec));
  if (!agent->has_environment())
    throw AgentConfigError("agent '" + spec.id + "' (visibility): the scene has no static body");
  return agent;
}

std::unique_ptr<AgentAlgorithm> make_ik(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params,
             {"target", "link", "point", "axis", "direction", "tolerance", "orientation_tolerance",
              "damping", "reach", "on", "on_point"});
  const auto ai = d.model.actor_index(spec.actor);
  if (!ai) throw AgentConfigError("agent '" + spec.id + "': unknown actor '" + spec.actor + "'");
  const Actor& actor = d.model.actors[*ai];
  if (!actor.kinematics)
    throw AgentConfigError("agent '" + spec.id + "' (ik): actor '" + actor.name +
                           "' has no kinematic model (give it a urdf)");
  IkAgentParams p;
  p.actor = *ai;
  const std::string link = params["link"] ? params["link"].as<std::string>() : "tool";
  const auto li = actor.kinematics->link_index(link);
  if (!li)
    throw AgentConfigError("agent '" + spec.id + "': actor '" + actor.name + "' has no link '" +
                           link + "'");
  p.target.link = *li;
  auto vector3 = [&](const char* key) {
    const YAML::Node n = params[key];
    if (!n.IsSequence() || n.size() != 3)
      throw AgentConfigError("agent '" + spec.id + "': " + key + " must be [x, y, z]");
    return Eigen::Vector3d(param_number(spec, n[0], key), param_number(spec, n[1], key),
                           param_number(spec, n[2], key));
  };
  if (params["point"]) p.target.point = vector3("point");
  if (params["axis"] || params["direction"]) {
    if (!(params["axis"] && params["direction"]))
      throw AgentConfigError("agent '" + spec.id + "': axis and direction go together");
    const Eigen::Vector3d axis = vector3("axis"), direction = vector3("direction");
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
    if (!oi || *oi == *ai)
      throw AgentConfigError("agent '" + spec.id + "': on names no other actor ('" + name + "')");
    p.on_actor = *oi;
    if (params["on_point"]) p.on_point = vector3("on_point");
  } else {
    p.target.position = target_position(d, spec, params);
  }
  if (params["tolerance"]) {
    p.tolerance = param_number(spec, params["tolerance"], "tolerance");
    if (!(*p.tolerance > 0))
      throw AgentConfigError("agent '" + spec.id + "': tolerance must be > 0");
  }
  if (params["orientation_tolerance"]) {
    p.orientation_tolerance =
        param_number(spec, params["orientation_tolerance"], "orientation_tolerance") *
        std::numbers::pi / 180;
    p.has_orientation_tolerance = true;
    if (!(p.orientation_tolerance > 0))
      throw AgentConfigError("agent '" + spec.id + "': orientation_tolerance must be > 0");
  }
  if (params["reach"]) {
    p.reach = param_number(spec, params["reach"], "reach");
    if (!(*p.reach > 0)) throw AgentConfigError("agent '" + spec.id + "': reach must be > 0");
  }
  if (params["damping"]) {
    p.options.damping = param_number(spec, params["damping"], "damping");
    if (!(p.options.damping >= 0))
      throw AgentConfigError("agent '" + spec.id + "': damping must be >= 0");
  }
  for (const auto& name : spec.dofs) {
    const auto di = actor.dof_index(name);
    if (!di || *di < actor.root_dof_count())
      throw AgentConfigError("agent '" + spec.id + "' (ik): '" + name + "' is not a joint of '" +
                             actor.name + "'");
    if (actor.dofs[*di].kind != DofKind::Rotational)
      throw AgentConfigError("agent '" + spec.id + "' (ik): joint '" + name +
                             "' is not revolute (the step is normalised to delta_or)");
    p.dofs.push_back(*di);
  }
  if (p.dofs.empty()) throw AgentConfigError("agent '" + spec.id + "' (ik): drives no joint");
  return std::make_unique<IkAgent>(d, std::move(p));
}

std::unique_ptr<AgentAlgorithm> make_constant(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params, {"delta"});
  const YAML::Node delta = params["delta"];
  if (!delta || !delta.IsMap() || delta.size() == 0)
    throw AgentConfigError("agent '" + spec.id +
                           "' (constant): params.delta must map DOFs to values");
  std::vector<std::pair<std::string, double>> out;
  for (const auto& kv : delta) {
    const auto dof = kv.first.as<std::string>();
    bool allowed = false;
    for (const auto& a : spec.dofs) allowed = allowed || a == dof;
    if (!allowed)
      throw AgentConfigError("agent '" + spec.id + "' (constant): may not drive DOF '" + dof + "'");
    out.emplace_back(dof, param_number(spec, kv.second, "delta." + dof));
  }
  (void)d;
  return std::make_unique<ConstantAgent>(std::move(out));
}

}  // namespace

HeadParams head_params(const SessionDescription& description, std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  if (spec.kind != "head") throw AgentConfigError("agent '" + spec.id + "' is not a head agent");
  return read_head(description, spec);
}

VisibilityParams visibility_params(const SessionDescription& description, std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  if (spec.kind != "visibility")
    throw AgentConfigError("agent '" + spec.id + "' is not a visibility agent");
  return read_visibility(description, spec);
}

std::unique_ptr<AgentAlgorithm> make_agent(const SessionDescription& description,
                                           std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  if (spec.kind == "attraction") return make_attraction(description, spec);
  if (spec.kind == "constant") return make_constant(description, spec);
  if (spec.kind == "repulsion") return make_repulsion(description, spec);
  if (spec.kind == "head") return make_head(description, spec);
  if (spec.kind == "visibility") return make_visibility(description, spec);
  if (spec.kind == "ik") return make_ik(description, spec);
  if (spec.kind == "operator")
    throw AgentConfigError("agent '" + spec.id +
                           "' is an operator: it runs in dmu-operator (a SpaceMouse, the keyboard "
                           "or a recording), not in dmu-agent");
  throw AgentConfigError("agent '" + spec.id + "': unknown kind '" + spec.kind + "'");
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
  if (waypoint != state.waypoints.end()) out.diagnostics.emplace_back("waypoint", 1.0);
  const double ux = u.x(), uy = u.y(), uz = u.z();
  const double distance = u.norm();
  const double pos_band = p_.position_deadband.value_or(0.5 * state.delta_pos);
  out.diagnostics.emplace_back("distance", distance);
  if (!p_.via.empty()) out.diagnostics.emplace_back("via_passed", static_cast<double>(next_via_));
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
        "orientation_error", rotation_angle(rotation_rpy(now[0], now[1], now[2]),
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
    out.diagnostics.emplace_back("heading_error", error);
    if (std::abs(error) > heading_band) out.deltas.emplace_back(p_.heading, error);
  }
}

RepulsionAgent::RepulsionAgent(const SessionDescription& d, std::size_t actor,
                               std::vector<std::size_t> dofs,
                               std::vector<std::optional<double>> steps, RepulsionParams params)
    : actor_(actor),
      actors_(d.model.actors),
      collision_(d.model, actor),
      clearance_(d.model, actor),
      params_(std::move(params)),
      dofs_(std::move(dofs)) {
  for (std::size_t k = 0; k < dofs_.size(); ++k) {
    names_.push_back(d.model.actors[actor].dofs[dofs_[k]].name);
    steps_.push_back(steps[k].value_or(collision_.default_step(dofs_[k])));
  }
}

void RepulsionAgent::compute(const StateData& state, Contribution& out) {
  if (params_.mode == RepulsionParams::Mode::Line) {
    compute_line(state, out);
    return;
  }
  const double safety = safety_distance(state.delta_pos);
  const ClearancePush push = clearance_push(state.q, safety, near_);
  double clearance = std::numeric_limits<double>::infinity();
  bool colliding = false;
  for (const auto& p : near_) {
    clearance = std::min(clearance, p.distance);
    colliding = colliding || p.colliding;
  }
  if (near_.empty()) clearance = clearance_.evaluate(state.q).distance;
  if (std::isfinite(clearance)) out.diagnostics.emplace_back("clearance", clearance);
  if (colliding) {
    // Penetrating: the distance is 0 and says nothing about the way out; the collision line
    // does (its length falls as the actor gets out).
    compute_line(state, out);
    if (!out.deltas.empty()) {
      out.weight = params_.max_weight;
      return;
    }
  } else {
    // No pair intersects, so no surfaces cross: l = 0 without evaluating it.
    out.diagnostics.emplace_back("collision_length", 0.0);
    out.diagnostics.emplace_back("crossing_pairs", 0.0);
  }
  for (std::size_t k = 0; k < dofs_.size(); ++k)
    if (push.direction[k] != 0.0) out.deltas.emplace_back(names_[k], push.direction[k]);
  if (!out.deltas.empty()) {
    out.weight = push.weight;
    out.diagnostics.emplace_back("repulsion_weight", push.weight);
  }
}

ClearancePush RepulsionAgent::clearance_push(const Configuration& q, double safety,
                                             std::vector<ClearanceResult>& near) const {
  ClearancePush push;
  push.direction.assign(dofs_.size(), 0.0);
  clearance_.near_pairs(q, safety, near);
  if (near.empty()) return push;
  const Actor& actor = actors_[actor_];
  // How a point fixed on each frame moves under each DOF: central differences of the frames'
  // poses (exact up to O(h²) and rounding; no distance query).
  constexpr double h = 1e-6;
  thread_local std::vector<Eigen::Isometry3d> frames;
  thread_local std::vector<std::vector<Eigen::Isometry3d>> plus, minus;
  thread_local std::vector<double> qq, grad;
  thread_local std::vector<signed char> planar;  // per frame: -1 unknown, 0 no, 1 yes
  frame_poses(actor, q[actor_], frames);
  plus.resize(dofs_.size());
  minus.resize(dofs_.size());
  qq = q[actor_];
  for (std::size_t k = 0; k < dofs_.size(); ++k) {
    const double q0 = qq[dofs_[k]];
    qq[dofs_[k]] = q0 + h;
    frame_poses(actor, qq, plus[k]);
    qq[dofs_[k]] = q0 - h;
    frame_poses(actor, qq, minus[k]);
    qq[dofs_[k]] = q0;
  }
  planar.assign(frames.size(), -1);
  // Whether every DOF moves frame f only horizontally: its origin in the floor plane and its
  // rotation about the vertical, so that no point of it changes height.
  auto moves_horizontally = [&](std::size_t f) {
    if (planar[f] < 0) {
      planar[f] = 1;
      for (std::size_t k = 0; k < dofs_.size() && planar[f]; ++k) {
        const Eigen::Vector3d v = (plus[k][f].translation() - minus[k][f].translation()) / (2 * h);
        const Eigen::AngleAxisd turn(plus[k][f].linear() * minus[k][f].linear().transpose());
        const Eigen::Vector3d w = turn.axis() * turn.angle() / (2 * h);
        if (std::abs(v.z()) > 1e-7 || std::hypot(w.x(), w.y()) > 1e-7) planar[f] = 0;
      }
    }
    return planar[f] == 1;
  };
  // Khatib: -dU/ddᵢ = η (1/dᵢ - 1/d0) / dᵢ². Below d_min the factor stops growing: the nearest
  // pair dominates the direction anyway, and rounding in a pair's gradient must not.
  const double d_min = 1e-3 * safety;
  auto force = [&](double d) {
    d = std::max(d, d_min);
    return params_.gain * (1.0 / d - 1.0 / safety) / (d * d);
  };
  grad.resize(dofs_.size());
  for (const auto& p : near) {
    const auto f = clearance_.frame_of(p.body_a);
    if (!f) continue;
    const bool above = p.box_a.min().z() >= p.box_b.max().z();
    const bool below = p.box_a.max().z() <= p.box_b.min().z();
    if ((above || below) && moves_horizontally(*f)) continue;
    const Eigen::Vector3d between = p.point_a - p.point_b;
    if (p.distance <= 1e-9 * safety || between.norm() == 0.0) {
      push.touching = true;
      continue;
    }
    const Eigen::Vector3d n = between.normalized();
    const Eigen::Vector3d local = frames[*f].inverse() * p.point_a;
    double largest = 0.0;
    for (std::size_t k = 0; k < dofs_.size(); ++k) {
      grad[k] = n.dot(plus[k][*f] * local - minus[k][*f] * local) / (2 * h);
      largest = std::max(largest, std::abs(grad[k]));
    }
    // A pair these DOFs can hardly move apart: its "gradient" is mostly rounding, which the
    // force of a near pair would blow up to a full step.
    if (largest < 1e-3) continue;
    const double w = force(p.distance);
    for (std::size_t k = 0; k < dofs_.size(); ++k) push.direction[k] += w * grad[k];
    push.nearest = std::min(push.nearest, p.distance);
  }
  if (push.touching) {
    // Surfaces in contact have no nearest-point direction; the clearance itself, a step to
    // either side, says which way is out.
    Configuration qs = q;
    for (std::size_t k = 0; k < dofs_.size(); ++k) {
      const double q0 = q[actor_][dofs_[k]];
      qs[actor_][dofs_[k]] = q0 + steps_[k];
      const double up = std::min(clearance_.evaluate(qs, safety).distance, safety);
      qs[actor_][dofs_[k]] = q0 - steps_[k];
      const double down = std::min(clearance_.evaluate(qs, safety).distance, safety);
      qs[actor_][dofs_[k]] = q0;
      push.direction[k] += force(0.0) * (up - down) / (2 * steps_[k]);
    }
    push.nearest = 0.0;
  }
  if (std::isfinite(push.nearest)) {
    const double d = std::max(push.nearest, d_min);
    push.weight =
        std::clamp(params_.gain * safety * (1.0 / d - 1.0 / safety), 1e-3, params_.max_weight);
  }
  bool any = false;
  for (double v : push.direction) any = any || v != 0.0;
  if (!any) push.weight = 0.0;
  return push;
}

void RepulsionAgent::compute_line(const StateData& state, Contribution& out) {
  const auto g = collision_.gradient(state.q, dofs_, steps_, workspace_);
  out.diagnostics.emplace_back("collision_length", g.length);
  out.diagnostics.emplace_back("crossing_pairs", static_cast<double>(g.crossing_pairs));
  if (g.length == 0.0) return;
  for (std::size_t k = 0; k < dofs_.size(); ++k)
    if (g.gradient[k] != 0.0) out.deltas.emplace_back(names_[k], -g.gradient[k]);
}

void RepulsionAgent::display(const StateData& state, std::vector<ContactSegment>& lines) const {
  lines = collision_.contact_lines(state.q);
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
  out.diagnostics.emplace_back("gaze_error", angle);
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

VisibilityAgent::VisibilityAgent(const SessionDescription& d, VisibilityParams p)
    : actors_(d.model.actors), p_(std::move(p)), radius_(p_.cone_min) {
  for (auto dof : p_.dofs) names_.push_back(actors_[p_.actor].dofs[dof].name);
  Mesh statics;
  for (std::size_t b = 0; b < d.model.bodies.size(); ++b)
    if (const Body& body = d.model.bodies[b]; body.actor.empty()) {
      environment_bodies_.add(static_cast<std::uint32_t>(statics.triangles.size()),
                              static_cast<int>(b));
      append(statics, *body.mesh);
      if (body.name == p_.target_body) surface_ = TargetSurface(*body.mesh, p_.target);
    }
  if (!p_.target_body.empty() && !surface_.has_body())
    throw AgentConfigError("visibility: the target's body '" + p_.target_body +
                           "' is no static body of the scene");
  if (!statics.triangles.empty()) environment_.emplace(std::move(statics));
}

void VisibilityAgent::display(const StateData& state, std::vector<ContactSegment>& lines) const {
  lines.clear();
  const Eigen::Isometry3d eye = eye_pose(state.q.at(p_.actor));
  if ((p_.target - eye.translation()).norm() == 0.0) return;
  const SightRegion region = surface_.region(eye.translation(), p_.target, radius_);
  const CollisionModel cone(make_view_cone(eye.translation(), p_.target, radius_));
  const auto r = collision_length(cone, Eigen::Isometry3d::Identity(), *environment_,
                                  Eigen::Isometry3d::Identity(), /*want_segments=*/true);
  std::vector<TriangleIntersection> kept;
  length_in_front(region, r.segments, &kept);
  for (const auto& s : kept)
    lines.push_back(ContactSegment{s.a, s.b, -1, environment_bodies_.body_of(s.triangle_b)});
}

Eigen::Isometry3d VisibilityAgent::eye_pose(const std::vector<double>& q) const {
  thread_local std::vector<Eigen::Isometry3d> frames;
  frame_poses(actors_[p_.actor], q, frames);
  return frames[p_.eye_link];
}

double VisibilityAgent::cone_length(const SightRegion& region) const {
  const CollisionModel cone(make_view_cone(region.apex, region.target, region.radius));
  return length_in_front(region, collision_length(cone, Eigen::Isometry3d::Identity(),
                                                  *environment_, Eigen::Isometry3d::Identity(),
                                                  /*want_segments=*/true)
                                     .segments);
}

double VisibilityAgent::criterion(const Eigen::Vector3d& apex, bool surface) const {
  if ((p_.target - apex).norm() == 0.0) return 0.0;
  const SightRegion region = surface_.region(apex, p_.target, radius_);
  return surface ? cone_length(region) : sightline_inside_length(*environment_, region);
}

void VisibilityAgent::compute(const StateData& state, Contribution& out) {
  std::vector<double> q = state.q.at(p_.actor);
  const Eigen::Isometry3d eye = eye_pose(q);
  if ((p_.target - eye.translation()).norm() == 0.0) return;
  radius_ = adapt_cone_radius(
      radius_, axis_inside_cone(eye.linear().col(1), eye.translation(), p_.target, radius_),
      p_.cone_min, p_.cone_max);
  // The verdict's sight lines, against the static bodies: to the target, or to the face of its
  // body.
  const SightRegion region = surface_.region(eye.translation(), p_.target, radius_);
  SightRegion segment = region;
  segment.radius = 0.0;
  const bool segment_blocked = region.empty() || region_meets(segment, *environment_);
  const bool blocked = segment_blocked || region_meets(region, *environment_);
  const double l0 = blocked ? cone_length(region) : 0.0;
  const double inside = blocked ? sightline_inside_length(*environment_, region) : 0.0;
  out.diagnostics.emplace_back("cone_length", l0);
  out.diagnostics.emplace_back("cone_radius", radius_);
  out.diagnostics.emplace_back("segment_blocked", segment_blocked ? 1.0 : 0.0);
  out.diagnostics.emplace_back("cone_blocked", blocked ? 1.0 : 0.0);
  out.diagnostics.emplace_back("sightline_length", inside);
  if (!blocked) return;
  // The gradient of the sight lines' length inside matter; of the surface's intersection line
  // when no sight line is inside (a thin body between them) or none of the differences moves a
  // sight line (it is piecewise smooth: a wall square to the lines gives the same length over a
  // small step). A body between the sight lines that crosses no surface gives neither: the
  // agent has nothing to say, and the verdict names the body.
  auto descend = [&](bool surface) {
    out.deltas.clear();
    for (std::size_t k = 0; k < p_.dofs.size(); ++k) {
      const std::size_t d = p_.dofs[k];
      const double q0 = q[d];
      q[d] = q0 + p_.steps[k];
      const double plus = criterion(eye_pose(q).translation(), surface);
      q[d] = q0 - p_.steps[k];
      const double minus = criterion(eye_pose(q).translation(), surface);
      q[d] = q0;
      const double g = (plus - minus) / (2.0 * p_.steps[k]);
      // Differences of lengths of some metres below 1e-9 m are rounding, not a direction.
      if (std::abs(plus - minus) > 1e-9) out.deltas.emplace_back(names_[k], -g);
    }
  };
  if (inside > 0.0) descend(false);
  if (out.deltas.empty() && l0 > 0.0) descend(true);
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
  out.diagnostics.emplace_back("position_error", e.position);
  out.diagnostics.emplace_back("orientation_error", e.orientation);
  out.diagnostics.emplace_back("aspect", aspect);
  out.diagnostics.emplace_back("manipulability",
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
  out.diagnostics.emplace_back("target_distance", distance);
  if (distance > reach_) {
    out.diagnostics.emplace_back("out_of_reach", 1.0);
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
    out.diagnostics.emplace_back("aspect_blocked", 1.0);
    return;
  }
  for (std::size_t k = 0; k < p_.dofs.size(); ++k)
    out.deltas.emplace_back(names_[k], dq[static_cast<Eigen::Index>(k)]);
}

void ConstantAgent::compute(const StateData&, Contribution& out) {
  out.deltas = delta_;
}

}  // namespace dmu
