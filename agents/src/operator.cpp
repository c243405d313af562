#include "dmu/agents/operator.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <ostream>

#include "dmu/agents/params.hpp"
#include "dmu/model/orientation.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"

namespace dmu {

const std::array<std::string, 6>& axis_names() {
  static const std::array<std::string, 6> names = {"tx", "ty", "tz", "rx", "ry", "rz"};
  return names;
}

std::vector<AxisBinding> default_bindings(const std::vector<std::string>& dofs) {
  // spacenavd (x right, y up, z toward the user) to the world (x right, y forward, z up) is a
  // proper rotation, so the rotation axes map as the translations do.
  struct Natural {
    const char* dof;
    int axis;
    double weight;
  };
  static constexpr Natural natural[] = {{"x", 0, 1.0},    {"y", 2, -1.0},     {"z", 1, 1.0},
                                        {"roll", 3, 1.0}, {"pitch", 5, -1.0}, {"yaw", 4, 1.0},
                                        {"theta", 4, 1.0}};
  std::vector<AxisBinding> out;
  for (const auto& n : natural)
    if (std::find(dofs.begin(), dofs.end(), n.dof) != dofs.end())
      out.push_back(AxisBinding{n.axis, n.dof, n.weight});
  return out;
}

std::vector<AxisBinding> parse_bindings(const std::string& text) {
  std::vector<AxisBinding> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto comma = std::min(text.find(',', pos), text.size());
    auto trim = [](std::string t) {
      const auto a = t.find_first_not_of(" \t");
      const auto b = t.find_last_not_of(" \t");
      return a == std::string::npos ? std::string() : t.substr(a, b - a + 1);
    };
    const std::string item = trim(text.substr(pos, comma - pos));
    pos = comma + 1;
    if (item.empty()) {
      if (comma == text.size()) break;
      throw std::invalid_argument("empty entry in the axis map '" + text + "'");
    }
    const auto colon = item.find(':');
    if (colon == std::string::npos || colon + 1 == item.size())
      throw std::invalid_argument("axis map entry '" + item + "' is not AXIS:DOF (e.g. -tz:y)");
    std::string axis = trim(item.substr(0, colon));
    AxisBinding b;
    b.dof = trim(item.substr(colon + 1));
    if (b.dof.empty() || axis.empty())
      throw std::invalid_argument("axis map entry '" + item + "' is not AXIS:DOF (e.g. -tz:y)");
    // An optional weight (a sign, or a number) before the axis name.
    std::size_t name_at = axis.size() >= 2 ? axis.size() - 2 : 0;
    std::string prefix = axis.substr(0, name_at);
    if (prefix.size() > 1 && prefix.front() == '+') prefix.erase(0, 1);  // from_chars takes no '+'

    axis = axis.substr(name_at);
    if (prefix == "-") {
      b.weight = -1.0;
    } else if (prefix == "+" || prefix.empty()) {
      b.weight = 1.0;
    } else {
      const auto r = std::from_chars(prefix.data(), prefix.data() + prefix.size(), b.weight);
      if (r.ec != std::errc{} || r.ptr != prefix.data() + prefix.size() ||
          !std::isfinite(b.weight) || std::abs(b.weight) > 1e3)
        throw std::invalid_argument("axis map entry '" + item + "': '" + prefix +
                                    "' is not a weight");
    }
    const auto& names = axis_names();
    const auto it = std::find(names.begin(), names.end(), axis);
    if (it == names.end())
      throw std::invalid_argument("axis map entry '" + item + "': unknown axis '" + axis +
                                  "' (tx ty tz rx ry rz)");
    b.axis = static_cast<int>(it - names.begin());
    out.push_back(b);
  }
  if (out.empty()) throw std::invalid_argument("the axis map is empty");
  return out;
}

void LiveInput::push(const InputEvent& e) {
  std::lock_guard lock(mutex_);
  // A device sends motions far faster than the agent takes them, and only the latest counts;
  // presses are kept (each may place a target), the oldest going first past a bound.
  if (e.kind == InputKind::Motion && !queue_.empty() && queue_.back().kind == InputKind::Motion)
    queue_.back() = e;
  else
    queue_.push_back(e);
  if (queue_.size() > kMaxQueued) queue_.pop_front();
}

void LiveInput::lost(const std::string& why) {
  std::lock_guard lock(mutex_);
  if (!queue_.empty() && queue_.back().kind == InputKind::Motion)
    queue_.back() = InputEvent{};  // zero motion: a lost device moves nothing
  else
    queue_.push_back(InputEvent{});
  status_ = why;
}

