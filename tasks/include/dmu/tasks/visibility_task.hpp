#pragma once
// What a visibility task asks (a scenario's `task:`), as the scenario parser reads it.

#include <array>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace dmu {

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

// Success of a visibility check (paper §III-IV): from the actor's eye, the segment to the
// target and the cone of radius cone_min around it meet no body, up to the target
// (VisibilityCheck, visibility_check.hpp, says which bodies count), the target lies in
// the field of view (within field_of_view of the vision axis y_s: what the eyes reach without
// moving the head), the eye is within max_distance of the target across the floor (a working
// place, not a glimpse from the far end of the bay), and the actor collides with nothing (its
// joints are within their limits by construction).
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

}  // namespace dmu
