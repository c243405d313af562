#pragma once
// The blackboard's session loop: publishes the description and a state per tick, collects
// contributions through a ServerBus, arbitrates with Blackboard, and stops on target reached,
// max ticks, stall or request. Lockstep or realtime; no DDS in here.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "dmu/blackboard/blackboard.hpp"
#include "dmu/model/path_check.hpp"
#include "dmu/protocol/bus.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/tasks/task.hpp"

namespace dmu {

enum class StopReason { TargetReached, MaxTicks, Stall, Stopped, NoAgents };
std::string_view to_string(StopReason r);

struct SessionResult;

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
  // Writes the task's report into results_dir when the session ends (the report library's
  // write_task_report, given by dmu-blackboard: the session knows no report format); empty:
  // none. Its exceptions become a warning in the log.
  std::function<void(const std::filesystem::path& dir, const Scenario& scenario,
                     const SessionResult& result)>
      write_report;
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

// The task's verdict and figures (TaskResult: goal_distance, visibility, the samples), and
// the session's own.
struct SessionResult : TaskResult {
  StopReason reason = StopReason::Stopped;
  std::uint64_t ticks = 0;  // ticks applied
  // The goal actor (else the first with a body) against everything else at the end.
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
  // Why the session stopped, when the reason alone does not say it (a guide that found no
  // path: "not reached within 30 s (planner RRTConnect): ..."); empty: to_string(reason).
  std::string stop_detail;
};

// The result line: stop_detail, else the reason.
std::string result_text(const SessionResult& result);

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

}  // namespace dmu
