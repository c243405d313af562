// The whole path judged (path_check.hpp, ActorCollision::sweep): collisions between ticks that
// the ticks alone miss, the motion bound as an upper bound of real motion, the depth estimate,
// jumps, and a manikin's stance on its supports.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dmu/model/kinematics.hpp"
#include "dmu/model/path_check.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

// A 0.1 m box moved along x, and a 2 cm cube at x = 0.85 in its way.
Scenario box_and_post(const std::string& extra = "") {
  return parse_scenario(R"(name: jump
delta_pos: 0.3
delta_or: 1
)" + extra + R"(environment:
  - {name: post, box: {size: [0.02, 0.02, 0.02]}, pose: {xyz: [0.85, 0, 0]}}
actors:
  - name: box
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    geometry:
      - {name: box-body, box: {size: [0.1, 0.1, 0.1]}}
targets:
  - {name: far, position: [2, 0]}
goal: {actor: box, target: far, tolerance: 0.03}
agents:
  - {id: pull, kind: attraction, actor: box, dofs: [x, y]}
)",
                        "jump.yaml");
}

Configuration at_x(double x, double theta = 0.0) {
  return {{x, 0.0, theta}};
}

TEST(Sweep, FindsACollisionBetweenTicksThatTheTicksMiss) {
  const Scenario s = box_and_post();
  const ActorCollision c(s.model, 0);
  // At x = 0.7 the box spans [0.65, 0.75], at x = 1.0 [0.95, 1.05]: the post at [0.84, 0.86]
  // is touched by neither, but the box passes through it on the way.
  EXPECT_FALSE(c.evaluate(at_x(0.7)).colliding());
  EXPECT_FALSE(c.evaluate(at_x(1.0)).colliding());
  const SweepResult r = c.sweep(at_x(0.7), at_x(1.0), 0.005);
  EXPECT_TRUE(r.colliding);
  EXPECT_GT(r.first, 0.0);
  EXPECT_LT(r.first, 1.0);
  EXPECT_NEAR(r.bound, 0.3, 1e-12);
  EXPECT_EQ(s.model.bodies[static_cast<std::size_t>(r.body_a)].name, "box-body");
  EXPECT_EQ(s.model.bodies[static_cast<std::size_t>(r.body_b)].name, "post");
  // A step coarser than the obstacle jumps it, which is why the resolution must be fine.
  const SweepResult coarse = c.sweep(at_x(0.7), at_x(1.0), 0.3);
  EXPECT_EQ(coarse.evaluations, 1u);
  EXPECT_FALSE(coarse.colliding);
}

TEST(Sweep, EvaluatesEnoughSubStepsForTheResolutionAndNoneWhenNothingIsNear) {
  const Scenario s = box_and_post();
  const ActorCollision c(s.model, 0);
  // Nowhere near the post: the traversal finds no candidate, nothing to evaluate.
  const SweepResult far = c.sweep({{0.0, 2.0, 0.0}}, {{0.3, 2.0, 0.0}}, 0.01);
  EXPECT_FALSE(far.colliding);
  EXPECT_EQ(far.evaluations, 30u);
  // A turn moves the box's corners by the angle times its radius.
  const double radius = std::sqrt(3.0) * 0.05;
  EXPECT_NEAR(c.motion_bound({0, 0, 0}, {0, 0, 0.5}), 0.5 * radius, 1e-12);
  // Continuous angles go the short way: from 179 deg to -179 deg is 2 deg.
  const double deg = std::numbers::pi / 180;
  EXPECT_NEAR(c.motion_bound({0, 0, 179 * deg}, {0, 0, -179 * deg}), 2 * deg * radius, 1e-12);
}

TEST(Sweep, DepthEstimateOfABoxPushedIntoAWall) {
  const Scenario s = parse_scenario(R"(name: depth
delta_pos: 0.01
delta_or: 1
environment:
  - {name: wall, box: {size: [0.2, 2, 2]}, pose: {xyz: [1.1, 0, 0]}}
actors:
  - name: box
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
    geometry:
      - {name: box-body, box: {size: [0.1, 0.1, 0.1]}}
agents: [{id: c, kind: constant, actor: box, dofs: [x], params: {delta: {x: 1}}}]
)",
                                    "depth.yaml");
  const ActorCollision c(s.model, 0);
  for (const double depth : {0.002, 0.012, 0.04}) {
    int a = -1, b = -1;
    // The wall's face is at x = 1.0; the box's front face at x + 0.05.
    EXPECT_NEAR(c.depth({{0.95 + depth}}, &a, &b), depth, 1e-9) << depth;
    EXPECT_EQ(s.model.bodies[static_cast<std::size_t>(a)].name, "box-body");
    EXPECT_EQ(s.model.bodies[static_cast<std::size_t>(b)].name, "wall");
  }
  EXPECT_EQ(c.depth({{0.9}}), 0.0);
}

