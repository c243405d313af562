#pragma once
// The results of a visibility check a person can use (paper §IV): per-tick view figures, the
// final posture's comfort figures (ISO 11226 class per axis, RULA neck score), and one
// self-contained HTML report with plots. Pure logic and files; no DDS.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dmu/scenario/scenario.hpp"
#include "dmu/session/session.hpp"
#include "dmu/tasks/samples.hpp"

namespace dmu {

// Writes goal.csv (a row per sample), report.json and report.html for a session with a goal:
// the verdict (reached, distance and tolerance, path collision-free when it was checked,
// joints within limits), the final configuration of every actor, and plots over the ticks of
// the distance to the target, the goal actor's collision length (when checked) and its path
// seen from above and from the side. Throws std::runtime_error when a file cannot be written,
// std::invalid_argument (before writing anything) when the scenario has no goal or the final
// configuration does not fit it.
void write_goal_report(const std::filesystem::path& dir, const Scenario& scenario,
                       const SessionResult& result, const std::vector<GoalSample>& samples);

enum class IsoClass { Acceptable, Conditional, NotAcceptable };
std::string_view to_string(IsoClass c);

// ISO 11226:2000 (../shared/reference/ergonomics.md), angles in degrees.
IsoClass iso11226_head_inclination(double degrees);  // head against the vertical, + forward
IsoClass iso11226_neck_flexion(double degrees);      // head relative to the thorax, + forward
IsoClass iso11226_lateral_tilt(double degrees);
// RULA neck score (McAtamney & Corlett 1993), 1..5; degrees.
int rula_neck_score(double flexion_degrees, double lateral_degrees, double rotation_degrees);

struct JointComfort {
  std::string joint;
  double value = 0.0;                               // radians
  double comfort_lower = 0.0, comfort_upper = 0.0;  // radians
  double lower = 0.0, upper = 0.0;                  // the URDF limits: the maximum
  std::string zone;                                 // "comfort", "beyond comfort" or "at maximum"
};

struct ComfortFigures {
  double head_inclination = 0.0;  // degrees, head against the vertical (+ forward)
  double neck_flexion = 0.0;      // degrees, head relative to the thorax
  double lateral_tilt = 0.0;      // degrees
  double axial_rotation = 0.0;    // degrees
  IsoClass inclination_class = IsoClass::Acceptable;
  IsoClass neck_class = IsoClass::Acceptable;
  IsoClass lateral_class = IsoClass::Acceptable;
  int rula_neck = 1;
  std::vector<JointComfort> joints;  // the task's comfort ranges, in the task's order
};

// The comfort figures of the task's actor at q. Head joints missing from the actor count 0.
// head_inclination comes from forward kinematics: the angle between the world vertical and the
// eye link's axis that is vertical at q = 0, negative when it leans away from the actor's
// facing direction (its root frame's y axis); a side bend adds to it; NaN when the actor has no
// link task.eye. Throws std::invalid_argument when the task's actor or a comfort joint is
// missing, or q does not fit the model.
ComfortFigures comfort_figures(const SceneModel& model, const VisibilityTask& task,
                               const Configuration& q);

// Writes view.csv (a row per sample), report.json and report.html into dir (created when
// missing). Samples are expected in tick order. The comfort figures are those of
// result.final_configuration. Throws std::invalid_argument when the scenario has no visibility
// task or the final configuration does not fit its model, std::runtime_error naming the file
// when a file cannot be written.
void write_visibility_report(const std::filesystem::path& dir, const Scenario& scenario,
                             const SessionResult& result, const std::vector<ViewSample>& samples);

// The report of the scenario's task, from the samples the session kept: the visibility report
// for a visibility task, the goal report for a goal, nothing without either. Throws as they do.
// What dmu-blackboard gives the session as its SessionOptions::write_report.
void write_task_report(const std::filesystem::path& dir, const Scenario& scenario,
                       const SessionResult& result);

}  // namespace dmu
