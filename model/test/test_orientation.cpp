// Orientation goals: the roll/pitch/yaw rate mapping against finite differences of the
// rotation, the attraction agent turning a rigid part to its goal orientation (and the session
// refusing success at the position alone), planar actors' final heading, intermediate targets
// with an orientation through the blackboard and the control channel.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include "agent_thread.hpp"
#include "dmu/blackboard/blackboard.hpp"
#include "dmu/control/control_client.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/orientation.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/report/summary.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Eigen::Matrix3d rot(const Rpy& a) {
  return rotation_rpy(a[0], a[1], a[2]);
}

// Eigen's own angle of b * a^T, independent of rotation_vector.
double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(b * a.transpose()).angle();
}

Rpy random_rpy(std::mt19937& rng) {
  std::uniform_real_distribution<double> turn(-kPi, kPi), half(-0.5 * kPi, 0.5 * kPi);
  return {turn(rng), half(rng), turn(rng)};
}

// Pitches within 1e-2 rad of +-90 degrees and a few exactly there.
Rpy near_singular_rpy(std::mt19937& rng, int i) {
  std::uniform_real_distribution<double> turn(-kPi, kPi), off(1e-6, 1e-2);
  const double sign = i % 2 ? 1.0 : -1.0;
  const double pitch = sign * (0.5 * kPi - (i % 5 == 0 ? 0.0 : off(rng)));
  return {turn(rng), pitch, turn(rng)};
}

// ------------------------------------------------------------------ the rate mapping

TEST(Orientation, RateMatrixMatchesFiniteDifferencesOfTheRotation) {
  std::mt19937 rng(20240614);
  std::normal_distribution<double> n(0.0, 1.0);
  const double h = 1e-6;
  for (int i = 0; i < 400; ++i) {
    const Rpy rpy = i < 300 ? random_rpy(rng) : near_singular_rpy(rng, i);
    const Eigen::Vector3d rate(n(rng), n(rng), n(rng));
    const Rpy plus{rpy[0] + h * rate[0], rpy[1] + h * rate[1], rpy[2] + h * rate[2]};
    const Rpy minus{rpy[0] - h * rate[0], rpy[1] - h * rate[1], rpy[2] - h * rate[2]};
    // Central difference of R(t): dR/dt R^T is [omega]x.
    const Eigen::Matrix3d d = (rot(plus) - rot(minus)) / (2 * h) * rot(rpy).transpose();
    const Eigen::Vector3d omega(d(2, 1), d(0, 2), d(1, 0));
    const Eigen::Vector3d expected = rpy_rate_matrix(rpy) * rate;
    EXPECT_LT((omega - expected).norm(), 1e-6 * (1.0 + rate.norm()))
        << "rpy " << rpy[0] << " " << rpy[1] << " " << rpy[2];
    // The skew part is all there is.
    EXPECT_LT((d + d.transpose()).norm(), 1e-6 * (1.0 + rate.norm()));
  }
}

TEST(Orientation, RatesInvertTheMatrixAwayFromTheSingularity) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const Rpy rpy = random_rpy(rng);
    if (std::abs(std::cos(rpy[1])) < 0.15) continue;  // damping starts below 0.1
    ++checked;
    const Eigen::Vector3d omega(n(rng), n(rng), n(rng));
    const Eigen::Vector3d rates = rpy_rates(rpy, omega);
    EXPECT_LT((rpy_rate_matrix(rpy) * rates - omega).norm(), 1e-9 * omega.norm());
  }
  EXPECT_GT(checked, 400);
}

TEST(Orientation, RatesNearPitchNinetyAreBoundedAndTurnTowardTheGoal) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    const Rpy rpy = near_singular_rpy(rng, i);
    const Eigen::Vector3d omega(n(rng), n(rng), n(rng));
    const Eigen::Vector3d rates = rpy_rates(rpy, omega);
    ASSERT_TRUE(rates.allFinite());
    // Damping 0.1 at worst: no rate beyond |omega| / (2 * 0.1) plus the undamped part.
    EXPECT_LT(rates.norm(), 12.0 * omega.norm());
    // The angular velocity the rates give has a positive component along omega: a step along
    // them reduces the rotation error.
    EXPECT_GT((rpy_rate_matrix(rpy) * rates).dot(omega), 0.0);
  }
}