void LiveInput::set_status(const std::string& status) {
  std::lock_guard lock(mutex_);
  status_ = status;
}

void LiveInput::take(std::uint64_t, std::vector<InputEvent>& out) {
  std::lock_guard lock(mutex_);
  out.insert(out.end(), queue_.begin(), queue_.end());
  queue_.clear();
}

std::string LiveInput::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

ReplayInput::ReplayInput(std::vector<RecordedEvent> events, Clock clock)
    : events_(std::move(events)), clock_(clock) {}

void ReplayInput::take(std::uint64_t tick, std::vector<InputEvent>& out) {
  const auto now = std::chrono::steady_clock::now();
  if (!start_) start_ = now;
  const double elapsed = std::chrono::duration<double>(now - *start_).count();
  while (next_ < events_.size()) {
    const RecordedEvent& e = events_[next_];
    if (clock_ == Clock::Ticks ? e.tick > tick : e.time > elapsed) break;
    out.push_back(e.event);
    ++next_;
  }
}

OperatorAgent::OperatorAgent(const SessionDescription& d, std::size_t agent, OperatorParams p,
                             InputSource& source, std::ostream* record)
    : actor_(d.model.actors.at(p.actor)),
      actor_name_(actor_.name),
      p_(std::move(p)),
      source_(source),
      record_(record) {
  const AgentSpec& spec = d.agents.at(agent);
  for (const auto& b : p_.mapping.axes) {
    if (b.axis < 0 || b.axis > 5)
      throw AgentConfigError("agent '" + spec.id + "': axis " + std::to_string(b.axis) +
                             " out of 0..5");
    if (std::find(spec.dofs.begin(), spec.dofs.end(), b.dof) == spec.dofs.end()) {
      std::string may;
      for (const auto& name : spec.dofs) may += " " + name;
      throw AgentConfigError("agent '" + spec.id + "': the axis map drives '" + b.dof +
                             "', which the scenario does not let it drive (it may drive:" + may +
                             ")");
    }
    dof_of_binding_.push_back(actor_.dof_index(b.dof));
  }
}

void OperatorAgent::compute(const StateData& state, Contribution& out) {
  events_.clear();
  source_.take(state.tick, events_);
  const auto now = std::chrono::steady_clock::now();
  if (!record_start_) record_start_ = now;
  if (state.resets != resets_) {  // a reset session starts the operator's list over
    resets_ = state.resets;
    next_target_ = 0;
  }
  const auto& q = state.q.at(p_.actor);
  for (const auto& e : events_) {
    if (record_) {
      const double t = std::chrono::duration<double>(now - *record_start_).count();
      write_recorded_event(*record_, RecordedEvent{state.tick, t, e});
    }
    if (e.kind == InputKind::Motion) {
      axes_ = e.axes;
      continue;
    }
    if (e.kind != InputKind::Press) continue;
    if (p_.mapping.place_button && e.button == *p_.mapping.place_button) {
      Waypoint w;
      if (const auto d = actor_.dof_index("x")) w.x = q[*d];
      if (const auto d = actor_.dof_index("y")) w.y = q[*d];
      if (const auto d = actor_.dof_index("z")) w.z = q[*d];
      w.tolerance = p_.tolerance;
      w.orientation_tolerance = p_.orientation_tolerance;
      if (p_.place_orientation) w.orientation = actor_rpy(actor_, q);
      w.label = out.agent_id + " (here)";
      out.waypoints.push_back(w);
    } else if (p_.mapping.next_button && e.button == *p_.mapping.next_button &&
               next_target_ < p_.targets.size()) {
      const std::size_t k = next_target_++;
      const auto& [name, position] = p_.targets[k];
      Waypoint w;
      w.x = position[0];
      w.y = position[1];
      w.z = position[2];
      w.tolerance = p_.tolerance;
      if (k < p_.target_orientations.size()) w.orientation = p_.target_orientations[k];
      w.orientation_tolerance = p_.orientation_tolerance;
      w.label = out.agent_id + " (" + name + ")";
      out.waypoints.push_back(w);
    }
  }
  if (record_ && !events_.empty()) record_->flush();  // a killed bridge keeps its recording
  // Per group (translation, rotation) the strongest deflection beyond the dead zone: the
  // blackboard normalises each group to a full step, so a SpaceMouse's crosstalk (a little
  // twist while pushing) would turn the actor at full speed unless the weak group is dropped.
  std::array<double, 2> strongest{};
  auto rotational = [&](const std::string& dof) {
    const auto d = actor_.dof_index(dof);
    return d && actor_.dofs[*d].kind == DofKind::Rotational;
  };
  for (std::size_t k = 0; k < p_.mapping.axes.size(); ++k) {
    const AxisBinding& b = p_.mapping.axes[k];
    // Clamped like a recording's values: no device can make the sums overflow.
    const double v =
        std::clamp(axes_[static_cast<std::size_t>(b.axis)], -kMaxAxisValue, kMaxAxisValue) *
        p_.mapping.sensitivity;
    if (std::abs(v) <= p_.mapping.dead_zone || !dof_of_binding_[k]) continue;
    const double beyond = v - std::copysign(p_.mapping.dead_zone, v);
    auto& group = strongest[rotational(b.dof) ? 1 : 0];
    group = std::max(group, std::abs(beyond));
    auto it = std::find_if(out.deltas.begin(), out.deltas.end(),
                           [&](const auto& d) { return d.first == b.dof; });
    if (it == out.deltas.end())
      out.deltas.emplace_back(b.dof, b.weight * beyond);
    else
      it->second += b.weight * beyond;
  }
  const double ratio = p_.mapping.crosstalk;
  const bool drop_translation = strongest[0] < ratio * strongest[1];
  const bool drop_rotation = strongest[1] < ratio * strongest[0];
  std::erase_if(out.deltas, [&](const auto& d) {
    return d.second == 0.0 || (rotational(d.first) ? drop_rotation : drop_translation);
  });
  double sum = 0.0;
  for (double a : axes_) {
    const double c = std::clamp(a, -kMaxAxisValue, kMaxAxisValue);
    sum += c * c;
  }
  out.diagnostics.emplace_back(diagnostic_keys::deflection, std::sqrt(sum));
}

