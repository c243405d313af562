#include "dmu/core/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dmu {

Mesh make_view_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& target, double radius,
                    int segments, double fraction) {
  const Eigen::Vector3d axis = target - apex;
  if (!(axis.norm() > 0.0) || !(radius > 0.0) || segments < 3)
    throw GeometryError("view cone: the eye is on the target, or the radius is not positive");
  const Eigen::Vector3d w = axis.normalized();
  // Any unit vector orthogonal to the axis, then the third one.
  const Eigen::Vector3d a =
      (std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
          .cross(w)
          .normalized();
  const Eigen::Vector3d b = w.cross(a);
  const Eigen::Vector3d centre = apex + fraction * axis;
  const double r = fraction * radius;
  Mesh m;
  m.vertices.push_back(apex);
  m.vertices.push_back(centre);
  for (int k = 0; k < segments; ++k) {
    const double t = 2.0 * std::numbers::pi * k / segments;
    m.vertices.push_back(centre + r * (std::cos(t) * a + std::sin(t) * b));
  }
  const auto n = static_cast<std::uint32_t>(segments);
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t p = 2 + k, q = 2 + (k + 1) % n;
    m.triangles.push_back({0, p, q});  // side
    m.triangles.push_back({1, q, p});  // base
  }
  return m;
}

bool axis_inside_cone(const Eigen::Vector3d& ys, const Eigen::Vector3d& apex,
                      const Eigen::Vector3d& target, double radius) {
  const Eigen::Vector3d u = target - apex;
  const double half_angle = std::atan2(radius, u.norm());
  const double angle =
      std::atan2(ys.normalized().cross(u.normalized()).norm(), ys.normalized().dot(u.normalized()));
  return angle <= half_angle;
}

double adapt_cone_radius(double radius, bool axis_inside, double minimum, double maximum,
                         double factor) {
  return std::clamp(axis_inside ? radius * factor : radius / factor, minimum, maximum);
}

}  // namespace dmu
