#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/constant.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

StateData state_at(double x, double y, double theta, double dpos = 0.02, double dor = 0.035) {
  StateData st;
  st.session_id = "s";
  st.q = {{x, y, theta}};
  st.delta_pos = dpos;
  st.delta_or = dor;
  return st;
}

double delta_of(const Contribution& c, const std::string& dof) {
  for (const auto& [n, v] : c.deltas)
    if (n == dof) return v;
  return 0.0;
}

class AttractionTest : public ::testing::Test {
 protected:
  Scenario scenario = builtin_scenario("planar-mobile");
  SessionDescription d = describe(scenario, "s");
  std::size_t index(const std::string& id) const {
    for (std::size_t i = 0; i < d.agents.size(); ++i)
      if (d.agents[i].id == id) return i;
    return 999;
  }
};

TEST_F(AttractionTest, MovesTowardTheTargetAndTurnsTheForwardAxisToIt) {
  auto agent = make_agent(d, index("attraction"));
  // Target at (4, 3). From (0, 3) the target lies along +x: y_m must turn to +x, θ = -90°.
  Contribution c;
  agent->compute(state_at(0, 3, 0), c);
  EXPECT_GT(delta_of(c, "x"), 0);
  EXPECT_NEAR(delta_of(c, "y"), 0, 1e-12);
  EXPECT_NEAR(delta_of(c, "theta"), -std::numbers::pi / 2, 1e-12);
  // Already facing it: no rotation.
  Contribution c2;
  agent->compute(state_at(0, 3, -std::numbers::pi / 2), c2);
  EXPECT_EQ(delta_of(c2, "theta"), 0.0);
  // Property: the forward axis (-sin θ, cos θ) after applying the wanted turn is along u.
  for (double x : {-3.0, 1.0, 7.0})
    for (double y : {-2.0, 5.0}) {
      Contribution ci;
      agent->compute(state_at(x, y, 0.3), ci);
      const double th = 0.3 + delta_of(ci, "theta");
      const double ux = 4 - x, uy = 3 - y;
      const double n = std::hypot(ux, uy);
      EXPECT_NEAR(-std::sin(th), ux / n, 1e-9);
      EXPECT_NEAR(std::cos(th), uy / n, 1e-9);
    }
}

TEST_F(AttractionTest, StopsWithinItsDeadBand) {
  auto agent = make_agent(d, index("attraction"));
  Contribution c;
  agent->compute(state_at(4.005, 3.0, 0), c);  // 5 mm < Δpos/2 = 10 mm
  EXPECT_TRUE(c.deltas.empty());
  ASSERT_FALSE(c.diagnostics.empty());
  EXPECT_NEAR(c.diagnostics[0].second, 0.005, 1e-12);
}

TEST_F(AttractionTest, StopsAtItsStandOffDistance) {
  auto with = d;
  with.agents[index("attraction")].params = "{target: goal, standoff: 1.0}";
  auto agent = make_agent(with, index("attraction"));
  Contribution far, near, at;
  agent->compute(state_at(0, 3, 0), far);     // 4 m from (4, 3): approach
  agent->compute(state_at(3.5, 3, 0), near);  // 0.5 m: back off
  agent->compute(state_at(3.0, 3, 0), at);    // 1 m: stay
  EXPECT_GT(delta_of(far, "x"), 0.0);
  EXPECT_LT(delta_of(near, "x"), 0.0);
  EXPECT_EQ(delta_of(at, "x"), 0.0);
  EXPECT_EQ(delta_of(at, "y"), 0.0);
}

TEST_F(AttractionTest, ConstantAgentPushesItsDelta) {
  auto agent = make_agent(d, index("drift"));
  Contribution c;
  agent->compute(state_at(0, 0, 0), c);
  EXPECT_DOUBLE_EQ(delta_of(c, "x"), 0.3);
  EXPECT_DOUBLE_EQ(delta_of(c, "y"), -1.0);
}

TEST_F(AttractionTest, BadParametersAreReported) {
  auto bad = d;
  bad.agents[index("attraction")].params = "{target: nowhere}";
  EXPECT_THROW(make_agent(bad, index("attraction")), AgentConfigError);
  bad.agents[index("attraction")].params = "{speed: 3}";
  EXPECT_THROW(make_agent(bad, index("attraction")), AgentConfigError);
  bad.agents[index("drift")].params = "{delta: {theta: 1}}";  // drift may only drive x, y
  EXPECT_THROW(make_agent(bad, index("drift")), AgentConfigError);
  bad.agents[index("drift")].params = "{delta: {x: .nan}}";
  EXPECT_THROW(make_agent(bad, index("drift")), AgentConfigError);
  bad.agents[index("drift")].kind = "telepathy";
  EXPECT_THROW(make_agent(bad, index("drift")), AgentConfigError);
}

}  // namespace
}  // namespace dmu