// Steps of Δor along the normalised rates, as the blackboard applies them, from random starts
// (some at pitch +-90 degrees) to random goals (some there too): the error goes down to the
// dead band, at every step along the shortest rotation.
TEST(Orientation, NormalisedStepsReachAnyGoalOrientation) {
  std::mt19937 rng(3);
  const double delta_or = 1.0 * kDeg;
  double max_ratio = 0.0;  // steps taken over the geodesic's
  int lines = 0;           // cases that finished on the straight line in roll/pitch/yaw
  for (int i = 0; i < 1000; ++i) {
    Turner turner;
    Rpy now = i % 4 == 0 ? near_singular_rpy(rng, i) : random_rpy(rng);
    const Rpy goal = i % 7 == 0 ? near_singular_rpy(rng, i + 1) : random_rpy(rng);
    const double start_error = angle_between(rot(now), rot(goal));
    int steps = 0;
    double previous = start_error;
    for (; steps < 5000; ++steps) {
      const auto rates = turner.direction(now, goal, delta_or, 0.5 * delta_or);
      if (!rates) break;
      for (int k = 0; k < 3; ++k) now[k] += delta_or * (*rates)[k] / rates->norm();
      // Every step along the shortest rotation brings the part closer.
      const double e = angle_between(rot(now), rot(goal));
      if (!turner.on_line()) {
        EXPECT_LT(e, previous) << "case " << i << " step " << steps;
      }
      previous = e;
    }
    lines += turner.on_line();
    // It stops within half the largest turn a step can make (sqrt(2) delta_or), never
    // oscillating about the goal.
    const double error = angle_between(rot(now), rot(goal));
    EXPECT_LE(error, 0.5 * std::sqrt(2.0) * delta_or + 1e-9)
        << "case " << i << " from " << start_error / kDeg << " deg";
    EXPECT_LT(steps, 5000) << "case " << i;
    max_ratio = std::max(max_ratio, steps / (start_error / delta_or));
  }
  std::cout << "steps over the geodesic's, at most: " << max_ratio << "; " << lines
            << " of 1000 finished along the roll/pitch/yaw line\n";
  EXPECT_LT(lines, 100);
}

