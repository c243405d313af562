#include "dmu/blackboard/blackboard.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "dmu/model/orientation.hpp"

namespace dmu {

std::string_view to_string(Refusal r) {
  switch (r) {
    case Refusal::NonFinite:
      return "non-finite value";
    case Refusal::UnknownAgent:
      return "unknown agent";
    case Refusal::WrongSession:
      return "wrong session";
    case Refusal::WrongActor:
      return "actor not the agent's";
    case Refusal::UnknownDof:
      return "unknown DOF";
    case Refusal::DuplicateDof:
      return "duplicate DOF";
    case Refusal::ForbiddenDof:
      return "DOF the agent may not drive";
    case Refusal::StaleTick:
      return "stale tick";
    case Refusal::FutureTick:
      return "future tick";
    case Refusal::Oversize:
      return "oversize sequence";
    case Refusal::Paused:
      return "paused agent";
    case Refusal::NotDue:
      return "agent not due at this tick";
    case Refusal::Duplicate:
      return "second contribution for the tick";
    case Refusal::AgentLost:
      return "agent not alive";
    case Refusal::WrongOrigin:
      return "sent by another process than the agent's";
    case Refusal::BadWeight:
      return "weight out of range";
  }
  return "?";
}

namespace {

bool finite_positive(double v) {
  return std::isfinite(v) && v > 0.0;
}

// Scales the entries of `v` selected by `pick` to Euclidean length `length`.
template <class Pick>
void scale_part(std::vector<double>& v, Pick pick, double length) {
  double max_abs = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (pick(i)) max_abs = std::max(max_abs, std::abs(v[i]));
  if (max_abs == 0.0) return;
  // Divide by the largest entry first so that squaring can neither overflow nor underflow.
  double sum = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (pick(i)) {
      v[i] /= max_abs;
      sum += v[i] * v[i];
    }
  const double factor = length / std::sqrt(sum);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (pick(i)) v[i] *= factor;
}

}  // namespace

void normalise(const Actor& actor, std::vector<double>& delta, double delta_pos, double delta_or) {
  assert(delta.size() == actor.dofs.size());
  scale_part(
      delta, [&](std::size_t i) { return actor.dofs[i].kind == DofKind::Translational; },
      delta_pos);
  scale_part(
      delta, [&](std::size_t i) { return actor.dofs[i].kind == DofKind::Rotational; }, delta_or);
}

Blackboard::Blackboard(SceneModel model, Configuration start, std::vector<AgentSpec> agents,
                       BlackboardParams params)
    : model_(std::move(model)),
      q_(std::move(start)),
      agents_(std::move(agents)),
      params_(std::move(params)) {
  if (!finite_positive(params_.delta_pos) || !finite_positive(params_.delta_or))
    throw std::invalid_argument("delta_pos and delta_or must be finite and > 0");
  if (q_.size() != model_.actors.size())
    throw std::invalid_argument("start configuration has " + std::to_string(q_.size()) +
                                " actors, the model " + std::to_string(model_.actors.size()));
  for (std::size_t a = 0; a < model_.actors.size(); ++a) {
    const Actor& actor = model_.actors[a];
    if (q_[a].size() != actor.dofs.size())
      throw std::invalid_argument("start configuration of actor '" + actor.name + "' has " +
                                  std::to_string(q_[a].size()) + " values for " +
                                  std::to_string(actor.dofs.size()) + " DOFs");
    for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
      const Dof& dof = actor.dofs[d];
      const double v = q_[a][d];
      if (!std::isfinite(v))
        throw std::invalid_argument("start value of " + actor.name + "." + dof.name +
                                    " is not finite");
      if (dof.continuous) {
        q_[a][d] = wrap_angle(v);
      } else if (v < dof.lower || v > dof.upper) {
        throw std::invalid_argument("start value " + std::to_string(v) + " of " + actor.name + "." +
                                    dof.name + " is outside its limits [" +
                                    std::to_string(dof.lower) + ", " + std::to_string(dof.upper) +
                                    "]");
      }
    }
  }
  std::sort(agents_.begin(), agents_.end(),
            [](const AgentSpec& a, const AgentSpec& b) { return a.id < b.id; });
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    const AgentSpec& spec = agents_[i];
    if (spec.id.empty()) throw std::invalid_argument("an agent has an empty id");
    if (i > 0 && agents_[i - 1].id == spec.id)
      throw std::invalid_argument("two agents have the id '" + spec.id + "'");
    if (spec.rate == 0)
      throw std::invalid_argument("agent '" + spec.id + "' has rate 0 (must be >= 1)");
    const auto ai = model_.actor_index(spec.actor);
    if (!ai)
      throw std::invalid_argument("agent '" + spec.id + "' drives unknown actor '" + spec.actor +
                                  "'");
    const Actor& actor = model_.actors[*ai];
    std::vector<bool> may(actor.dofs.size(), false);
    for (const auto& dof : spec.dofs) {
      const auto di = actor.dof_index(dof);
      if (!di)
        throw std::invalid_argument("agent '" + spec.id + "' may drive '" + dof +
                                    "', which actor '" + actor.name + "' does not have");
      may[*di] = true;
    }
    agent_actor_.push_back(*ai);
    agent_may_drive_.push_back(std::move(may));
  }
  alive_.assign(agents_.size(), false);
  origin_.resize(agents_.size());
  pending_.resize(agents_.size());
  pending_waypoints_.resize(agents_.size());
  pending_dropped_.resize(agents_.size());
  answered_.assign(agents_.size(), false);
  for (std::size_t i = 0; i < agents_.size(); ++i)
    pending_[i].delta.assign(model_.actors[agent_actor_[i]].dofs.size(), 0.0);
}

