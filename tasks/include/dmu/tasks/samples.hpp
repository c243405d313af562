#pragma once
// What the session loop records of a task at every tick, for its report.

#include <cstdint>
#include <optional>

namespace dmu {

// One tick of a visibility session, as the session loop saw it.
struct ViewSample {
  std::uint64_t tick = 0;
  bool segment_free = false, cone_free = false, collision_free = false, in_view = false;
  double cone_length = 0.0;           // the minimum cone's collision-line length (m)
  double collision_length = 0.0;      // the actor against the scene (m)
  double gaze_angle = 0.0;            // radians between y_s and eye → target
  double eye_distance = 0.0;          // metres, eye → target across the floor
  std::optional<double> cone_radius;  // ε_c the visibility agent reported for this tick
  // The task actor's root DOFs x and y (metres, world frame; 0 where the actor has none) at
  // this tick, for the report's top view of the trajectory.
  double x = 0.0, y = 0.0;
};

// One tick of a session with a goal (an actor to a target), as the session loop saw it.
struct GoalSample {
  std::uint64_t tick = 0;
  double distance = 0.0;                   // the goal actor's DOFs x, y, z to the target (m)
  std::optional<double> collision_length;  // the goal actor against the scene, when checked
  double x = 0.0, y = 0.0, z = 0.0;        // the goal actor's position DOFs (0 when absent)
};

}  // namespace dmu
