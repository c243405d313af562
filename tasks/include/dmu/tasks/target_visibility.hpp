#pragma once
// The visibility task (paper §III-IV): the target seen from the actor's eye through a clear
// cone, in the field of view, from a working distance, the actor clear of the scene (and, for
// a robot's tool, the target reached) — VisibilityCheck's verdict.

#include <optional>
#include <string>

#include "dmu/model/model.hpp"
#include "dmu/tasks/task.hpp"
#include "dmu/tasks/visibility_check.hpp"
#include "dmu/tasks/visibility_task.hpp"

namespace dmu {

class TargetVisibility : public Task {
 public:
  // Throws what VisibilityCheck throws for a task that does not fit the model.
  TargetVisibility(const SceneModel& model, VisibilityTask task);

  const std::string& actor() const override { return task_.actor; }
  TaskJudgement judge(std::uint64_t tick, const Configuration& q, TaskResult& record) override;
  // The visibility agent's cone radius (its diagnostic cone_radius), recorded with each tick.
  void observe(const Contribution& accepted) override;
  std::optional<double> kept_report() const override { return cone_radius_; }
  void restore_kept_report(std::optional<double> value) override { cone_radius_ = value; }
  void conclude(const Configuration& q, TaskResult& result) const override;
  void write_summary(std::ostream& out, const TaskResult& result) const override;

 private:
  VisibilityTask task_;
  VisibilityCheck check_;
  std::size_t actor_;
  std::optional<std::size_t> x_, y_;  // the actor's root position, for the report's top view
  std::optional<double> cone_radius_;
};

}  // namespace dmu