TEST(Orientation, RotationVectorIsTheShortestRotation) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> angle(1e-3, kPi - 1e-3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d from = rot(random_rpy(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const double a = angle(rng);
    const Eigen::Matrix3d to = Eigen::AngleAxisd(a, axis).toRotationMatrix() * from;
    EXPECT_LT((rotation_vector(from, to) - a * axis).norm(), 1e-9);
    EXPECT_NEAR(rotation_angle(from, to), a, 1e-9);
  }
  EXPECT_EQ(rotation_vector(rot({0.1, 0.2, 0.3}), rot({0.1, 0.2, 0.3})).norm(), 0.0);
  // Half a turn: an angle of pi about some axis, never NaN.
  const Eigen::Vector3d half = rotation_vector(Eigen::Matrix3d::Identity(), rot({kPi, 0, 0}));
  EXPECT_NEAR(half.norm(), kPi, 1e-12);
}

TEST(Orientation, RpyOfInvertsRotationRpy) {
  std::mt19937 rng(9);
  for (int i = 0; i < 200; ++i) {
    const Rpy a = i < 150 ? random_rpy(rng) : near_singular_rpy(rng, i);
    EXPECT_LT(angle_between(rot(rpy_of(rot(a))), rot(a)), 1e-9);
  }
}

Actor planar_actor() {
  Actor a;
  a.name = "mobile";
  a.dofs = {Dof{"x", DofKind::Translational, -5, 5}, Dof{"y", DofKind::Translational, -5, 5},
            Dof{"theta", DofKind::Rotational, 0, 0, true}};
  return a;
}

TEST(Orientation, AnActorCannotTakeAnOrientationItHasNoDofFor) {
  Actor a = planar_actor();
  EXPECT_EQ(orientation_unreachable(a, {0, 0, 2.5}), "");
  EXPECT_NE(orientation_unreachable(a, {0.1, 0, 0}).find("has no root DOF roll"),
            std::string::npos);
  EXPECT_NE(orientation_unreachable(a, {0, -0.1, 0}).find("has no root DOF pitch"),
            std::string::npos);
  a.dofs[2] = Dof{"theta", DofKind::Rotational, -kPi / 2, kPi / 2};
  EXPECT_NE(orientation_unreachable(a, {0, 0, 2.5}).find("outside the limits of mobile.theta"),
            std::string::npos);
  // One turn down lies inside: -1.5 + 2 pi is the same heading.
  EXPECT_EQ(orientation_unreachable(a, {0, 0, -1.5 + 2 * kPi}), "");
  EXPECT_FALSE(valid_orientation({0, 0, 7.0}));
  EXPECT_FALSE(valid_orientation({0, std::nan(""), 0}));
  EXPECT_TRUE(valid_orientation({-6.2, 0, 6.2}));
  EXPECT_FALSE(valid_orientation_tolerance(0.0));
  EXPECT_FALSE(valid_orientation_tolerance(3.2));
  EXPECT_TRUE(valid_orientation_tolerance(kPi));
}

// ------------------------------------------------------------------ sessions

// A rigid part (a box) free in space, its attraction on `dofs`; the goal `target` at
// (0.4, -0.3, 0.2) with `goal_rpy` (radians).
std::string part_scenario(const Rpy& start, const std::optional<Rpy>& goal_rpy,
                          const std::string& dofs, std::uint64_t stall_ticks = 200,
                          const Eigen::Vector3d& at = {0.4, -0.3, 0.2}) {
  std::ostringstream y;
  y.precision(17);
  y << "name: turn\nangle_unit: rad\ndelta_pos: 0.01\ndelta_or: " << 1.0 * kDeg << "\n"
    << "stop: {max_ticks: 5000, stall_ticks: " << stall_ticks << "}\n"
    << "actors:\n  - name: part\n    dofs:\n";
  for (const char* n : {"x", "y", "z"})
    y << "      - {name: " << n << ", type: translational, lower: -2, upper: 2}\n";
  for (const char* n : {"roll", "pitch", "yaw"})
    y << "      - {name: " << n << ", type: rotational, continuous: true}\n";
  y << "    start: {roll: " << start[0] << ", pitch: " << start[1] << ", yaw: " << start[2] << "}\n"
    << "    geometry:\n      - {name: block, box: {size: [0.3, 0.1, 0.05]}}\n"
    << "targets:\n  - {name: seat, position: [" << at.x() << ", " << at.y() << ", " << at.z()
    << "]";
  if (goal_rpy)
    y << ", orientation: [" << (*goal_rpy)[0] << ", " << (*goal_rpy)[1] << ", " << (*goal_rpy)[2]
      << "]";
  y << "}\n"
    << "goal: {actor: part, target: seat, tolerance: 0.02, orientation_tolerance: " << 3 * kDeg
    << "}\n"
    << "agents:\n  - {id: attraction, kind: attraction, actor: part, dofs: [" << dofs << "]}\n";
  return y.str();
}

struct Trajectory {
  std::vector<std::uint64_t> ticks;
  std::vector<std::vector<double>> q;  // every column after the tick
};

Trajectory read_trajectory(const fs::path& file) {
  Trajectory t;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string cell;
    std::getline(ls, cell, ',');
    t.ticks.push_back(std::stoull(cell));
    std::vector<double> q;
    while (std::getline(ls, cell, ',')) {
      try {
        q.push_back(std::stod(cell));
      } catch (const std::exception&) {
        break;  // the contributors' column
      }
    }
    t.q.push_back(q);
  }
  return t;
}

test::InProcessRun run(const std::string& text, const std::string& name) {
  return test::run_in_process(parse_scenario(text, name + ".yaml"), name,
                              fs::temp_directory_path());
}

