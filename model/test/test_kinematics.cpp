#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dmu/model/kinematics.hpp"

namespace dmu {
namespace {

const char* kPlanarArm = R"(<robot name="planar">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tool" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>)";

// Six revolute joints with skewed axes and offsets, plus a prismatic one: nothing lines up.
const char* kSkewArm = R"(<robot name="skew">
  <link name="b"/><link name="a1"/><link name="a2"/><link name="a3"/><link name="a4"/>
  <link name="a5"/><link name="a6"/><link name="a7"/>
  <joint name="q1" type="revolute"><parent link="b"/><child link="a1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="q2" type="revolute"><parent link="a1"/><child link="a2"/>
    <origin xyz="0.1 0 0.2" rpy="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="q3" type="continuous"><parent link="a2"/><child link="a3"/>
    <origin xyz="0 0.05 0.5" rpy="0 0.4 0"/><axis xyz="0 1 0.2"/></joint>
  <joint name="slide" type="prismatic"><parent link="a3"/><child link="a4"/>
    <origin xyz="0.2 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="q4" type="revolute"><parent link="a4"/><child link="a5"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.5"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="q5" type="revolute"><parent link="a5"/><child link="a6"/>
    <origin xyz="0.1 0.02 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="q6" type="revolute"><parent link="a6"/><child link="a7"/>
    <origin xyz="0.08 0 0" rpy="0.1 0.2 0.3"/><axis xyz="1 0.3 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>)";

TEST(Kinematics, PlanarArmMatchesItsClosedForm) {
  const auto m = KinematicModel::from_urdf(kPlanarArm, "planar.urdf");
  ASSERT_EQ(m.dof_count(), 2u);
  ASSERT_EQ(m.links().size(), 4u);
  KinematicData data;
  for (double q1 : {-1.0, 0.3, 2.0})
    for (double q2 : {-0.5, 0.0, 1.2}) {
      forward_kinematics(m, Eigen::Isometry3d::Identity(), {q1, q2}, data);
      const Eigen::Vector3d tip = data.link_pose[*m.link_index("tip")].translation();
      EXPECT_NEAR(tip.x(), std::cos(q1) + 0.5 * std::cos(q1 + q2), 1e-12);
      EXPECT_NEAR(tip.y(), std::sin(q1) + 0.5 * std::sin(q1 + q2), 1e-12);
      const auto J = point_jacobian(m, data, *m.link_index("tip"), Eigen::Vector3d::Zero());
      EXPECT_NEAR(J(0, 0), -std::sin(q1) - 0.5 * std::sin(q1 + q2), 1e-12);
      EXPECT_NEAR(J(0, 1), -0.5 * std::sin(q1 + q2), 1e-12);
      EXPECT_NEAR(J(5, 0), 1.0, 1e-12);
    }
}

// Property: the analytic Jacobian equals central finite differences of forward kinematics,
// for random configurations, bases and points.
TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  const auto m = KinematicModel::from_urdf(kSkewArm, "skew.urdf");
  ASSERT_EQ(m.dof_count(), 7u);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1, 1);
  KinematicData data, plus, minus;
  const std::size_t link = *m.link_index("a7");
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> q(7);
    for (auto& v : q) v = 1.5 * u(rng);
    q[3] = 0.25 + 0.2 * u(rng);  // the prismatic joint
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.linear() =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    base.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d point(u(rng) * 0.1, u(rng) * 0.1, u(rng) * 0.1);
    forward_kinematics(m, base, q, data);
    const auto J = point_jacobian(m, data, link, point);
    const double h = 1e-6;
    for (std::size_t k = 0; k < 7; ++k) {
      auto qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      forward_kinematics(m, base, qp, plus);
      forward_kinematics(m, base, qm, minus);
      const Eigen::Vector3d v =
          (plus.link_pose[link] * point - minus.link_pose[link] * point) / (2 * h);
      const Eigen::AngleAxisd w(plus.link_pose[link].linear() *
                                minus.link_pose[link].linear().transpose());
      const Eigen::Vector3d omega = w.axis() * w.angle() / (2 * h);
      EXPECT_LT((J.block<3, 1>(0, k) - v).norm(), 1e-6) << "trial " << trial << " DOF " << k;
      EXPECT_LT((J.block<3, 1>(3, k) - omega).norm(), 1e-6) << "trial " << trial << " DOF " << k;
    }
  }
}