// The bound is an upper bound of how far any vertex of any body really moves along the
// straight joint-space motion, for the manikin's 26 joints and its root (seeded, dense
// sampling of the motion).
TEST(Sweep, MotionBoundIsAnUpperBoundOfTheManikinsRealMotion) {
  const Scenario s = parse_scenario(R"(name: manikin
delta_pos: 0.01
delta_or: 1
actors:
  - name: manikin
    urdf: )" + std::string(DMU_MODELS_DIR) +
                                        R"(/manikin/manikin.urdf
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
agents: [{id: c, kind: constant, actor: manikin, dofs: [x], params: {delta: {x: 1}}}]
)",
                                    "manikin.yaml");
  const ActorCollision c(s.model, 0);
  const Actor& actor = s.model.actors[0];
  std::mt19937_64 rng(14);
  auto random_q = [&] {
    std::vector<double> q(actor.dofs.size());
    for (std::size_t d = 0; d < q.size(); ++d) {
      const Dof& dof = actor.dofs[d];
      const double lo = dof.continuous ? -3.1 : std::max(dof.lower, -2.0);
      const double hi = dof.continuous ? 3.1 : std::min(dof.upper, 2.0);
      q[d] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    return q;
  };
  auto vertices = [&](const std::vector<double>& q) {
    std::vector<Eigen::Isometry3d> frames;
    frame_poses(actor, q, frames);
    std::vector<Eigen::Vector3d> out;
    for (const auto& b : s.model.bodies) {
      const auto link = *actor.kinematics->link_index(b.link);
      for (const auto& v : b.mesh->vertices) out.push_back(frames[link] * v);
    }
    return out;
  };
  for (int trial = 0; trial < 40; ++trial) {
    const auto q0 = random_q();
    auto q1 = q0;
    const double scale = trial < 20 ? 0.02 : 0.5;  // tick-sized steps, then large ones
    for (std::size_t d = 0; d < q1.size(); ++d)
      q1[d] += std::uniform_real_distribution<double>(-scale, scale)(rng);
    const double bound = c.motion_bound(q0, q1);
    const auto start = vertices(q0);
    double moved = 0.0;
    for (int k = 1; k <= 50; ++k) {
      std::vector<double> q(q0.size());
      for (std::size_t d = 0; d < q.size(); ++d) q[d] = q0[d] + (q1[d] - q0[d]) * k / 50.0;
      const auto now = vertices(q);
      for (std::size_t v = 0; v < now.size(); ++v)
        moved = std::max(moved, (now[v] - start[v]).norm());
    }
    EXPECT_LE(moved, bound + 1e-12) << trial;
    EXPECT_GT(moved, 0.05 * bound) << "a bound this loose would cost needless sub-steps";
  }
}

TEST(PathMonitor, JudgesEveryTickAndTheWayBetweenAndStartsOverAfterAJump) {
  const Scenario s = box_and_post();
  PathMonitor m(s.model, {}, 0.005);
  m.begin(0, at_x(0.4));
  m.advance(1, at_x(0.7));
  EXPECT_TRUE(m.report().collision_free());
  m.advance(2, at_x(1.0));  // through the post between ticks 1 and 2
  EXPECT_EQ(m.report().colliding_ticks, 1u);
  EXPECT_EQ(m.report().first_collision, 2u);
  EXPECT_EQ(m.report().deepest_body_b, "post");
  // A control moved the box back to x = 0.7: not a motion through the post.
  m.begin(3, at_x(0.7));
  m.advance(4, at_x(0.75));
  EXPECT_EQ(m.report().colliding_ticks, 1u);
  EXPECT_EQ(m.report().last_collision, 2u);
  EXPECT_EQ(m.report().jumps, 1u);
  EXPECT_EQ(m.report().ticks, 5u);
  EXPECT_GE(m.report().evaluations, 5u + 60u);  // 0.3 m at 5 mm apart
}

