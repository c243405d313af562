#include "dmu/protocol/messages.hpp"

namespace dmu {

std::string_view to_string(Mode m) {
  return m == Mode::Lockstep ? "lockstep" : "realtime";
}

std::string_view to_string(EventKind k) {
  switch (k) {
    case EventKind::SessionStarted:
      return "session-started";
    case EventKind::AgentJoined:
      return "agent-joined";
    case EventKind::AgentLost:
      return "agent-lost";
    case EventKind::AgentLate:
      return "agent-late";
    case EventKind::ContributionRefused:
      return "contribution-refused";
    case EventKind::ControlApplied:
      return "control-applied";
    case EventKind::ControlRefused:
      return "control-refused";
    case EventKind::TargetReached:
      return "target-reached";
    case EventKind::Stall:
      return "stall";
    case EventKind::MaxTicks:
      return "max-ticks";
    case EventKind::SessionStopped:
      return "session-stopped";
    case EventKind::PathCollision:
      return "path-collision";
    case EventKind::AspectHeld:
      return "aspect-held";
    case EventKind::WaypointAdded:
      return "waypoint-added";
    case EventKind::WaypointReached:
      return "waypoint-reached";
    case EventKind::GuideAsked:
      return "guide-asked";
    case EventKind::GuideAnswered:
      return "guide-answered";
  }
  return "?";
}

std::string_view to_string(ControlCommand c) {
  switch (c) {
    case ControlCommand::PauseAgent:
      return "pause";
    case ControlCommand::WorkAgent:
      return "work";
    case ControlCommand::SetRate:
      return "rate";
    case ControlCommand::SetDeltas:
      return "deltas";
    case ControlCommand::Start:
      return "start";
    case ControlCommand::Stop:
      return "stop";
    case ControlCommand::AddWaypoint:
      return "add-target";
    case ControlCommand::RemoveWaypoint:
      return "remove-target";
    case ControlCommand::MoveActor:
      return "move";
    case ControlCommand::Reset:
      return "reset";
    case ControlCommand::Invalid:
      return "invalid";
  }
  return "?";
}

std::string_view to_string(SessionPhase p) {
  switch (p) {
    case SessionPhase::WaitingForAgents:
      return "waiting for agents";
    case SessionPhase::WaitingForStart:
      return "waiting for start";
    case SessionPhase::Running:
      return "running";
    case SessionPhase::Stopped:
      return "stopped";
  }
  return "?";
}

}  // namespace dmu