TEST(Kinematics, BadUrdfIsAClearError) {
  auto expect_error = [](const std::string& xml, const std::string& part) {
    try {
      KinematicModel::from_urdf(xml, "bad.urdf");
      FAIL() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("bad.urdf"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_error("<robot name='x'><link", "not a valid URDF");
  std::string floating = kPlanarArm;
  floating.replace(floating.find(R"(type="revolute")"), 15, R"(type="floating")");
  expect_error(floating, "floating and planar joints are not supported");
  std::string nan = kPlanarArm;
  nan.replace(nan.find(R"(xyz="1 0 0")"), 11, R"(xyz="nan 0 0")");
  expect_error(nan, "not a valid URDF");  // urdfdom refuses it itself
  std::string zero_axis = kPlanarArm;
  zero_axis.replace(zero_axis.find(R"(<axis xyz="0 0 1"/>)"), 19, R"(<axis xyz="0 0 0"/>)");
  expect_error(zero_axis, "axis");
  EXPECT_THROW(KinematicModel::from_urdf_file("/nonexistent.urdf"), std::invalid_argument);
}

// The project's manikin: enough DOFs for the carrying task, and the anthropometry it claims.
TEST(Kinematics, ManikinModelHasItsAnthropometry) {
  const auto m = KinematicModel::from_urdf_file(DMU_MODELS_DIR "/manikin/manikin.urdf");
  EXPECT_GE(m.dof_count() + 3, 23u);  // with the root's x, y, theta
  KinematicData data;
  forward_kinematics(m, Eigen::Isometry3d::Identity(), std::vector<double>(m.dof_count(), 0.0),
                     data);
  const auto eye = data.link_pose[*m.link_index("eye")];
  EXPECT_NEAR(eye.translation().z(), 0.936 * 1.755, 2e-5);              // the URDF keeps 10 µm
  EXPECT_TRUE(eye.linear().col(1).isApprox(Eigen::Vector3d::UnitY()));  // looking forward
  for (const char* foot : {"left_foot", "right_foot"})
    EXPECT_NEAR(data.link_pose[*m.link_index(foot)].translation().z(), 0.039 * 1.755, 2e-5);
  // Head limits are the physiological maxima: flexion 50°, extension 45°, axial 80°.
  const auto& flex = m.dof_joint(*m.dof_index("head_flexion"));
  EXPECT_NEAR(flex.upper * 180 / M_PI, 50, 1e-3);
  EXPECT_NEAR(flex.lower * 180 / M_PI, -45, 1e-3);
  EXPECT_NEAR(m.dof_joint(*m.dof_index("head_rotation")).upper * 180 / M_PI, 80, 1e-3);
  // Positive flexion looks down.
  std::vector<double> q(m.dof_count(), 0.0);
  q[*m.dof_index("head_flexion")] = 0.3;
  forward_kinematics(m, Eigen::Isometry3d::Identity(), q, data);
  EXPECT_LT(data.link_pose[*m.link_index("eye")].linear().col(1).z(), -0.2);
  // Positive shoulder and elbow flexion take the hand forward; positive abduction away from
  // the body; positive hip flexion lifts the knee forward.
  auto palm_after = [&](const char* joint, double value, const char* link) {
    std::vector<double> qj(m.dof_count(), 0.0);
    qj[*m.dof_index(joint)] = value;
    forward_kinematics(m, Eigen::Isometry3d::Identity(), qj, data);
    return data.link_pose[*m.link_index(link)].translation();
  };
  EXPECT_GT(palm_after("right_shoulder_flexion", 0.5, "right_palm").y(), 0.2);
  EXPECT_GT(palm_after("left_shoulder_flexion", 0.5, "left_palm").y(), 0.2);
  EXPECT_GT(palm_after("right_elbow", 0.5, "right_palm").y(), 0.1);
  EXPECT_GT(palm_after("right_shoulder_abduction", 0.5, "right_palm").x(), 0.4);
  EXPECT_LT(palm_after("left_shoulder_abduction", 0.5, "left_palm").x(), -0.4);
  EXPECT_GT(palm_after("right_hip_flexion", 0.5, "right_shank").y(), 0.1);
}

}  // namespace
}  // namespace dmu
