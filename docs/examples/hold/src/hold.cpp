#include "dmu/agents/hold.hpp"

#include <cmath>

#include "dmu/agents/params.hpp"

namespace dmu {
namespace {

std::unique_ptr<AgentAlgorithm> make_hold(const SessionDescription& d, const AgentSpec& spec) {
  // The parser checked the params against the schema; a description made by hand may not be.
  const YAML::Node params = agent_params::parse_params(spec);
  if (const auto problem = check_params(hold_kind(), params))
    throw AgentConfigError("agent '" + spec.id + "' (hold): " + problem->message);
  HoldParams p;
  p.actor = agent_params::actor_index(d, spec);
  for (const auto& name : spec.dofs) {
    const auto dof = d.model.actors[p.actor].dof_index(name);
    if (!dof) throw AgentConfigError("agent '" + spec.id + "': no DOF '" + name + "'");
    p.dofs.push_back(*dof);
    p.names.push_back(name);
  }
  if (params["home"]) p.home = agent_params::param_number(spec, params["home"], "home");
  if (params["deadband"])
    p.deadband = agent_params::param_number(spec, params["deadband"], "deadband");
  return std::make_unique<HoldAgent>(std::move(p));
}

}  // namespace

AgentKind hold_kind() {
  return {
      .name = "hold",
      .summary = "pulls its DOFs toward one value",
      .dofs = DofUse::Any,
      .params = {{.name = "home",
                  .type = ParamType::Number,
                  .default_value = HoldParams{}.home,  // the algorithm's own default
                  .help = "the value each DOF is pulled to, in the DOF's unit (m, rad)"},
                 {.name = "deadband",
                  .type = ParamType::Number,
                  .min = 0.0,
                  .default_value = HoldParams{}.deadband,
                  .help = "quiet within this of home"}},
      .make = make_hold,
  };
}

void HoldAgent::compute(const StateData& state, Contribution& out) {
  const auto& q = state.q.at(p_.actor);
  for (std::size_t k = 0; k < p_.dofs.size(); ++k) {
    const double error = p_.home - q.at(p_.dofs[k]);
    // A direction: the blackboard scales the sum of the contributions to delta_pos / delta_or.
    if (std::abs(error) > p_.deadband) out.deltas.emplace_back(p_.names[k], error);
  }
}

}  // namespace dmu
