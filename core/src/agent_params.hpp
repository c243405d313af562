#pragma once
// Reading an agent's scenario params (YAML flow text), shared by the agent factories of
// agents.cpp and operator.cpp. Every failure is an AgentConfigError naming the agent.

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <string>
#include <string_view>

#include "dmu/core/agents.hpp"

namespace dmu::agent_params {

// The params as a mapping ({} when there are none).
YAML::Node parse_params(const AgentSpec& spec);
// A finite number.
double param_number(const AgentSpec& spec, const YAML::Node& n, const std::string& key);
// Refuses keys outside `allowed`.
void check_keys(const AgentSpec& spec, const YAML::Node& params,
                std::initializer_list<std::string_view> allowed);

}  // namespace dmu::agent_params
