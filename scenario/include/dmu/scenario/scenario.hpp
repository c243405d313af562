#pragma once
// A scenario file (YAML) turned into a session set-up. See docs/scenario-format.md.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/blackboard/blackboard.hpp"
#include "dmu/model/model.hpp"
#include "dmu/protocol/messages.hpp"
#include "dmu/tasks/visibility_task.hpp"

namespace dmu {

struct StopCriteria {
  std::uint64_t max_ticks = 10000;
  // Stall: the goal distance has not improved by stall_epsilon within stall_ticks ticks.
  std::uint64_t stall_ticks = 200;
  double stall_epsilon = 1e-6;
};

struct Timing {
  double tick_period = 0.02;      // realtime: seconds per tick
  double agent_timeout = 2.0;     // lockstep: seconds to wait for a due agent's answer
  double startup_timeout = 30.0;  // seconds to wait for the scenario's agents to join
};

// The guide agent (issue 16): a global planner that hands the task's actor intermediate targets
// out of local minima. A scenario's `guide:` block sets it; a scenario that says nothing gets
// one (on_stall) when it has a task and the build has the guide kind; an agent of kind guide
// listed under agents: is the guide (then without a `guide:` block).
enum class GuideWhen {
  Off,      // no guide: a local minimum ends the session
  AtStart,  // it plans once before the others move (and again on a stall)
  OnStall,  // the session asks it when the local agents stall
};
std::string_view to_string(GuideWhen w);

struct GuideSettings {
  GuideWhen when = GuideWhen::Off;
  std::string agent;  // its agent id (empty: no guide)
  // What the session needs to know of it: how long to hold a tick for its answer, what to say
  // when it fails, how many times to ask.
  double budget = 30.0;  // seconds per plan
  std::vector<std::string> planners;
  std::uint64_t attempts = 5;  // plans per session, at most
};

struct Scenario {
  std::string name;
  std::string source;  // file name or "<built-in>", for messages
  Mode mode = Mode::Lockstep;
  double delta_pos = 0.01;  // metres
  double delta_or = 0.01;   // radians
  SceneModel model;
  Configuration start;
  std::vector<AgentSpec> agents;
  std::optional<Goal> goal;
  // Every path is judged (path_check.hpp): every actor at every tick and between ticks, at
  // most path_resolution metres of motion of any point apart (default delta_pos / 4). A task
  // whose path collided, or whose stance lost its support, is no success — unless
  // allow_path_collisions, the paper's own criterion, kept for replaying its figures.
  bool allow_path_collisions = false;
  double path_resolution = 0.0025;
  std::vector<SupportSpec> supports;  // actors[].support
  std::optional<VisibilityTask> visibility;
  std::vector<AspectGuard> aspect_guards;  // actors[].keep_aspect
  // Intermediate targets the database starts with (and goes back to on a reset): kept by the
  // blackboard, so a restarted agent does not start over.
  std::vector<Waypoint> waypoints;
  StopCriteria stop;
  Timing timing;
  GuideSettings guide;
  // The actor the scenario's task is about (the goal's or the visibility task's); empty: none.
  std::string task_actor() const {
    return goal ? goal->actor : visibility ? visibility->actor : std::string();
  }
};

// Invalid user input: the message names the file, the place in it and what to change.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The description of a session of `scenario`, agents sorted by id (the summation order).
SessionDescription describe(const Scenario& scenario, const std::string& session_id);

// Mesh files named in the scenario are found relative to `base_dir`.
Scenario parse_scenario(const std::string& yaml_text, const std::string& source,
                        const std::filesystem::path& base_dir = ".");
Scenario load_scenario(const std::filesystem::path& file);

// The scenarios compiled in (scenarios/*.yaml of the source tree), by name, and the files they
// name (the manikin's URDF), by the path they are named with. The main job runs
// kDefaultScenario when no file is given.
inline constexpr std::string_view kDefaultScenario = "trap-visibility";
const std::map<std::string, std::string>& builtin_scenarios();
const std::map<std::string, std::string>& builtin_files();
// Throws ScenarioError for an unknown name.
Scenario builtin_scenario(std::string_view name = kDefaultScenario);

}  // namespace dmu
