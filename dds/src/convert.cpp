#include "dmu/dds/convert.hpp"

#include <algorithm>

#include "dmu/geometry/geometry.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/model/orientation.hpp"

namespace dmu::dds {

namespace {

// The optional orientation of a target, a waypoint or a control command: a flag and three
// angles (zeros when there is none, so that a reused message keeps no old angles).
template <class Msg>
void put_orientation(Msg& m, const std::optional<Rpy>& orientation) {
  m.has_orientation(orientation.has_value());
  const Rpy rpy = orientation.value_or(Rpy{0.0, 0.0, 0.0});
  m.roll(rpy[0]);
  m.pitch(rpy[1]);
  m.yaw(rpy[2]);
}

template <class Msg>
std::optional<Rpy> orientation_of(const Msg& m) {
  if (!m.has_orientation()) return std::nullopt;
  return Rpy{m.roll(), m.pitch(), m.yaw()};
}

}  // namespace

msg::SceneDescription to_msg(const SessionDescription& d) {
  msg::SceneDescription m;
  m.session_id(d.session_id);
  m.scenario(d.scenario);
  m.mode(std::string(to_string(d.mode)));
  m.delta_pos(d.delta_pos);
  m.delta_or(d.delta_or);
  for (const auto& a : d.model.actors) {
    msg::ActorDesc am;
    am.name(a.name);
    am.urdf(a.urdf);
    for (const auto& dof : a.dofs) {
      msg::DofDesc dm;
      dm.name(dof.name);
      dm.rotational(dof.kind == DofKind::Rotational);
      dm.continuous(dof.continuous);
      dm.lower(dof.lower);
      dm.upper(dof.upper);
      am.dofs().push_back(dm);
    }
    m.actors().push_back(am);
  }
  for (const auto& t : d.model.targets) {
    msg::TargetDesc tm;
    tm.name(t.name);
    tm.x(t.x);
    tm.y(t.y);
    tm.z(t.z);
    tm.tolerance(t.tolerance);
    tm.body(t.body);
    put_orientation(tm, t.orientation);
    m.targets().push_back(tm);
  }
  for (const auto& a : d.agents) {
    msg::AgentDesc am;
    am.id(a.id);
    am.kind(a.kind);
    am.actor(a.actor);
    am.dofs(a.dofs);
    am.rate(a.rate);
    am.paused(a.paused);
    am.params(a.params);
    m.agents().push_back(am);
  }
  for (const auto& b : d.model.bodies) {
    msg::BodyDesc bm;
    bm.name(b.name);
    bm.actor(b.actor);
    bm.link(b.link);
    bm.allow_non_manifold(b.allow_non_manifold);
    bm.may_touch(b.may_touch);
    bm.vertex_count(static_cast<std::uint32_t>(b.mesh->vertices.size()));
    bm.triangle_count(static_cast<std::uint32_t>(b.mesh->triangles.size()));
    m.bodies().push_back(bm);
  }
  m.geometry_chunks(static_cast<std::uint32_t>(geometry_chunk_count(d)));
  if (d.goal) {
    m.goal().actor(d.goal->actor);
    m.goal().target(d.goal->target);
    m.goal().tolerance(d.goal->tolerance);
    m.goal().orientation_tolerance(d.goal->orientation_tolerance);
  }
  return m;
}

SessionDescription from_msg(const msg::SceneDescription& m) {
  SessionDescription d;
  d.session_id = m.session_id();
  d.scenario = m.scenario();
  d.mode = m.mode() == "realtime" ? Mode::Realtime : Mode::Lockstep;
  d.delta_pos = m.delta_pos();
  d.delta_or = m.delta_or();
  for (const auto& am : m.actors()) {
    Actor a;
    a.name = am.name();
    if (!am.urdf().empty()) {
      // Throws std::invalid_argument for a URDF this build cannot drive.
      a.urdf = am.urdf();
      a.kinematics = std::make_shared<const KinematicModel>(
          KinematicModel::from_urdf(a.urdf, "actor '" + a.name + "' from the blackboard"));
    }
    for (const auto& dm : am.dofs())
      a.dofs.push_back(Dof{dm.name(),
                           dm.rotational() ? DofKind::Rotational : DofKind::Translational,
                           dm.lower(), dm.upper(), dm.continuous()});
    d.model.actors.push_back(std::move(a));
  }
  for (const auto& tm : m.targets()) {
    Target t{tm.name(), tm.x(), tm.y(), tm.z(), tm.tolerance(), tm.body()};
    t.orientation = orientation_of(tm);
    if (t.orientation) {
      // Agents steer by it: a value no scenario file could give is not taken.
      if (!valid_orientation(*t.orientation))
        throw std::invalid_argument("target '" + t.name +
                                    "' from the blackboard has an orientation that is not finite "
                                    "within one turn");
    }
    d.model.targets.push_back(std::move(t));
  }
  for (const auto& am : m.agents())
    d.agents.push_back(
        AgentSpec{am.id(), am.kind(), am.actor(), am.dofs(), am.rate(), am.paused(), am.params()});
  if (!m.goal().actor().empty()) {
    d.goal = Goal{m.goal().actor(), m.goal().target(), m.goal().tolerance(),
                  m.goal().orientation_tolerance()};
    if (!valid_orientation_tolerance(d.goal->orientation_tolerance))
      throw std::invalid_argument(
          "the goal from the blackboard has an orientation tolerance outside (0, pi]");
  }
  for (const auto& bm : m.bodies())
    d.model.bodies.push_back(
        Body{bm.name(), bm.actor(), nullptr, bm.allow_non_manifold(), bm.link(), bm.may_touch()});
  return d;
}

namespace {
std::size_t per_vertex_chunk(std::size_t max_bytes) {
  return std::max<std::size_t>(1, max_bytes / (3 * sizeof(double)));
}
std::size_t per_triangle_chunk(std::size_t max_bytes) {
  return std::max<std::size_t>(1, max_bytes / (3 * sizeof(std::uint32_t)));
}
}  // namespace

std::size_t geometry_chunk_count(const SessionDescription& d, std::size_t max_bytes) {
  const std::size_t pv = per_vertex_chunk(max_bytes), pt = per_triangle_chunk(max_bytes);
  std::size_t n = 0;
  for (const auto& b : d.model.bodies)
    n += (b.mesh->vertices.size() + pv - 1) / pv + (b.mesh->triangles.size() + pt - 1) / pt;
  return n;
}

std::vector<msg::GeometryChunk> geometry_chunks(const SessionDescription& d,
                                                std::size_t max_bytes) {
  std::vector<msg::GeometryChunk> out;
  const std::size_t per_vertex = per_vertex_chunk(max_bytes);
  const std::size_t per_triangle = per_triangle_chunk(max_bytes);
  for (std::size_t b = 0; b < d.model.bodies.size(); ++b) {
    const Mesh& mesh = *d.model.bodies[b].mesh;
    // Vertices and triangles alike: runs of at most per_chunk items of three numbers, each run
    // a chunk of its own.
    auto add_chunks = [&](const auto& items, std::size_t per_chunk, auto numbers_of) {
      for (std::size_t first = 0; first < items.size(); first += per_chunk) {
        msg::GeometryChunk c;
        c.session_id(d.session_id);
        c.body(static_cast<std::uint32_t>(b));
        c.first(static_cast<std::uint32_t>(first));
        const std::size_t n = std::min(per_chunk, items.size() - first);
        auto& numbers = numbers_of(c);
        numbers.reserve(3 * n);
        for (std::size_t i = first; i < first + n; ++i)
          for (int k = 0; k < 3; ++k) numbers.push_back(items[i][k]);
        out.push_back(std::move(c));
      }
    };
    add_chunks(
        mesh.vertices, per_vertex, [](msg::GeometryChunk & c) -> auto& { return c.vertices(); });
    add_chunks(
        mesh.triangles, per_triangle,
        [](msg::GeometryChunk & c) -> auto& { return c.triangles(); });
  }
  return out;
}

bool assemble_geometry(const msg::SceneDescription& m,
                       const std::vector<msg::GeometryChunk>& chunks, SessionDescription& d,
                       std::string& why) {
  const auto& bodies = m.bodies();
  std::vector<Mesh> meshes(bodies.size());
  std::vector<std::size_t> vertices_seen(bodies.size(), 0), triangles_seen(bodies.size(), 0);
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    meshes[b].vertices.resize(bodies[b].vertex_count());
    meshes[b].triangles.resize(bodies[b].triangle_count());
  }
  for (const auto& c : chunks) {
    if (c.session_id() != m.session_id()) continue;
    if (c.body() >= bodies.size()) {
      why = "a geometry chunk names body " + std::to_string(c.body()) + " of " +
            std::to_string(bodies.size());
      return false;
    }
    Mesh& mesh = meshes[c.body()];
    const std::size_t nv = c.vertices().size() / 3, nt = c.triangles().size() / 3;
    if (c.vertices().size() % 3 != 0 || c.triangles().size() % 3 != 0 || (nv > 0) == (nt > 0) ||
        (nv > 0 && c.first() + nv > mesh.vertices.size()) ||
        (nt > 0 && c.first() + nt > mesh.triangles.size())) {
      why = "a geometry chunk of body '" + bodies[c.body()].name() + "' does not fit its sizes";
      return false;
    }
    for (std::size_t i = 0; i < c.vertices().size() / 3; ++i)
      mesh.vertices[c.first() + i] =
          Eigen::Vector3d(c.vertices()[3 * i], c.vertices()[3 * i + 1], c.vertices()[3 * i + 2]);
    for (std::size_t i = 0; i < c.triangles().size() / 3; ++i)
      mesh.triangles[c.first() + i] = {c.triangles()[3 * i], c.triangles()[3 * i + 1],
                                       c.triangles()[3 * i + 2]};
    vertices_seen[c.body()] += c.vertices().size() / 3;
    triangles_seen[c.body()] += c.triangles().size() / 3;
  }
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    if (vertices_seen[b] != meshes[b].vertices.size() ||
        triangles_seen[b] != meshes[b].triangles.size()) {
      why = "body '" + bodies[b].name() + "' is incomplete";
      return false;
    }
    try {
      validate_mesh(meshes[b], "body '" + bodies[b].name() + "' from the blackboard",
                    bodies[b].allow_non_manifold());
    } catch (const GeometryError& e) {
      why = e.what();
      return false;
    }
    d.model.bodies.at(b).mesh = std::make_shared<const Mesh>(std::move(meshes[b]));
  }
  return true;
}

