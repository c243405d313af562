#pragma once
// The blackboard's session loop: publishes the description and a state per tick, collects
// contributions through a ServerBus, arbitrates with Blackboard, and stops on target reached,
// max ticks, stall or request. Lockstep or realtime; no DDS in here.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "dmu/core/blackboard.hpp"
#include "dmu/core/bus.hpp"
#include "dmu/core/path_check.hpp"
#include "dmu/core/scenario.hpp"
#include "dmu/core/visibility.hpp"

namespace dmu {

enum class StopReason { TargetReached, MaxTicks, Stall, Stopped, NoAgents };
std::string_view to_string(StopReason r);

struct SessionOptions {
  std::string session_id;
  std::filesystem::path results_dir;  // empty: write no files
  std::ostream* log = nullptr;        // progress, events, summary; nullptr: silent
  double progress_interval = 1.0;     // seconds between progress lines
  bool hold_for_start = false;        // tick only after a Start control (dmu-ctl start)
  double status_interval = 0.25;      // seconds between session-status publications
  // The session journal (core/journal.hpp), written tick by tick; empty: none. With `resume`,
  // the journal of this session (same id), interrupted: the session goes on from its last
  // committed tick, as the uninterrupted one would have.
  std::filesystem::path journal;
  bool resume = false;
  // What the journal keeps to rebuild the scenario for a resume: the YAML text as read, the
  // file it came from, and the folder its paths are relative to.
  std::string scenario_text;
  std::string scenario_source;
  std::string scenario_base_dir;
};

struct AgentReport {
  std::string id;
  std::string kind;
  std::string host;
  std::uint32_t rate = 1;
  bool alive = false;
  std::uint64_t contributions = 0;  // accepted and non-empty
  std::uint64_t late = 0;           // lockstep ticks it did not answer in time
  std::uint64_t joins = 0;
  std::uint64_t losses = 0;
  std::uint64_t last_tick = 0;  // of its last non-empty contribution
  double last_size = 0.0;       // norm of that contribution's deltas, as sent
  std::string message;          // its last status message
};

struct SessionResult {
  StopReason reason = StopReason::Stopped;
  std::uint64_t ticks = 0;  // ticks applied
  std::optional<double> goal_distance;
  // Geodesic angle (radians) between the goal actor's root rotation and its target's
  // orientation, when the target has one.
  std::optional<double> goal_orientation_error;
  // The goal actor against everything else at the end, when it has geometry.
  std::optional<VisibilityVerdict> visibility;  // a visibility task's verdict at the end
  std::optional<double> collision_length;
  std::string collision_actor;
  std::size_t crossing_pairs = 0;
  Configuration final_configuration;
  double wall_seconds = 0.0;  // from start-up, agents' joining included
  double tick_seconds = 0.0;  // from the first tick to the stop
  // Contribution round trip: from publishing a state to receiving a due agent's answer.
  std::optional<double> latency_p50_us;
  std::optional<double> latency_p99_us;
  std::vector<AgentReport> agents;
  std::array<std::uint64_t, kRefusalCount> refusals{};
  std::uint64_t accepted = 0;
  std::uint64_t aspect_held_ticks = 0;  // ticks where a chain's joints were held (keep_aspect)
  // The whole path, every actor, at every tick and between ticks (path_check.hpp).
  PathReport path;
  double path_seconds = 0.0;  // spent judging it (off the lockstep critical path)
  std::uint64_t waypoints_reached = 0;
  std::uint64_t controls_applied = 0;
  std::uint64_t controls_refused = 0;
  std::uint64_t moves = 0;  // MoveActor and Reset commands applied: the path jumped
  std::uint64_t resets = 0;
};

// Process exit code for a result: 0 target reached (or, without a goal, max ticks),
// 2 stall (local minimum), 3 max ticks without reaching the goal, 4 no agent, 5 stopped,
// 6 target reached but along a path that collided or lost its support (no success unless the
// scenario says allow_path_collisions).
int exit_code(const Scenario& scenario, const SessionResult& result);
// Whether the result is a success: the target reached along a valid path (or, with
// allow_path_collisions, reached at all).
bool succeeded(const Scenario& scenario, const SessionResult& result);
// The verdict's path and support lines: "collision-free at every tick and between ticks (...)"
// or "collided on the way: N ticks from tick a to b, deepest d mm, bodies A x B".
std::string path_text(const PathReport& path);
std::string support_text(const PathReport& path);

class Session {
 public:
  Session(Scenario scenario, ServerBus& bus, SessionOptions options);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  SessionResult run(const std::atomic<bool>& stop_requested);

  const Scenario& scenario() const { return scenario_; }
  const Blackboard& blackboard() const { return blackboard_; }

 private:
  struct Impl;
  Scenario scenario_;
  ServerBus& bus_;
  SessionOptions options_;
  Blackboard blackboard_;
  std::unique_ptr<Impl> impl_;
};

// Writes a human-readable summary of a finished session.
void print_summary(std::ostream& os, const Scenario& scenario, const SessionResult& result,
                   const std::string& session_id, const std::filesystem::path& results_dir);

}  // namespace dmu
