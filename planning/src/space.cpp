#include "space.hpp"

#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "dmu/geometry/geometry.hpp"
#include "dmu/model/orientation.hpp"

namespace dmu {

namespace {

constexpr double kPi = std::numbers::pi;

// The root DOF's role: 0..2 x, y, z; 3..5 roll, pitch, yaw (theta is yaw); -1 for a joint.
int root_role(const Actor& actor, std::size_t dof) {
  if (dof >= actor.root_dof_count()) return -1;
  static const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  const std::string& n = actor.dofs[dof].name;
  for (int k = 0; k < 6; ++k)
    if (n == names[k]) return k;
  return n == "theta" ? 5 : -1;
}

std::string limits_text(const Dof& d) {
  std::ostringstream os;
  os << "[" << d.lower << ", " << d.upper << "]";
  return os.str();
}

}  // namespace

std::string to_string(PlanSpaceKind k) {
  switch (k) {
    case PlanSpaceKind::SE3:
      return "SE3";
    case PlanSpaceKind::SE2:
      return "SE2";
    case PlanSpaceKind::RealVector:
      return "RealVector";
  }
  return "?";
}

PlanSpaceKind plan_space(const Actor& actor, const std::vector<std::size_t>& dofs) {
  std::array<int, 6> roles{};
  for (std::size_t d : dofs) {
    if (d >= actor.dofs.size())
      throw PlanError("actor '" + actor.name + "' has " + std::to_string(actor.dofs.size()) +
                      " DOFs: there is no DOF " + std::to_string(d) + " to plan");
    const int r = root_role(actor, d);
    if (r >= 0) ++roles[static_cast<std::size_t>(r)];
  }
  const auto has = [&](int r) { return roles[static_cast<std::size_t>(r)] == 1; };
  if (dofs.size() == 6 && has(0) && has(1) && has(2) && has(3) && has(4) && has(5))
    return PlanSpaceKind::SE3;
  if (dofs.size() == 3 && has(0) && has(1) && has(5)) return PlanSpaceKind::SE2;
  return PlanSpaceKind::RealVector;
}

std::vector<std::size_t> default_plan_dofs(const Actor& actor) {
  std::vector<std::size_t> out;
  const std::size_t n = actor.root_dof_count() > 0 ? actor.root_dof_count() : actor.dofs.size();
  for (std::size_t d = 0; d < n; ++d) out.push_back(d);
  return out;
}

namespace planning_detail {

namespace {

// KPIECE, SBL and ProjEST need a projection; a compound of bounded DOFs and SO2s has none of
// OMPL's own. The first (up to) three planned DOFs: the root position when there is one, else
// the joints nearest the root, which move the most. Cell sizes are inferred by OMPL.
class FirstValues : public ob::ProjectionEvaluator {
 public:
  FirstValues(const ob::StateSpace* space, const ActorSpace& layout)
      : ob::ProjectionEvaluator(space), layout_(layout) {}
  unsigned int getDimension() const override {
    return static_cast<unsigned int>(std::min<std::size_t>(3, layout_.dofs().size()));
  }
  void project(const ob::State* s, Eigen::Ref<Eigen::VectorXd> projection) const override {
    const auto v = layout_.values(s);
    for (unsigned i = 0; i < getDimension(); ++i) projection[i] = v ? (*v)[i] : 0.0;
  }

