#include "dmu/agents/visibility.hpp"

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

// The default difference step on rotational DOFs, degrees.
constexpr double kStepRotationDegrees = 3.0;

VisibilityParams read_visibility(const SessionDescription& d, const AgentSpec& spec) {
  using namespace agent_params;
  const YAML::Node params = checked_params(spec);
  const Viewer v = find_viewer(d, spec, params);
  const Actor& actor = d.model.actors[v.actor];
  VisibilityParams p;
  p.actor = v.actor;
  p.eye_link = v.eye_link;
  p.target = v.target;
  p.target_body = named_target(d, spec, params).body;
  p.cone_min = optional_number(spec, params, "cone_min").value_or(p.cone_min);
  p.cone_max = optional_number(spec, params, "cone_max").value_or(p.cone_max);
  p.range = optional_number(spec, params, "range");
  if (!(p.cone_min > 0 && p.cone_min <= p.cone_max))
    throw AgentConfigError("agent '" + spec.id + "': need 0 < cone_min <= cone_max");
  // Differences at the cone's scale: a step far below it follows the triangulation and the
  // sight lines' discrete crossings, not the view.
  const double step_t = optional_number(spec, params, "step_translation").value_or(p.cone_min);
  const double step_r =
      optional_number(spec, params, "step_rotation").value_or(kStepRotationDegrees) *
      std::numbers::pi / 180;
  if (!(step_t > 0 && step_r > 0))
    throw AgentConfigError("agent '" + spec.id + "': steps must be > 0");
  for (const auto& name : spec.dofs) {
    p.dofs.push_back(dof_index(spec, actor, name));
    p.steps.push_back(actor.dofs[p.dofs.back()].kind == DofKind::Translational ? step_t : step_r);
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

}  // namespace

VisibilityParams visibility_params(const SessionDescription& description, std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  if (spec.kind != "visibility")
    throw AgentConfigError("agent '" + spec.id + "' is not a visibility agent");
  return read_visibility(description, spec);
}

AgentKind visibility_kind() {
  return {
      .name = "visibility",
      .summary =
          "moves its DOFs until the view cone from the eye to the target meets no static "
          "body",
      .dofs = DofUse::Any,
      .params =
          {
              {.name = "target",
               .type = ParamType::Name,
               .default_text = "the goal's target",
               .help = "the target to see"},
              {.name = "eye",
               .type = ParamType::Name,
               .default_text = "eye",
               .help = "the link the cone starts from"},
              {.name = "cone_min",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_value = VisibilityParams{}.cone_min,
               .help = "the smallest radius of the cone's disc at the target"},
              {.name = "cone_max",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_value = VisibilityParams{}.cone_max,
               .help = "the largest radius of the cone's disc at the target (>= cone_min)"},
              {.name = "range",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "anywhere",
               .help = "push only while the eye is within this of the target across the floor"},
              {.name = "step_translation",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "cone_min",
               .help = "central-difference step on translational DOFs"},
              {.name = "step_rotation",
               .type = ParamType::Number,
               .unit = "deg",
               .min = 0.0,
               .min_open = true,
               .default_value = kStepRotationDegrees,
               .help = "central-difference step on rotational DOFs"},
          },
      .display = {.contact_lines = true,
                  .line_color = 0xffe14a,
                  .view_cone =
                      [](const SessionDescription& d, std::size_t agent) {
                        const VisibilityParams p = visibility_params(d, agent);
                        return ConeView{p.actor, p.eye_link, p.target, p.cone_min};
                      },
                  .cone_radius = diagnostic_keys::cone_radius},
      .make = make_visibility,
  };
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
  out.diagnostics.emplace_back(diagnostic_keys::cone_length, l0);
  out.diagnostics.emplace_back(diagnostic_keys::cone_radius, radius_);
  out.diagnostics.emplace_back(diagnostic_keys::segment_blocked, segment_blocked ? 1.0 : 0.0);
  out.diagnostics.emplace_back(diagnostic_keys::cone_blocked, blocked ? 1.0 : 0.0);
  out.diagnostics.emplace_back(diagnostic_keys::sightline_length, inside);
  if (!blocked) return;
  if (p_.range && (p_.target - eye.translation()).head<2>().norm() > *p_.range) return;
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

}  // namespace dmu
