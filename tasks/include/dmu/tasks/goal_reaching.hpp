#pragma once
// The goal-reaching task: an actor's position (and, when its target has one, orientation) to
// its target within the goal's tolerances, and the actor clear of the scene there.

#include <optional>
#include <string>

#include "dmu/model/model.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/tasks/task.hpp"

namespace dmu {

class GoalReaching : public Task {
 public:
  // `collision`: the goal actor against the scene, when it has bodies (else nullptr: it
  // cannot collide); both must outlive the task.
  GoalReaching(const SceneModel& model, Goal goal, const ActorCollision* collision);

  const std::string& actor() const override { return goal_.actor; }
  TaskJudgement judge(std::uint64_t tick, const Configuration& q, TaskResult& record) override;
  void conclude(const Configuration& q, TaskResult& result) const override;
  void write_summary(std::ostream& out, const TaskResult& result) const override;
  void write_progress(std::ostream& out) const override;

 private:
  const SceneModel& model_;
  Goal goal_;
  const ActorCollision* collision_;
  std::size_t actor_;
  std::optional<std::size_t> x_, y_, z_;  // the goal actor's position DOFs
  bool target_oriented_;
  double last_distance_ = 0.0;
};

}  // namespace dmu
