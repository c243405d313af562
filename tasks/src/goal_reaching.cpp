#include "dmu/tasks/goal_reaching.hpp"

#include <iomanip>
#include <numbers>
#include <stdexcept>

#include "dmu/model/orientation.hpp"

namespace dmu {

GoalReaching::GoalReaching(const SceneModel& model, Goal goal, const ActorCollision* collision)
    : model_(model), goal_(std::move(goal)), collision_(collision) {
  const auto actor = model_.actor_index(goal_.actor);
  const auto target = model_.target_index(goal_.target);
  if (!actor || !target)
    throw std::invalid_argument("goal: unknown actor '" + goal_.actor + "' or target '" +
                                goal_.target + "'");
  actor_ = *actor;
  const Actor& a = model_.actors[actor_];
  x_ = a.dof_index("x");
  y_ = a.dof_index("y");
  z_ = a.dof_index("z");
  target_oriented_ = model_.targets[*target].orientation.has_value();
}

TaskJudgement GoalReaching::judge(std::uint64_t tick, const Configuration& q, TaskResult& record) {
  const double distance = goal_distance(model_, q, goal_);
  last_distance_ = distance;
  GoalSample sample;
  sample.tick = tick;
  sample.distance = distance;
  if (collision_) sample.collision_length = collision_->evaluate(q).length;
  const auto& aq = q[actor_];
  if (x_) sample.x = aq[*x_];
  if (y_) sample.y = aq[*y_];
  if (z_) sample.z = aq[*z_];
  record.goal_samples.push_back(sample);

  const double orientation_error = goal_orientation_error(model_, q, goal_);
  TaskJudgement j;
  // Position and orientation together, an orientation tolerance weighing as much as a
  // position tolerance: a part turning toward its goal is making progress.
  j.progress = distance + goal_.tolerance / goal_.orientation_tolerance * orientation_error;
  j.achieved = distance <= goal_.tolerance && orientation_error <= goal_.orientation_tolerance &&
               (!collision_ || !collision_->evaluate(q).colliding());
  return j;
}

void GoalReaching::conclude(const Configuration& q, TaskResult& result) const {
  result.goal_distance = goal_distance(model_, q, goal_);
  if (target_oriented_) result.goal_orientation_error = goal_orientation_error(model_, q, goal_);
}

void GoalReaching::write_summary(std::ostream& out, const TaskResult& result) const {
  if (result.goal_distance) out << "goal_distance: " << *result.goal_distance << "\n";
  if (result.goal_orientation_error)
    out << "goal_orientation_error_deg: " << *result.goal_orientation_error * 180 / std::numbers::pi
        << "\n";
}

void GoalReaching::write_progress(std::ostream& out) const {
  out << std::setprecision(4) << ", distance to target " << last_distance_ << " m";
}

}  // namespace dmu