 private:
  const ActorSpace& layout_;
};

}  // namespace

ActorSpace::ActorSpace(const Actor& actor, std::vector<std::size_t> dofs)
    : actor_(actor), dofs_(std::move(dofs)) {
  if (dofs_.empty()) throw PlanError("no DOFs to plan for actor '" + actor_.name + "'");
  std::set<std::size_t> seen;
  for (std::size_t d : dofs_) {
    if (d < actor_.dofs.size() && !seen.insert(d).second)
      throw PlanError("actor '" + actor_.name + "': DOF '" + actor_.dofs[d].name +
                      "' is named twice in the DOFs to plan");
  }
  kind_ = plan_space(actor_, dofs_);  // throws for an index out of range
  for (std::size_t i = 0; i < dofs_.size(); ++i) {
    const int r = root_role(actor_, dofs_[i]);
    if (r >= 0 && r < 3) pos_[static_cast<std::size_t>(r)] = static_cast<int>(i);
    if (r == 5) yaw_ = static_cast<int>(i);
    if (kind_ == PlanSpaceKind::SE3 && r >= 3)
      rpy_[static_cast<std::size_t>(r - 3)] = static_cast<int>(i);
  }
  // Bounded: every DOF but a continuous angle (and, in an SE2 or SE3, the angles: OMPL's SO2 and
  // SO3 cover every value, limits are checked on the converted values).
  for (std::size_t i = 0; i < dofs_.size(); ++i) {
    const Dof& d = dof(i);
    const bool angle_of_group = kind_ != PlanSpaceKind::RealVector &&
                                d.kind == DofKind::Rotational && root_role(actor_, dofs_[i]) >= 3;
    if (d.continuous || angle_of_group) {
      real_index_.push_back(-1);
      so2_index_.push_back(d.continuous ? so2s_++ : -1);
      if (!d.continuous && !(std::isfinite(d.lower) && std::isfinite(d.upper) && d.lower < d.upper))
        throw PlanError("actor '" + actor_.name + "': DOF '" + d.name + "' has the limits " +
                        limits_text(d) +
                        ": give finite limits, lower < upper, or make it continuous");
      continue;
    }
    if (!(std::isfinite(d.lower) && std::isfinite(d.upper) && d.lower < d.upper)) {
      const std::string what = kind_ == PlanSpaceKind::SE3   ? "an SE3 plan needs"
                               : kind_ == PlanSpaceKind::SE2 ? "an SE2 plan needs"
                                                             : "a plan needs";
      throw PlanError("actor '" + actor_.name + "': " + what + " finite limits for DOF '" + d.name +
                      "' (now " + limits_text(d) + "): give it finite limits, lower < upper");
    }
    real_index_.push_back(reals_++);
    so2_index_.push_back(-1);
  }
}

ob::StateSpacePtr ActorSpace::make_space(double lever) const {
  const double w = std::isfinite(lever) && lever > 0.0 ? lever : 1.0;
  ob::RealVectorBounds bounds(kind_ == PlanSpaceKind::RealVector ? std::max(reals_, 1)
                              : kind_ == PlanSpaceKind::SE3      ? 3
                                                                 : 2);
  if (kind_ == PlanSpaceKind::SE3 || kind_ == PlanSpaceKind::SE2) {
    for (std::size_t k = 0; k < (kind_ == PlanSpaceKind::SE3 ? 3u : 2u); ++k) {
      const Dof& d = dof(static_cast<std::size_t>(pos_[k]));
      bounds.setLow(static_cast<unsigned>(k), d.lower);
      bounds.setHigh(static_cast<unsigned>(k), d.upper);
    }
    if (kind_ == PlanSpaceKind::SE3) {
      auto space = std::make_shared<ob::SE3StateSpace>();
      space->setBounds(bounds);
      // OMPL's SO3 distance is half the rotation angle.
      space->setSubspaceWeight(1, 2.0 * w);
      return space;
    }
    auto space = std::make_shared<ob::SE2StateSpace>();
    space->setBounds(bounds);
    space->setSubspaceWeight(1, w);
    return space;
  }
  for (std::size_t i = 0; i < dofs_.size(); ++i)
    if (real_index_[i] >= 0) {
      bounds.setLow(static_cast<unsigned>(real_index_[i]), dof(i).lower);
      bounds.setHigh(static_cast<unsigned>(real_index_[i]), dof(i).upper);
    }
  if (so2s_ == 0) {
    auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(reals_));
    space->setBounds(bounds);
    return space;
  }
  auto space = std::make_shared<ob::CompoundStateSpace>();
  if (reals_ > 0) {
    auto reals = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(reals_));
    reals->setBounds(bounds);
    space->addSubspace(reals, 1.0);
  }
  for (int k = 0; k < so2s_; ++k) space->addSubspace(std::make_shared<ob::SO2StateSpace>(), 1.0);
  space->lock();
  space->registerDefaultProjection(std::make_shared<FirstValues>(space.get(), *this));
  return space;
}