namespace {

void fill_waypoints(const std::vector<Waypoint>& in, std::vector<msg::Waypoint>& out) {
  out.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    out[i].actor(in[i].actor);
    out[i].x(in[i].x);
    out[i].y(in[i].y);
    out[i].z(in[i].z);
    out[i].tolerance(in[i].tolerance);
    out[i].label(in[i].label);
    out[i].armed(in[i].armed);
    put_orientation(out[i], in[i].orientation);
    out[i].orientation_tolerance(in[i].orientation_tolerance);
  }
}

std::vector<Waypoint> waypoints_from(const std::vector<msg::Waypoint>& in) {
  std::vector<Waypoint> out;
  out.reserve(in.size());
  // Values are checked where they are used (Blackboard::submit, add_waypoint), not here.
  for (const auto& w : in) {
    out.push_back(Waypoint{w.actor(), w.x(), w.y(), w.z(), w.tolerance(), w.label(), w.armed()});
    out.back().orientation = orientation_of(w);
    out.back().orientation_tolerance = w.orientation_tolerance();
  }
  return out;
}

}  // namespace

msg::SceneState to_msg(const StateData& s) {
  msg::SceneState m;
  fill_msg(s, m);
  return m;
}

void fill_msg(const StateData& s, msg::SceneState& m) {
  if (m.session_id() != s.session_id) m.session_id(s.session_id);
  m.tick(s.tick);
  m.actors().resize(s.q.size());
  for (std::size_t a = 0; a < s.q.size(); ++a)
    m.actors()[a].q().assign(s.q[a].begin(), s.q[a].end());
  m.due().assign(s.due.begin(), s.due.end());
  m.delta_pos(s.delta_pos);
  m.delta_or(s.delta_or);
  m.running(s.running);
  fill_waypoints(s.waypoints, m.waypoints());
  m.moves(s.moves);
  m.resets(s.resets);
  m.incarnation(s.incarnation);
  m.help_requests(s.help_requests);
}

