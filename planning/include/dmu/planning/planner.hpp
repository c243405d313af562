#pragma once
// A global path for one actor, planned with OMPL in the configuration space of some of its DOFs
// (the guide agent's algorithm, issue 16). Validity is the project's own collision model: a
// state is valid when ActorCollision::evaluate sees no crossing (the criterion every verdict
// uses), a motion when ActorCollision::sweep at the resolution sees none. The other DOFs of the
// actor, and every other actor, stay at the start configuration. No DDS, no agent in here.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dmu/model/model.hpp"

namespace dmu {

// Which space the planned DOFs make (chosen from their names and kinds, plan_space()).
enum class PlanSpaceKind {
  SE3,         // x, y, z, roll, pitch, yaw of a rigid part's root
  SE2,         // x, y and yaw / theta of a mobile base
  RealVector,  // any other set (joints with their URDF limits; x, y without a yaw; ...)
};
std::string to_string(PlanSpaceKind k);

// Where the plan must end. Either a configuration of the planned DOFs (`state`, their order),
// or a region: the actor's root position within `radius` of `point` (in the position DOFs the
// planned set has: x, y and z when it has z), and, when `face` is set and the set has a yaw,
// facing the point in the horizontal plane within `face_tolerance`.
struct PlanGoal {
  std::optional<std::vector<double>> state;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double radius = 0.0;  // metres (> 0 for a region)
  bool face = false;
  double face_tolerance = 0.5;  // radians
};

// OMPL's geometric planners this library knows by name (RRTConnect, RRT, BiTRRT, KPIECE1,
// BKPIECE1, LBKPIECE1, PRM, LazyPRM, SBL, EST, BITstar, ...). A name may be followed by a
// valid-state sampler and by OMPL parameters of the planner, NAME[:SAMPLER][:PARAM=VALUE]...,
// SAMPLER one of uniform, bridge, obstacle, gaussian, retract (colliding samples retracted along
// the collision length's gradient; used by the planners that draw valid states, PRM's roadmap
// for one): PRM:bridge, PRM:retract, RRTConnect:range=2.
std::vector<std::string> known_planners();
// Throws PlanError for a name (or sampler) that is not known, listing the known ones: for a
// scenario's parameters, checked before any plan.
void check_planners(const std::vector<std::string>& planners);
// The portfolio plan_path runs when PlanOptions::planners is empty: two RRTConnect searches (see
// planners.cpp for why; measured in docs/benchmarks.md, section Planning).
std::vector<std::string> default_planners();

struct PlanOptions {
  // OMPL geometric planners by name (known_planners()); several run in parallel threads, one
  // OMPL set-up each on the shared collision model, and the first exact solution is taken (a
  // portfolio). Empty: default_planners().
  std::vector<std::string> planners = {};
  double time_budget = 30.0;  // seconds of wall-clock time for the planners
  // Seconds for simplification and the clearance push after a solution (negative: a tenth of
  // the time budget, within 1..5 s). Both end earlier when nothing more improves.
  double polish_budget = -1.0;
  // OMPL's random seed (ompl::RNG::setSeed before each plan). One planner alone repeats its
  // plan for a seed; a portfolio does not (its threads draw their samplers' seeds in the order
  // they start). RNGs OMPL made before the first plan of the process are not reseeded.
  std::uint32_t seed = 1;
  bool simplify = true;  // shortcut and smooth the path (OMPL's PathSimplifier)
  // Push the simplified path away from obstacles: the interior states near its narrowest place
  // move up the clearance gradient while their clearance grows and their motions stay valid.
  // A path with less clearance than the planner's raw one is never handed out (the raw path,
  // pushed or not, is taken instead).
  bool clearance = true;
  // Motion-validation resolution: no point of the actor's bodies moves more than this between
  // two checked states (metres; the session's path_resolution is the natural choice).
  double resolution = 0.0025;
  // The planners' own motion checks, coarser (0 or less: 8 x resolution): most of a plan's
  // time goes into checking motions, and a motion that passes at the search resolution but
  // not at the resolution is rare (an obstacle thinner than the step). Every motion of the
  // path found is then swept at `resolution`, and one that fails is planned again between its
  // two states at `resolution` (PlanResult::repairs).
  double search_resolution = 0.0;
  // A further condition on a valid state, given every actor's configuration (a manikin standing
  // on its supports, PathMonitor::supported); the states of a motion are checked against it at
  // the resolution too. Called from the planning threads at once: it must be thread-safe.
  // Empty: none.
  std::function<bool(const Configuration&)> also_valid;
  // Polish by a fixed amount of work (OMPL's simplifyMax, every clearance pass) instead of
  // polish_budget's time: a single seeded planner then gives the same path however loaded the
  // machine is (a lockstep session's guide). The planners' own budget is still time.
  bool fixed_work = false;
  // Progress: called about every 0.1 s while the planners run, from the thread that called
  // plan_path (the planners have their own), with the seconds spent.
  std::function<void(double seconds)> progress;
};

struct PlanResult {
  bool solved = false;
  PlanSpaceKind space = PlanSpaceKind::RealVector;
  std::vector<std::size_t> dofs;  // the planned DOFs (indices into the actor's)
  // States of the planned DOFs, start first: straight joint-space motions between consecutive
  // ones are collision-free (ActorCollision::sweep at the resolution), as the agents move. It
  // ends at the goal: a goal state's values (an SE3's rotation may come in the other
  // roll/pitch/yaw chart, the one nearest the path, so that the last motion stays short), or
  // a state inside the region.
  std::vector<std::vector<double>> path;
  std::vector<std::vector<double>> raw_path;  // the planner's own path, before any polish
  std::string planner;   // the one whose solution was taken (or those tried, comma-separated)
  double seconds = 0.0;  // planning, simplification and clearance included
  double planning_seconds = 0.0;  // the planners alone (until the first solution or the budget)
  // The smallest distance to anything along the raw path and along `path` (m): at the states
  // and at points of the motions between them at most 1/256 of the raw path's motion apart
  // (and no closer than the resolution).
  double raw_min_clearance = 0.0;
  double min_clearance = 0.0;
  std::size_t repairs = 0;  // motions planned again at the resolution (see search_resolution)
  std::string message;      // why not solved ("not reached within 30 s (planner RRTConnect)")
};

// Invalid input to plan_path (no such DOF, an empty set, a planner OMPL does not have, a start
// that collides); the message says what to fix.
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The space the DOFs make for the actor (an SE3 needs all six root DOFs, an SE2 x, y and a yaw).
PlanSpaceKind plan_space(const Actor& actor, const std::vector<std::size_t>& dofs);

// The actor's DOFs a guide plans when none are named: the root DOFs (all of them; SE3 or SE2),
// or, for an actor without root DOFs, its joints.
std::vector<std::size_t> default_plan_dofs(const Actor& actor);

// Plans for model.actors[actor] from `start` (every actor's configuration). Thread-safe for
// distinct calls; throws PlanError for invalid input (the message says what to fix).
// An unsolved plan is not an error: solved = false and `message` say it. The first call lowers
// OMPL's console log to warnings (ompl::msg::setLogLevel), once per process.
PlanResult plan_path(const SceneModel& model, std::size_t actor,
                     const std::vector<std::size_t>& dofs, const Configuration& start,
                     const PlanGoal& goal, const PlanOptions& options);

// The smallest clearance along a path of the planned DOFs (the others at `start`): at its states
// and at points of the straight joint-space motions between them at most `spacing` metres of
// motion apart (ActorCollision::motion_bound); 0 where it touches or crosses anything.
double path_min_clearance(const SceneModel& model, std::size_t actor,
                          const std::vector<std::size_t>& dofs, const Configuration& start,
                          const std::vector<std::vector<double>>& path, double spacing);

}  // namespace dmu