std::optional<double> ActorSpace::angle_near(std::size_t slot, double v, const double* prev) const {
  const Dof& d = dof(slot);
  if (d.continuous) return wrap_angle(v);
  // The turn within the limits nearest the previous value (without one: the value itself first).
  std::optional<double> best;
  double best_far = 0.0;
  const double eps = 1e-9;
  for (int turn : {0, -1, 1}) {
    const double c = v + 2.0 * kPi * turn;
    if (c < d.lower - eps || c > d.upper + eps) continue;
    const double far = prev ? std::abs(c - *prev) : std::abs(static_cast<double>(turn));
    if (!best || far < best_far) {
      best = std::clamp(c, d.lower, d.upper);
      best_far = far;
    }
  }
  return best;
}

std::optional<Values> ActorSpace::values(const ob::State* s, const Values* prev) const {
  Values v(dofs_.size(), 0.0);
  const auto angle_distance = [&](std::size_t slot, double a) {
    if (!prev) return 0.0;
    return dof(slot).continuous ? std::abs(wrap_angle(a - (*prev)[slot]))
                                : std::abs(a - (*prev)[slot]);
  };
  switch (kind_) {
    case PlanSpaceKind::SE3: {
      const auto* se3 = s->as<ob::SE3StateSpace::StateType>();
      v[static_cast<std::size_t>(pos_[0])] = se3->getX();
      v[static_cast<std::size_t>(pos_[1])] = se3->getY();
      v[static_cast<std::size_t>(pos_[2])] = se3->getZ();
      const auto& r = se3->rotation();
      const Rpy a = rpy_of(Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix());
      // The second chart of the same rotation: R(r + pi, pi - p, y + pi) = R(r, p, y).
      const Rpy b = {a[0] + kPi, kPi - a[1], a[2] + kPi};
      std::optional<Rpy> best;
      double best_far = 0.0;
      for (const Rpy& c : {a, b}) {
        Rpy got{};
        double far = 0.0;
        bool ok = true;
        for (std::size_t k = 0; k < 3 && ok; ++k) {
          const std::size_t slot = static_cast<std::size_t>(rpy_[k]);
          const double* p = prev ? &(*prev)[slot] : nullptr;
          const auto x = angle_near(slot, c[k], p);
          ok = x.has_value();
          if (ok) {
            got[k] = *x;
            far += angle_distance(slot, *x);
          }
        }
        if (ok && (!best || far < best_far - 1e-12)) {
          best = got;
          best_far = far;
        }
      }
      if (!best) return std::nullopt;
      for (std::size_t k = 0; k < 3; ++k) v[static_cast<std::size_t>(rpy_[k])] = (*best)[k];
      return v;
    }
    case PlanSpaceKind::SE2: {
      const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
      v[static_cast<std::size_t>(pos_[0])] = se2->getX();
      v[static_cast<std::size_t>(pos_[1])] = se2->getY();
      const std::size_t slot = static_cast<std::size_t>(yaw_);
      const auto x = angle_near(slot, se2->getYaw(), prev ? &(*prev)[slot] : nullptr);
      if (!x) return std::nullopt;
      v[slot] = *x;
      return v;
    }
    case PlanSpaceKind::RealVector: {
      if (so2s_ == 0) {
        const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
        for (std::size_t i = 0; i < dofs_.size(); ++i) v[i] = rv->values[real_index_[i]];
        return v;
      }
      const auto* c = s->as<ob::CompoundStateSpace::StateType>();
      const unsigned first_so2 = reals_ > 0 ? 1u : 0u;
      for (std::size_t i = 0; i < dofs_.size(); ++i) {
        if (real_index_[i] >= 0)
          v[i] = c->as<ob::RealVectorStateSpace::StateType>(0)->values[real_index_[i]];
        else
          v[i] =
              c->as<ob::SO2StateSpace::StateType>(first_so2 + static_cast<unsigned>(so2_index_[i]))
                  ->value;
      }
      return v;
    }
  }
  return std::nullopt;
}

