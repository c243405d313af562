#pragma once
// The agent kinds this build knows, each with its parameter schema, what a viewer draws of it
// and its factory. The scenario parser checks every agent's params against its kind's schema
// (so that `dmu-blackboard --check` refuses a misspelt or ill-typed parameter with its line),
// dmu-agent builds its algorithm through it, `dmu-agent --list-kinds` and `KIND --help` print
// it, and the contract test runs over every entry. The list is explicit (kinds.cpp): a kind
// that registered itself from a static initialiser would be dropped by the linker from a
// static library nobody references.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/agents/algorithm.hpp"

namespace dmu {

enum class ParamType {
  Number,     // a finite number (min/max below)
  Integer,    // a whole number (min/max below)
  Flag,       // true or false
  Choice,     // one of `choices`
  Name,       // a name (of a target, an actor, a link: the factory checks that it exists)
  Text,       // any text
  Names,      // a list of names
  Vector3,    // [x, y, z], finite numbers
  NumberMap,  // a mapping of names (DOFs) to finite numbers
  RangeMap,   // a mapping of names (joints) to [low, high], finite numbers
};
std::string_view to_string(ParamType t);

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Number;
  std::string unit;  // as the scenario writes it: "m", "deg", "" (none)
  // Bounds on a Number or Integer (on each number of a Vector3, NumberMap or RangeMap);
  // `*_open`: the bound itself is refused.
  std::optional<double> min, max;
  bool min_open = false, max_open = false;
  // What a value must be, when the type and range say it badly ("a button number 0..63");
  // errors and the help say this instead.
  std::string expects;
  std::vector<std::string> choices;  // Choice
  // The value when the parameter is absent: a number (default_value), or what it depends on
  // (default_text, e.g. "delta_pos / 2"); neither and not required: nothing (the feature is
  // off).
  std::optional<double> default_value;
  std::string default_text;
  bool required = false;
  std::string example;  // YAML of a valid value: what the contract test gives a required one
  std::string help;     // one line
};

// Which of the actor's DOFs an agent of the kind may be given (checked at parse time).
enum class DofUse {
  Any,             // root DOFs and joints
  Joints,          // joints only (not the root x, y, z, roll, pitch, yaw/theta)
  RevoluteJoints,  // rotational joints only
  Root,            // root DOFs only (x, y, z, roll, pitch, yaw / theta)
};

// What a viewer draws of an agent of the kind, besides its contribution: the kind says, so that
// the viewer names no kind.
struct ConeView {  // the sight cone from an eye link to a target
  std::size_t actor = 0;
  std::size_t eye_link = 0;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double radius = 0.0;  // at the target, until the agent reports AgentDisplay::cone_radius
};
struct ComfortView {  // a joint's comfort range
  std::size_t actor = 0;
  std::size_t dof = 0;
  double lower = 0.0, upper = 0.0;  // radians
};
// The plots of the viewer's page, by their names in the state message's "metrics"
// (viewer/PROTOCOL.md).
namespace viewer_metrics {
// Those the kinds feed (PlottedMetric):
inline constexpr std::string_view collision_length = "collision_length";  // m
inline constexpr std::string_view distance = "distance";  // m; the goal's own when there is one
inline constexpr std::array<std::string_view, 2> fed = {collision_length, distance};
// The first cone's radius (AgentDisplay::view_cone and cone_radius), m.
inline constexpr std::string_view cone_radius = "cone_radius";
}  // namespace viewer_metrics
// A diagnostic of the kind that a plot of the viewer shows, from the agents' displays of the last
// 1.5 s.
struct PlottedMetric {
  std::string_view diagnostic;  // one the kind writes (diagnostic_keys.hpp)
  std::string_view metric;      // the plot: one of viewer_metrics::fed
  // Several agents feeding the plot: their values summed, or the first agent's that has one.
  enum class Combine { Sum, First } combine = Combine::First;
};
struct AgentDisplay {
  bool contact_lines = false;           // AgentAlgorithm::display() fills lines (contacts, a path)
  std::uint32_t line_color = 0xff3030;  // 0xRRGGBB: how the viewer draws those lines
  std::vector<PlottedMetric> metrics;
  // The cone of description.agents[agent]; throws AgentConfigError for bad params.
  std::function<ConeView(const SessionDescription&, std::size_t agent)> view_cone;
  // The diagnostic (> 0) that sizes the cone once the agent reports it; empty: the cone keeps
  // view_cone's radius.
  std::string_view cone_radius;
  // The comfort ranges of its joints; throws AgentConfigError for bad params.
  std::function<std::vector<ComfortView>(const SessionDescription&, std::size_t agent)> comfort;
};

using AgentFactory =
    std::function<std::unique_ptr<AgentAlgorithm>(const SessionDescription&, const AgentSpec&)>;

struct AgentKind {
  std::string name;
  std::string summary;  // one line
  DofUse dofs = DofUse::Any;
  std::vector<ParamSpec> params;
  AgentDisplay display;
  // Builds the algorithm; throws AgentConfigError. Empty: the kind runs in another process
  // (`runs_in`), never in dmu-agent.
  AgentFactory make;
  std::string runs_in;
  // For a kind that runs elsewhere: reads description.agents[agent]'s params as its process
  // will (dmu-blackboard --check); throws AgentConfigError.
  std::function<void(const SessionDescription&, std::size_t agent)> check;
  // It acts only when the session asks (a new StateData::help_requests: the guide), and
  // answers other states with nothing.
  bool on_request = false;
};

// Every kind of this build, sorted by name.
const std::vector<AgentKind>& agent_registry();
const AgentKind* find_agent_kind(std::string_view name);
const ParamSpec* find_param(const AgentKind& kind, std::string_view name);

struct ParamProblem {
  YAML::Node node;  // where it is (its Mark()), or the params mapping itself
  std::string message;
};
// The first way `params` (a mapping, or an undefined node when the agent has none) breaks the
// schema: an unknown key (with the nearest known one), a missing required one, a wrong type, a
// value that is not finite or out of range.
std::optional<ParamProblem> check_params(const AgentKind& kind, const YAML::Node& params);

// " (did you mean 'x'?)" for the candidate nearest to `word` by edit distance, when it is
// near enough to be a misspelling (at most a third of the word's letters wrong); else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);
std::size_t edit_distance(std::string_view a, std::string_view b);

// `dmu-agent KIND --help`: the summary, the DOFs it takes and one line per parameter.
std::string describe_kind(const AgentKind& kind);
// One parameter's range, e.g. "> 0", "[1, 10]", "" when unbounded.
std::string range_text(const ParamSpec& p);

}  // namespace dmu
