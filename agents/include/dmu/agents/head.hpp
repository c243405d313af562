#pragma once
#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "dmu/agents/algorithm.hpp"

namespace dmu {

// Head orientation ("Cone", paper §III.B): turns the head joints so that the vision axis y_s
// (the y axis of the eye link) becomes collinear with u, the eye→target direction: a damped
// least-squares step on the eye's angular Jacobian, without the DOFs that sit at a limit in the
// direction they would move. With a third head DOF the spare motion pulls toward the middle of
// the comfort range. Quiet once the gaze error is below Δor/2.
struct HeadParams {
  std::size_t actor = 0;
  std::size_t eye_link = 0;
  std::vector<std::size_t> dofs;                   // actor DOF indices of the head joints driven
  std::vector<std::pair<double, double>> comfort;  // per driven DOF, radians
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
};

class HeadAgent final : public AgentAlgorithm {
 public:
  HeadAgent(const SessionDescription& d, HeadParams p);
  void compute(const StateData& state, Contribution& out) override;

 private:
  const Actor* actor_;  // points into actors_
  std::vector<Actor> actors_;
  HeadParams p_;
  std::vector<std::string> names_;
};

// The parameters of the description's head agent `agent`, as its factory reads them (the viewer
// draws comfort bands from them). Throws AgentConfigError.
HeadParams head_params(const SessionDescription& description, std::size_t agent);

// The kind's registry entry (kinds.cpp lists it).
struct AgentKind;
AgentKind head_kind();

}  // namespace dmu