StateData from_msg(const msg::SceneState& m) {
  StateData s;
  s.session_id = m.session_id();
  s.tick = m.tick();
  s.q.reserve(m.actors().size());
  for (const auto& a : m.actors()) s.q.push_back(a.q());
  s.due = m.due();
  s.delta_pos = m.delta_pos();
  s.delta_or = m.delta_or();
  s.running = m.running();
  s.waypoints = waypoints_from(m.waypoints());
  s.moves = m.moves();
  s.resets = m.resets();
  s.incarnation = m.incarnation();
  s.help_requests = m.help_requests();
  return s;
}

namespace {

using Named = std::vector<std::pair<std::string, double>>;

void fill_diagnostics(const Named& from, std::vector<msg::Diagnostic>& to) {
  to.resize(from.size());
  for (std::size_t i = 0; i < from.size(); ++i) {
    to[i].name(from[i].first);
    to[i].value(from[i].second);
  }
}

Named diagnostics_from(const std::vector<msg::Diagnostic>& from) {
  Named to;
  to.reserve(from.size());
  for (const auto& d : from) to.emplace_back(d.name(), d.value());
  return to;
}

}  // namespace

msg::Contribution to_msg(const Contribution& c) {
  msg::Contribution m;
  m.agent_id(c.agent_id);
  m.session_id(c.session_id);
  m.tick(c.tick);
  m.actor(c.actor);
  m.deltas().resize(c.deltas.size());
  for (std::size_t i = 0; i < c.deltas.size(); ++i) {
    m.deltas()[i].dof(c.deltas[i].first);
    m.deltas()[i].delta(c.deltas[i].second);
  }
  m.weight(c.weight);
  fill_diagnostics(c.diagnostics, m.diagnostics());
  fill_waypoints(c.waypoints, m.waypoints());
  return m;
}

