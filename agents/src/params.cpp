#include "dmu/agents/params.hpp"

#include <cmath>

#include "dmu/agents/registry.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/protocol/messages.hpp"

namespace dmu::agent_params {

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

std::optional<double> optional_number(const AgentSpec& spec, const YAML::Node& params,
                                      const std::string& key) {
  const YAML::Node n = params[key];
  if (!n) return std::nullopt;
  return param_number(spec, n, key);
}

std::string name_or(const YAML::Node& params, const std::string& key, const std::string& fallback) {
  const YAML::Node n = params[key];
  return n ? n.as<std::string>() : fallback;
}

Eigen::Vector3d vector3(const AgentSpec& spec, const YAML::Node& params, const std::string& key) {
  const YAML::Node n = params[key];
  if (!n.IsSequence() || n.size() != 3)
    throw AgentConfigError("agent '" + spec.id + "': " + key + " must be [x, y, z]");
  return Eigen::Vector3d(param_number(spec, n[0], key), param_number(spec, n[1], key),
                         param_number(spec, n[2], key));
}

void check_schema(const AgentSpec& spec, const YAML::Node& params) {
  const AgentKind* kind = find_agent_kind(spec.kind);
  if (!kind) throw AgentConfigError("agent '" + spec.id + "': unknown kind '" + spec.kind + "'");
  if (const auto problem = check_params(*kind, params))
    throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): " + problem->message);
}

std::vector<const Target*> target_list(const SessionDescription& d, const AgentSpec& spec,
                                       const YAML::Node& params, const std::string& key) {
  std::vector<const Target*> targets;
  const YAML::Node list = params[key];
  if (!list) return targets;
  if (!list.IsSequence())
    throw AgentConfigError("agent '" + spec.id + "': " + key + " must be a list of target names");
  for (const auto& n : list) {
    const auto name = n.IsScalar() ? n.as<std::string>() : std::string();
    const auto ti = d.model.target_index(name);
    if (!ti)
      throw AgentConfigError("agent '" + spec.id + "': " + key + " names unknown target '" + name +
                             "'");
    targets.push_back(&d.model.targets[*ti]);
  }
  return targets;
}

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

YAML::Node checked_params(const AgentSpec& spec) {
  YAML::Node params = parse_params(spec);
  check_schema(spec, params);
  return params;
}

std::size_t actor_index(const SessionDescription& d, const AgentSpec& spec) {
  const auto ai = d.model.actor_index(spec.actor);
  if (!ai) throw AgentConfigError("agent '" + spec.id + "': unknown actor '" + spec.actor + "'");
  return *ai;
}

std::size_t articulated_actor_index(const SessionDescription& d, const AgentSpec& spec) {
  const std::size_t ai = actor_index(d, spec);
  const Actor& actor = d.model.actors[ai];
  if (!actor.kinematics)
    throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): actor '" + actor.name +
                           "' has no kinematic model (give it a urdf)");
  return ai;
}

std::size_t link_index(const AgentSpec& spec, const Actor& actor, const std::string& name) {
  const auto link = actor.kinematics->link_index(name);
  if (!link)
    throw AgentConfigError("agent '" + spec.id + "': actor '" + actor.name + "' has no link '" +
                           name + "'");
  return *link;
}

std::size_t dof_index(const AgentSpec& spec, const Actor& actor, const std::string& name) {
  const auto di = actor.dof_index(name);
  if (!di) throw AgentConfigError("agent '" + spec.id + "': unknown DOF '" + name + "'");
  return *di;
}

std::size_t joint_index(const AgentSpec& spec, const Actor& actor, const std::string& name) {
  const auto di = actor.dof_index(name);
  if (!di || *di < actor.root_dof_count())
    throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): '" + name +
                           "' is not a joint of '" + actor.name + "'");
  return *di;
}

Viewer find_viewer(const SessionDescription& d, const AgentSpec& spec, const YAML::Node& params) {
  const std::size_t ai = articulated_actor_index(d, spec);
  const Actor& actor = d.model.actors[ai];
  return Viewer{ai, link_index(spec, actor, name_or(params, "eye", "eye")),
                target_position(d, spec, params)};
}

}  // namespace dmu::agent_params
