#pragma once
// What dmu-viewer tells the browsers, and what it accepts from them (viewer/PROTOCOL.md): the
// scene, state, status and event messages built from the blackboard's data, the meshes as
// binary, and a browser's control turned into the blackboard's ControlData. Pure logic: no
// DDS, no sockets.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/protocol/bus.hpp"
#include "dmu/protocol/messages.hpp"

namespace dmu {
struct AgentKind;
}

namespace dmu::viewer {

using nlohmann::json;

// The session a viewer watches: its description, the latest state and agent displays.
class ViewerModel {
 public:
  // A new session (meshes included). What each agent shows is its kind's (AgentDisplay in
  // agents/registry.hpp): the cones and comfort bands from its parameters (an agent whose
  // parameters cannot be read is left out of them), its lines' colour, the plots it feeds.
  void set_description(SessionDescription description);
  bool has_scene() const { return description_.has_value(); }
  std::string session_id() const { return description_ ? description_->session_id : ""; }

  // Ignored (false) when of another session than the description's, or before one (then kept
  // for the description of its session, should it come next).
  bool set_state(StateData state);
  // Untrusted: kept only when of this session and from one of its agents; non-finite
  // diagnostics and segments are dropped, body indices out of range become -1.
  bool add_display(AgentDisplayData display, Clock::time_point received = Clock::now());

  json scene_message() const;
  // The latest state with the poses of every body, the cones, the lines and the metrics;
  // nullopt before a state of this session. Displays older than 1.5 s at `now` (their agent
  // died or stopped watching) show nothing.
  std::optional<json> state_message(Clock::time_point now = Clock::now()) const;
  // The body's mesh as PROTOCOL.md says (Float32 xyz, then Uint32 triangles, little-endian);
  // nullopt for another session or an unknown body.
  std::optional<std::string> mesh_bytes(std::string_view session_id, std::size_t body) const;

 private:
  struct Cone {
    std::string agent;
    std::size_t actor = 0, eye_link = 0;
    std::array<double, 3> target{};
    double radius = 0.0;                 // cone_min until the agent's display says
    std::string_view radius_diagnostic;  // AgentDisplay::cone_radius
  };
  struct Comfort {
    std::size_t actor = 0, dof = 0;
    double lower = 0.0, upper = 0.0;
  };
  std::optional<SessionDescription> description_;
  std::vector<std::size_t> body_frame_;  // per body: index into its actor's frame_poses()
  std::vector<Cone> cones_;
  std::vector<Comfort> comfort_;
  std::vector<const AgentKind*> kinds_;  // per description agent; null: a kind of another build
  std::optional<StateData> state_;
  std::optional<StateData> early_state_;  // of a session whose description is not here yet
  struct Shown {
    AgentDisplayData display;
    Clock::time_point received;
  };
  std::vector<Shown> displays_;  // the latest per agent
};

json status_message(const SessionStatusData& status);
json event_message(const EventData& event);
std::string_view phase_name(SessionPhase phase);  // "waiting_for_agents", ...

// A browser's control message: the command to send (issuer and command_id set), or why it is
// refused. `id` is the browser's own id when it had a valid one.
struct BrowserControl {
  std::optional<ControlData> control;
  std::string error;
  std::optional<std::int64_t> id;
};
BrowserControl parse_control(std::string_view text, const std::string& issuer,
                             std::uint64_t command_id);

// `tick`: the blackboard's tick at which it applied (or refused) the command.
json answer_message(std::optional<std::int64_t> id, bool ok, std::string_view text,
                    std::optional<std::uint64_t> tick = std::nullopt);

}  // namespace dmu::viewer
