#include "dmu/dds/convert.hpp"

namespace dmu::dds {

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
  if (d.goal) {
    m.goal().actor(d.goal->actor);
    m.goal().target(d.goal->target);
    m.goal().tolerance(d.goal->tolerance);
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
    for (const auto& dm : am.dofs())
      a.dofs.push_back(Dof{dm.name(), dm.rotational() ? DofKind::Rotational : DofKind::Translational,
                           dm.lower(), dm.upper(), dm.continuous()});
    d.model.actors.push_back(std::move(a));
  }
  for (const auto& tm : m.targets())
    d.model.targets.push_back(Target{tm.name(), tm.x(), tm.y(), tm.z(), tm.tolerance()});
  for (const auto& am : m.agents())
    d.agents.push_back(
        AgentSpec{am.id(), am.kind(), am.actor(), am.dofs(), am.rate(), am.paused(), am.params()});
  if (!m.goal().actor().empty())
    d.goal = Goal{m.goal().actor(), m.goal().target(), m.goal().tolerance()};
  return d;
}

msg::SceneState to_msg(const StateData& s) {
  msg::SceneState m;
  m.session_id(s.session_id);
  m.tick(s.tick);
  m.actors().resize(s.q.size());
  for (std::size_t a = 0; a < s.q.size(); ++a) m.actors()[a].q(s.q[a]);
  m.due(s.due);
  m.delta_pos(s.delta_pos);
  m.delta_or(s.delta_or);
  m.running(s.running);
  return m;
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
  return s;
}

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
  m.diagnostics().resize(c.diagnostics.size());
  for (std::size_t i = 0; i < c.diagnostics.size(); ++i) {
    m.diagnostics()[i].name(c.diagnostics[i].first);
    m.diagnostics()[i].value(c.diagnostics[i].second);
  }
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
  c.diagnostics.reserve(m.diagnostics().size());
  for (const auto& d : m.diagnostics()) c.diagnostics.emplace_back(d.name(), d.value());
  return c;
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
  return AgentStatusData{m.agent_id(), m.kind(), m.host(), m.pid(),
                         h <= 3 ? static_cast<AgentHealth>(h) : AgentHealth::Failed, m.message(), ""};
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
  return m;
}

ControlData from_msg(const msg::Control& m) {
  ControlData c;
  c.issuer = m.issuer();
  c.command_id = m.command_id();
  const auto cmd = static_cast<std::uint32_t>(m.command());
  c.command = cmd <= 5 ? static_cast<ControlCommand>(cmd) : ControlCommand::Invalid;
  c.agent_id = m.agent_id();
  c.rate = m.rate();
  c.delta_pos = m.delta_pos();
  c.delta_or = m.delta_or();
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
  return m;
}

EventData from_msg(const msg::Event& m) {
  return EventData{m.session_id(), m.tick(), static_cast<EventKind>(m.kind()), m.agent_id(),
                   m.text(), m.value()};
}

}  // namespace dmu::dds