TEST(OrientationSession, ARigidPartReachesGoalsFarOffItsStartOrientation) {
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  const Rpy start{0.3, -0.4, 1.0};
  for (const double degrees : {12.0, 60.0, 120.0, 168.0}) {
    SCOPED_TRACE(std::to_string(degrees) + " deg");
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Matrix3d goal = Eigen::AngleAxisd(degrees * kDeg, axis) * rot(start);
    const Rpy goal_rpy = rpy_of(goal);
    const auto r = run(part_scenario(start, goal_rpy, "x, y, z, roll, pitch, yaw"),
                       "turn-" + std::to_string(static_cast<int>(degrees)));
    EXPECT_EQ(r.result.reason, StopReason::TargetReached);
    ASSERT_TRUE(r.result.goal_orientation_error);
    EXPECT_LE(*r.result.goal_orientation_error, 3 * kDeg);
    EXPECT_LE(*r.result.goal_distance, 0.02);
    // Read back independently: the final rotation against the goal's, by Eigen.
    const auto& q = r.result.final_configuration[0];
    EXPECT_LE(angle_between(rot({q[3], q[4], q[5]}), goal), 3 * kDeg);
    // The shortest rotation: the error goes down at every tick until the last steps, at about
    // a degree a tick.
    const Trajectory t = read_trajectory(r.results / "trajectory.csv");
    ASSERT_GT(t.q.size(), 2u);
    double previous = 10.0;
    for (std::size_t k = 0; k < t.q.size(); ++k) {
      const double e = angle_between(rot({t.q[k][3], t.q[k][4], t.q[k][5]}), goal);
      if (e > 2 * kDeg) {
        EXPECT_LT(e, previous) << "tick " << t.ticks[k];
      }
      previous = e;
    }
    // About a degree or 1 cm a tick, whichever takes longer (the two run together).
    EXPECT_LT(static_cast<double>(r.result.ticks),
              std::max(1.6 * degrees, std::hypot(0.4, 0.3, 0.2) / 0.01) + 30);
    const std::string summary = [&] {
      std::ifstream in(r.results / "summary.yaml");
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    }();
    EXPECT_NE(summary.find("goal_orientation_error_deg: "), std::string::npos) << summary;
    std::ifstream report(r.results / "report.json");
    std::stringstream rs;
    rs << report.rdbuf();
    EXPECT_NE(rs.str().find("\"orientation_error_deg\""), std::string::npos);
    fs::remove_all(r.results);
  }
}

TEST(OrientationSession, AtThePositionAloneThePartHasNotReachedItsGoal) {
  const Rpy start{0, 0, 0};
  const Rpy goal{0, 0, 90 * kDeg};
  const auto r = run(part_scenario(start, goal, "x, y, z", 60), "position-only");
  EXPECT_EQ(r.result.reason, StopReason::Stall);
  EXPECT_NE(exit_code(parse_scenario(part_scenario(start, goal, "x, y, z"), "p.yaml"), r.result),
            0);
  ASSERT_TRUE(r.result.goal_distance);
  EXPECT_LE(*r.result.goal_distance, 0.02);  // there, but turned the wrong way
  ASSERT_TRUE(r.result.goal_orientation_error);
  EXPECT_NEAR(*r.result.goal_orientation_error, 90 * kDeg, 1e-9);
  std::ostringstream printed;
  print_summary(printed, parse_scenario(part_scenario(start, goal, "x, y, z"), "p.yaml"), r.result,
                "s", {});
  EXPECT_NE(printed.str().find("orientation 90 deg off, tolerance 3 deg"), std::string::npos)
      << printed.str();
  fs::remove_all(r.results);
}

// Turning in place counts as progress: the position never improves, yet no stall in 20 ticks.
TEST(OrientationSession, TurningTowardTheGoalIsProgress) {
  const Rpy goal{0, 0, 120 * kDeg};
  const auto r = run(part_scenario({0, 0, 0}, goal, "x, y, z, roll, pitch, yaw", 20, {0, 0, 0}),
                     "turn-in-place");
  EXPECT_EQ(r.result.reason, StopReason::TargetReached);
  EXPECT_GT(r.result.ticks, 100u);  // a degree a tick, far beyond the stall window
  fs::remove_all(r.results);
}

