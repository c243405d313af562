#include "dmu/viewer/viewer_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>

#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/registry.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/kinematics.hpp"

namespace dmu::viewer {

namespace {

bool finite3(const std::array<double, 3>& p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

json position(double x, double y, double z) {
  return json::array({x, y, z});
}

// Column-major, as three.js's Matrix4.fromArray reads it. Floats: a browser draws in single
// precision anyway, and the messages are half as long.
json matrix(const Eigen::Isometry3d& pose) {
  json m = json::array();
  const Eigen::Matrix4d a = pose.matrix();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m.push_back(static_cast<float>(a(r, c)));
  return m;
}

json orientation_json(const std::optional<std::array<double, 3>>& rpy) {
  if (!rpy) return nullptr;
  return json::array({(*rpy)[0], (*rpy)[1], (*rpy)[2]});
}

json waypoints_json(const std::vector<Waypoint>& waypoints) {
  json out = json::array();
  for (const auto& w : waypoints)
    out.push_back({{"actor", w.actor},
                   {"position", position(w.x, w.y, w.z)},
                   {"tolerance", w.tolerance},
                   {"orientation", orientation_json(w.orientation)},
                   {"orientation_tolerance", w.orientation_tolerance},
                   {"label", w.label},
                   {"armed", w.armed}});
  return out;
}

std::optional<double> diagnostic(const AgentDisplayData& d, std::string_view name) {
  for (const auto& [n, v] : d.diagnostics)
    if (n == name) return v;
  return std::nullopt;
}

constexpr auto kDisplayMaxAge = std::chrono::milliseconds(1500);

// "#rrggbb", as the page's colours are written.
std::string color_text(std::uint32_t rgb) {
  char text[8];
  std::snprintf(text, sizeof text, "#%06x", static_cast<unsigned>(rgb & 0xffffffu));
  return text;
}

}  // namespace

std::string_view phase_name(SessionPhase phase) {
  switch (phase) {
    case SessionPhase::WaitingForAgents:
      return "waiting_for_agents";
    case SessionPhase::WaitingForStart:
      return "waiting_for_start";
    case SessionPhase::Running:
      return "running";
    case SessionPhase::Stopped:
      return "stopped";
  }
  return "unknown";
}

void ViewerModel::set_description(SessionDescription description) {
  description_ = std::move(description);
  const SessionDescription& d = *description_;
  state_.reset();
  displays_.clear();
  body_frame_.assign(d.model.bodies.size(), 0);
  for (std::size_t b = 0; b < d.model.bodies.size(); ++b) {
    const Body& body = d.model.bodies[b];
    if (body.actor.empty() || body.link.empty()) continue;
    const auto a = d.model.actor_index(body.actor);
    if (!a || !d.model.actors[*a].kinematics) continue;
    if (const auto link = d.model.actors[*a].kinematics->link_index(body.link))
      body_frame_[b] = *link;
  }
  cones_.clear();
  comfort_.clear();
  kinds_.clear();
  std::optional<StateData> early = std::move(early_state_);
  early_state_.reset();
  for (std::size_t i = 0; i < d.agents.size(); ++i) {
    const AgentKind* kind = find_agent_kind(d.agents[i].kind);
    kinds_.push_back(kind);
    if (!kind) continue;
    try {
      if (kind->display.view_cone) {
        const ConeView c = kind->display.view_cone(d, i);
        cones_.push_back(Cone{d.agents[i].id,
                              c.actor,
                              c.eye_link,
                              {c.target.x(), c.target.y(), c.target.z()},
                              c.radius,
                              kind->display.cone_radius});
      }
      if (kind->display.comfort)
        for (const ComfortView& c : kind->display.comfort(d, i))
          comfort_.push_back(Comfort{c.actor, c.dof, c.lower, c.upper});
    } catch (const AgentConfigError&) {
      // The agent itself reports its bad parameters; the view just goes without its cone.
    }
  }
  if (early && early->session_id == d.session_id) set_state(std::move(*early));
}

bool ViewerModel::set_state(StateData state) {
  if (!description_ || state.session_id != description_->session_id) {
    // A late viewer may get the state before the description's geometry is complete: kept for
    // it (a held session publishes its one state once).
    early_state_ = std::move(state);
    return false;
  }
  const auto& actors = description_->model.actors;
  if (state.q.size() != actors.size()) return false;
  for (std::size_t a = 0; a < actors.size(); ++a)
    if (state.q[a].size() != actors[a].dofs.size()) return false;
  state_ = std::move(state);
  return true;
}

bool ViewerModel::add_display(AgentDisplayData display, Clock::time_point received) {
  if (!description_ || display.session_id != description_->session_id) return false;
  const auto& agents = description_->agents;
  if (std::none_of(agents.begin(), agents.end(),
                   [&](const AgentSpec& a) { return a.id == display.agent_id; }))
    return false;
  std::erase_if(display.diagnostics, [](const auto& d) { return !std::isfinite(d.second); });
  std::erase_if(display.lines,
                [](const DisplaySegment& s) { return !finite3(s.a) || !finite3(s.b); });
  if (display.lines.size() > kMaxDisplaySegments) display.lines.resize(kMaxDisplaySegments);
  const auto bodies = static_cast<std::int32_t>(description_->model.bodies.size());
  for (auto& s : display.lines) {
    if (s.body_a < 0 || s.body_a >= bodies) s.body_a = -1;
    if (s.body_b < 0 || s.body_b >= bodies) s.body_b = -1;
  }
  auto same = std::find_if(displays_.begin(), displays_.end(),
                           [&](const Shown& d) { return d.display.agent_id == display.agent_id; });
  if (same != displays_.end())
    *same = Shown{std::move(display), received};
  else
    displays_.push_back(Shown{std::move(display), received});
  return true;
}

json ViewerModel::scene_message() const {
  if (!description_) return json{{"type", "scene"}, {"session_id", nullptr}};
  const SessionDescription& d = *description_;
  json actors = json::array();
  for (const auto& a : d.model.actors) {
    json dofs = json::array();
    for (const auto& dof : a.dofs)
      dofs.push_back({{"name", dof.name},
                      {"rotational", dof.kind == DofKind::Rotational},
                      {"continuous", dof.continuous},
                      {"lower", dof.lower},
                      {"upper", dof.upper}});
    actors.push_back({{"name", a.name}, {"dofs", std::move(dofs)}});
  }
  json bodies = json::array();
  for (std::size_t b = 0; b < d.model.bodies.size(); ++b) {
    const Body& body = d.model.bodies[b];
    bodies.push_back({{"index", b},
                      {"name", body.name},
                      {"actor", body.actor},
                      {"link", body.link},
                      {"vertex_count", body.mesh ? body.mesh->vertices.size() : 0},
                      {"triangle_count", body.mesh ? body.mesh->triangles.size() : 0},
                      {"mesh", "/api/mesh/" + d.session_id + "/" + std::to_string(b)}});
  }
  json targets = json::array();
  for (const auto& t : d.model.targets)
    targets.push_back({{"name", t.name},
                       {"position", position(t.x, t.y, t.z)},
                       {"orientation", orientation_json(t.orientation)},
                       {"tolerance", t.tolerance}});
  json agents = json::array();
  for (std::size_t i = 0; i < d.agents.size(); ++i) {
    const AgentSpec& a = d.agents[i];
    const AgentKind* kind = i < kinds_.size() ? kinds_[i] : nullptr;
    json lines = nullptr;
    if (kind && kind->display.contact_lines) lines = color_text(kind->display.line_color);
    agents.push_back({{"id", a.id},
                      {"kind", a.kind},
                      {"actor", a.actor},
                      {"dofs", a.dofs},
                      {"rate", a.rate},
                      {"paused", a.paused},
                      {"display", {{"lines", std::move(lines)}}}});
  }
  json comfort = json::array();
  for (const auto& c : comfort_)
    comfort.push_back({{"actor", d.model.actors[c.actor].name},
                       {"dof", d.model.actors[c.actor].dofs[c.dof].name},
                       {"lower", c.lower},
                       {"upper", c.upper}});
  json goal = nullptr;
  if (d.goal)
    goal = {{"actor", d.goal->actor},
            {"target", d.goal->target},
            {"tolerance", d.goal->tolerance},
            {"orientation_tolerance", d.goal->orientation_tolerance}};
  std::string main_actor = d.goal                   ? d.goal->actor
                           : d.model.actors.empty() ? std::string()
                                                    : d.model.actors.front().name;
  return {{"type", "scene"},
          {"session_id", d.session_id},
          {"scenario", d.scenario},
          {"mode", d.mode == Mode::Lockstep ? "lockstep" : "realtime"},
          {"delta_pos", d.delta_pos},
          {"delta_or", d.delta_or},
          {"actors", std::move(actors)},
          {"bodies", std::move(bodies)},
          {"targets", std::move(targets)},
          {"goal", std::move(goal)},
          {"agents", std::move(agents)},
          {"comfort", std::move(comfort)},
          {"main_actor", main_actor}};
}

std::optional<json> ViewerModel::state_message(Clock::time_point now) const {
  if (!description_ || !state_) return std::nullopt;
  const SessionDescription& d = *description_;
  const StateData& s = *state_;
  std::vector<std::vector<Eigen::Isometry3d>> frames(d.model.actors.size());
  for (std::size_t a = 0; a < d.model.actors.size(); ++a)
    frame_poses(d.model.actors[a], s.q[a], frames[a]);
  json poses = json::array();
  for (std::size_t b = 0; b < d.model.bodies.size(); ++b) {
    const Body& body = d.model.bodies[b];
    const auto a = body.actor.empty() ? std::nullopt : d.model.actor_index(body.actor);
    if (!a || body_frame_[b] >= frames[*a].size()) {
      poses.push_back(matrix(Eigen::Isometry3d::Identity()));
      continue;
    }
    poses.push_back(matrix(frames[*a][body_frame_[b]]));
  }
  auto recent = [&](const Shown& shown) { return now - shown.received <= kDisplayMaxAge; };
  auto agent_of = [&](const std::string& agent) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < d.agents.size(); ++i)
      if (d.agents[i].id == agent) return i;
    return std::nullopt;
  };
  json cones = json::array();
  std::optional<double> cone_radius;
  for (const auto& c : cones_) {
    double radius = c.radius;
    for (const auto& shown : displays_)
      if (shown.display.agent_id == c.agent && !c.radius_diagnostic.empty())
        if (const auto r = diagnostic(shown.display, c.radius_diagnostic); r && *r > 0) radius = *r;
    if (!cone_radius) cone_radius = radius;
    const Eigen::Vector3d apex = frames[c.actor].at(c.eye_link).translation();
    cones.push_back({{"agent", c.agent},
                     {"apex", position(apex.x(), apex.y(), apex.z())},
                     {"target", position(c.target[0], c.target[1], c.target[2])},
                     {"radius", radius}});
  }
  json lines = json::array();
  std::set<std::int32_t> colliding;
  json metrics = {{viewer_metrics::collision_length, nullptr},
                  {viewer_metrics::distance, nullptr},
                  {viewer_metrics::cone_radius, nullptr}};
  for (const auto& shown : displays_) {
    if (!recent(shown)) continue;
    const AgentDisplayData& display = shown.display;
    const auto agent = agent_of(display.agent_id);
    if (!agent) continue;
    if (const AgentKind* kind = *agent < kinds_.size() ? kinds_[*agent] : nullptr)
      for (const PlottedMetric& m : kind->display.metrics) {
        const auto v = diagnostic(display, m.diagnostic);
        if (!v) continue;
        json& plotted = metrics[m.metric];
        if (m.combine == PlottedMetric::Combine::Sum)
          plotted = plotted.is_null() ? *v : plotted.get<double>() + *v;
        else if (plotted.is_null())
          plotted = *v;
      }
    if (display.lines.empty()) continue;
    json segments = json::array();
    for (const auto& seg : display.lines) {
      for (double v : seg.a) segments.push_back(static_cast<float>(v));
      for (double v : seg.b) segments.push_back(static_cast<float>(v));
      if (seg.body_a >= 0) colliding.insert(seg.body_a);
      if (seg.body_b >= 0) colliding.insert(seg.body_b);
    }
    lines.push_back({{"agent", display.agent_id},
                     {"kind", d.agents[*agent].kind},
                     {"tick", display.tick},
                     {"segments", std::move(segments)}});
  }
  json head = json::array();
  for (const auto& c : comfort_)
    head.push_back({{"dof", d.model.actors[c.actor].dofs[c.dof].name},
                    {"value", s.q[c.actor][c.dof]},
                    {"lower", c.lower},
                    {"upper", c.upper}});
  metrics["head"] = std::move(head);
  // The goal's distance; without a goal (a visibility task), what the agents feed it.
  if (d.goal && d.model.actor_index(d.goal->actor) && d.model.target_index(d.goal->target))
    metrics[viewer_metrics::distance] = goal_distance(d.model, s.q, *d.goal);
  if (cone_radius) metrics[viewer_metrics::cone_radius] = *cone_radius;
  return json{{"type", "state"},
              {"session_id", d.session_id},
              {"tick", s.tick},
              {"running", s.running},
              {"delta_pos", s.delta_pos},
              {"delta_or", s.delta_or},
              {"poses", std::move(poses)},
              {"q", s.q},
              {"waypoints", waypoints_json(s.waypoints)},
              {"cones", std::move(cones)},
              {"lines", std::move(lines)},
              {"colliding", colliding},
              {"metrics", std::move(metrics)}};
}

