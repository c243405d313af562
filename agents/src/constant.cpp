#include "dmu/agents/constant.hpp"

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

namespace dmu {

namespace {

std::unique_ptr<AgentAlgorithm> make_constant(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = agent_params::checked_params(spec);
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
    out.emplace_back(dof, agent_params::param_number(spec, kv.second, "delta." + dof));
  }
  (void)d;
  return std::make_unique<ConstantAgent>(std::move(out));
}

}  // namespace

AgentKind constant_kind() {
  return {
      .name = "constant",
      .summary =
          "the same push on some DOFs at every tick (a disturbance, the benchmarks' "
          "trivial agent)",
      .dofs = DofUse::Any,
      .params =
          {
              {.name = "delta",
               .type = ParamType::NumberMap,
               .required = true,
               .example = "{x: 1}",
               .help = "DOF name to its share of the push (DOFs the agent may drive)"},
          },
      .make = make_constant,
  };
}

void ConstantAgent::compute(const StateData&, Contribution& out) {
  out.deltas = delta_;
}

}  // namespace dmu
