#pragma once
// Reading an agent's scenario params (YAML flow text) in its factory. The scenario parser has
// checked them against the kind's schema already (registry.hpp); what is left here are the
// checks that need the scene (a target's name, a DOF's kind) or several parameters at once.
// Every failure is an AgentConfigError naming the agent.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "dmu/agents/algorithm.hpp"

namespace dmu {
struct Actor;
struct Target;
}  // namespace dmu

namespace dmu::agent_params {

// The params as a mapping ({} when there are none).
YAML::Node parse_params(const AgentSpec& spec);
// A finite number.
double param_number(const AgentSpec& spec, const YAML::Node& n, const std::string& key);
// params[key] as a finite number, or nullopt when the params do not give it. Its range is the
// schema's, checked before any factory reads it.
std::optional<double> optional_number(const AgentSpec& spec, const YAML::Node& params,
                                      const std::string& key);
// params[key] as a name, or `fallback` when the params do not give it.
std::string name_or(const YAML::Node& params, const std::string& key, const std::string& fallback);
// params[key] as [x, y, z].
Eigen::Vector3d vector3(const AgentSpec& spec, const YAML::Node& params, const std::string& key);
// Refuses params that break the kind's schema (registry.hpp). The parser has refused them with
// their line already; a description built without it (tests, a hand-made one) meets it here.
void check_schema(const AgentSpec& spec, const YAML::Node& params);

// parse_params then check_schema: what every factory starts with.
YAML::Node checked_params(const AgentSpec& spec);
// The index of the agent's actor (spec.actor) in the scene.
std::size_t actor_index(const SessionDescription& d, const AgentSpec& spec);
// actor_index, for an actor that must have a kinematic model (a urdf).
std::size_t articulated_actor_index(const SessionDescription& d, const AgentSpec& spec);
// The index of the actor's link `name` (an articulated actor).
std::size_t link_index(const AgentSpec& spec, const Actor& actor, const std::string& name);
// The index of the actor's DOF `name`, of any kind.
std::size_t dof_index(const AgentSpec& spec, const Actor& actor, const std::string& name);
// The index of the actor's joint `name`: a DOF after its root's.
std::size_t joint_index(const AgentSpec& spec, const Actor& actor, const std::string& name);

// The target params.target names, or the goal's target when the params name none.
const Target& named_target(const SessionDescription& d, const AgentSpec& spec,
                           const YAML::Node& params);
Eigen::Vector3d target_position(const SessionDescription& d, const AgentSpec& spec,
                                const YAML::Node& params);
// The targets the list params[key] names, in its order (none when the params give no list).
std::vector<const Target*> target_list(const SessionDescription& d, const AgentSpec& spec,
                                       const YAML::Node& params, const std::string& key);

// What the head and visibility agents share: an articulated actor, its eye link (params.eye,
// default "eye") and a target.
struct Viewer {
  std::size_t actor;
  std::size_t eye_link;
  Eigen::Vector3d target;
};
Viewer find_viewer(const SessionDescription& d, const AgentSpec& spec, const YAML::Node& params);

}  // namespace dmu::agent_params