Contribution from_msg(const msg::Contribution& m) {
  Contribution c;
  c.agent_id = m.agent_id();
  c.session_id = m.session_id();
  c.tick = m.tick();
  c.actor = m.actor();
  c.deltas.reserve(m.deltas().size());
  for (const auto& d : m.deltas()) c.deltas.emplace_back(d.dof(), d.delta());
  c.weight = m.weight();
  c.diagnostics = diagnostics_from(m.diagnostics());
  c.waypoints = waypoints_from(m.waypoints());
  return c;
}

msg::AgentDisplay to_msg(const AgentDisplayData& d) {
  msg::AgentDisplay m;
  m.agent_id(d.agent_id);
  m.session_id(d.session_id);
  m.tick(d.tick);
  m.actor(d.actor);
  fill_diagnostics(d.diagnostics, m.diagnostics());
  m.lines().resize(d.lines.size());
  for (std::size_t i = 0; i < d.lines.size(); ++i) {
    auto& l = m.lines()[i];
    const auto& s = d.lines[i];
    l.ax(s.a[0]);
    l.ay(s.a[1]);
    l.az(s.a[2]);
    l.bx(s.b[0]);
    l.by(s.b[1]);
    l.bz(s.b[2]);
    l.body_a(s.body_a);
    l.body_b(s.body_b);
  }
  return m;
}

AgentDisplayData from_msg(const msg::AgentDisplay& m) {
  AgentDisplayData d;
  d.agent_id = m.agent_id();
  d.session_id = m.session_id();
  d.tick = m.tick();
  d.actor = m.actor();
  d.diagnostics = diagnostics_from(m.diagnostics());
  // A display only: beyond the bound, the rest is not worth a copy.
  const std::size_t n = std::min(m.lines().size(), kMaxDisplaySegments);
  d.lines.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (const auto& l = m.lines()[i]; true)
      d.lines.push_back(DisplaySegment{
          {l.ax(), l.ay(), l.az()}, {l.bx(), l.by(), l.bz()}, l.body_a(), l.body_b()});
  return d;
}

msg::AgentStatus to_msg(const AgentStatusData& s) {
  msg::AgentStatus m;
  m.agent_id(s.agent_id);
  m.kind(s.kind);
  m.host(s.host);
  m.pid(s.pid);
  m.health(static_cast<msg::AgentHealth>(s.health));
  m.message(s.message);
  return m;
}

