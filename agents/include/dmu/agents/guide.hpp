#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/planning/planner.hpp"

namespace dmu {

// The guide (issue 16): a global planner among the local agents. Asked for a plan — by the
// first state when the session asks at the start, or by a new StateData::help_requests when
// the local agents stall — it plans, with OMPL (planning/planner.hpp), a collision-free path
// for its actor's DOFs from the state's configuration to the task's target, and hands it to
// the blackboard as intermediate targets: the same waypoints an operator places, which the
// attraction agent heads for one after the other while repulsion keeps clearance. It never
// moves a DOF itself. Its answer to a request carries guide_solved (1 or 0), guide_seconds,
// guide_waypoints, guide_clearance and guide_request (diagnostic_keys.hpp); the session holds
// the tick until that answer comes.
//
// A long path is handed over a part at a time: at most `ahead` of its targets are in the
// database at once, the next ones follow as those are reached (the database keeps at most
// Limits::max_waypoints).
struct GuideParams {
  PlanOptions options;
  PlanGoal goal;
  double spacing = 0.1;       // metres between two targets, at most
  std::size_t ahead = 16;     // targets in the database at once, at most
  bool orientations = false;  // the targets carry the path's root rotation (an SE3 plan)
  std::vector<std::string> support_links;  // the actor's, standing at every state
  // Clearance the plan keeps where it can (metres; 0: none): what the local agents keep, so
  // that repulsion does not hold the actor back from its targets.
  double margin = 0.0;
};

// The scene as a guide plans in it: the actor's support links may touch the static bodies.
SceneModel planning_model(const SceneModel& model, std::size_t actor,
                          const std::vector<std::string>& support_links);

class GuideAgent final : public AgentAlgorithm {
 public:
  GuideAgent(const SessionDescription& d, std::string id, std::size_t actor,
             std::vector<std::size_t> dofs, GuideParams params);
  void compute(const StateData& state, Contribution& out) override;
  std::string status_message() const override { return status_; }
  // The whole planned way, as a polyline through its targets (the viewer draws it in the
  // kind's line colour; the database holds only the next few targets).
  void display(const StateData& state, std::vector<ContactSegment>& lines) const override;

  // The last plan's outcome (empty before the first).
  const std::optional<PlanResult>& last_plan() const { return last_; }
  // The intermediate targets the last plan made, in order (placed or still to place).
  const std::vector<Waypoint>& targets() const { return targets_; }

 private:
  void plan(const StateData& state, Contribution& out);
  // Whether the actor's DOFs `q` are at the goal in the planned DOFs already.
  bool at_goal(const std::vector<double>& q) const;
  // The actor's root position (x, y, z it has; 0 for those it has not) from its DOF values.
  Eigen::Vector3d root_position(const std::vector<double>& q) const;
  void place(const StateData& state, Contribution& out);

  SceneModel model_;
  std::string id_;
  std::size_t actor_;
  std::vector<std::size_t> dofs_;
  GuideParams params_;
  double delta_pos_ = 0.01, delta_or_ = 0.01;
  std::optional<std::uint64_t> answered_;  // the help_requests it last planned for
  std::uint64_t resets_ = 0;
  std::optional<PlanResult> last_;
  std::vector<Waypoint> targets_;
  std::size_t next_ = 0;  // the first of targets_ not placed yet
  std::string status_;
  // Whether a configuration keeps params_.margin (empty when the margin is 0).
  std::function<bool(const Configuration&)> margin_check_;
};

// The targets a path makes: its states resampled so that two consecutive ones are at most
// `spacing` metres (position) and 4 * delta_or (rotation) apart, the start left out. Each
// target's tolerance is half its distance to the next one but no more than the path's
// `clearance`, and at least 2 delta_pos.
std::vector<Waypoint> path_targets(const Actor& actor, const std::vector<std::size_t>& dofs,
                                   const std::vector<double>& current_root,
                                   const std::vector<std::vector<double>>& path, double spacing,
                                   double delta_pos, double delta_or, double clearance,
                                   bool orientations, const std::string& label);

struct AgentKind;
AgentKind guide_kind();

}  // namespace dmu
