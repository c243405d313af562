#pragma once
// The session journal: a session written tick by tick into an SQLite database (WAL mode), so
// that a killed blackboard can resume from the last committed tick and a session can be
// exported and analysed afterwards. Pure logic and SQLite; no DDS, no clock of the loop.
//
// Commit rule: commit_tick(state k) makes durable, in one transaction, the state k and every
// contribution, control and event recorded since the previous commit. After a SIGKILL a reader
// sees every committed tick and nothing of the one being written. Records carry their own tick:
// an event raised while the agents compute tick k is committed with tick k + 1.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/blackboard/blackboard.hpp"
#include "dmu/protocol/messages.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {

// A file that cannot be used as the journal asked for: the message names the file and says
// what to do (not a journal, a newer schema, another session's, an ended session...).
class JournalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The schema this build writes and reads (PRAGMA user_version of the file).
inline constexpr int kJournalSchemaVersion =
    4;  // 2: waypoint orientations, 3: contribution weights, 4: the guide's help requests

struct JournalActor {
  std::string name;
  std::vector<std::string> dofs;  // the order of the actor's values in every configuration
};

struct JournalAgent {
  std::string id;
  std::string kind;
  std::string actor;
};

// What is fixed for the whole session: enough to rebuild the scenario (its YAML text, and the
// folder its mesh files are named relative to) and to read the journal without it.
struct JournalSession {
  std::string session_id;
  std::string scenario_name;
  std::string scenario_source;    // the file it was read from, or "<built-in>"
  std::string scenario_text;      // the YAML as read: parse_scenario(text, source, base_dir)
  std::string scenario_base_dir;  // parse_scenario's base_dir
  // The command line's overrides of the scenario (dmu-blackboard --mode, --tick-period, --hold).
  Mode mode = Mode::Lockstep;
  double tick_period = 0.02;
  bool hold_for_start = false;
  double delta_pos = 0.0;  // at the start; later values are in every tick
  double delta_or = 0.0;
  std::chrono::system_clock::time_point started{};
  std::vector<JournalActor> actors;  // the layout of every configuration
  std::vector<JournalAgent> agents;  // in id order (the summation order, StateData::due's)
};

// The session part of a journal for `scenario`: everything but scenario_text,
// scenario_base_dir and hold_for_start, which the scenario does not know. Agents sorted by id;
// started = now.
JournalSession journal_session(const Scenario& scenario, const std::string& session_id);

// What the session loop (session.cpp, run()) keeps across ticks besides the blackboard's
// database, as it stands when state k is published: a resumed loop that starts from these
// publishes state k and goes on as the uninterrupted one would.
struct SessionLoopState {
  // Stall tracking: the best progress measure so far and when it was reached; without a goal,
  // the tick since which the configuration has not changed (it equals the state's then).
  std::optional<double> best;
  std::uint64_t best_tick = 0;
  std::uint64_t unchanged_since = 0;
  // SessionResult tallies that decide the outcome or the summary.
  std::uint64_t path_collision_ticks = 0;
  std::optional<std::uint64_t> first_path_collision;
  std::uint64_t aspect_held_ticks = 0;
  std::uint64_t waypoints_reached = 0;
  std::uint64_t controls_applied = 0;
  std::uint64_t controls_refused = 0;
  // ε_c as the visibility agent last reported it (a visibility task's view samples).
  std::optional<double> cone_radius;
  // Local minima the guide agent was asked about (StateData::help_requests).
  std::uint64_t help_requests = 0;
  friend bool operator==(const SessionLoopState&, const SessionLoopState&) = default;
};

struct AgentSetting {
  std::string id;
  std::uint32_t rate = 1;
  bool paused = false;
  friend bool operator==(const AgentSetting&, const AgentSetting&) = default;
};

// One committed tick: the state as published (without the due list: who is due depends on who
// is alive, and agents come back by themselves) and what a resume needs besides.
struct JournalTick {
  std::uint64_t tick = 0;
  Configuration q;
  double delta_pos = 0.0;
  double delta_or = 0.0;
  std::vector<Waypoint> waypoints;
  std::uint64_t moves = 0;
  std::uint64_t resets = 0;
  bool running = true;
  std::vector<AgentSetting> agents;       // in id order
  std::vector<std::string> contributors;  // agents whose contributions produced this state
  SessionLoopState loop;
  std::chrono::system_clock::time_point committed{};
};