TEST(PathMonitor, ReportsTheSmallestClearanceAtATickAndWhere) {
  const Scenario s = box_and_post();
  PathMonitor m(s.model, {}, 0.005);
  m.begin(0, at_x(0.4));
  EXPECT_NEAR(*m.report().min_clearance, 0.84 - 0.45, 1e-9);
  m.advance(1, at_x(0.7));
  m.advance(2, at_x(0.6));
  ASSERT_TRUE(m.report().min_clearance);
  EXPECT_NEAR(*m.report().min_clearance, 0.84 - 0.75, 1e-9);  // the box's face to the post's
  EXPECT_EQ(m.report().min_clearance_tick, 1u);
  EXPECT_EQ(m.report().clearance_body_a, "box-body");
  EXPECT_EQ(m.report().clearance_body_b, "post");
  m.advance(3, at_x(0.8));  // into the post: no clearance left
  EXPECT_EQ(*m.report().min_clearance, 0.0);
}

// The manikin's feet on a floor with a hole: supported on the floor, on nothing over the hole.
TEST(PathMonitor, AManikinOverAHoleStandsOnNothing) {
  const Scenario s = parse_scenario(R"(name: stance
delta_pos: 0.01
delta_or: 1
environment:
  - {name: floor-left, box: {size: [2, 4, 0.03]}, pose: {xyz: [-1, 0, -0.015]}}
  - {name: floor-right, box: {size: [2, 4, 0.03]}, pose: {xyz: [2, 0, -0.015]}}
actors:
  - name: manikin
    urdf: )" + std::string(DMU_MODELS_DIR) +
                                        R"(/manikin/manikin.urdf
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    support: {links: [left_foot, right_foot], tolerance: 0.01}
agents: [{id: c, kind: constant, actor: manikin, dofs: [x], params: {delta: {x: 1}}}]
)",
                                    "stance.yaml");
  ASSERT_EQ(s.supports.size(), 1u);
  const std::size_t n = s.model.actors[0].dofs.size();
  auto q = [&](double x) {
    std::vector<double> v(n, 0.0);
    v[0] = x;
    return Configuration{v};
  };
  PathMonitor m(s.model, s.supports, 0.0025);
  m.begin(0, q(-0.5));  // on floor-left
  EXPECT_TRUE(m.report().supported());
  m.advance(1, q(0.5));  // the hole spans x in [0, 1]
  EXPECT_FALSE(m.report().supported());
  EXPECT_EQ(m.report().first_unsupported, 1u);
  EXPECT_EQ(m.report().unsupported_actor, "manikin");
  m.advance(2, q(1.5));  // on floor-right
  EXPECT_EQ(m.report().unsupported_ticks, 1u);
  // The feet touch the floor: that is no collision, and standing is no lack of clearance.
  EXPECT_TRUE(m.report().collision_free());
  ASSERT_TRUE(m.report().min_clearance);
  EXPECT_GT(*m.report().min_clearance, 0.0);
}

TEST(PathMonitor, SupportNeedsLinksWithBodies) {
  const std::string base = R"(name: stance
delta_pos: 0.01
delta_or: 1
actors:
  - name: manikin
    urdf: )" + std::string(DMU_MODELS_DIR) +
                           R"(/manikin/manikin.urdf
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
agents: [{id: c, kind: constant, actor: manikin, dofs: [x], params: {delta: {x: 1}}}]
)";
  auto with = [&](const std::string& support) {
    std::string text = base;
    text.insert(text.find("agents:"), support);
    return text;
  };
  EXPECT_THROW(parse_scenario(with("    support: {links: [left_toe]}\n"), "s.yaml"), ScenarioError);
  EXPECT_THROW(parse_scenario(with("    support: {links: [eye]}\n"), "s.yaml"), ScenarioError);
  EXPECT_THROW(parse_scenario(with("    support: {links: []}\n"), "s.yaml"), ScenarioError);
  EXPECT_NO_THROW(parse_scenario(with("    support: {links: [left_foot]}\n"), "s.yaml"));
}

}  // namespace
}  // namespace dmu
