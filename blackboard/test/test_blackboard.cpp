#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>

#include "dmu/blackboard/blackboard.hpp"

namespace dmu {
namespace {

SceneModel planar_model() {
  SceneModel m;
  m.actors.push_back(
      Actor{"mobile",
            {Dof{"x", DofKind::Translational, -10, 10, false},
             Dof{"y", DofKind::Translational, -10, 10, false},
             Dof{"theta", DofKind::Rotational, -std::numbers::pi, std::numbers::pi, true},
             Dof{"tilt", DofKind::Rotational, -0.5, 0.5, false}},
            nullptr,
            ""});
  m.actors.push_back(Actor{"other", {Dof{"z", DofKind::Translational, 0, 1, false}}, nullptr, ""});
  return m;
}

AgentSpec agent(std::string id, std::uint32_t rate,
                std::vector<std::string> dofs = {"x", "y", "theta", "tilt"},
                std::string actor = "mobile") {
  return AgentSpec{std::move(id), "constant", std::move(actor), std::move(dofs), rate, false, "{}"};
}

class BlackboardTest : public ::testing::Test {
 protected:
  Blackboard make(std::vector<AgentSpec> agents, double dpos = 0.1, double dor = 0.05) {
    Blackboard bb(planar_model(), {{0, 0, 0, 0}, {0.5}}, std::move(agents),
                  BlackboardParams{"s1", dpos, dor, {}, {}});
    for (std::size_t i = 0; i < bb.agents().size(); ++i) bb.set_alive(i, true);
    return bb;
  }
  static Contribution contrib(std::string agent, std::uint64_t tick,
                              std::vector<std::pair<std::string, double>> deltas,
                              std::string actor = "mobile") {
    return Contribution{std::move(agent),  "s1", tick, std::move(actor),
                        std::move(deltas), {},   "",   {}};
  }
};

// Paper Figure 6: an agent of rate λ acts at the ticks k with k mod λ = 0.
TEST_F(BlackboardTest, RateScheduleOfFigure6) {
  auto bb = make({agent("a1", 1), agent("a3", 3), agent("a9", 9)});
  std::vector<int> acted(3, 0);
  for (std::uint64_t k = 0; k < 27; ++k) {
    ASSERT_EQ(bb.tick(), k);
    const auto due = bb.due_agents();
    std::vector<std::size_t> expected = {0};
    if (k % 3 == 0) expected.push_back(1);
    if (k % 9 == 0) expected.push_back(2);
    EXPECT_EQ(due, expected) << "tick " << k;
    for (auto i : due) {
      ++acted[i];
      EXPECT_TRUE(bb.submit(contrib(bb.agents()[i].id, k, {{"x", 1.0}})).accepted());
    }
    bb.step();
  }
  EXPECT_EQ(acted, (std::vector<int>{27, 9, 3}));
}

TEST_F(BlackboardTest, ScheduleSkipsPausedAndDeadAgents) {
  auto bb = make({agent("a", 1), agent("b", 1), agent("c", 2)});
  bb.set_paused("b", true);
  bb.set_alive(2, false);
  EXPECT_EQ(bb.due_agents(), (std::vector<std::size_t>{0}));
  bb.set_paused("b", false);
  bb.set_alive(2, true);
  EXPECT_EQ(bb.due_agents(), (std::vector<std::size_t>{0, 1, 2}));
  ASSERT_TRUE(bb.set_rate("a", 4));
  bb.step();
  EXPECT_EQ(bb.due_agents(), (std::vector<std::size_t>{1}));  // tick 1: a (4) and c (2) rest
}

// Any magnitude, from denormal-small to near-overflow, gives a step of exactly Δpos / Δor.
TEST_F(BlackboardTest, NormalisationGivesExactStepLengths) {
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> exponent(-300, 300);
  std::uniform_real_distribution<double> unit(-1, 1);
  const Actor actor = planar_model().actors[0];
  for (int trial = 0; trial < 2000; ++trial) {
    const double scale = std::pow(10.0, exponent(rng));
    std::vector<double> d = {unit(rng) * scale, unit(rng) * scale, unit(rng) * scale,
                             unit(rng) * scale};
    const auto original = d;
    normalise(actor, d, 0.1, 0.05);
    EXPECT_NEAR(std::hypot(d[0], d[1]), 0.1, 1e-15) << "scale " << scale;
    EXPECT_NEAR(std::hypot(d[2], d[3]), 0.05, 1e-15) << "scale " << scale;
    // Direction is kept: same signs, same ratios.
    for (int i = 0; i < 4; ++i) EXPECT_EQ(std::signbit(d[i]), std::signbit(original[i]));
    EXPECT_NEAR(d[0] * original[1], d[1] * original[0],
                1e-12 * std::abs(d[0] * original[1]) + 1e-300);
  }
  std::vector<double> only_rotation = {0, 0, 7, 0};
  normalise(actor, only_rotation, 0.1, 0.05);
  EXPECT_EQ(only_rotation, (std::vector<double>{0, 0, 0.05, 0}));  // a zero part stays zero
}

TEST_F(BlackboardTest, SumsNormalisedContributions) {
  auto bb = make({agent("a", 1), agent("b", 1)});
  ASSERT_TRUE(bb.submit(contrib("a", 0, {{"x", 5.0}})).accepted());
  ASSERT_TRUE(bb.submit(contrib("b", 0, {{"y", 1e-9}, {"theta", -3.0}})).accepted());
  const auto report = bb.step();
  EXPECT_EQ(report.contributors, (std::vector<std::size_t>{0, 1}));
  EXPECT_DOUBLE_EQ(bb.configuration()[0][0], 0.1);
  EXPECT_DOUBLE_EQ(bb.configuration()[0][1], 0.1);
  EXPECT_DOUBLE_EQ(bb.configuration()[0][2], -0.05);
  EXPECT_EQ(bb.tick(), 1u);
}

// The sum is taken in agent-id order, so arrival order cannot change a single bit.
// A contribution's weight scales its normalised step: a repulsion of weight 3 outweighs two
// agents pushing the other way, each at one Δpos.
TEST_F(BlackboardTest, AWeightScalesTheNormalisedStep) {
  auto bb = make({agent("a", 1), agent("b", 1), agent("r", 1)}, 0.1, 0.05);
  ASSERT_TRUE(bb.submit(contrib("a", 0, {{"x", 7.0}})).accepted());
  ASSERT_TRUE(bb.submit(contrib("b", 0, {{"x", 0.1}, {"y", 1e-9}})).accepted());
  auto r = contrib("r", 0, {{"x", -1e-6}, {"theta", 2.0}});
  r.weight = 3.0;
  ASSERT_TRUE(bb.submit(r).accepted());
  bb.step();
  EXPECT_NEAR(bb.configuration()[0][0], 0.1 + 0.1 * (1 / std::sqrt(1 + 1e-16)) - 0.3, 1e-12);
  EXPECT_NEAR(bb.configuration()[0][2], 3 * 0.05, 1e-15);  // rotations scale too
  // The largest weight the limits allow is taken as it is; a weight below 1 makes a shorter step.
  r.tick = 1;
  r.weight = Limits{}.max_weight;
  bb.set_configuration({{0, 0, 0, 0}, {0.5}});
  ASSERT_TRUE(bb.submit(r).accepted());
  bb.step();
  EXPECT_NEAR(bb.configuration()[0][0], -1.0, 1e-12);
  r.tick = 2;
  r.weight = 0.25;
  r.deltas = {{"y", 4.0}};
  ASSERT_TRUE(bb.submit(r).accepted());
  bb.step();
  EXPECT_NEAR(bb.configuration()[0][1], 0.025, 1e-15);
}

TEST_F(BlackboardTest, SumDoesNotDependOnArrivalOrder) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<AgentSpec> specs;
  for (int i = 0; i < 12; ++i) specs.push_back(agent("agent" + std::to_string(i), 1));
  auto forward = make(specs);
  auto backward = make(specs);
  for (int tick = 0; tick < 50; ++tick) {
    std::vector<Contribution> cs;
    for (int i = 0; i < 12; ++i)
      cs.push_back(contrib("agent" + std::to_string(i), tick,
                           {{"x", u(rng)}, {"y", u(rng)}, {"theta", u(rng)}, {"tilt", u(rng)}}));
    for (const auto& c : cs) ASSERT_TRUE(forward.submit(c).accepted());
    for (auto it = cs.rbegin(); it != cs.rend(); ++it) ASSERT_TRUE(backward.submit(*it).accepted());
    forward.step();
    backward.step();
    ASSERT_EQ(forward.configuration(), backward.configuration()) << "tick " << tick;
  }
}

TEST_F(BlackboardTest, ClampsToLimitsAndWrapsContinuousDofs) {
  auto bb = make({agent("a", 1)}, 3.0, 1.0);
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(bb.submit(contrib("a", k, {{"x", 1.0}})).accepted());
    const auto r = bb.step();
    EXPECT_EQ(r.clamped, k >= 3) << k;  // 3, 6, 9, then 10 (clamped) from the fourth step
  }
  EXPECT_EQ(bb.configuration()[0][0], 10.0);
  // theta is continuous: 4 steps of 1 rad wrap past pi.
  for (int k = 6; k < 10; ++k) {
    ASSERT_TRUE(bb.submit(contrib("a", k, {{"theta", 1.0}})).accepted());
    bb.step();
  }
  EXPECT_NEAR(bb.configuration()[0][2], 4.0 - 2 * std::numbers::pi, 1e-12);
  // tilt is limited to [-0.5, 0.5]
  ASSERT_TRUE(bb.submit(contrib("a", 10, {{"tilt", -1.0}})).accepted());
  EXPECT_TRUE(bb.step().clamped);
  EXPECT_EQ(bb.configuration()[0][3], -0.5);
}