std::string OperatorAgent::status_message() const {
  return source_.status();
}

OperatorParams operator_params(const SessionDescription& d, std::size_t agent) {
  using namespace agent_params;
  const AgentSpec& spec = d.agents.at(agent);
  const YAML::Node params = checked_params(spec);
  OperatorParams p;
  p.actor = actor_index(d, spec);
  if (params["map"]) {
    try {
      p.mapping.axes = parse_bindings(params["map"].as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw AgentConfigError("agent '" + spec.id + "': " + e.what());
    }
  } else {
    p.mapping.axes = default_bindings(spec.dofs);
    if (p.mapping.axes.empty())
      throw AgentConfigError("agent '" + spec.id +
                             "' (operator): none of its DOFs (x y z roll pitch yaw theta) has a "
                             "natural device axis; give params.map");
  }
  p.mapping.dead_zone = optional_number(spec, params, "dead_zone").value_or(p.mapping.dead_zone);
  p.mapping.sensitivity =
      optional_number(spec, params, "sensitivity").value_or(p.mapping.sensitivity);
  p.mapping.crosstalk = optional_number(spec, params, "crosstalk").value_or(p.mapping.crosstalk);
  auto button = [&](const char* key, std::optional<int>& out) {
    if (!params[key]) return;
    const double v = param_number(spec, params[key], key);
    if (v < 0) {
      out.reset();  // -1: no such button
      return;
    }
    if (v != std::floor(v) || v > 63)
      throw AgentConfigError("agent '" + spec.id + "': " + key + " must be a button number 0..63");
    out = static_cast<int>(v);
  };
  button("place_button", p.mapping.place_button);
  button("next_button", p.mapping.next_button);
  for (const Target* t : target_list(d, spec, params, "targets")) {
    p.targets.emplace_back(t->name, std::array<double, 3>{t->x, t->y, t->z});
    p.target_orientations.push_back(t->orientation);
  }
  p.tolerance =
      optional_number(spec, params, "tolerance").value_or(d.goal ? d.goal->tolerance : 0.05);
  p.orientation_tolerance = d.goal ? d.goal->orientation_tolerance : kDefaultOrientationTolerance;
  if (params["orientation_tolerance"]) {
    p.orientation_tolerance =
        param_number(spec, params["orientation_tolerance"], "orientation_tolerance") *
        std::numbers::pi / 180;
    if (!valid_orientation_tolerance(p.orientation_tolerance))
      throw AgentConfigError("agent '" + spec.id +
                             "': orientation_tolerance must be > 0 and at most 180 (degrees)");
  }
  if (params["place_orientation"]) {
    try {
      p.place_orientation = params["place_orientation"].as<bool>();
    } catch (const YAML::Exception&) {
      throw AgentConfigError("agent '" + spec.id + "': place_orientation must be true or false");
    }
  }
  return p;
}

}  // namespace dmu
