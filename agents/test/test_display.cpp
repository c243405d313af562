// What agents show a viewer: the intersection lines with the bodies they cross, published
// only while a viewer listens, and never changing a lockstep run.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <thread>

#include "agent_thread.hpp"
#include "dmu/agents/algorithm.hpp"
#include "dmu/agents/repulsion.hpp"
#include "dmu/agents/visibility.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/protocol/diagnostic_keys.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/session/session.hpp"

namespace dmu {
namespace {

using namespace std::chrono_literals;

// A box actor across the first of two walls; the second is far away.
const char* kCrossing = R"(name: display
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 400, stall_ticks: 100000}
environment:
  - {name: far-wall, box: {size: [0.1, 2, 1]}, pose: {xyz: [5, 0, 0]}}
  - {name: wall, box: {size: [0.1, 2, 1]}, pose: {xyz: [0, 0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -2, upper: 2}
      - {name: y, type: translational, lower: -2, upper: 2}
      - {name: theta, type: rotational, continuous: true}
    geometry:
      - {name: block, box: {size: [0.4, 0.4, 0.4]}}
    start: {x: 0.1, y: 0.3, theta: 10}
agents:
  - {id: repulsion, kind: repulsion, actor: mobile, dofs: [x, y, theta]}
)";

double total_length(const std::vector<ContactSegment>& lines) {
  double l = 0.0;
  for (const auto& s : lines) l += (s.b - s.a).norm();
  return l;
}

TEST(ContactLines, AddUpToTheCollisionLengthAndNameTheBodiesOnBothSides) {
  const Scenario s = parse_scenario(kCrossing, "test");
  const SessionDescription d = describe(s, "t");
  const ActorCollision collision(d.model, 0);
  Configuration q = {{0.1, 0.3, 10 * std::numbers::pi / 180}};
  const auto lines = collision.contact_lines(q);
  const double length = collision.evaluate(q).length;
  ASSERT_GT(length, 0.0);
  EXPECT_NEAR(total_length(lines), length, 1e-9 * length);
  auto index_of = [&](const std::string& name) {
    const auto it = std::find_if(d.model.bodies.begin(), d.model.bodies.end(),
                                 [&](const Body& b) { return b.name == name; });
    return static_cast<int>(it - d.model.bodies.begin());
  };
  const int wall = index_of("wall"), block = index_of("block");
  ASSERT_LT(block, static_cast<int>(d.model.bodies.size()));
  for (const auto& seg : lines) {
    EXPECT_EQ(seg.body_a, block);
    EXPECT_EQ(seg.body_b, wall);
  }
  // Out of the wall: no line.
  q[0][0] = 1.0;
  EXPECT_TRUE(collision.contact_lines(q).empty());
}

TEST(ContactLines, BodyRangesFindTheBodyOfEveryTriangle) {
  BodyRanges r;
  EXPECT_EQ(r.body_of(0), -1);
  r.add(0, 4);
  r.add(12, 7);
  r.add(30, 2);
  EXPECT_EQ(r.body_of(0), 4);
  EXPECT_EQ(r.body_of(11), 4);
  EXPECT_EQ(r.body_of(12), 7);
  EXPECT_EQ(r.body_of(29), 7);
  EXPECT_EQ(r.body_of(30), 2);
  EXPECT_EQ(r.body_of(1000), 2);
}

TEST(Display, TheRepulsionAgentShowsItsLineAndTheVisibilityAgentItsConesLine) {
  const Scenario trap =
      load_scenario(std::filesystem::path(DMU_SCENARIOS_DIR) / "trap-visibility.yaml");
  const SessionDescription d = describe(trap, "t");
  StateData state;
  state.session_id = "t";
  state.q = {std::vector<double>(d.model.actors[0].dofs.size(), 0.0)};
  // Standing in the far corner, the cone toward the element under the floor crosses the
  // floor beside the opening.
  for (std::size_t i = 0; i < d.agents.size(); ++i) {
    if (d.agents[i].kind != "visibility") continue;
    auto agent = make_agent(d, i);
    Contribution c;
    state.q[0][0] = 1.4;
    state.q[0][1] = -1.1;
    agent->compute(state, c);
    std::vector<ContactSegment> lines;
    agent->display(state, lines);
    ASSERT_FALSE(lines.empty());
    for (const auto& seg : lines) {
      EXPECT_EQ(seg.body_a, -1);  // the cone is no body
      ASSERT_GE(seg.body_b, 0);
      EXPECT_TRUE(d.model.bodies[static_cast<std::size_t>(seg.body_b)].actor.empty());
    }
  }
}

// Agents of a lockstep session on threads, with or without a viewer on the bus: the
// trajectories must be the same, and displays come only with the viewer.
struct Recorded {
  std::uint64_t ticks = 0;
  Configuration end;
  std::vector<AgentDisplayData> displays;
};

Recorded run_crossing(bool with_viewer) {
  InProcessBus bus;
  InProcessBus::Server server(bus);
  std::optional<InProcessBus::Viewer> viewer;
  if (with_viewer) viewer.emplace(bus);
  Scenario s = parse_scenario(kCrossing, "test");
  SessionOptions o;
  o.session_id = "display";
  Session session(s, server, o);
  std::atomic<bool> stop{false};
  Recorded run;
  std::atomic<bool> done{false};
  std::thread watcher;
  // The bus keeps an agent's latest display only, so a watcher descheduled past the next one
  // (30 ms later by default, when the box is out of the wall) never saw the first: the agent
  // publishes one display per hour here, and the watcher takes what is left once the run ends.
  if (viewer)
    watcher = std::thread([&] {
      ViewerUpdate u;
      for (bool last = false; !last;) {
        last = done.load();
        if (viewer->take(u, last ? Clock::now() : Clock::now() + 20ms))
          for (auto& d : u.displays) run.displays.push_back(std::move(d));
      }
    });
  {
    test::AgentThread repulsion(bus, "repulsion", "repulsion", std::chrono::hours(1));
    run.ticks = session.run(stop).ticks;
  }
  run.end = session.blackboard().configuration();
  done = true;
  if (watcher.joinable()) watcher.join();
  return run;
}

TEST(Display, AgentsPublishDisplaysOnlyWhileAViewerListensAndTheRunIsTheSame) {
  const Recorded without = run_crossing(false);
  EXPECT_TRUE(without.displays.empty());
  const Recorded with = run_crossing(true);
  EXPECT_EQ(with.ticks, without.ticks);
  EXPECT_EQ(with.end, without.end);  // bit for bit
  ASSERT_FALSE(with.displays.empty());
  const auto& first = with.displays.front();
  EXPECT_EQ(first.agent_id, "repulsion");
  EXPECT_EQ(first.session_id, "display");
  ASSERT_FALSE(first.lines.empty());  // it starts inside the wall
  bool has_length = false;
  for (const auto& [name, value] : first.diagnostics)
    if (name == diagnostic_keys::collision_length) {
      has_length = true;
      double l = 0.0;
      for (const auto& seg : first.lines)
        l += std::hypot(seg.b[0] - seg.a[0], seg.b[1] - seg.a[1], seg.b[2] - seg.a[2]);
      EXPECT_NEAR(l, value, 1e-9 * value);
    }
  EXPECT_TRUE(has_length);
}

}  // namespace
}  // namespace dmu