struct RefusalCase {
  const char* name;
  Refusal expected;
  std::function<void(Blackboard&)> prepare;
  Contribution c;
};

TEST_F(BlackboardTest, EveryRefusalReasonIsCountedAndLeavesTheStateAlone) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto nothing = [](Blackboard&) {};
  auto base = [](std::vector<std::pair<std::string, double>> d) {
    return Contribution{"a", "s1", 1, "mobile", std::move(d), {}, "", {}};
  };
  std::vector<RefusalCase> cases;
  cases.push_back({"NaN delta", Refusal::NonFinite, nothing, base({{"x", nan}})});
  cases.push_back({"Inf delta", Refusal::NonFinite, nothing, base({{"y", -inf}})});
  {
    auto c = base({{"x", 1}});
    c.diagnostics = {{"length", nan}};
    cases.push_back({"NaN diagnostic", Refusal::NonFinite, nothing, c});
  }
  {
    auto c = base({{"x", 1}});
    c.weight = nan;
    cases.push_back({"NaN weight", Refusal::NonFinite, nothing, c});
    c.weight = inf;
    cases.push_back({"Inf weight", Refusal::NonFinite, nothing, c});
    for (double w : {0.0, -1.0, 10.5}) {
      c.weight = w;
      cases.push_back({"weight out of (0, 10]", Refusal::BadWeight, nothing, c});
    }
  }
  {
    auto c = base({{"x", 1}});
    c.agent_id = "nobody";
    cases.push_back({"unknown agent", Refusal::UnknownAgent, nothing, c});
  }
  {
    auto c = base({{"x", 1}});
    c.session_id = "old";
    cases.push_back({"wrong session", Refusal::WrongSession, nothing, c});
  }
  cases.push_back({"wrong actor", Refusal::WrongActor, nothing,
                   Contribution{"a", "s1", 1, "other", {{"z", 1}}, {}, "", {}}});
  cases.push_back({"unknown DOF", Refusal::UnknownDof, nothing, base({{"w", 1}})});
  cases.push_back({"duplicate DOF", Refusal::DuplicateDof, nothing, base({{"x", 1}, {"x", 2}})});
  cases.push_back({"forbidden DOF", Refusal::ForbiddenDof, nothing,
                   Contribution{"b", "s1", 1, "mobile", {{"x", 1}}, {}, "", {}}});
  {
    auto c = base({{"x", 1}});
    c.tick = 0;
    cases.push_back({"stale tick", Refusal::StaleTick, nothing, c});
  }
  {
    auto c = base({{"x", 1}});
    c.tick = 2;
    cases.push_back({"future tick", Refusal::FutureTick, nothing, c});
  }
  {
    std::vector<std::pair<std::string, double>> many(65, {"x", 1.0});
    cases.push_back({"oversize deltas", Refusal::Oversize, nothing, base(many)});
    auto c = base({{"x", 1}});
    c.diagnostics.assign(65, {"d", 1.0});
    cases.push_back({"oversize diagnostics", Refusal::Oversize, nothing, c});
    auto n = base({{std::string(200, 'x'), 1}});
    cases.push_back({"oversize name", Refusal::Oversize, nothing, n});
  }
  cases.push_back({"paused", Refusal::Paused, [](Blackboard& bb) { bb.set_paused("a", true); },
                   base({{"x", 1}})});
  cases.push_back({"not due", Refusal::NotDue, nothing,
                   Contribution{"c", "s1", 1, "mobile", {{"x", 1}}, {}, "", {}}});
  cases.push_back({"duplicate", Refusal::Duplicate,
                   [&](Blackboard& bb) {
                     ASSERT_TRUE(bb.submit(base({{"y", 1}})).accepted());
                   },
                   base({{"x", 1}})});
  cases.push_back({"dead agent", Refusal::AgentLost, [](Blackboard& bb) { bb.set_alive(0, false); },
                   base({{"x", 1}})});
  {
    auto c = base({{"x", 1}});
    c.origin = "old-process";
    cases.push_back({"previous incarnation", Refusal::WrongOrigin,
                     [](Blackboard& bb) { bb.set_origin(0, "new-process"); }, c});
  }

  std::set<Refusal> covered;
  for (const auto& tc : cases) covered.insert(tc.expected);
  EXPECT_EQ(covered.size(), kRefusalCount) << "a refusal reason has no case here";

  for (const auto& tc : cases) {
    SCOPED_TRACE(tc.name);
    auto bb = make({agent("a", 1), agent("b", 1, {"y"}), agent("c", 2)});
    bb.step();  // tick 1: a and b are due, c (rate 2) is not
    tc.prepare(bb);
    const auto before = bb.configuration();
    const auto counts_before = bb.refusal_counts();
    const auto r = bb.submit(tc.c);
    ASSERT_FALSE(r.accepted());
    EXPECT_EQ(*r.refusal, tc.expected) << "got: " << to_string(*r.refusal) << " " << r.detail;
    EXPECT_FALSE(r.detail.empty());
    EXPECT_EQ(bb.refusal_count(tc.expected),
              counts_before[static_cast<std::size_t>(tc.expected)] + 1);
    bb.step();
    if (tc.expected != Refusal::Duplicate) {
      EXPECT_EQ(bb.configuration(), before);
    }
  }
}

