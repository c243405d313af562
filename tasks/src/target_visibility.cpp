#include "dmu/tasks/target_visibility.hpp"

#include <algorithm>
#include <numbers>

#include "dmu/protocol/diagnostic_keys.hpp"

namespace dmu {

TargetVisibility::TargetVisibility(const SceneModel& model, VisibilityTask task)
    : task_(std::move(task)), check_(model, task_), actor_(*model.actor_index(task_.actor)) {
  const Actor& actor = model.actors[actor_];
  x_ = actor.dof_index("x");
  y_ = actor.dof_index("y");
}

TaskJudgement TargetVisibility::judge(std::uint64_t tick, const Configuration& q,
                                      TaskResult& record) {
  const VisibilityVerdict v = check_.evaluate(q);
  ViewSample sample;
  sample.tick = tick;
  sample.segment_free = v.segment_free;
  sample.cone_free = v.cone_free;
  sample.collision_free = v.collision_free;
  sample.in_view = v.in_view;
  sample.cone_length = v.cone_length;
  sample.collision_length = v.collision_length;
  sample.gaze_angle = v.gaze_angle;
  sample.eye_distance = v.eye_distance;
  sample.cone_radius = cone_radius_;
  if (x_) sample.x = q[actor_][*x_];
  if (y_) sample.y = q[actor_][*y_];
  record.view_samples.push_back(sample);

  // Progress: the cone's and the actor's collision lengths, the gaze angle beyond the field of
  // view and the distance beyond the working one going down (and a robot's tool coming to the
  // target).
  const double beyond_reach =
      task_.max_distance ? std::max(0.0, v.eye_distance - *task_.max_distance) : 0.0;
  TaskJudgement j;
  j.progress = v.cone_length + v.collision_length + (v.segment_free ? 0.0 : 1.0) +
               std::max(0.0, v.gaze_angle - task_.field_of_view) + beyond_reach +
               v.reach_position_error + 0.1 * v.reach_orientation_error;
  j.achieved = v.success();
  return j;
}

void TargetVisibility::observe(const Contribution& accepted) {
  for (const auto& [name, value] : accepted.diagnostics)
    if (name == diagnostic_keys::cone_radius) cone_radius_ = value;
}

void TargetVisibility::conclude(const Configuration& q, TaskResult& result) const {
  result.visibility = check_.evaluate(q);
}

void TargetVisibility::write_summary(std::ostream& out, const TaskResult& result) const {
  if (!result.visibility) return;
  const VisibilityVerdict& v = *result.visibility;
  out << "visible: " << (v.visible() ? "true" : "false") << "\n";
  if (task_.reach)
    out << "reached: " << (v.reached ? "true" : "false") << "\n"
        << "reach_position_error: " << v.reach_position_error << "\n"
        << "reach_orientation_error_deg: " << v.reach_orientation_error * 180 / std::numbers::pi
        << "\n";
  out << "segment_free: " << (v.segment_free ? "true" : "false") << "\n"
      << "cone_free: " << (v.cone_free ? "true" : "false") << "\n"
      << "in_view: " << (v.in_view ? "true" : "false") << "\n"
      << "within_reach: " << (v.within_reach ? "true" : "false") << "\n"
      << "gaze_angle_deg: " << v.gaze_angle * 180 / std::numbers::pi << "\n"
      << "eye_distance: " << v.eye_distance << "\n"
      << "cone_length: " << v.cone_length << "\n"
      << "blocked_by: [";
  for (std::size_t i = 0; i < v.blockers.size(); ++i) out << (i ? ", " : "") << v.blockers[i];
  out << "]\n";
}

}  // namespace dmu