std::optional<std::size_t> Blackboard::agent_index(std::string_view id) const {
  const auto it = std::lower_bound(agents_.begin(), agents_.end(), id,
                                   [](const AgentSpec& a, std::string_view v) { return a.id < v; });
  if (it == agents_.end() || it->id != id) return std::nullopt;
  return static_cast<std::size_t>(it - agents_.begin());
}

bool Blackboard::due(std::size_t agent, std::uint64_t tick) const {
  const AgentSpec& spec = agents_[agent];
  return alive_[agent] && !spec.paused && tick % spec.rate == 0;
}

std::vector<std::size_t> Blackboard::due_agents() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < agents_.size(); ++i)
    if (due(i, tick_)) out.push_back(i);
  return out;
}

SubmitResult Blackboard::refuse(Refusal r, std::string detail) {
  ++refusals_[static_cast<std::size_t>(r)];
  return SubmitResult{r, std::move(detail)};
}

SubmitResult Blackboard::submit(const Contribution& c) {
  const Limits& lim = params_.limits;
  if (c.agent_id.size() > lim.max_name_length || c.actor.size() > lim.max_name_length ||
      c.session_id.size() > lim.max_name_length)
    return refuse(Refusal::Oversize,
                  "a name is longer than " + std::to_string(lim.max_name_length) + " characters");
  const auto ai = agent_index(c.agent_id);
  if (!ai) return refuse(Refusal::UnknownAgent, "agent '" + c.agent_id + "' is not registered");
  const std::size_t agent = *ai;
  const AgentSpec& spec = agents_[agent];
  if (c.session_id != params_.session_id)
    return refuse(Refusal::WrongSession, "session '" + c.session_id + "'");
  if (c.deltas.size() > lim.max_deltas || c.diagnostics.size() > lim.max_diagnostics)
    return refuse(Refusal::Oversize, std::to_string(c.deltas.size()) + " deltas, " +
                                         std::to_string(c.diagnostics.size()) + " diagnostics");
  for (const auto& [name, value] : c.deltas) {
    if (name.size() > lim.max_name_length)
      return refuse(Refusal::Oversize, "a DOF name is too long");
    if (!std::isfinite(value)) return refuse(Refusal::NonFinite, "delta of '" + name + "'");
  }
  for (const auto& [name, value] : c.diagnostics) {
    if (name.size() > lim.max_name_length)
      return refuse(Refusal::Oversize, "a diagnostic name is too long");
    if (!std::isfinite(value)) return refuse(Refusal::NonFinite, "diagnostic '" + name + "'");
  }
  if (!std::isfinite(c.weight)) return refuse(Refusal::NonFinite, "weight");
  if (!(c.weight > 0.0) || c.weight > lim.max_weight)
    return refuse(Refusal::BadWeight, "weight " + std::to_string(c.weight) + " not in (0, " +
                                          std::to_string(lim.max_weight) + "]");
  if (c.waypoints.size() > lim.max_waypoints)
    return refuse(Refusal::Oversize, std::to_string(c.waypoints.size()) + " waypoints");
  for (const auto& w : c.waypoints) {
    if (w.label.size() > lim.max_name_length)
      return refuse(Refusal::Oversize, "a waypoint label is too long");
    bool finite = std::isfinite(w.x) && std::isfinite(w.y) && std::isfinite(w.z) &&
                  std::isfinite(w.tolerance) && std::isfinite(w.orientation_tolerance);
    if (w.orientation)
      for (double v : *w.orientation) finite = finite && std::isfinite(v);
    if (!finite) return refuse(Refusal::NonFinite, "waypoint '" + w.label + "'");
  }
  if (c.tick < tick_)
    return refuse(Refusal::StaleTick,
                  "tick " + std::to_string(c.tick) + " < current " + std::to_string(tick_));
  if (c.tick > tick_)
    return refuse(Refusal::FutureTick,
                  "tick " + std::to_string(c.tick) + " > current " + std::to_string(tick_));
  if (!alive_[agent]) return refuse(Refusal::AgentLost, "agent '" + spec.id + "'");
  if (!c.origin.empty() && !origin_[agent].empty() && c.origin != origin_[agent])
    return refuse(Refusal::WrongOrigin, "agent '" + spec.id + "' from a previous process");
  if (spec.paused) return refuse(Refusal::Paused, "agent '" + spec.id + "'");
  if (!due(agent, tick_)) return refuse(Refusal::NotDue, "rate " + std::to_string(spec.rate));
  if (answered_[agent]) return refuse(Refusal::Duplicate, "tick " + std::to_string(c.tick));

  const std::size_t actor_index = agent_actor_[agent];
  const Actor& actor = model_.actors[actor_index];
  if (c.actor != actor.name)
    return refuse(Refusal::WrongActor, "'" + c.actor + "' instead of '" + actor.name + "'");
  seen_.assign(actor.dofs.size(), false);
  index_.clear();
  for (const auto& [name, value] : c.deltas) {
    const auto di = actor.dof_index(name);
    if (!di) return refuse(Refusal::UnknownDof, "'" + name + "' of actor '" + actor.name + "'");
    if (seen_[*di]) return refuse(Refusal::DuplicateDof, "'" + name + "'");
    if (!agent_may_drive_[agent][*di])
      return refuse(Refusal::ForbiddenDof, "'" + name + "' for agent '" + spec.id + "'");
    seen_[*di] = true;
    index_.push_back(*di);
  }
  // Written only once every delta has passed, so a refusal leaves the pending answer alone.
  std::vector<double>& delta = pending_[agent].delta;
  std::fill(delta.begin(), delta.end(), 0.0);
  for (std::size_t k = 0; k < index_.size(); ++k) delta[index_[k]] = c.deltas[k].second;
  normalise(actor, delta, params_.delta_pos, params_.delta_or);
  if (c.weight != 1.0)
    for (double& v : delta) v *= c.weight;
  // A placement the database cannot take is dropped with its reason, the motion still applies:
  // refusing the whole contribution would cost the operator the tick's motion too.
  pending_waypoints_[agent].clear();
  pending_dropped_[agent].clear();
  for (const auto& w : c.waypoints) {
    std::string why;
    if (!actor.dof_index("x") || !actor.dof_index("y"))
      why = "actor '" + actor.name + "' has no x and y";
    else if (!finite_positive(w.tolerance))
      why = "its tolerance must be > 0";
    if (why.empty()) {
      pending_waypoints_[agent].push_back(w);
      pending_waypoints_[agent].back().actor = actor.name;
    } else {
      pending_dropped_[agent].push_back(why);
    }
  }
  answered_[agent] = true;
  ++accepted_;
  return {};
}