TEST_F(BlackboardTest, RejectsInconsistentSetUp) {
  auto build = [](std::vector<AgentSpec> agents, Configuration q = {{0, 0, 0, 0}, {0.5}},
                  double dpos = 0.1) {
    Blackboard bb(planar_model(), std::move(q), std::move(agents),
                  BlackboardParams{"s", dpos, 0.1, {}, {}});
  };
  EXPECT_THROW(build({agent("a", 0)}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1), agent("a", 2)}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1, {"nope"})}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1, {"x"}, "ghost")}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1)}, {{11, 0, 0, 0}, {0.5}}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1)}, {{std::nan(""), 0, 0, 0}, {0.5}}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1)}, {{0, 0, 0}, {0.5}}), std::invalid_argument);
  EXPECT_THROW(build({agent("a", 1)}, {{0, 0, 0, 0}, {0.5}}, std::nan("")), std::invalid_argument);
  EXPECT_NO_THROW(build({agent("a", 1)}));
}

TEST_F(BlackboardTest, ControlValuesAreChecked) {
  auto bb = make({agent("a", 1)});
  EXPECT_THROW(bb.set_rate("a", 0), std::invalid_argument);
  EXPECT_FALSE(bb.set_rate("ghost", 2));
  EXPECT_FALSE(bb.set_paused("ghost", true));
  EXPECT_THROW(bb.set_deltas(std::nan(""), 0.1), std::invalid_argument);
  EXPECT_THROW(bb.set_deltas(0.1, -1), std::invalid_argument);
  EXPECT_THROW(bb.set_deltas(std::numeric_limits<double>::infinity(), 0.1), std::invalid_argument);
  bb.set_deltas(0.5, 0.2);
  ASSERT_TRUE(bb.submit(contrib("a", 0, {{"x", 1e-3}})).accepted());
  bb.step();
  EXPECT_DOUBLE_EQ(bb.configuration()[0][0], 0.5);
}

}  // namespace
}  // namespace dmu