std::optional<std::string> ViewerModel::mesh_bytes(std::string_view session_id,
                                                   std::size_t body) const {
  if (!description_ || session_id != description_->session_id ||
      body >= description_->model.bodies.size())
    return std::nullopt;
  static_assert(std::endian::native == std::endian::little, "the mesh format is little-endian");
  const auto& mesh = description_->model.bodies[body].mesh;
  if (!mesh) return std::string();
  std::string out(4 * 3 * (mesh->vertices.size() + mesh->triangles.size()), '\0');
  char* p = out.data();
  for (const auto& v : mesh->vertices)
    for (int k = 0; k < 3; ++k) {
      const float f = static_cast<float>(v[k]);
      std::memcpy(p, &f, 4);
      p += 4;
    }
  for (const auto& t : mesh->triangles) {
    std::memcpy(p, t.data(), 12);
    p += 12;
  }
  return out;
}

json status_message(const SessionStatusData& status) {
  json agents = json::array();
  for (const auto& a : status.agents)
    agents.push_back({{"id", a.id},
                      {"kind", a.kind},
                      {"actor", a.actor},
                      {"host", a.host},
                      {"rate", a.rate},
                      {"paused", a.paused},
                      {"alive", a.alive},
                      {"contributions", a.contributions},
                      {"last_tick", a.last_tick},
                      {"last_size", a.last_size},
                      {"late", a.late},
                      {"message", a.message}});
  return {{"type", "status"},
          {"session_id", status.session_id},
          {"scenario", status.scenario},
          {"phase", phase_name(status.phase)},
          {"tick", status.tick},
          {"delta_pos", status.delta_pos},
          {"delta_or", status.delta_or},
          {"result", status.result},
          {"agents", std::move(agents)},
          {"waypoints", waypoints_json(status.waypoints)}};
}