void Blackboard::clamp(std::size_t actor, std::vector<double>& q, bool* clamped) const {
  const auto& dofs = model_.actors[actor].dofs;
  for (std::size_t d = 0; d < dofs.size(); ++d) {
    if (dofs[d].continuous) {
      q[d] = wrap_angle(q[d]);
    } else if (q[d] < dofs[d].lower || q[d] > dofs[d].upper) {
      q[d] = std::clamp(q[d], dofs[d].lower, dofs[d].upper);
      if (clamped) *clamped = true;
    }
  }
}

StepReport Blackboard::step() {
  StepReport report;
  report.tick = tick_;
  held_before_.resize(params_.aspect_guards.size());
  for (std::size_t g = 0; g < params_.aspect_guards.size(); ++g)
    held_before_[g] = q_[params_.aspect_guards[g].actor];
  // Sum in agent-id order (agents_ is sorted), never in arrival order: floating-point
  // addition is not associative, and lockstep runs must be bit-identical.
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    if (!answered_[i]) continue;
    auto& q = q_[agent_actor_[i]];
    const auto& delta = pending_[i].delta;
    bool moves = false;
    for (std::size_t d = 0; d < q.size(); ++d) {
      q[d] += delta[d];
      moves = moves || delta[d] != 0.0;
    }
    if (moves || !pending_waypoints_[i].empty() || !pending_dropped_[i].empty())
      report.contributors.push_back(i);
    answered_[i] = false;
  }
  for (std::size_t a = 0; a < q_.size(); ++a) clamp(a, q_[a], &report.clamped);
  for (std::size_t g = 0; g < params_.aspect_guards.size(); ++g) {
    const AspectGuard& guard = params_.aspect_guards[g];
    const Actor& actor = model_.actors[guard.actor];
    auto& q = q_[guard.actor];
    const auto& before = held_before_[g];
    bool moved = false;
    for (auto d : guard.dofs) moved = moved || q[d] != before[d];
    if (!moved) continue;
    const int was = chain_aspect(actor, before, guard.dofs, guard.chain);
    if (was == 0) continue;  // already singular (a start there): nothing to keep
    if (chain_aspect(actor, q, guard.dofs, guard.chain) != was) {
      for (auto d : guard.dofs) q[d] = before[d];
      report.aspect_held.push_back(g);
    }
  }
  // An actor's active waypoint is reached by the tick's update; only then come the waypoints
  // the tick's contributions place (a waypoint placed "here" is not reached on the spot).
  for (std::size_t a = 0; a < model_.actors.size(); ++a) {
    const auto it = std::find_if(waypoints_.begin(), waypoints_.end(), [&](const Waypoint& w) {
      return w.actor == model_.actors[a].name;
    });
    if (it == waypoints_.end()) continue;
    if (!waypoint_within(*it)) {
      it->armed = true;
    } else if (it->armed) {
      report.waypoints_reached.push_back(*it);
      waypoints_.erase(it);
    }
  }
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    for (const auto& why : pending_dropped_[i])
      report.waypoints_dropped.emplace_back(agents_[i].id, why);
    for (auto& w : pending_waypoints_[i]) {
      try {
        add_waypoint(w);
        report.waypoints_added.push_back(waypoints_.back());
      } catch (const std::invalid_argument& e) {
        report.waypoints_dropped.emplace_back(agents_[i].id, e.what());  // e.g. a full list
      }
    }
    pending_waypoints_[i].clear();
    pending_dropped_[i].clear();
  }
  ++tick_;
  return report;
}

