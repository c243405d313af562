#pragma once
// A session's task (paper §IV: a goal to reach, a target to see from a working place): what
// success is, what is recorded at every tick, and the verdict at the end. The session loop
// judges the database's configuration through it once per tick and names no task; a new task
// is a class here and a line where the session makes its task (session.cpp, make_task).

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "dmu/model/model.hpp"
#include "dmu/protocol/messages.hpp"
#include "dmu/tasks/samples.hpp"
#include "dmu/tasks/visibility_check.hpp"

namespace dmu {

// What a task says of a configuration.
struct TaskJudgement {
  bool achieved = false;  // the success criterion holds
  // How far the task is from success, falling as it comes closer: a session whose progress
  // has not fallen by stall_epsilon within stall_ticks ticks is in a local minimum.
  double progress = 0.0;
};

// A task's part of a session's result: its verdict at the end and its figures at every tick
// (for its report).
struct TaskResult {
  std::optional<double> goal_distance;
  // Geodesic angle (radians) between the goal actor's root rotation and its target's
  // orientation, when the target has one.
  std::optional<double> goal_orientation_error;
  std::optional<VisibilityVerdict> visibility;  // a visibility task's verdict at the end
  // The task's figures at every tick: a visibility task's view, or a goal's distance.
  std::vector<ViewSample> view_samples;
  std::vector<GoalSample> goal_samples;
};

class Task {
 public:
  virtual ~Task() = default;
  // The actor the task is about: its progress toward its own intermediate targets counts as
  // progress (an operator's detour is not a stall).
  virtual const std::string& actor() const = 0;
  // Judges the database's configuration at `tick` and records the tick's figures into
  // `record`.
  virtual TaskJudgement judge(std::uint64_t tick, const Configuration& q, TaskResult& record) = 0;
  // An accepted contribution: what an agent reports of the task (the visibility agent's ε_c)
  // is recorded with the following ticks.
  virtual void observe(const Contribution& accepted) { (void)accepted; }
  // What the task keeps of the agents' reports across ticks, journaled with every tick so
  // that a resumed session records the same (nothing for most tasks).
  virtual std::optional<double> kept_report() const { return std::nullopt; }
  virtual void restore_kept_report(std::optional<double> value) { (void)value; }
  // The verdict at the end, at the final configuration.
  virtual void conclude(const Configuration& q, TaskResult& result) const = 0;
  // The verdict's lines of summary.yaml.
  virtual void write_summary(std::ostream& out, const TaskResult& result) const = 0;
  // What the progress line of the log adds after the tick rate (the distance to a goal).
  virtual void write_progress(std::ostream& out) const { (void)out; }
};

}  // namespace dmu