json event_message(const EventData& event) {
  return {{"type", "event"},
          {"session_id", event.session_id},
          {"tick", event.tick},
          {"kind", to_string(event.kind)},
          {"agent", event.agent_id},
          {"text", event.text},
          {"value", std::isfinite(event.value) ? json(event.value) : json(nullptr)}};
}

json answer_message(std::optional<std::int64_t> id, bool ok, std::string_view text,
                    std::optional<std::uint64_t> tick) {
  return {{"type", "answer"},
          {"id", id ? json(*id) : json(nullptr)},
          {"ok", ok},
          {"text", text},
          {"tick", tick ? json(*tick) : json(nullptr)}};
}

namespace {

constexpr std::size_t kMaxName = 256;

// Field readers: each throws std::invalid_argument with a message for the browser.
const json& field(const json& m, const char* name) {
  const auto it = m.find(name);
  if (it == m.end()) throw std::invalid_argument(std::string("missing \"") + name + "\"");
  return *it;
}

std::string name_field(const json& m, const char* name) {
  const json& v = field(m, name);
  if (!v.is_string()) throw std::invalid_argument(std::string("\"") + name + "\" must be a string");
  auto s = v.get<std::string>();
  if (s.empty() || s.size() > kMaxName)
    throw std::invalid_argument(std::string("\"") + name + "\" must be 1 to 256 characters");
  return s;
}

double number_field(const json& m, const char* name) {
  const json& v = field(m, name);
  if (!v.is_number()) throw std::invalid_argument(std::string("\"") + name + "\" must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x))
    throw std::invalid_argument(std::string("\"") + name + "\" must be finite");
  return x;
}

std::int64_t integer_field(const json& m, const char* name, std::int64_t lo, std::int64_t hi) {
  const json& v = field(m, name);
  if (!v.is_number_integer())
    throw std::invalid_argument(std::string("\"") + name + "\" must be an integer");
  const bool above =
      v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi);
  const auto x = above ? hi : v.get<std::int64_t>();
  if (above || x < lo || x > hi)
    throw std::invalid_argument(std::string("\"") + name + "\" must be in " + std::to_string(lo) +
                                ".." + std::to_string(hi));
  return x;
}

}  // namespace

