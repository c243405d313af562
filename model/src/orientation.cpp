#include "dmu/model/orientation.hpp"

#include <Eigen/SVD>
#include <cassert>
#include <cmath>

#include "dmu/geometry/geometry.hpp"

namespace dmu {

bool valid_orientation(const Rpy& rpy) {
  for (double v : rpy)
    if (!std::isfinite(v) || std::abs(v) > 2.0 * std::numbers::pi) return false;
  return true;
}

bool valid_orientation_tolerance(double radians) {
  return std::isfinite(radians) && radians > 0.0 && radians <= std::numbers::pi;
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to) {
  // Through the quaternion: stable near 0 and near pi, where the matrix's antisymmetric part
  // vanishes.
  Eigen::Quaterniond q(to * from.transpose());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s == 0.0) return Eigen::Vector3d::Zero();
  return (2.0 * std::atan2(s, q.w()) / s) * q.vec();
}

double rotation_angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rotation_vector(a, b).norm();
}

Eigen::Matrix3d rpy_rate_matrix(const Rpy& rpy) {
  const double cp = std::cos(rpy[1]), sp = std::sin(rpy[1]);
  const double cy = std::cos(rpy[2]), sy = std::sin(rpy[2]);
  Eigen::Matrix3d e;
  // Roll turns about Rz(yaw) Ry(pitch) x, pitch about Rz(yaw) y, yaw about z.
  e.col(0) << cy * cp, sy * cp, -sp;
  e.col(1) << -sy, cy, 0.0;
  e.col(2) << 0.0, 0.0, 1.0;
  return e;
}

Eigen::Vector3d rpy_rates(const Rpy& rpy, const Eigen::Vector3d& omega,
                          const std::array<bool, 3>& driven) {
  Eigen::Matrix3d e = rpy_rate_matrix(rpy);
  for (int k = 0; k < 3; ++k)
    if (!driven[static_cast<std::size_t>(k)]) e.col(k).setZero();
  // Damped least squares with a damping that is zero away from the singularity (the exact
  // inverse there) and grows to kMaxDamping as the smallest singular value goes to 0.
  constexpr double kSigmaOnset = 0.1, kMaxDamping = 0.1;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(e, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sigma = svd.singularValues();
  const Eigen::Vector3d projected = svd.matrixU().transpose() * omega;
  Eigen::Vector3d scaled = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const double s = sigma[k];
    const double ratio = s / kSigmaOnset;
    const double damping2 =
        s >= kSigmaOnset ? 0.0 : kMaxDamping * kMaxDamping * (1.0 - ratio * ratio);
    const double denominator = s * s + damping2;
    if (denominator > 0.0) scaled[k] = s / denominator * projected[k];
  }
  Eigen::Vector3d rates = svd.matrixV() * scaled;
  for (int k = 0; k < 3; ++k)
    if (!driven[static_cast<std::size_t>(k)]) rates[k] = 0.0;
  return rates;
}

std::optional<Eigen::Vector3d> turn_direction(const Rpy& now, const Rpy& goal, double delta_or,
                                              double dead_band, const std::array<bool, 3>& driven) {
  const Eigen::Matrix3d from = rotation_rpy(now[0], now[1], now[2]);
  const Eigen::Matrix3d to = rotation_rpy(goal[0], goal[1], goal[2]);
  const Eigen::Vector3d omega = rotation_vector(from, to);
  const double error = omega.norm();
  if (error <= dead_band) return std::nullopt;
  auto closer = [&](const Eigen::Vector3d& rates) {
    const double n = rates.norm();
    if (!(n > 0.0)) return false;
    const Eigen::Vector3d step = delta_or / n * rates;
    return rotation_angle(rotation_rpy(now[0] + step[0], now[1] + step[1], now[2] + step[2]), to) <
           error;
  };
  const Eigen::Vector3d rates = rpy_rates(now, omega, driven);
  if (closer(rates)) return rates;
  // Near pitch +-90 degrees a whole step along the damped solution can miss (roll and yaw turn
  // about almost the same axis there); the gradient of the error, E^T omega, is a descent
  // direction to first order whatever the conditioning.
  Eigen::Matrix3d e = rpy_rate_matrix(now);
  for (int k = 0; k < 3; ++k)
    if (!driven[static_cast<std::size_t>(k)]) e.col(k).setZero();
  const Eigen::Vector3d gradient = e.transpose() * omega;
  if (closer(gradient)) return gradient;
  return std::nullopt;
}

