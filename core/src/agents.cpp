#include "dmu/core/agents.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <numbers>

namespace dmu {

const std::vector<std::string>& agent_kinds() {
  static const std::vector<std::string> kinds = {"attraction", "constant"};
  return kinds;
}

namespace {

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
  if (!std::isfinite(v)) throw AgentConfigError("agent '" + spec.id + "': " + key + " must be finite");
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

std::unique_ptr<AgentAlgorithm> make_attraction(const SessionDescription& d,
                                                const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params, {"target", "position_deadband", "heading_deadband"});
  AttractionParams p;
  const auto ai = d.model.actor_index(spec.actor);
  if (!ai) throw AgentConfigError("agent '" + spec.id + "': unknown actor '" + spec.actor + "'");
  p.actor = *ai;
  const Actor& actor = d.model.actors[*ai];
  std::string target_name;
  if (params["target"])
    target_name = params["target"].as<std::string>();
  else if (d.goal)
    target_name = d.goal->target;
  else
    throw AgentConfigError("agent '" + spec.id + "': no params.target and no goal to attract to");
  const auto ti = d.model.target_index(target_name);
  if (!ti) throw AgentConfigError("agent '" + spec.id + "': unknown target '" + target_name + "'");
  p.target_x = d.model.targets[*ti].x;
  p.target_y = d.model.targets[*ti].y;
  auto driven = [&](const char* name) -> std::optional<std::size_t> {
    for (const auto& dof : spec.dofs)
      if (dof == name) return actor.dof_index(name);
    return std::nullopt;
  };
  p.x = driven("x");
  p.y = driven("y");
  p.theta = driven("theta");
  if (!p.x && !p.y && !p.theta)
    throw AgentConfigError("agent '" + spec.id +
                           "' (attraction) drives none of the DOFs x, y, theta of its actor");
  const bool has_position = actor.dof_index("x") || actor.dof_index("y");
  if (!has_position || (p.theta && !(actor.dof_index("x") && actor.dof_index("y"))))
    throw AgentConfigError("agent '" + spec.id + "' (attraction): actor '" + actor.name +
                           "' needs DOFs x and y");
  if (p.theta && actor.dofs[*p.theta].kind != DofKind::Rotational)
    throw AgentConfigError("agent '" + spec.id + "': DOF theta must be rotational");
  if (params["position_deadband"])
    p.position_deadband = param_number(spec, params["position_deadband"], "position_deadband");
  if (params["heading_deadband"])
    p.heading_deadband =
        param_number(spec, params["heading_deadband"], "heading_deadband") * std::numbers::pi / 180;
  return std::make_unique<AttractionAgent>(p);
}

std::unique_ptr<AgentAlgorithm> make_constant(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = parse_params(spec);
  check_keys(spec, params, {"delta"});
  const YAML::Node delta = params["delta"];
  if (!delta || !delta.IsMap() || delta.size() == 0)
    throw AgentConfigError("agent '" + spec.id + "' (constant): params.delta must map DOFs to values");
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

std::unique_ptr<AgentAlgorithm> make_agent(const SessionDescription& description,
                                           std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  if (spec.kind == "attraction") return make_attraction(description, spec);
  if (spec.kind == "constant") return make_constant(description, spec);
  throw AgentConfigError("agent '" + spec.id + "': unknown kind '" + spec.kind + "'");
}

void AttractionAgent::compute(const StateData& state, Contribution& out) {
  const auto& q = state.q.at(p_.actor);
  const double px = p_.x ? q[*p_.x] : 0.0;
  const double py = p_.y ? q[*p_.y] : 0.0;
  const double ux = p_.x ? p_.target_x - px : 0.0;
  const double uy = p_.y ? p_.target_y - py : 0.0;
  const double distance = std::hypot(ux, uy);
  const double pos_band = p_.position_deadband.value_or(0.5 * state.delta_pos);
  out.diagnostics.emplace_back("distance", distance);
  if (distance > pos_band) {
    if (p_.x) out.deltas.emplace_back("x", ux);
    if (p_.y) out.deltas.emplace_back("y", uy);
  }
  if (p_.theta && distance > pos_band) {
    // Heading that makes y_m = (-sin θ, cos θ) collinear with u.
    const double wanted = std::atan2(-ux, uy);
    const double error = wrap_angle(wanted - q[*p_.theta]);
    out.diagnostics.emplace_back("heading_error", error);
    if (std::abs(error) > p_.heading_deadband.value_or(0.5 * state.delta_or))
      out.deltas.emplace_back("theta", error);
  }
}

void ConstantAgent::compute(const StateData&, Contribution& out) { out.deltas = delta_; }

}  // namespace dmu