BrowserControl parse_control(std::string_view text, const std::string& issuer,
                             std::uint64_t command_id) {
  BrowserControl out;
  const json m = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (m.is_discarded()) {
    out.error = "not valid JSON (or a number out of range)";
    return out;
  }
  if (!m.is_object()) {
    out.error = "not a JSON object";
    return out;
  }
  try {
    if (m.contains("id"))
      out.id = integer_field(m, "id", 0, std::numeric_limits<std::int64_t>::max());
    const json& type = field(m, "type");
    if (type != "control")
      throw std::invalid_argument("unknown message type " + type.dump() +
                                  " (expected \"control\")");
    const std::string command = name_field(m, "command");
    ControlData c;
    c.issuer = issuer;
    c.command_id = command_id;
    if (command == "pause" || command == "work") {
      c.command = command == "pause" ? ControlCommand::PauseAgent : ControlCommand::WorkAgent;
      c.agent_id = name_field(m, "agent");
    } else if (command == "rate") {
      c.command = ControlCommand::SetRate;
      c.agent_id = name_field(m, "agent");
      c.rate = static_cast<std::uint32_t>(integer_field(m, "rate", 1, 1'000'000));
    } else if (command == "deltas") {
      c.command = ControlCommand::SetDeltas;
      c.delta_pos = number_field(m, "delta_pos");
      c.delta_or = number_field(m, "delta_or");
      if (c.delta_pos <= 0 || c.delta_or <= 0)
        throw std::invalid_argument("\"delta_pos\" and \"delta_or\" must be > 0");
    } else if (command == "add_waypoint") {
      c.command = ControlCommand::AddWaypoint;
      c.actor = name_field(m, "actor");
      const json& p = field(m, "position");
      if (!p.is_array() || p.size() < 2 || p.size() > 3)
        throw std::invalid_argument("\"position\" must be [x, y] or [x, y, z]");
      for (const auto& v : p) {
        if (!v.is_number() || !std::isfinite(v.get<double>()))
          throw std::invalid_argument("\"position\" must hold finite numbers");
        c.values.push_back(v.get<double>());
      }
      if (m.contains("tolerance")) {
        c.tolerance = number_field(m, "tolerance");
        if (c.tolerance < 0) throw std::invalid_argument("\"tolerance\" must be >= 0");
      }
      if (m.contains("orientation")) {
        const json& o = field(m, "orientation");
        if (!o.is_array() || o.size() != 3)
          throw std::invalid_argument("\"orientation\" must be [roll, pitch, yaw] in radians");
        std::array<double, 3> rpy{};
        for (std::size_t k = 0; k < 3; ++k) {
          if (!o[k].is_number() || !std::isfinite(o[k].get<double>()))
            throw std::invalid_argument("\"orientation\" must hold finite numbers");
          rpy[k] = o[k].get<double>();
        }
        c.orientation = rpy;
      }
      if (m.contains("orientation_tolerance")) {
        c.orientation_tolerance = number_field(m, "orientation_tolerance");
        if (c.orientation_tolerance < 0)
          throw std::invalid_argument("\"orientation_tolerance\" must be >= 0");
      }
    } else if (command == "remove_waypoint") {
      c.command = ControlCommand::RemoveWaypoint;
      if (m.contains("actor")) c.actor = name_field(m, "actor");
      c.index = m.contains("index")
                    ? static_cast<std::int32_t>(integer_field(m, "index", -1, 1 << 20))
                    : -1;
    } else if (command == "start") {
      c.command = ControlCommand::Start;
    } else if (command == "stop") {
      c.command = ControlCommand::Stop;
    } else if (command == "reset") {
      c.command = ControlCommand::Reset;
    } else {
      throw std::invalid_argument("unknown command \"" + command +
                                  "\" (pause, work, rate, deltas, add_waypoint, remove_waypoint, "
                                  "start, stop, reset)");
    }
    out.control = std::move(c);
  } catch (const std::invalid_argument& e) {
    out.error = e.what();
  }
  return out;
}

}  // namespace dmu::viewer