double Blackboard::waypoint_distance(const Waypoint& w) const {
  const auto a = model_.actor_index(w.actor);
  assert(a);
  const Actor& actor = model_.actors[*a];
  const auto& q = q_[*a];
  double sum = 0.0;
  if (const auto d = actor.dof_index("x")) sum += (q[*d] - w.x) * (q[*d] - w.x);
  if (const auto d = actor.dof_index("y")) sum += (q[*d] - w.y) * (q[*d] - w.y);
  if (const auto d = actor.dof_index("z")) sum += (q[*d] - w.z) * (q[*d] - w.z);
  return std::sqrt(sum);
}

double Blackboard::waypoint_orientation_error(const Waypoint& w) const {
  if (!w.orientation) return 0.0;
  const auto a = model_.actor_index(w.actor);
  assert(a);
  return orientation_error(model_.actors[*a], q_[*a], *w.orientation);
}

bool Blackboard::waypoint_within(const Waypoint& w) const {
  return waypoint_distance(w) <= w.tolerance &&
         waypoint_orientation_error(w) <= w.orientation_tolerance;
}

void Blackboard::add_waypoint(Waypoint w) {
  const auto a = model_.actor_index(w.actor);
  if (!a) throw std::invalid_argument("unknown actor '" + w.actor + "'");
  const Actor& actor = model_.actors[*a];
  if (!actor.dof_index("x") || !actor.dof_index("y"))
    throw std::invalid_argument("actor '" + w.actor + "' has no x and y DOFs to send anywhere");
  if (!std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.z))
    throw std::invalid_argument("the waypoint's position must be finite");
  if (!finite_positive(w.tolerance))
    throw std::invalid_argument("the waypoint's tolerance must be finite and > 0");
  if (w.orientation) {
    if (!valid_orientation(*w.orientation))
      throw std::invalid_argument(
          "the waypoint's roll, pitch and yaw must be finite and within one turn (2 pi)");
    if (const std::string why = orientation_unreachable(actor, *w.orientation); !why.empty())
      throw std::invalid_argument("the waypoint's orientation cannot be reached: " + why);
  }
  if (!valid_orientation_tolerance(w.orientation_tolerance))
    throw std::invalid_argument(
        "the waypoint's orientation tolerance must be finite, > 0 and at most 180 degrees");
  if (waypoints_.size() >= params_.limits.max_waypoints)
    throw std::invalid_argument("there are already " + std::to_string(waypoints_.size()) +
                                " intermediate targets, the most the blackboard keeps");
  w.armed = !waypoint_within(w);
  waypoints_.push_back(std::move(w));
}

