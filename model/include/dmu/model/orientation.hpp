#pragma once
// Orientation goals: the error between an actor's root rotation and a target orientation, and
// the roll/pitch/yaw rates that turn the actor toward it. Orientations are roll, pitch, yaw in
// radians with R = Rz(yaw) Ry(pitch) Rx(roll), as everywhere in the project (rotation_rpy).

#include <Eigen/Geometry>
#include <array>
#include <numbers>
#include <optional>
#include <string>

#include "dmu/model/model.hpp"

namespace dmu {

using Rpy = std::array<double, 3>;  // roll, pitch, yaw (radians)

// A finite angle within one turn either way: more is a value in the wrong unit, not a pose.
bool valid_orientation(const Rpy& rpy);
// Finite, > 0 and at most pi (every orientation is within pi of every other).
bool valid_orientation_tolerance(double radians);

// The shortest rotation from `from` to `to`, as axis * angle (angle in [0, pi]) in the world
// frame: the rotation vector of to * from^T.
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to);
// The geodesic angle between two rotations, in [0, pi].
double rotation_angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// E(rpy), the world-frame angular velocity per unit rate of roll, pitch and yaw (its columns,
// in that order): omega = E * d(rpy)/dt. Singular at pitch = +-90 degrees (det E = cos pitch).
Eigen::Matrix3d rpy_rate_matrix(const Rpy& rpy);

// The roll/pitch/yaw rates that give the angular velocity `omega` best, using only the rates
// marked in `driven` (the others are 0): a least-squares solution of E * rates = omega, damped
// near the singularity (the damping grows as E's smallest singular value on the driven
// columns falls below 0.1), so rates stay bounded at pitch = +-90 degrees.
Eigen::Vector3d rpy_rates(const Rpy& rpy, const Eigen::Vector3d& omega,
                          const std::array<bool, 3>& driven = {true, true, true});

// What an attraction agent sends to turn an actor at `now` toward `goal`: the rates of
// rpy_rates along the shortest rotation, as a direction (the blackboard scales it to
// `delta_or`). Nothing when the error is within `dead_band`, or when a step of delta_or along
// the direction would not bring the actor closer (near the goal a step can turn it by up to
// sqrt(2) delta_or, and overshooting back and forth would never settle).
std::optional<Eigen::Vector3d> turn_direction(const Rpy& now, const Rpy& goal, double delta_or,
                                              double dead_band,
                                              const std::array<bool, 3>& driven = {true, true,
                                                                                   true});

// The straight line in roll/pitch/yaw coordinates to the nearest representation of `goal`
// (each angle a turn up or down, or the second chart (roll + pi, pi - pitch, yaw + pi)), over
// the driven angles: always a way there, if not the shortest rotation. Nothing once the
// rotation error is within `dead_band` or the line is shorter than delta_or / 2 (a step would
// overshoot).
std::optional<Eigen::Vector3d> line_direction(const Rpy& now, const Rpy& goal, double delta_or,
                                              double dead_band,
                                              const std::array<bool, 3>& driven = {true, true,
                                                                                   true});

// What the attraction agent sends to turn toward a goal orientation, tick after tick: the
// shortest rotation (turn_direction) while a step along it brings the actor closer, then,
// should it stop short of the dead band (at pitch +-90 degrees the last degrees of some goals
// need a second-order motion no single step gives), the straight line in roll/pitch/yaw
// (line_direction) until the goal changes: it never oscillates and always arrives.
class Turner {
 public:
  std::optional<Eigen::Vector3d> direction(const Rpy& now, const Rpy& goal, double delta_or,
                                           double dead_band,
                                           const std::array<bool, 3>& driven = {true, true, true});
  // Back to the shortest rotation (a control moved the actor).
  void reset() { line_.reset(); }
  bool on_line() const { return line_.has_value(); }

 private:
  std::optional<Rpy> line_;  // the goal the straight line goes to
};

// Roll, pitch, yaw of a rotation (pitch in [-pi/2, pi/2]; at pitch = +-pi/2 roll and yaw
// share one angle and roll is taken 0).
Rpy rpy_of(const Eigen::Matrix3d& r);

// The actor's current roll, pitch, yaw from its root DOFs (theta counts as yaw; DOFs it does
// not have are 0).
Rpy actor_rpy(const Actor& actor, const std::vector<double>& q);

// Geodesic angle between the actor's root rotation and `rpy`.
double orientation_error(const Actor& actor, const std::vector<double>& q, const Rpy& rpy);

// Why the actor cannot take the orientation `rpy` (empty when it can): it lacks the root DOF
// for a non-zero roll, pitch or yaw, or the value lies outside that DOF's limits.
std::string orientation_unreachable(const Actor& actor, const Rpy& rpy);

// Geodesic angle between the goal actor's root rotation and its target's orientation; 0 when
// the target has none.
double goal_orientation_error(const SceneModel& model, const Configuration& q, const Goal& goal);

}  // namespace dmu
