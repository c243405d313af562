#pragma once
// Inverse kinematics for any serial chain of a URDF actor (paper §II.E): damped least squares
// on the chain's Jacobian, keeping the chain in its aspect — the connected region of joint
// space free of singularities it starts in (Wenger, Chedmail): a step that would change the
// sign of the Jacobian's determinant, or bring it near zero, is refused. Pure functions over
// the immutable Actor; the caller's vectors are the workspace.

#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "dmu/model/model.hpp"

namespace dmu {

// |det J| below this counts as singular: for an arm of UR5 size |det J| is of order 1e-2 away
// from singularities.
inline constexpr double kSingularFloor = 1e-6;

// Where a point of a link must go, and optionally which way one of its axes must point.
struct IkTarget {
  std::size_t link = 0;                                  // link index of the actor's model
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       // in the link frame (the tool tip)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();    // world
  std::optional<Eigen::Vector3d> link_axis;              // unit, in the link frame
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit, world: where link_axis points
};

struct IkOptions {
  double damping = 0.05;            // λ of (J Jᵀ + λ² I)⁻¹, metres
  double orientation_weight = 0.2;  // metres of position error one radian counts as
};

struct IkError {
  double position = 0.0;     // metres
  double orientation = 0.0;  // radians between link_axis and direction (0 without one)
};

// The aspect of the chain at q: +1 or -1, the sign of the determinant of its square Jacobian
// (6 driven DOFs with position and axis, 3 with position only, …), 0 when the determinant's
// magnitude is below `floor` (singular). Chains whose Jacobian is not square have no
// determinant: their aspect is +1 unless the smallest singular value is below `floor`.
int chain_aspect(const Actor& actor, const std::vector<double>& q,
                 const std::vector<std::size_t>& dofs, const IkTarget& target,
                 double floor = kSingularFloor);
// |det J| (or the smallest singular value for a non-square J), the measure chain_aspect uses.
double chain_manipulability(const Actor& actor, const std::vector<double>& q,
                            const std::vector<std::size_t>& dofs, const IkTarget& target);

IkError ik_error(const Actor& actor, const std::vector<double>& q, const IkTarget& target);

// One damped-least-squares direction for the DOFs `dofs` (actor DOF indices of joints) at q,
// one entry per DOF; joints at a limit in the direction they would move are left out.
Eigen::VectorXd ik_direction(const Actor& actor, const std::vector<double>& q,
                             const std::vector<std::size_t>& dofs, const IkTarget& target,
                             const IkOptions& options = {});

struct IkSolution {
  std::vector<double> q;  // the actor's configuration at the end
  bool converged = false;
  IkError error;
  int iterations = 0;
  bool aspect_kept = true;  // always true: steps that would leave the aspect are refused
  std::string why;          // when not converged: what stopped it
};

// Iterates ik_direction with steps of at most `max_step` (radians or metres per DOF vector),
// halving a step that would leave the aspect, until within the tolerances, or no step helps
// (unreachable from this aspect, or beyond reach), or max_iterations.
IkSolution solve_ik(const Actor& actor, std::vector<double> q, const std::vector<std::size_t>& dofs,
                    const IkTarget& target, double position_tolerance, double orientation_tolerance,
                    const IkOptions& options = {}, int max_iterations = 2000,
                    double max_step = 0.05);

}  // namespace dmu