std::size_t Blackboard::remove_waypoints(std::string_view actor, std::optional<std::size_t> index) {
  std::size_t k = 0;
  std::size_t removed = 0;
  for (auto it = waypoints_.begin(); it != waypoints_.end();) {
    if (!actor.empty() && it->actor != actor) {
      ++it;
      continue;
    }
    if (!index || k++ == *index) {
      it = waypoints_.erase(it);
      ++removed;
    } else {
      ++it;
    }
  }
  return removed;
}

bool Blackboard::set_paused(std::string_view agent, bool paused) {
  const auto i = agent_index(agent);
  if (!i) return false;
  agents_[*i].paused = paused;
  if (paused) {
    answered_[*i] = false;
    pending_waypoints_[*i].clear();
    pending_dropped_[*i].clear();
  }
  return true;
}

bool Blackboard::set_rate(std::string_view agent, std::uint32_t rate) {
  if (rate == 0) throw std::invalid_argument("rate must be >= 1");
  const auto i = agent_index(agent);
  if (!i) return false;
  agents_[*i].rate = rate;
  return true;
}

void Blackboard::set_deltas(double delta_pos, double delta_or) {
  if (!finite_positive(delta_pos) || !finite_positive(delta_or))
    throw std::invalid_argument("delta_pos and delta_or must be finite and > 0");
  params_.delta_pos = delta_pos;
  params_.delta_or = delta_or;
}

void Blackboard::set_alive(std::size_t agent, bool alive) {
  assert(agent < agents_.size());
  alive_[agent] = alive;
  if (!alive) {
    answered_[agent] = false;
    pending_waypoints_[agent].clear();
    pending_dropped_[agent].clear();
  }
}

void Blackboard::set_origin(std::size_t agent, std::string origin) {
  assert(agent < agents_.size());
  origin_[agent] = std::move(origin);
}

void Blackboard::restore(std::uint64_t tick, Configuration q, std::vector<Waypoint> waypoints) {
  set_configuration(std::move(q));
  for (const auto& w : waypoints)
    if (!model_.actor_index(w.actor))
      throw std::invalid_argument("intermediate target of unknown actor '" + w.actor + "'");
  if (waypoints.size() > params_.limits.max_waypoints)
    throw std::invalid_argument("more intermediate targets than the database holds");
  waypoints_ = std::move(waypoints);
  tick_ = tick;
  std::fill(answered_.begin(), answered_.end(), false);
  for (auto& p : pending_waypoints_) p.clear();
  for (auto& p : pending_dropped_) p.clear();
}

void Blackboard::set_configuration(Configuration q) {
  if (q.size() != q_.size()) throw std::invalid_argument("configuration has the wrong shape");
  for (std::size_t a = 0; a < q.size(); ++a) {
    if (q[a].size() != q_[a].size())
      throw std::invalid_argument("configuration has the wrong shape");
    for (double v : q[a])
      if (!std::isfinite(v)) throw std::invalid_argument("configuration value is not finite");
    clamp(a, q[a], nullptr);
  }
  q_ = std::move(q);
}

}  // namespace dmu
