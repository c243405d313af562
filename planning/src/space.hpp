#pragma once
// The planned DOFs of one actor as an OMPL state space, and the conversions between OMPL states
// and the DOF values the agents follow (internal to the planning library).
//
// The motion between two states that matters is the one the blackboard makes: a straight line in
// joint space, continuous angles the short way (ActorCollision::sweep). For an SE3 that is not
// OMPL's quaternion slerp, so the conversion of a state to roll/pitch/yaw takes, of the two
// roll/pitch/yaw charts of a rotation (and their turns), the one nearest the previous state of
// the path: the joint-space line between consecutive states then does not depend on which chart
// the path started in (the chart map (r, p, y) -> (r + pi, pi - p, y + pi) is an isometry of the
// angles that poses every point of a line identically), and stays short near pitch = +-90 deg.

#include <ompl/base/StateSpace.h>

#include <array>
#include <optional>
#include <vector>

#include "dmu/model/model.hpp"
#include "dmu/planning/planner.hpp"

namespace dmu::planning_detail {

namespace ob = ompl::base;

using Values = std::vector<double>;  // the planned DOFs, in the order of ActorSpace::dofs()

class ActorSpace {
 public:
  // Checks the DOFs (PlanError: out of range, repeated, empty, unbounded where a bound is
  // needed) and chooses the space (plan_space).
  ActorSpace(const Actor& actor, std::vector<std::size_t> dofs);

  PlanSpaceKind kind() const { return kind_; }
  const std::vector<std::size_t>& dofs() const { return dofs_; }
  const Actor& actor() const { return actor_; }

  // A new OMPL space with the bounds of the DOFs (one per planner thread: OMPL's spaces keep
  // per-setup state). `lever`: how far a point of the actor moves per radian of its root's
  // rotation; an SE3's or SE2's rotation weighs that much in OMPL's distance, so that its
  // metric (nearest neighbours, the planners' step) measures motion as the sweep does, not
  // a long part's turn as if it were a step of a few millimetres.
  ob::StateSpacePtr make_space(double lever = 1.0) const;

  // The values of the planned DOFs at an OMPL state: the representation nearest `prev` when
  // given (see the file comment), else the principal one; empty when no representation lies
  // within the DOF limits.
  std::optional<Values> values(const ob::State* s, const Values* prev = nullptr) const;
  void set_state(const Values& v, ob::State* s) const;

  // The joint-space point at t in [0, 1] of the straight motion from a to b, as the blackboard
  // moves (continuous angles the short way, wrapped).
  Values lerp(const Values& a, const Values& b, double t) const;

  Values of(const std::vector<double>& actor_q) const;  // the planned DOFs of the actor's q
  void apply(const Values& v, std::vector<double>& actor_q) const;  // written into it
  bool within_limits(const Values& v) const;  // bounded DOFs inside their limits

  // Index (into dofs()) of the planned DOFs named x, y, z and of the yaw / theta; -1 if absent.
  int position(int axis) const { return pos_[static_cast<std::size_t>(axis)]; }
  int yaw() const { return yaw_; }

 private:
  // An angle's representation nearest `prev` within the DOF's limits (continuous: wrapped).
  std::optional<double> angle_near(std::size_t slot, double v, const double* prev) const;
  const Dof& dof(std::size_t slot) const { return actor_.dofs[dofs_[slot]]; }

  Actor actor_;
  std::vector<std::size_t> dofs_;
  PlanSpaceKind kind_;
  std::array<int, 3> pos_{-1, -1, -1};
  int yaw_ = -1;
  std::array<int, 3> rpy_{-1, -1, -1};  // SE3: roll, pitch, yaw slots
  // RealVector: per planned DOF, its index among the bounded ones or among the continuous ones
  // (SO2 subspaces of a compound space, after one RealVector subspace of the bounded ones).
  std::vector<int> real_index_, so2_index_;
  int reals_ = 0, so2s_ = 0;
};

}  // namespace dmu::planning_detail