AgentStatusData from_msg(const msg::AgentStatus& m) {
  const auto h = static_cast<std::uint32_t>(m.health());
  return AgentStatusData{m.agent_id(),
                         m.kind(),
                         m.host(),
                         m.pid(),
                         h <= 3 ? static_cast<AgentHealth>(h) : AgentHealth::Failed,
                         m.message(),
                         ""};
}

msg::Control to_msg(const ControlData& c) {
  msg::Control m;
  m.issuer(c.issuer);
  m.command_id(c.command_id);
  m.command(static_cast<msg::ControlCommand>(c.command));
  m.agent_id(c.agent_id);
  m.rate(c.rate);
  m.delta_pos(c.delta_pos);
  m.delta_or(c.delta_or);
  m.actor(c.actor);
  m.target(c.target);
  m.dofs(c.dofs);
  m.values(c.values);
  m.tolerance(c.tolerance);
  m.index(c.index);
  put_orientation(m, c.orientation);
  m.orientation_tolerance(c.orientation_tolerance);
  return m;
}

ControlData from_msg(const msg::Control& m) {
  ControlData c;
  c.issuer = m.issuer();
  c.command_id = m.command_id();
  const auto cmd = static_cast<std::uint32_t>(m.command());
  c.command = cmd < static_cast<std::uint32_t>(ControlCommand::Invalid)
                  ? static_cast<ControlCommand>(cmd)
                  : ControlCommand::Invalid;
  c.agent_id = m.agent_id();
  c.rate = m.rate();
  c.delta_pos = m.delta_pos();
  c.delta_or = m.delta_or();
  c.actor = m.actor();
  c.target = m.target();
  c.dofs = m.dofs();
  c.values = m.values();
  c.tolerance = m.tolerance();
  c.index = m.index();
  c.orientation = orientation_of(m);
  c.orientation_tolerance = m.orientation_tolerance();
  return c;
}

msg::Event to_msg(const EventData& e) {
  msg::Event m;
  m.session_id(e.session_id);
  m.tick(e.tick);
  m.kind(static_cast<msg::EventKind>(e.kind));
  m.agent_id(e.agent_id);
  m.text(e.text);
  m.value(e.value);
  m.issuer(e.issuer);
  m.command_id(e.command_id);
  return m;
}

EventData from_msg(const msg::Event& m) {
  return EventData{m.session_id(), m.tick(),      static_cast<EventKind>(m.kind()),
                   m.agent_id(),   m.text(),      m.value(),
                   m.issuer(),     m.command_id()};
}

msg::SessionStatus to_msg(const SessionStatusData& s) {
  msg::SessionStatus m;
  m.session_id(s.session_id);
  m.scenario(s.scenario);
  m.tick(s.tick);
  m.phase(static_cast<msg::SessionPhase>(s.phase));
  m.delta_pos(s.delta_pos);
  m.delta_or(s.delta_or);
  m.agents().resize(s.agents.size());
  for (std::size_t i = 0; i < s.agents.size(); ++i) {
    const AgentRow& a = s.agents[i];
    msg::AgentRow& r = m.agents()[i];
    r.id(a.id);
    r.kind(a.kind);
    r.actor(a.actor);
    r.host(a.host);
    r.rate(a.rate);
    r.paused(a.paused);
    r.alive(a.alive);
    r.contributions(a.contributions);
    r.last_tick(a.last_tick);
    r.last_size(a.last_size);
    r.late(a.late);
    r.message(a.message);
  }
  fill_waypoints(s.waypoints, m.waypoints());
  m.result(s.result);
  return m;
}

SessionStatusData from_msg(const msg::SessionStatus& m) {
  SessionStatusData s;
  s.session_id = m.session_id();
  s.scenario = m.scenario();
  s.tick = m.tick();
  const auto phase = static_cast<std::uint32_t>(m.phase());
  s.phase = phase <= 3 ? static_cast<SessionPhase>(phase) : SessionPhase::Stopped;
  s.delta_pos = m.delta_pos();
  s.delta_or = m.delta_or();
  for (const auto& r : m.agents())
    s.agents.push_back(AgentRow{r.id(), r.kind(), r.actor(), r.host(), r.rate(), r.paused(),
                                r.alive(), r.contributions(), r.last_tick(), r.last_size(),
                                r.late(), r.message()});
  s.waypoints = waypoints_from(m.waypoints());
  s.result = m.result();
  return s;
}

}  // namespace dmu::dds
