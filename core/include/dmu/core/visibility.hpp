#pragma once
// The visibility criterion (paper §III.B, Fig. 10): the cone C from the eye to a disc of
// radius ε_c around the target, orthogonal to u (eye → target), must not cross the
// environment; its collision-line length and that length's gradient drive the visibility
// agent ("Visual"). ε_c widens while the vision axis lies inside the cone and shrinks
// otherwise, between a minimum (its start) and a maximum given by the task.

#include <Eigen/Geometry>

#include "dmu/core/geometry.hpp"

namespace dmu {

// The cone as a closed triangle mesh, world frame: apex at `apex`, base disc of `radius`
// centred on apex + fraction * (target - apex), orthogonal to the axis. A fraction below 1
// keeps the base off the surface the target lies on. Throws GeometryError if apex == target.
Mesh make_view_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& target, double radius,
                    int segments = 16, double fraction = 0.95);

// Whether the vision axis y_s lies inside the cone of base radius `radius` at the target.
bool axis_inside_cone(const Eigen::Vector3d& ys, const Eigen::Vector3d& apex,
                      const Eigen::Vector3d& target, double radius);

// The ε_c rule: widen by `factor` while the axis is inside, shrink by it otherwise, within
// [minimum, maximum].
double adapt_cone_radius(double radius, bool axis_inside, double minimum, double maximum,
                         double factor = 1.1);

}  // namespace dmu