void ActorSpace::set_state(const Values& v, ob::State* s) const {
  switch (kind_) {
    case PlanSpaceKind::SE3: {
      auto* se3 = s->as<ob::SE3StateSpace::StateType>();
      se3->setXYZ(v[static_cast<std::size_t>(pos_[0])], v[static_cast<std::size_t>(pos_[1])],
                  v[static_cast<std::size_t>(pos_[2])]);
      const Eigen::Quaterniond q(rotation_rpy(v[static_cast<std::size_t>(rpy_[0])],
                                              v[static_cast<std::size_t>(rpy_[1])],
                                              v[static_cast<std::size_t>(rpy_[2])]));
      auto& r = se3->rotation();
      r.w = q.w();
      r.x = q.x();
      r.y = q.y();
      r.z = q.z();
      return;
    }
    case PlanSpaceKind::SE2: {
      auto* se2 = s->as<ob::SE2StateSpace::StateType>();
      se2->setXY(v[static_cast<std::size_t>(pos_[0])], v[static_cast<std::size_t>(pos_[1])]);
      // OMPL's SO2 lives in [-pi, pi); a bounded yaw beyond it is the same heading.
      double yaw = wrap_angle(v[static_cast<std::size_t>(yaw_)]);
      if (yaw >= kPi) yaw -= 2.0 * kPi;
      se2->setYaw(yaw);
      return;
    }
    case PlanSpaceKind::RealVector: {
      if (so2s_ == 0) {
        auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
        for (std::size_t i = 0; i < dofs_.size(); ++i) rv->values[real_index_[i]] = v[i];
        return;
      }
      auto* c = s->as<ob::CompoundStateSpace::StateType>();
      const unsigned first_so2 = reals_ > 0 ? 1u : 0u;
      for (std::size_t i = 0; i < dofs_.size(); ++i) {
        if (real_index_[i] >= 0) {
          c->as<ob::RealVectorStateSpace::StateType>(0)->values[real_index_[i]] = v[i];
        } else {
          double a = wrap_angle(v[i]);
          if (a >= kPi) a -= 2.0 * kPi;
          c->as<ob::SO2StateSpace::StateType>(first_so2 + static_cast<unsigned>(so2_index_[i]))
              ->value = a;
        }
      }
      return;
    }
  }
}

Values ActorSpace::lerp(const Values& a, const Values& b, double t) const {
  Values out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (dof(i).continuous)
      out[i] = wrap_angle(a[i] + t * wrap_angle(b[i] - a[i]));
    else
      out[i] = t >= 1.0 ? b[i] : a[i] + t * (b[i] - a[i]);
  }
  return out;
}

Values ActorSpace::of(const std::vector<double>& actor_q) const {
  Values v(dofs_.size());
  for (std::size_t i = 0; i < dofs_.size(); ++i) v[i] = actor_q[dofs_[i]];
  return v;
}

void ActorSpace::apply(const Values& v, std::vector<double>& actor_q) const {
  for (std::size_t i = 0; i < dofs_.size(); ++i) actor_q[dofs_[i]] = v[i];
}

bool ActorSpace::within_limits(const Values& v) const {
  for (std::size_t i = 0; i < dofs_.size(); ++i) {
    const Dof& d = dof(i);
    if (!std::isfinite(v[i])) return false;
    if (d.continuous) continue;
    if (v[i] < d.lower - 1e-9 || v[i] > d.upper + 1e-9) return false;
  }
  return true;
}

}  // namespace planning_detail
}  // namespace dmu
