#include "dmu/agents/guide.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "dmu/agents/params.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/agents/repulsion.hpp"
#include "dmu/model/path_check.hpp"
#include "dmu/model/scene_clearance.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"

namespace dmu {

namespace {

constexpr double kPi = std::numbers::pi;

double wrap(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

bool is_position(const Dof& d) {
  return d.kind == DofKind::Translational && (d.name == "x" || d.name == "y" || d.name == "z");
}

// Where the root field of a planned DOF goes: 0..2 x y z, 3..5 roll pitch yaw; -1: a joint.
int root_field(const Actor& actor, std::size_t dof) {
  if (dof >= actor.root_dof_count()) return -1;
  static const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  const std::string& n = actor.dofs[dof].name;
  if (n == "theta") return 5;
  for (int k = 0; k < 6; ++k)
    if (n == names[k]) return k;
  return -1;
}

// The clearance the local agents keep: the largest safety distance of the actor's repulsion
// agents in clearance mode (theirs, else RepulsionParams' factor times delta_pos).
double repulsion_margin(const SessionDescription& d, const std::string& actor) {
  double m = 0.0;
  for (const auto& a : d.agents) {
    if (a.kind != "repulsion" || a.actor != actor) continue;
    const YAML::Node p = YAML::Load(a.params);
    if (p["mode"] && p["mode"].as<std::string>() == "line") continue;
    m = std::max(m, p["safety_distance"] ? p["safety_distance"].as<double>()
                                         : RepulsionParams{}.safety_factor * d.delta_pos);
  }
  return m;
}

std::unique_ptr<AgentAlgorithm> make_guide(const SessionDescription& d, const AgentSpec& spec) {
  const YAML::Node params = agent_params::checked_params(spec);
  const std::size_t actor_index = agent_params::actor_index(d, spec);
  const Actor& actor = d.model.actors[actor_index];
  std::vector<std::size_t> dofs;
  for (const auto& name : spec.dofs) {
    const std::size_t k = agent_params::dof_index(spec, actor, name);
    if (root_field(actor, k) < 0)
      throw AgentConfigError("agent '" + spec.id + "' (guide): '" + name + "' is no root DOF of '" +
                             actor.name +
                             "': the guide hands over intermediate targets, which carry the "
                             "root's position and rotation only (x, y, z, roll, pitch, yaw, "
                             "theta)");
    dofs.push_back(k);
  }
  GuideParams p;
  auto number = [&](const char* key) { return agent_params::optional_number(spec, params, key); };
  // Unnamed, the planners are the planning library's portfolio in realtime, and its first alone
  // in lockstep: a portfolio's first path depends on the threads' timing, and a lockstep run must
  // be the same run every time (a resumed one too).
  if (d.mode == Mode::Lockstep) p.options.planners = {default_planners().front()};
  // Likewise its polish: a fixed amount of work, not a time.
  p.options.fixed_work = d.mode == Mode::Lockstep;
  if (const YAML::Node pl = params["planners"]) {
    p.options.planners.clear();
    for (const auto& n : pl) p.options.planners.push_back(n.as<std::string>());
    try {
      check_planners(p.options.planners);
    } catch (const PlanError& e) {
      throw AgentConfigError("agent '" + spec.id + "' (guide): " + e.what());
    }
  }
  if (const auto v = number("budget")) p.options.time_budget = *v;
  if (const auto v = number("seed")) p.options.seed = static_cast<std::uint32_t>(*v);
  if (params["simplify"]) p.options.simplify = params["simplify"].as<bool>();
  if (params["clearance"]) p.options.clearance = params["clearance"].as<bool>();
  p.options.resolution = number("resolution").value_or(d.delta_pos / 4.0);
  p.spacing = number("spacing").value_or(10.0 * d.delta_pos);
  if (const auto v = number("ahead")) p.ahead = static_cast<std::size_t>(*v);
  p.margin = number("margin").value_or(repulsion_margin(d, actor.name));

  if (const YAML::Node links = params["support"]) {
    // A manikin plans standing: every state on its feet, as the verdict judges a tick; the feet
    // on the floor are no collision and no clearance for the planner.
    SupportSpec support{actor.name, {}, number("support_tolerance").value_or(0.01)};
    for (const auto& l : links) support.links.push_back(l.as<std::string>());
    try {
      auto monitor =
          std::make_shared<const PathMonitor>(d.model, std::vector{support}, p.options.resolution);
      p.options.also_valid = [monitor](const Configuration& q) { return monitor->supported(q); };
    } catch (const GeometryError& e) {
      throw AgentConfigError("agent '" + spec.id + "' (guide): " + e.what());
    }
    p.support_links = support.links;
  }
  const Target& target = agent_params::named_target(d, spec, params);
  const PlanSpaceKind space = plan_space(actor, dofs);
  p.orientations = space == PlanSpaceKind::SE3;
  p.goal.point = Eigen::Vector3d(target.x, target.y, target.z);
  p.goal.radius = number("radius").value_or(d.goal ? d.goal->tolerance : 0.05);
  if (target.orientation && space != PlanSpaceKind::RealVector) {
    // A pose to end in: the exact state (its position the target's, its rotation the target's).
    std::vector<double> goal;
    for (const std::size_t k : dofs) {
      const int f = root_field(actor, k);
      goal.push_back(f < 3 ? p.goal.point[f]
                           : (*target.orientation)[static_cast<std::size_t>(f - 3)]);
    }
    p.goal.state = goal;
  } else {
    // A region; for a task without a goal (a visibility task) a mobile base ends facing the
    // target, which it is to see.
    p.goal.face = space == PlanSpaceKind::SE2 && !d.goal;
  }
  return std::make_unique<GuideAgent>(d, spec.id, actor_index, std::move(dofs), std::move(p));
}

}  // namespace

AgentKind guide_kind() {
  return {
      .name = "guide",
      .summary =
          "plans, with OMPL, a collision-free path for its actor to the task's target and hands "
          "it over as intermediate targets (at the start, or when the local agents stall)",
      .dofs = DofUse::Root,
      .params =
          {
              {.name = "when",
               .type = ParamType::Choice,
               .choices = {"at_start", "on_stall", "off"},
               .default_text = "on_stall",
               .help = "plan before the others move, when the session stalls, or never"},
              {.name = "planners",
               .type = ParamType::Names,
               .default_text = "lockstep: RRTConnect alone (reproducible); realtime: the planning "
                               "library's portfolio",
               .example = "[RRTConnect]",
               .help = "OMPL geometric planners (RRTConnect, BiTRRT, KPIECE1, LBKPIECE1, PRM, "
                       "BITstar, ...); several run in parallel, the first path wins"},
              {.name = "budget",
               .type = ParamType::Number,
               .unit = "s",
               .min = 0.0,
               .max = 3600.0,
               .min_open = true,
               .default_value = 30.0,
               .help = "planning time per request; no path within it ends the session"},
              {.name = "attempts",
               .type = ParamType::Integer,
               .min = 1.0,
               .max = 1000.0,
               .default_value = 5.0,
               .help = "plans the session asks for, at most (a stall after the last one ends it)"},
              {.name = "simplify",
               .type = ParamType::Flag,
               .default_text = "true",
               .help = "shortcut and smooth the planner's path"},
              {.name = "clearance",
               .type = ParamType::Flag,
               .default_text = "true",
               .help = "push the path away from the obstacles"},
              {.name = "seed",
               .type = ParamType::Integer,
               .min = 0.0,
               .max = 4294967295.0,
               .default_value = 1.0,
               .help = "OMPL's random seed (one planner: the same path every run)"},
              {.name = "spacing",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "10 delta_pos",
               .help = "distance between two intermediate targets, at most"},
              {.name = "resolution",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "delta_pos / 4",
               .help = "motions are checked so that no point moves more than this unchecked"},
              {.name = "ahead",
               .type = ParamType::Integer,
               .min = 1.0,
               .max = 32.0,
               .default_value = 16.0,
               .help = "intermediate targets in the database at once; the next follow as they "
                       "are reached"},
              {.name = "margin",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .default_text = "the safety distance of the actor's repulsion agents",
               .help = "the plan keeps this clearance where it can (tried first, on a third of the "
                       "budget)"},
              {.name = "support",
               .type = ParamType::Names,
               .default_text = "the actor's support links",
               .example = "[left_foot, right_foot]",
               .help = "links that must stand on a static body at every state of the plan"},
              {.name = "support_tolerance",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_value = 0.01,
               .help = "how far above a static body a support link still stands"},
              {.name = "target",
               .type = ParamType::Name,
               .default_text = "the goal's",
               .help = "the target to plan to"},
              {.name = "radius",
               .type = ParamType::Number,
               .unit = "m",
               .min = 0.0,
               .min_open = true,
               .default_text = "the goal's tolerance",
               .help = "the path ends with the actor's position within this of the target "
                       "(a target with an orientation: at its pose)"},
          },
      .display = {.contact_lines = true, .line_color = 0x40e070},
      .make = make_guide,
      .on_request = true,
  };
}

// The scene as the guide plans in it: its actor's support links may touch the static bodies
// (the feet on the floor; PlanOptions::also_valid keeps them there).
SceneModel planning_model(const SceneModel& model, std::size_t actor,
                          const std::vector<std::string>& support_links) {
  SceneModel m = model;
  if (support_links.empty()) return m;
  std::vector<std::string> statics;
  for (const auto& b : m.bodies)
    if (b.actor.empty()) statics.push_back(b.name);
  for (auto& b : m.bodies)
    if (b.actor == m.actors[actor].name &&
        std::find(support_links.begin(), support_links.end(), b.link) != support_links.end())
      b.may_touch.insert(b.may_touch.end(), statics.begin(), statics.end());
  return m;
}

GuideAgent::GuideAgent(const SessionDescription& d, std::string id, std::size_t actor,
                       std::vector<std::size_t> dofs, GuideParams params)
    : model_(planning_model(d.model, actor, params.support_links)),
      id_(std::move(id)),
      actor_(actor),
      dofs_(std::move(dofs)),
      params_(std::move(params)),
      delta_pos_(d.delta_pos),
      delta_or_(d.delta_or) {
  if (params_.margin > 0.0) {
    auto clearance = std::make_shared<const ActorClearance>(model_, actor_);
    margin_check_ = [clearance, m = params_.margin](const Configuration& q) {
      return clearance->evaluate(q, m).distance >= m;
    };
  }
  std::ostringstream os;
  os << "ready (" << to_string(plan_space(model_.actors[actor_], dofs_)) << ")";
  status_ = os.str();
}

void GuideAgent::compute(const StateData& state, Contribution& out) {
  delta_pos_ = state.delta_pos;
  delta_or_ = state.delta_or;
  if (state.resets != resets_) {
    // Back to the start, intermediate targets cleared: the plan is void.
    resets_ = state.resets;
    targets_.clear();
    next_ = 0;
  }
  // A request is a change of help_requests (a guide that joins while one is pending answers
  // it too).
  const bool asked = answered_ ? state.help_requests != *answered_ : state.help_requests > 0;
  answered_ = state.help_requests;
  if (asked)
    plan(state, out);
  else
    place(state, out);
}

namespace {
std::string seconds_text(double s) {
  std::ostringstream os;
  os << s;
  return os.str();
}
}  // namespace

Eigen::Vector3d GuideAgent::root_position(const std::vector<double>& q) const {
  const Actor& a = model_.actors[actor_];
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t d = 0; d < a.root_dof_count(); ++d)
    if (const int f = root_field(a, d); f >= 0 && f < 3) p[f] = q[d];
  return p;
}

bool GuideAgent::at_goal(const std::vector<double>& q) const {
  const Actor& actor = model_.actors[actor_];
  const PlanGoal& g = params_.goal;
  if (g.state) {
    for (std::size_t j = 0; j < dofs_.size(); ++j) {
      const Dof& dof = actor.dofs[dofs_[j]];
      const double diff =
          dof.continuous ? wrap(q[dofs_[j]] - (*g.state)[j]) : q[dofs_[j]] - (*g.state)[j];
      if (std::abs(diff) > (is_position(dof) ? 2.0 * delta_pos_ : 2.0 * delta_or_)) return false;
    }
    return true;
  }
  double d2 = 0.0;
  for (const std::size_t k : dofs_) {
    const int f = root_field(actor, k);
    if (f >= 0 && f < 3) d2 += std::pow(q[k] - g.point[f], 2);
  }
  return std::sqrt(d2) <= g.radius;
}

void GuideAgent::plan(const StateData& state, Contribution& out) {
  const Actor& actor = model_.actors[actor_];
  PlanResult r;
  double failure = 0.0;
  if (at_goal(state.q[actor_])) {
    // Nothing to plan: what stalls is in DOFs it does not plan (a part there but turned).
    failure = 2.0;
    r.message = "its DOFs are at the target already: the stall is in others";
  } else {
    try {
      PlanOptions options = params_.options;
      std::string planners;
      for (const auto& n : options.planners.empty() ? default_planners() : options.planners)
        planners += (planners.empty() ? "" : ", ") + n;
      // The agent table shows the planning as it goes, once a second.
      double shown = 0.0;
      announce("planning (" + planners + ")");
      options.progress = [&](double seconds) {
        if (seconds < shown + 1.0) return;
        shown = seconds;
        std::ostringstream os;
        os << "planning (" << planners << "): " << static_cast<int>(seconds) << " s of "
           << options.time_budget << " s";
        announce(os.str());
      };
      // First with the margin the local agents keep from obstacles, on a third of the budget:
      // a way they can follow without repulsion holding the actor back; then, if there is
      // none, any collision-free way on the rest.
      const double budget = options.time_budget;
      if (margin_check_) {
        PlanOptions wide = options;
        wide.time_budget = budget / 3.0;
        const auto base = options.also_valid;
        const auto wide_enough = margin_check_;
        // An actor stalled against an obstacle is nearer than the margin where it stands: the
        // way may keep less within a few margins of its start, where it backs off.
        const Eigen::Vector3d from = root_position(state.q[actor_]);
        const double escape = std::max(4.0 * params_.margin, 10.0 * delta_pos_);
        const std::size_t actor = actor_;
        wide.also_valid = [this, base, wide_enough, from, escape, actor](const Configuration& q) {
          if (base && !base(q)) return false;
          return (root_position(q[actor]) - from).norm() <= escape || wide_enough(q);
        };
        r = plan_path(model_, actor_, dofs_, state.q, params_.goal, wide);
        options.time_budget = std::max(budget - r.seconds, 0.1 * budget);
      }
      if (!r.solved) {
        const double spent = r.seconds;
        r = plan_path(model_, actor_, dofs_, state.q, params_.goal, options);
        r.seconds += spent;
        if (!r.solved)
          r.message = "not reached within " + seconds_text(budget) + " s (planner" +
                      (planners.find(',') == std::string::npos ? " " : "s ") + planners + ")";
      }
      if (!r.solved) failure = 1.0;
    } catch (const PlanError& e) {
      r.solved = false;
      r.message = e.what();
      failure = 3.0;
    }
  }
  targets_.clear();
  next_ = 0;
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  if (r.solved) {
    targets_ = path_targets(actor, dofs_, state.q[actor_], r.path, params_.spacing, delta_pos_,
                            delta_or_, r.min_clearance, params_.orientations, id_);
    os << r.planner << ": a path in " << r.seconds << " s, " << targets_.size()
       << " intermediate targets, clearance " << r.min_clearance * 1000 << " mm (raw "
       << r.raw_min_clearance * 1000 << " mm)";
  } else {
    os << (r.message.empty() ? "no path" : r.message);
  }
  status_ = os.str();
  out.diagnostics.emplace_back(diagnostic_keys::guide_request,
                               static_cast<double>(state.help_requests));
  out.diagnostics.emplace_back(diagnostic_keys::guide_solved, r.solved ? 1.0 : 0.0);
  out.diagnostics.emplace_back(diagnostic_keys::guide_seconds, r.seconds);
  out.diagnostics.emplace_back(diagnostic_keys::guide_waypoints,
                               static_cast<double>(targets_.size()));
  out.diagnostics.emplace_back(diagnostic_keys::guide_clearance, r.solved ? r.min_clearance : 0.0);
  if (!r.solved) out.diagnostics.emplace_back(diagnostic_keys::guide_failure, failure);
  last_ = std::move(r);
  // Its own targets still in the database were dropped by the session when it asked.
  StateData without_mine = state;
  std::erase_if(without_mine.waypoints, [&](const Waypoint& w) {
    return w.actor == actor.name && w.label.rfind(id_ + " ", 0) == 0;
  });
  place(without_mine, out);
}

void GuideAgent::place(const StateData& state, Contribution& out) {
  if (next_ >= targets_.size()) return;
  const std::string& actor = model_.actors[actor_].name;
  const auto mine = static_cast<std::size_t>(std::count_if(
      state.waypoints.begin(), state.waypoints.end(),
      [&](const Waypoint& w) { return w.actor == actor && w.label.rfind(id_ + " ", 0) == 0; }));
  // Topped up when half of those ahead are reached: fewer, larger contributions.
  if (mine > params_.ahead / 2) return;
  // Targets the actor is within already are passed: the blackboard would arm one placed where
  // the actor stands only once the actor has left it, and the attraction, there already, would
  // not move.
  // (Its targets carry 0 for a position DOF the actor has not, as root_position does.)
  const Eigen::Vector3d at = root_position(state.q[actor_]);
  auto within = [&](const Waypoint& w) {
    return (Eigen::Vector3d(w.x, w.y, w.z) - at).norm() <= w.tolerance;
  };
  while (mine == 0 && next_ + 1 < targets_.size() && within(targets_[next_])) ++next_;
  const std::size_t room = Limits{}.max_waypoints > state.waypoints.size()
                               ? Limits{}.max_waypoints - state.waypoints.size()
                               : 0;
  const std::size_t n = std::min({params_.ahead - mine, room, targets_.size() - next_});
  for (std::size_t k = 0; k < n; ++k) out.waypoints.push_back(targets_[next_ + k]);
  next_ += n;
}

void GuideAgent::display(const StateData& state, std::vector<ContactSegment>& lines) const {
  (void)state;
  for (std::size_t i = 1; i < targets_.size(); ++i) {
    ContactSegment s;
    s.a = Eigen::Vector3d(targets_[i - 1].x, targets_[i - 1].y, targets_[i - 1].z);
    s.b = Eigen::Vector3d(targets_[i].x, targets_[i].y, targets_[i].z);
    lines.push_back(s);
  }
}

std::vector<Waypoint> path_targets(const Actor& actor, const std::vector<std::size_t>& dofs,
                                   const std::vector<double>& current_root,
                                   const std::vector<std::vector<double>>& path, double spacing,
                                   double delta_pos, double delta_or, double clearance,
                                   bool orientations, const std::string& label) {
  std::vector<std::vector<double>> states;  // resampled, the start left out
  for (std::size_t i = 1; i < path.size(); ++i) {
    const auto& a = path[i - 1];
    const auto& b = path[i];
    double pos2 = 0.0, rot = 0.0;
    for (std::size_t j = 0; j < dofs.size(); ++j) {
      const Dof& dof = actor.dofs[dofs[j]];
      const double diff = dof.continuous ? wrap(b[j] - a[j]) : b[j] - a[j];
      if (is_position(dof))
        pos2 += diff * diff;
      else
        rot = std::max(rot, std::abs(diff));
    }
    const auto n = static_cast<std::size_t>(
        std::max({1.0, std::ceil(std::sqrt(pos2) / spacing), std::ceil(rot / (4.0 * delta_or))}));
    for (std::size_t k = 1; k <= n; ++k) {
      const double s = static_cast<double>(k) / static_cast<double>(n);
      std::vector<double> q(dofs.size());
      for (std::size_t j = 0; j < dofs.size(); ++j) {
        const Dof& dof = actor.dofs[dofs[j]];
        const double diff = dof.continuous ? wrap(b[j] - a[j]) : b[j] - a[j];
        q[j] = a[j] + s * diff;
        if (dof.continuous) q[j] = wrap(q[j]);
      }
      states.push_back(std::move(q));
    }
  }
  // Two targets nearer than two steps are one (the later kept): the attraction stops within
  // half a step of a target, and one placed within reach of the last would never be left.
  std::vector<std::vector<double>> kept;
  auto position = [&](const std::vector<double>& q) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (std::size_t j = 0; j < dofs.size(); ++j)
      if (const int f = root_field(actor, dofs[j]); f >= 0 && f < 3) p[f] = q[j];
    return p;
  };
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::vector<double>& before = kept.empty() ? path.front() : kept.back();
    if ((position(states[i]) - position(before)).norm() < 2.0 * delta_pos && !kept.empty() &&
        !orientations) {
      kept.back() = states[i];
      continue;
    }
    kept.push_back(states[i]);
  }
  states = std::move(kept);
  std::vector<Waypoint> out;
  for (std::size_t i = 0; i < states.size(); ++i) {
    std::array<double, 6> root{};
    for (std::size_t d = 0; d < actor.root_dof_count() && d < current_root.size(); ++d)
      if (const int f = root_field(actor, d); f >= 0)
        root[static_cast<std::size_t>(f)] = current_root[d];
    for (std::size_t j = 0; j < dofs.size(); ++j)
      if (const int f = root_field(actor, dofs[j]); f >= 0)
        root[static_cast<std::size_t>(f)] = states[i][j];
    Waypoint w;
    w.actor = actor.name;
    w.x = root[0];
    w.y = root[1];
    w.z = root[2];
    w.label = label + " " + std::to_string(i + 1) + "/" + std::to_string(states.size());
    if (orientations) {
      w.orientation = std::array<double, 3>{root[3], root[4], root[5]};
      w.orientation_tolerance = std::max(kDefaultOrientationTolerance, 3.0 * delta_or);
    }
    out.push_back(std::move(w));
  }
  // The attraction turns to the next target once within the tolerance of one, cutting the
  // corner by up to that much: at most half the way to the next target, and no more than the
  // path's clearance, so that the way followed stays clear; at least two steps, which a
  // normalised step can always close.
  for (std::size_t i = 0; i < out.size(); ++i) {
    double gap = spacing;
    if (i + 1 < out.size()) {
      const Eigen::Vector3d a(out[i].x, out[i].y, out[i].z),
          b(out[i + 1].x, out[i + 1].y, out[i + 1].z);
      gap = (b - a).norm();
    }
    out[i].tolerance = std::max(std::min(0.5 * gap, clearance), 2.0 * delta_pos);
  }
  return out;
}

}  // namespace dmu
