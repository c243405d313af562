#include "dmu/agents/repulsion.hpp"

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

std::unique_ptr<AgentAlgorithm> make_repulsion(const SessionDescription& d, const AgentSpec& spec) {
  using namespace agent_params;
  const YAML::Node params = checked_params(spec);
  const std::size_t ai = actor_index(d, spec);
  const Actor& actor = d.model.actors[ai];
  RepulsionParams rp;
  if (name_or(params, "mode", "clearance") == "line") rp.mode = RepulsionParams::Mode::Line;
  rp.safety_distance = optional_number(spec, params, "safety_distance");
  rp.gain = optional_number(spec, params, "gain").value_or(rp.gain);
  rp.max_weight = optional_number(spec, params, "max_weight").value_or(rp.max_weight);
  const std::optional<double> step_t = optional_number(spec, params, "step_translation");
  std::optional<double> step_r = optional_number(spec, params, "step_rotation");
  if (step_r) step_r = *step_r * std::numbers::pi / 180;
  std::vector<std::size_t> dofs;
  std::vector<std::optional<double>> steps;
  for (const auto& name : spec.dofs) {
    dofs.push_back(dof_index(spec, actor, name));
    steps.push_back(actor.dofs[dofs.back()].kind == DofKind::Translational ? step_t : step_r);
  }
  auto agent = std::make_unique<RepulsionAgent>(d, ai, std::move(dofs), std::move(steps), rp);
  if (!agent->collision().has_geometry())
    throw AgentConfigError("agent '" + spec.id + "' (repulsion): actor '" + actor.name +
                           "' has no geometry to keep out of collision");
  return agent;
}

}  // namespace

AgentKind repulsion_kind() {
  return {
      .name = "repulsion",
      .summary =
          "keeps its actor's bodies out of collision: a push before contact (clearance "
          "mode) or -grad of the intersection line's length (line mode)",
      .dofs = DofUse::Any,
      .params =
          {
              {.name = "mode",
               .type = ParamType::Choice,
               .choices = {"clearance", "line"},
               .default_text = "clearance",
               .help = "clearance: Khatib's potential within safety_distance; line: the "
                       "paper's -grad l, only once in contact"},
              {.name = "safety_distance",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "5 * delta_pos",
               .help = "clearance mode: pushes within this distance of the nearest bodies"},
              {.name = "gain",
               .type = ParamType::Number,
               .min = 0.0,
               .min_open = true,
               .default_value = RepulsionParams{}.gain,
               .help = "clearance mode: the potential's eta (the weight grows with it)"},
              {.name = "max_weight",
               .type = ParamType::Number,
               .min = 1.0,
               .max = Limits{}.max_weight,
               .default_value = RepulsionParams{}.max_weight,
               .help = "the largest weight of its contribution (in steps of delta_pos)"},
              {.name = "step_translation",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "the collision model's step for the DOF",
               .help = "central-difference step on translational DOFs"},
              {.name = "step_rotation",
               .type = ParamType::Number,
               .unit = "deg",
               .min = 0.0,
               .min_open = true,
               .default_text = "the collision model's step for the DOF",
               .help = "central-difference step on rotational DOFs"},
          },
      .display = {.contact_lines = true,
                  .line_color = 0xff3030,
                  .metrics = {{.diagnostic = diagnostic_keys::collision_length,
                               .metric = viewer_metrics::collision_length,
                               .combine = PlottedMetric::Combine::Sum}}},
      .make = make_repulsion,
  };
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
  if (std::isfinite(clearance)) out.diagnostics.emplace_back(diagnostic_keys::clearance, clearance);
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
    out.diagnostics.emplace_back(diagnostic_keys::collision_length, 0.0);
    out.diagnostics.emplace_back(diagnostic_keys::crossing_pairs, 0.0);
  }
  for (std::size_t k = 0; k < dofs_.size(); ++k)
    if (push.direction[k] != 0.0) out.deltas.emplace_back(names_[k], push.direction[k]);
  if (!out.deltas.empty()) {
    out.weight = push.weight;
    out.diagnostics.emplace_back(diagnostic_keys::repulsion_weight, push.weight);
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
  out.diagnostics.emplace_back(diagnostic_keys::collision_length, g.length);
  out.diagnostics.emplace_back(diagnostic_keys::crossing_pairs,
                               static_cast<double>(g.crossing_pairs));
  if (g.length == 0.0) return;
  for (std::size_t k = 0; k < dofs_.size(); ++k)
    if (g.gradient[k] != 0.0) out.deltas.emplace_back(names_[k], -g.gradient[k]);
}

void RepulsionAgent::display(const StateData& state, std::vector<ContactSegment>& lines) const {
  lines = collision_.contact_lines(state.q);
}

}  // namespace dmu
