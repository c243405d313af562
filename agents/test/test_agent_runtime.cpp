// The agent runtime facing a resumed blackboard: the last journaled tick comes again from a
// new incarnation, and the agent must answer it as it did, not compute a second time (an
// operator's button press or an adapting ε_c would answer differently).

#include <gtest/gtest.h>

#include <thread>

#include "dmu/agents/agent_runtime.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/protocol/messages.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

using namespace std::chrono_literals;

const char* kScenario = R"(name: runtime
delta_pos: 0.01
delta_or: 1
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
    start: {x: 0}
agents:
  - {id: counter, kind: constant, actor: mobile, dofs: [x], params: {delta: {x: 1}}}
)";

// Answers with how many times it has computed: any second computation shows.
class CountingAgent final : public AgentAlgorithm {
 public:
  void compute(const StateData&, Contribution& out) override {
    out.deltas.emplace_back("x", static_cast<double>(++calls_));
  }

 private:
  int calls_ = 0;
};

class Runtime : public ::testing::Test {
 protected:
  void SetUp() override {
    description_ = describe(parse_scenario(kScenario, "test"), "s");
    server_.publish_description(description_);
    thread_ = std::thread([this] {
      AgentOptions o;
      o.id = "counter";
      o.kind = "constant";
      o.exit_when_session_stops = false;
      o.make = [](const SessionDescription&, std::size_t) {
        return std::make_unique<CountingAgent>();
      };
      run_agent(agent_, o, stop_);
    });
  }
  void TearDown() override {
    stop_ = true;
    thread_.join();
  }

  // Publishes a state and returns the contribution that answers it.
  double answer(std::uint64_t tick, double x, std::uint64_t incarnation) {
    StateData s;
    s.session_id = "s";
    s.tick = tick;
    s.q = {{x}};
    s.due = {0};
    s.incarnation = incarnation;
    server_.publish_state(s);
    const auto deadline = Clock::now() + 10s;
    while (Clock::now() < deadline) {
      std::vector<ServerInput> in;
      server_.receive(in, Clock::now() + 50ms);
      for (const auto& i : in)
        if (const auto* c = std::get_if<Contribution>(&i); c && c->tick == tick)
          return c->deltas.at(0).second;
    }
    ADD_FAILURE() << "no answer to tick " << tick;
    return -1;
  }

  SessionDescription description_;
  InProcessBus bus_;
  InProcessBus::Server server_{bus_};
  InProcessBus::Agent agent_{bus_};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(Runtime, ATickAskedAgainByAResumedBlackboardGetsTheSameAnswer) {
  EXPECT_EQ(answer(5, 0.0, 1), 1.0);
  EXPECT_EQ(answer(5, 0.0, 2), 1.0);  // the same tick and configuration: resent, not recomputed
  EXPECT_EQ(answer(5, 0.5, 3), 2.0);  // another configuration at that tick: computed
  EXPECT_EQ(answer(6, 0.5, 3), 3.0);
  EXPECT_EQ(answer(6, 0.5, 4), 3.0);
}

}  // namespace
}  // namespace dmu