struct JournalControl {
  ControlData control;
  std::uint64_t tick = 0;  // the tick it was applied at (or refused at)
  bool applied = false;
  std::string answer;  // what was done, or why it was refused
};

struct JournalEnd {
  std::string result;  // to_string(StopReason)
  int exit_code = 0;
  std::optional<std::uint64_t> last_tick;
  std::chrono::system_clock::time_point ended{};
};

// The writing end. One per journal file: it holds SQLite's write lock from commit to commit,
// so a second writer is refused ("being written by another process"); the lock dies with the
// process. Not thread-safe: the session loop's thread only.
class Journal {
 public:
  // A new journal. Throws JournalError when the file exists (a journal is never overwritten)
  // or cannot be created.
  static Journal create(const std::filesystem::path& file, const JournalSession& session);
  // Goes on writing the journal of session `session_id` after its last committed tick. Throws
  // JournalError for a file that is not a journal, a newer schema, another session's journal
  // or a session that has ended.
  static Journal resume(const std::filesystem::path& file, std::string_view session_id);

  Journal(Journal&&) noexcept;
  Journal& operator=(Journal&&) noexcept;
  // What was recorded but not committed is rolled back: it belongs to no committed tick.
  ~Journal();

  const std::filesystem::path& file() const;
  const JournalSession& session() const;
  std::optional<std::uint64_t> last_committed_tick() const;

  // Recorded into the transaction of the next commit_tick. Contributions and events must be
  // of this journal's session (std::invalid_argument).
  void record_contribution(const Contribution& c);
  void record_control(const ControlData& c, std::uint64_t tick, bool applied,
                      std::string_view answer);
  void record_event(const EventData& e);

  // Commits `state` (its tick, q, deltas, waypoints, moves, resets, running), the agents' rates
  // and paused flags, the contributors (indices into the session's agents) and the loop's
  // state, with everything recorded since the last commit. Ticks come one after the other;
  // the last committed tick may be committed again (a held session's tick 0 after a control,
  // the final state), which replaces it. Throws std::invalid_argument for a state that does
  // not fit the session (another session, configuration layout, agents), std::logic_error
  // for a tick out of order, JournalError when SQLite fails (nothing of the tick is kept).
  void commit_tick(const StateData& state, const std::vector<AgentSpec>& agents,
                   const std::vector<std::size_t>& contributors, const SessionLoopState& loop);

  // Marks the session ended and commits whatever is recorded (the final events) with it.
  void end_session(std::string_view result, int exit_code);

 private:
  struct Impl;
  explicit Journal(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The reading end; any number, in any process, also while the writer is running (WAL): each
// call reads one committed snapshot. Throws JournalError from the constructor for a missing
// file, a file that is not a journal or a newer schema, and (when expected_session is given)
// another session's journal.
class JournalReader {
 public:
  explicit JournalReader(const std::filesystem::path& file,
                         std::optional<std::string_view> expected_session = std::nullopt);
  JournalReader(JournalReader&&) noexcept;
  JournalReader& operator=(JournalReader&&) noexcept;
  ~JournalReader();

  const JournalSession& session() const;
  std::optional<JournalEnd> end() const;
  std::optional<std::uint64_t> first_tick() const;
  std::optional<std::uint64_t> last_tick() const;  // the last committed one; empty: none yet
  std::uint64_t tick_count() const;

  // Empty for a tick the journal does not hold.
  std::optional<JournalTick> state_at(std::uint64_t tick) const;
  // By their own tick, from..to inclusive, in the order recorded.
  std::vector<Contribution> contributions(std::uint64_t from, std::uint64_t to) const;
  std::vector<JournalControl> controls(std::uint64_t from, std::uint64_t to) const;
  std::vector<EventData> events(std::uint64_t from, std::uint64_t to) const;

  // The columns of results/trajectory.csv (tick, every DOF as actor.dof in the shortest digits
  // that read back to the same double, ';'-separated contributors), a row per committed tick.
  void export_trajectory(std::ostream& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dmu
