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

#include "dmu/core/blackboard.hpp"
#include "dmu/core/model.hpp"

namespace dmu {

enum class Mode { Lockstep, Realtime };
std::string_view to_string(Mode m);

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

// The head joints a comfort report classifies (ISO 11226, RULA), by role; an empty name means
// the actor has no such joint.
struct HeadJoints {
  std::string flexion = "head_flexion";    // positive looks down (neck flexion)
  std::string lateral = "head_lateral";    // side bend
  std::string rotation = "head_rotation";  // axial rotation (twist)
};

// A joint's comfort range (radians), inside its URDF limits (the physiological maximum).
struct ComfortRange {
  std::string joint;
  double lower = 0.0, upper = 0.0;
};

// Success of a visibility check (paper §III-IV): from the actor's eye, the segment to the
// target and the cone of radius cone_min around it meet no body, up to the target
// (VisibilityCheck, visibility.hpp, says which bodies count), the target lies in
// the field of view (within field_of_view of the vision axis y_s: what the eyes reach without
// moving the head), the eye is within max_distance of the target across the floor (a working
// place, not a glimpse from the far end of the bay), and the actor collides with nothing (its
// joints are within their limits by construction).
// A point of a link (the tool tip) that must reach a target, optionally with one of the link's
// axes along a direction (the robot's tool square to a wall).
struct ReachTask {
  std::string link = "tool";
  std::array<double, 3> point{0, 0, 0};  // in the link frame
  std::string target;
  std::optional<std::array<double, 3>> axis;                      // unit, link frame
  std::array<double, 3> direction{0, 0, 1};                       // unit, world
  double tolerance = 0.01;                                        // metres
  double orientation_tolerance = 3.0 * std::numbers::pi / 180.0;  // radians
};

struct VisibilityTask {
  std::string actor;
  std::string target;
  std::string eye = "eye";
  double cone_min = 0.02;                                  // metres
  double field_of_view = 35.0 * std::numbers::pi / 180.0;  // radians, half-angle
  std::optional<double> max_distance;                      // metres, horizontal eye → target
  HeadJoints head;
  std::vector<ComfortRange> comfort;  // for the comfort report; joints of the task's actor
  std::optional<ReachTask> reach;     // also reach the target (a robot's tool)
  // Whether the task names head joints whose comfort can be classified (a manikin's).
  bool has_head() const {
    return !head.flexion.empty() || !head.lateral.empty() || !head.rotation.empty();
  }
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
};

// Invalid user input: the message names the file, the place in it and what to change.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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