// A planar mobile heads toward the target on the way (the paper's attraction), then turns to
// the target's own heading.
TEST(OrientationSession, APlanarActorEndsWithTheTargetsHeading) {
  const char* text = R"(name: planar-heading
delta_pos: 0.01
delta_or: 2
stop: {max_ticks: 2000, stall_ticks: 100}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
targets:
  - {name: dock, position: [1, 0], orientation: [0, 0, 90]}
goal: {actor: mobile, target: dock, tolerance: 0.02, orientation_tolerance: 2}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta]}
)";
  const auto r = run(text, "planar-heading");
  EXPECT_EQ(r.result.reason, StopReason::TargetReached);
  const auto& q = r.result.final_configuration[0];
  EXPECT_NEAR(q[2], 90 * kDeg, 2 * kDeg);
  // Halfway, it faced the target: y_m = (-sin θ, cos θ) along +x is θ = -90 degrees.
  const Trajectory t = read_trajectory(r.results / "trajectory.csv");
  bool faced = false;
  for (const auto& row : t.q)
    if (std::abs(row[0] - 0.5) < 0.01) faced = faced || std::abs(row[2] + 90 * kDeg) < 2 * kDeg;
  EXPECT_TRUE(faced);
  fs::remove_all(r.results);
}

TEST(OrientationScenario, TargetsAndGoalsWithAnOrientation) {
  const Scenario s = parse_scenario(part_scenario({0, 0, 0}, Rpy{0.1, 0.2, 0.3}, "x, y"), "a.yaml");
  ASSERT_TRUE(s.model.targets[0].orientation);
  EXPECT_EQ(*s.model.targets[0].orientation, (Rpy{0.1, 0.2, 0.3}));
  EXPECT_NEAR(s.goal->orientation_tolerance, 3 * kDeg, 1e-15);
  const char* planar = R"(name: p
delta_pos: 0.01
delta_or: 2
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
targets:
  - {name: dock, position: [1, 0], ORIENTATION}
goal: {actor: mobile, target: dock, tolerance: 0.02GOALEXTRA}
waypoints: [{actor: mobile, target: dock}]
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta]}
)";
  auto with = [&](const std::string& orientation, const std::string& goal_extra = "") {
    std::string t = planar;
    t.replace(t.find("ORIENTATION"), 11, orientation);
    t.replace(t.find("GOALEXTRA"), 9, goal_extra);
    return t;
  };
  auto error = [&](const std::string& text) {
    try {
      parse_scenario(text, "p.yaml");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const Scenario p = parse_scenario(with("orientation: [0, 0, 45]"), "p.yaml");
  EXPECT_NEAR((*p.model.targets[0].orientation)[2], 45 * kDeg, 1e-15);
  EXPECT_NEAR(p.goal->orientation_tolerance, kDefaultOrientationTolerance, 1e-15);
  ASSERT_EQ(p.waypoints.size(), 1u);
  ASSERT_TRUE(p.waypoints[0].orientation);
  EXPECT_NEAR((*p.waypoints[0].orientation)[2], 45 * kDeg, 1e-15);
  EXPECT_NE(error(with("orientation: [0, 45]")).find("p.yaml:11:"), std::string::npos);
  EXPECT_NE(error(with("orientation: [0, 45]")).find("must be [roll, pitch, yaw]"),
            std::string::npos);
  EXPECT_NE(error(with("orientation: [0, 0, 400]")).find("within one turn"), std::string::npos);
  EXPECT_NE(error(with("orientation: [0, 0, .nan]")).find("must be a finite number"), std::string::npos);
  EXPECT_NE(error(with("orientation: [10, 0, 0]"))
                .find("has an orientation the goal actor cannot take: actor 'mobile' has no root "
                      "DOF roll"),
            std::string::npos);
  EXPECT_NE(
      error(with("orientation: [0, 0, 1]", ", orientation_tolerance: 200")).find("at most 180 deg"),
      std::string::npos);
  EXPECT_NE(error(with("orientation: [0, 0, 1]", ", orientation_tolerance: 0")).find("must be > 0"),
            std::string::npos);
}

// ------------------------------------------------------------------ intermediate targets

SceneModel part_model() {
  const Scenario s = parse_scenario(part_scenario({0, 0, 0}, std::nullopt, "x, y, z"), "m.yaml");
  return s.model;
}

TEST(OrientationWaypoint, ReachedOnlyWithinBothTolerances) {
  const SceneModel model = part_model();
  BlackboardParams params;
  params.session_id = "s";
  params.delta_or = 1 * kDeg;
  AgentSpec spec{"turner", "constant", "part", {"x", "yaw"}, 1, false, "{}"};
  Blackboard bb(model, {{0, 0, 0, 0, 0, 0}}, {spec}, params);
  bb.set_alive(0, true);
  Waypoint w;
  w.actor = "part";
  w.tolerance = 0.05;
  w.orientation = Rpy{0, 0, 10 * kDeg};
  w.orientation_tolerance = 2.5 * kDeg;
  bb.add_waypoint(w);
  // At the position already, but turned 10 degrees away: armed, not reached.
  ASSERT_EQ(bb.waypoints().size(), 1u);
  EXPECT_TRUE(bb.waypoints()[0].armed);
  EXPECT_NEAR(bb.waypoint_orientation_error(bb.waypoints()[0]), 10 * kDeg, 1e-12);
  std::uint64_t reached_at = 0;
  for (int k = 0; k < 20 && !bb.waypoints().empty(); ++k) {
    Contribution c{"turner", "s", bb.tick(), "part", {{"yaw", 1.0}}, {}, "", {}};
    ASSERT_TRUE(bb.submit(c).accepted());
    const StepReport report = bb.step();
    if (!report.waypoints_reached.empty()) reached_at = bb.tick();
  }
  // Reached at 8 degrees (within 2.5 of 10), not before.
  EXPECT_EQ(reached_at, 8u);
}

TEST(OrientationWaypoint, BadOrientationsAreRefusedWhereTheyEnter) {
  const SceneModel model = part_model();
  BlackboardParams params;
  params.session_id = "s";
  AgentSpec spec{"op", "operator", "part", {"x"}, 1, false, "{}"};
  Blackboard bb(model, {{0, 0, 0, 0, 0, 0}}, {spec}, params);
  bb.set_alive(0, true);
  auto refused = [&](Waypoint w) {
    w.actor = "part";
    try {
      bb.add_waypoint(w);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  Waypoint w;
  w.orientation = Rpy{0, std::nan(""), 0};
  EXPECT_NE(refused(w).find("finite and within one turn"), std::string::npos);
  w.orientation = Rpy{0, 0, 10.0};
  EXPECT_NE(refused(w).find("finite and within one turn"), std::string::npos);
  w.orientation = Rpy{0, 0, 1.0};
  w.orientation_tolerance = 0.0;
  EXPECT_NE(refused(w).find("orientation tolerance"), std::string::npos);
  w.orientation_tolerance = 4.0;
  EXPECT_NE(refused(w).find("at most 180 degrees"), std::string::npos);
  w.orientation_tolerance = 0.1;
  EXPECT_EQ(refused(w), "accepted");
  // On the wire (a contribution's placement): a non-finite value refuses the contribution.
  Contribution c{"op", "s", 0, "part", {{"x", 1.0}}, {}, "", {}};
  Waypoint bad;
  bad.orientation = Rpy{0, 0, std::numeric_limits<double>::infinity()};
  c.waypoints = {bad};
  const SubmitResult r = bb.submit(c);
  ASSERT_FALSE(r.accepted());
  EXPECT_EQ(*r.refusal, Refusal::NonFinite);
  // A value out of range is the database's to refuse: dropped with its reason, the motion kept.
  c.waypoints[0].orientation = Rpy{0, 0, 9.0};
  ASSERT_TRUE(bb.submit(c).accepted());
  const StepReport report = bb.step();
  ASSERT_EQ(report.waypoints_dropped.size(), 1u);
  EXPECT_NE(report.waypoints_dropped[0].second.find("within one turn"), std::string::npos);
  EXPECT_EQ(bb.configuration()[0][0], params.delta_pos);
  // A planar actor cannot be sent to a roll.
  SceneModel planar;
  planar.actors = {planar_actor()};
  Blackboard pb(planar, {{0, 0, 0}}, {}, params);
  Waypoint roll;
  roll.actor = "mobile";
  roll.orientation = Rpy{0.2, 0, 0};
  try {
    pb.add_waypoint(roll);
    ADD_FAILURE() << "a roll for a planar actor was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has no root DOF roll"), std::string::npos) << e.what();
  }
}

// A control places an intermediate target with an orientation (as dmu-ctl target add ... --rpy
// does); the part's attraction turns to it on the way, the blackboard sees it reached only once
// turned, and the part then goes on to its goal (which has no orientation).
TEST(OrientationWaypoint, AControlPlacesOneAndThePartTurnsToIt) {
  const Scenario s = parse_scenario(
      part_scenario({0, 0, 0}, std::nullopt, "x, y, z, roll, pitch, yaw", 300), "wp.yaml");
  InProcessBus bus;
  InProcessBus::Server server(bus);
  InProcessBus::Controller controller(bus);
  SessionOptions o;
  o.session_id = "orient-wp";
  o.hold_for_start = true;
  o.results_dir = fs::temp_directory_path() / ("dmu-orient-wp-" + std::to_string(getpid()));
  fs::remove_all(o.results_dir);
  Session session(s, server, o);
  std::atomic<bool> stop{false};
  SessionResult result;
  std::thread thread([&] { result = session.run(stop); });
  test::AgentThread attraction(bus, "attraction", "attraction");
  ControlData add;
  add.command = ControlCommand::AddWaypoint;
  add.actor = "part";
  add.values = {0.0, 0.4, 0.0};
  add.orientation = Rpy{0.5, -0.3, 1.2};
  add.orientation_tolerance = 2 * kDeg;
  const auto answer = send_and_wait(controller, add, 20s, "test");
  ASSERT_TRUE(answer);
  EXPECT_TRUE(answer->applied) << answer->text;
  EXPECT_NE(answer->text.find("roll/pitch/yaw ("), std::string::npos) << answer->text;
  ControlData bad = add;
  bad.orientation = Rpy{0, 0, std::nan("")};
  const auto refused = send_and_wait(controller, bad, 20s, "test");
  ASSERT_TRUE(refused);
  EXPECT_FALSE(refused->applied);
  EXPECT_NE(refused->text.find("finite and within one turn"), std::string::npos) << refused->text;
  ControlData start;
  start.command = ControlCommand::Start;
  ASSERT_TRUE(send_and_wait(controller, start, 20s, "test"));
  thread.join();
  EXPECT_EQ(result.reason, StopReason::TargetReached);
  EXPECT_EQ(result.waypoints_reached, 1u);
  std::optional<std::uint64_t> reached;
  for (const auto& e : bus.events())
    if (e.kind == EventKind::WaypointReached) reached = e.tick;
  ASSERT_TRUE(reached);
  const Trajectory t = read_trajectory(o.results_dir / "trajectory.csv");
  const Eigen::Matrix3d wanted = rot({0.5, -0.3, 1.2});
  for (std::size_t k = 0; k < t.ticks.size(); ++k) {
    const auto& q = t.q[k];
    const double e = angle_between(rot({q[3], q[4], q[5]}), wanted);
    const double d = std::hypot(q[0], q[1] - 0.4, q[2]);
    if (t.ticks[k] < *reached) {
      EXPECT_FALSE(d <= 0.02 && e <= 2 * kDeg) << "tick " << t.ticks[k];
    }
    if (t.ticks[k] == *reached) {
      EXPECT_LE(d, 0.02);
      EXPECT_LE(e, 2 * kDeg);
    }
  }
  fs::remove_all(o.results_dir);
}

}  // namespace
}  // namespace dmu
