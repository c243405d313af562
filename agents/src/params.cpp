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

void check_schema(const AgentSpec& spec, const YAML::Node& params) {
  const AgentKind* kind = find_agent_kind(spec.kind);
  if (!kind) throw AgentConfigError("agent '" + spec.id + "': unknown kind '" + spec.kind + "'");
  if (const auto problem = check_params(*kind, params))
    throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): " + problem->message);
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

Viewer find_viewer(const SessionDescription& d, const AgentSpec& spec, const YAML::Node& params) {
  const std::size_t ai = actor_index(d, spec);
  const Actor& actor = d.model.actors[ai];
  if (!actor.kinematics)
    throw AgentConfigError("agent '" + spec.id + "' (" + spec.kind + "): actor '" + actor.name +
                           "' has no kinematic model (give it a urdf)");
  const std::string eye = params["eye"] ? params["eye"].as<std::string>() : "eye";
  const auto link = actor.kinematics->link_index(eye);
  if (!link)
    throw AgentConfigError("agent '" + spec.id + "': actor '" + actor.name + "' has no link '" +
                           eye + "'");
  return Viewer{ai, *link, target_position(d, spec, params)};
}

}  // namespace dmu::agent_params
