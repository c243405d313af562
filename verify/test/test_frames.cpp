// The library's own forward kinematics against poses worked out by hand, and its motion bound
// against the motion it bounds.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "dmu/scenario/scenario.hpp"
#include "dmu/verify/frames.hpp"

namespace dmu::verify {
namespace {

constexpr double kPi = std::numbers::pi;

// A base with a pan joint, a link 0.5 m up turned by the joint origin's rpy, an elbow, and a
// slide along the forearm; a fixed tool at its end.
const char* kArm = R"(<robot name="arm">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="slider"/><link name="tool"/>
  <joint name="pan" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="slide" type="prismatic"><parent link="fore"/><child link="slider"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="1" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="slider"/><child link="tool"/><origin xyz="0.2 0 0"/></joint>
</robot>)";

Actor arm_actor() {
  Actor a;
  a.name = "arm";
  a.urdf = kArm;
  for (const char* n : {"x", "y", "theta"})
    a.dofs.push_back(
        Dof{n, n[0] == 't' ? DofKind::Rotational : DofKind::Translational, -5, 5, n[0] == 't'});
  a.dofs.push_back(Dof{"pan", DofKind::Rotational, -3, 3, false});
  a.dofs.push_back(Dof{"elbow", DofKind::Rotational, -kPi, kPi, true});
  a.dofs.push_back(Dof{"slide", DofKind::Translational, 0, 0.3, false});
  return a;
}

TEST(VerifyFrames, ArmMatchesPosesWorkedOutByHand) {
  const Actor actor = arm_actor();
  const ActorFrames f(actor);
  ASSERT_EQ(f.frame_count(), 5u);
  const auto tool = f.frame("tool");
  ASSERT_TRUE(tool);
  EXPECT_EQ(*f.frame(""), 0u);
  EXPECT_FALSE(f.frame("nose"));
  std::vector<Eigen::Isometry3d> poses;
  // Everything at zero: the elbow frame's rpy turns the forearm's z to -y, x stays x.
  f.pose({0, 0, 0, 0, 0, 0}, poses);
  EXPECT_TRUE(poses[*tool].translation().isApprox(Eigen::Vector3d(0.6, 0, 0.5), 1e-12));
  // Root at (1, 2), theta 90 deg, pan 90 deg: the upper arm turned 180 deg about z, the elbow
  // 0.4 along -x from (1, 2, 0.5), at (0.6, 2, 0.5). The forearm's x: Rz(180) Rx(90) Rz(90) x
  // = Rz(180) Rx(90) y = +z; slid 0.1 and the tool 0.2 further: 0.3 up from the elbow.
  f.pose({1, 2, kPi / 2, kPi / 2, kPi / 2, 0.1}, poses);
  EXPECT_TRUE(poses[*f.frame("fore")].translation().isApprox(Eigen::Vector3d(0.6, 2, 0.5), 1e-12))
      << poses[*f.frame("fore")].translation().transpose();
  EXPECT_TRUE(poses[*tool].translation().isApprox(Eigen::Vector3d(0.6, 2, 0.8), 1e-12))
      << poses[*tool].translation().transpose();
  // The tool's x axis along the world's z, its z axis (the elbow axis) along the world's y
  // (the forearm's z was -y, turned 180 deg about z).
  EXPECT_TRUE(poses[*tool].linear().col(0).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(poses[*tool].linear().col(2).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(VerifyFrames, RootPoseIsRzRyRx) {
  Actor part;
  part.name = "part";
  for (const char* n : {"x", "y", "z"})
    part.dofs.push_back(Dof{n, DofKind::Translational, -5, 5, false});
  for (const char* n : {"roll", "pitch", "yaw"})
    part.dofs.push_back(Dof{n, DofKind::Rotational, -kPi, kPi, true});
  const ActorFrames f(part);
  ASSERT_EQ(f.frame_count(), 1u);
  std::vector<Eigen::Isometry3d> poses;
  const double r = 0.3, p = -0.7, y = 1.1;
  f.pose({1, 2, 3, r, p, y}, poses);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_TRUE(poses[0].linear().isApprox(expected, 1e-12));
  EXPECT_TRUE(poses[0].translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  // Worked out by hand: yaw 90 deg alone takes x to y.
  f.pose({0, 0, 0, 0, 0, kPi / 2}, poses);
  EXPECT_TRUE((poses[0] * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(VerifyFrames, ContinuousAnglesInterpolateTheShortWay) {
  const ActorFrames f(arm_actor());
  std::vector<double> out;
  // theta (continuous) from 170 to -170 deg: through 180, not through 0; pan (limited) linear.
  const double a = 170 * kPi / 180, b = -170 * kPi / 180;
  f.interpolate({0, 0, a, a, 0, 0}, {0, 0, b, b, 0, 0}, 0.5, out);
  EXPECT_NEAR(std::abs(std::remainder(out[2], 2 * kPi)), kPi, 1e-12);
  EXPECT_NEAR(out[3], 0.0, 1e-12);
}

TEST(VerifyFrames, AUrdfJointThatIsNoDofIsAnError) {
  Actor a = arm_actor();
  a.dofs.pop_back();  // no "slide"
  EXPECT_THROW(ActorFrames{a}, InputError);
  a = arm_actor();
  a.urdf = "<robot name='broken'><link name='a'>";
  EXPECT_THROW(ActorFrames{a}, InputError);
}

// Property: no point within the radius moves farther along the interpolated path than the
// bound says, for random configurations, steps and points (the path measured finely).
TEST(VerifyFrames, MotionBoundHoldsForRandomMotions) {
  const Actor actor = arm_actor();
  const ActorFrames f(actor);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Isometry3d> p0, p1, pt;
  std::vector<double> q;
  double tightest = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<double> q0 = {u(rng),     u(rng),     3 * u(rng),
                              2 * u(rng), 3 * u(rng), 0.15 + 0.15 * u(rng)};
    std::vector<double> q1 = q0;
    const double scale = trial % 3 == 0 ? 1.0 : 0.05;
    for (std::size_t d = 0; d < q1.size(); ++d) q1[d] += scale * u(rng);
    q1[5] = std::clamp(q1[5], 0.0, 0.3);
    const std::size_t frame = static_cast<std::size_t>(trial) % f.frame_count();
    const double radius = 0.1;
    const Eigen::Vector3d local = radius * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    f.pose(q0, p0);
    f.pose(q1, p1);
    const double bound = f.motion_bound(frame, radius, q0, q1, p0[frame], p1[frame]);
    double length = 0.0;
    Eigen::Vector3d last = p0[frame] * local;
    for (int k = 1; k <= 2000; ++k) {
      f.interpolate(q0, q1, k / 2000.0, q);
      f.pose(q, pt);
      const Eigen::Vector3d x = pt[frame] * local;
      length += (x - last).norm();
      last = x;
    }
    EXPECT_LE(length, bound * (1 + 1e-9) + 1e-12) << "trial " << trial;
    tightest = std::max(tightest, length / bound);
  }
  // Not a uselessly loose bound either.
  EXPECT_GT(tightest, 0.3);
}

}  // namespace
}  // namespace dmu::verify
