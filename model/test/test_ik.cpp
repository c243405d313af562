// Inverse kinematics on the UR5-sized arm of models/robot: damped least squares converges on
// reachable poses, reports unreachable ones, and never leaves the aspect it starts in.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "dmu/model/ik.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

struct Robot {
  Scenario s;
  const Actor* actor = nullptr;
  std::vector<std::size_t> arm;
  IkTarget tool;
  Robot() {
    s = parse_scenario(std::string(R"(name: ik
delta_pos: 0.01
delta_or: 1
actors:
  - name: robot
    urdf: )") + DMU_MODELS_DIR +
                           R"(/robot/mobile-ur5.urdf
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
agents:
  - {id: none, kind: constant, actor: robot, dofs: [x], params: {delta: {x: 0}}}
)",
                       "ik.yaml");
    actor = &s.model.actors[0];
    for (const char* j :
         {"shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"})
      arm.push_back(*actor->dof_index(j));
    tool.link = *actor->kinematics->link_index("tool");
    tool.link_axis = Eigen::Vector3d::UnitZ();
  }
  // A working pose: elbow bent, wrist away from its singularities.
  std::vector<double> home() const {
    std::vector<double> q(actor->dofs.size(), 0.0);
    const double v[6] = {0, -60 * kDeg, 90 * kDeg, -120 * kDeg, -90 * kDeg, 0};
    for (std::size_t k = 0; k < 6; ++k) q[arm[k]] = v[k];
    return q;
  }
  // The tool target where configuration q puts the tool.
  IkTarget at(const std::vector<double>& q) const {
    std::vector<Eigen::Isometry3d> frames;
    frame_poses(*actor, q, frames);
    IkTarget t = tool;
    t.position = frames[tool.link].translation();
    t.direction = frames[tool.link].linear().col(2);
    return t;
  }
};

TEST(InverseKinematics, TheArmHasTheUr5Dimensions) {
  Robot r;
  std::vector<double> q(r.actor->dofs.size(), 0.0);
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(*r.actor, q, frames);
  // Stretched out (all joints 0): the flange at x = a2 + a3 = -0.817, y = 0.10 - d4 - d6 ...
  // in the arm's base frame (mounted at (0, 0.10, 0.45) on the cart).
  const Eigen::Vector3d flange = frames[*r.actor->kinematics->link_index("flange")].translation();
  EXPECT_NEAR(flange.x(), -0.425 - 0.39225, 1e-9);
  EXPECT_NEAR(flange.y(), 0.10 - 0.10915 - 0.0823, 1e-9);
  EXPECT_NEAR(flange.z(), 0.45 + 0.089159 - 0.09465, 1e-9);
  // A stretched arm is singular (the elbow at 0); the home pose is not.
  EXPECT_EQ(chain_aspect(*r.actor, q, r.arm, r.at(q)), 0);
  EXPECT_NE(chain_aspect(*r.actor, r.home(), r.arm, r.at(r.home())), 0);
}

// Random reachable poses (made by forward kinematics from a configuration of the same aspect)
// are reached from the home pose, within 1 mm and 0.5°.
TEST(InverseKinematics, ConvergesOnReachableRandomPoses) {
  Robot r;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  const auto home = r.home();
  const int aspect = chain_aspect(*r.actor, home, r.arm, r.at(home));
  int tried = 0;
  for (int trial = 0; tried < 30 && trial < 500; ++trial) {
    auto goal_q = home;
    for (auto d : r.arm) goal_q[d] += u(rng);
    const IkTarget goal = r.at(goal_q);
    if (chain_aspect(*r.actor, goal_q, r.arm, goal) != aspect) continue;  // another aspect
    ++tried;
    const IkSolution sol = solve_ik(*r.actor, home, r.arm, goal, 1e-3, 0.5 * kDeg);
    EXPECT_TRUE(sol.converged) << "trial " << trial << ": " << sol.why << " (error "
                               << sol.error.position << " m, " << sol.error.orientation << " rad)";
    EXPECT_EQ(chain_aspect(*r.actor, sol.q, r.arm, goal), aspect);
    const IkError e = ik_error(*r.actor, sol.q, goal);
    EXPECT_LE(e.position, 1e-3);
    EXPECT_LE(e.orientation, 0.5 * kDeg);
  }
  EXPECT_EQ(tried, 30);
}

// Beyond the arm's reach: no convergence, and a reason.
TEST(InverseKinematics, ReportsAnUnreachablePose) {
  Robot r;
  IkTarget far = r.tool;
  far.position = Eigen::Vector3d(2.5, 0.3, 0.8);
  far.direction = Eigen::Vector3d::UnitX();
  const IkSolution sol = solve_ik(*r.actor, r.home(), r.arm, far, 1e-3, 0.5 * kDeg);
  EXPECT_FALSE(sol.converged);
  EXPECT_FALSE(sol.why.empty());
  EXPECT_GT(sol.error.position, 1.0);
}

// A pose of the other elbow aspect is not reached by crossing the elbow singularity: the
// solver stops in its own aspect and says why.
TEST(InverseKinematics, NeverCrossesIntoAnotherAspect) {
  Robot r;
  const auto home = r.home();
  auto mirrored = home;
  mirrored[r.arm[1]] = home[r.arm[1]] + home[r.arm[2]];  // elbow down: same flange point...
  mirrored[r.arm[2]] = -home[r.arm[2]];
  const IkTarget goal = r.at(mirrored);
  const int aspect = chain_aspect(*r.actor, home, r.arm, goal);
  ASSERT_NE(chain_aspect(*r.actor, mirrored, r.arm, goal), aspect);
  const IkSolution sol = solve_ik(*r.actor, home, r.arm, goal, 1e-3, 0.5 * kDeg);
  EXPECT_EQ(chain_aspect(*r.actor, sol.q, r.arm, goal), aspect);
}

// The direction is a descent direction of the error, and zero at the goal.
TEST(InverseKinematics, TheDirectionReducesTheError) {
  Robot r;
  const auto home = r.home();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    auto goal_q = home;
    for (auto d : r.arm) goal_q[d] += u(rng);
    const IkTarget goal = r.at(goal_q);
    const Eigen::VectorXd dq = ik_direction(*r.actor, home, r.arm, goal);
    auto q = home;
    for (std::size_t k = 0; k < r.arm.size(); ++k)
      q[r.arm[k]] += 1e-3 * dq[static_cast<Eigen::Index>(k)] / dq.norm();
    const IkError before = ik_error(*r.actor, home, goal), after = ik_error(*r.actor, q, goal);
    EXPECT_LT(after.position + 0.2 * after.orientation, before.position + 0.2 * before.orientation);
  }
  EXPECT_LT(ik_direction(*r.actor, home, r.arm, r.at(home)).norm(), 1e-12);
}

}  // namespace
}  // namespace dmu