std::optional<Eigen::Vector3d> line_direction(const Rpy& now, const Rpy& goal, double delta_or,
                                              double dead_band, const std::array<bool, 3>& driven) {
  if (rotation_angle(rotation_rpy(now[0], now[1], now[2]),
                     rotation_rpy(goal[0], goal[1], goal[2])) <= dead_band)
    return std::nullopt;
  const double pi = std::numbers::pi;
  const Rpy second{goal[0] + pi, pi - goal[1], goal[2] + pi};
  std::optional<Eigen::Vector3d> best;
  for (const Rpy& g : {goal, second}) {
    Eigen::Vector3d d;
    bool reachable = true;
    for (std::size_t k = 0; k < 3; ++k) {
      double v = g[k] - now[k];
      v = std::remainder(v, 2.0 * pi);  // the same angle a turn up or down
      if (!driven[k]) {
        reachable = reachable && std::abs(v) < 1e-9;
        v = 0.0;
      }
      d[static_cast<Eigen::Index>(k)] = v;
    }
    if (reachable && (!best || d.norm() < best->norm())) best = d;
  }
  if (!best || best->norm() <= 0.5 * delta_or) return std::nullopt;
  return best;
}

std::optional<Eigen::Vector3d> Turner::direction(const Rpy& now, const Rpy& goal, double delta_or,
                                                 double dead_band,
                                                 const std::array<bool, 3>& driven) {
  if (line_ && *line_ != goal) line_.reset();
  if (!line_) {
    if (auto d = turn_direction(now, goal, delta_or, dead_band, driven)) return d;
    if (rotation_angle(rotation_rpy(now[0], now[1], now[2]),
                       rotation_rpy(goal[0], goal[1], goal[2])) <= dead_band)
      return std::nullopt;
    line_ = goal;
  }
  return line_direction(now, goal, delta_or, dead_band, driven);
}

Rpy rpy_of(const Eigen::Matrix3d& r) {
  // atan2 rather than asin: full precision near +-90 degrees.
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  // Away from the singularity roll and yaw come from the last row and first column; at it only
  // their sum (or difference) is defined, read from the second column.
  if (std::hypot(r(2, 1), r(2, 2)) > 1e-12 && std::hypot(r(0, 0), r(1, 0)) > 1e-12)
    return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
  return {0.0, pitch, std::atan2(-r(0, 1), r(1, 1))};
}

Rpy actor_rpy(const Actor& actor, const std::vector<double>& q) {
  Rpy rpy{0.0, 0.0, 0.0};
  for (std::size_t d = 0; d < actor.root_dof_count(); ++d) {
    const std::string& n = actor.dofs[d].name;
    if (n == "roll") rpy[0] = q[d];
    if (n == "pitch") rpy[1] = q[d];
    if (n == "yaw" || n == "theta") rpy[2] = q[d];
  }
  return rpy;
}

double orientation_error(const Actor& actor, const std::vector<double>& q, const Rpy& rpy) {
  const Rpy now = actor_rpy(actor, q);
  return rotation_angle(rotation_rpy(now[0], now[1], now[2]), rotation_rpy(rpy[0], rpy[1], rpy[2]));
}

std::string orientation_unreachable(const Actor& actor, const Rpy& rpy) {
  static const char* names[3] = {"roll", "pitch", "yaw"};
  for (std::size_t k = 0; k < 3; ++k) {
    std::optional<std::size_t> dof;
    for (std::size_t d = 0; d < actor.root_dof_count(); ++d)
      if (actor.dofs[d].name == names[k] || (k == 2 && actor.dofs[d].name == "theta")) dof = d;
    const double v = rpy[k];
    if (!dof) {
      if (v != 0.0)
        return std::string("actor '") + actor.name + "' has no root DOF " + names[k] +
               " to turn to " + names[k] + " " + std::to_string(v * 180 / std::numbers::pi) +
               " deg";
      continue;
    }
    const Dof& d = actor.dofs[*dof];
    if (d.kind != DofKind::Rotational)
      return "DOF '" + d.name + "' of actor '" + actor.name + "' is not rotational";
    if (d.continuous) continue;
    // The same angle one turn up or down may lie within the limits.
    const double turn = 2.0 * std::numbers::pi;
    bool inside = false;
    for (double w : {v, v - turn, v + turn}) inside = inside || (w >= d.lower && w <= d.upper);
    if (!inside)
      return std::string(names[k]) + " " + std::to_string(v * 180 / std::numbers::pi) +
             " deg is outside the limits of " + actor.name + "." + d.name;
  }
  return {};
}

double goal_orientation_error(const SceneModel& model, const Configuration& q, const Goal& goal) {
  const auto ai = model.actor_index(goal.actor);
  const auto ti = model.target_index(goal.target);
  assert(ai && ti && "goal validated when the scenario was loaded");
  const Target& target = model.targets[*ti];
  if (!target.orientation) return 0.0;
  return orientation_error(model.actors[*ai], q[*ai], *target.orientation);
}

}  // namespace dmu
