// The DDS adapter's conversions between core types and the IDL types: what goes out comes back
// the same, and what cannot be taken from the wire is refused where it enters.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dmu/dds/convert.hpp"
#include "dmu/geometry/geometry.hpp"

namespace dmu {
namespace {

Waypoint oriented(double yaw) {
  Waypoint w;
  w.actor = "part";
  w.x = 1.5;
  w.y = -2;
  w.z = 0.25;
  w.tolerance = 0.03;
  w.label = "dmu-ctl@h:1";
  w.armed = false;
  w.orientation = std::array<double, 3>{0.1, -0.2, yaw};
  w.orientation_tolerance = 0.04;
  return w;
}

Waypoint plain() {
  Waypoint w;
  w.actor = "part";
  w.x = 3;
  w.tolerance = 0.05;
  w.label = "here";
  return w;
}

TEST(Convert, WaypointsKeepTheirOrientationInStatesContributionsAndStatus) {
  StateData s;
  s.session_id = "s";
  s.tick = 7;
  s.q = {{1, 2, 3}};
  s.waypoints = {oriented(1.25), plain()};
  const StateData back = dds::from_msg(dds::to_msg(s));
  EXPECT_EQ(back.waypoints, s.waypoints);
  EXPECT_FALSE(back.waypoints[1].orientation);

  Contribution c;
  c.agent_id = "op";
  c.session_id = "s";
  c.actor = "part";
  c.waypoints = {plain(), oriented(-3.0)};
  EXPECT_EQ(dds::from_msg(dds::to_msg(c)).waypoints, c.waypoints);

  SessionStatusData st;
  st.waypoints = {oriented(0.5)};
  EXPECT_EQ(dds::from_msg(dds::to_msg(st)).waypoints, st.waypoints);
}

TEST(Convert, AControlCarriesAWaypointsOrientation) {
  ControlData c;
  c.command = ControlCommand::AddWaypoint;
  c.actor = "part";
  c.values = {1, 2, 3};
  c.orientation = std::array<double, 3>{0.3, 0.2, 0.1};
  c.orientation_tolerance = 0.05;
  const ControlData back = dds::from_msg(dds::to_msg(c));
  ASSERT_TRUE(back.orientation);
  EXPECT_EQ(*back.orientation, *c.orientation);
  EXPECT_EQ(back.orientation_tolerance, 0.05);
  c.orientation.reset();
  c.orientation_tolerance = 0.0;
  const ControlData none = dds::from_msg(dds::to_msg(c));
  EXPECT_FALSE(none.orientation);
  EXPECT_EQ(none.orientation_tolerance, 0.0);
  // Not checked here but where it is applied (the session refuses it with a reason): the value
  // crosses as it is.
  c.orientation = std::array<double, 3>{0, std::numeric_limits<double>::quiet_NaN(), 0};
  EXPECT_TRUE(std::isnan((*dds::from_msg(dds::to_msg(c)).orientation)[1]));
}

SessionDescription description() {
  SessionDescription d;
  d.session_id = "s";
  d.scenario = "turn";
  Actor a;
  a.name = "part";
  a.dofs = {Dof{"x", DofKind::Translational, -1, 1}, Dof{"yaw", DofKind::Rotational, 0, 0, true}};
  d.model.actors = {a};
  Target t{"seat", 1, 0, 0, 0};
  t.orientation = std::array<double, 3>{0, 0, 0.75};
  d.model.targets = {t, Target{"plain", 0, 1, 0, 0}};
  d.goal = Goal{"part", "seat", 0.02, 0.06};
  return d;
}

TEST(Convert, TargetsAndTheGoalKeepTheirOrientation) {
  const SessionDescription d = description();
  const SessionDescription back = dds::from_msg(dds::to_msg(d));
  ASSERT_EQ(back.model.targets.size(), 2u);
  ASSERT_TRUE(back.model.targets[0].orientation);
  EXPECT_EQ(*back.model.targets[0].orientation, *d.model.targets[0].orientation);
  EXPECT_FALSE(back.model.targets[1].orientation);
  ASSERT_TRUE(back.goal);
  EXPECT_EQ(back.goal->orientation_tolerance, 0.06);
}

TEST(Convert, ADescriptionWithABadOrientationIsRefused) {
  msg::SceneDescription m = dds::to_msg(description());
  m.targets()[0].yaw(std::numeric_limits<double>::infinity());
  EXPECT_THROW(dds::from_msg(m), std::invalid_argument);
  m = dds::to_msg(description());
  m.targets()[0].roll(40.0);  // degrees sent as radians: more than a turn
  EXPECT_THROW(dds::from_msg(m), std::invalid_argument);
  m = dds::to_msg(description());
  m.goal().orientation_tolerance(0.0);
  EXPECT_THROW(dds::from_msg(m), std::invalid_argument);
}

// Meshes travel in chunks of vertices and of triangles: cut small, they come back the same.
TEST(Convert, MeshesCutIntoChunksComeBackTheSame) {
  SessionDescription d = description();
  const std::vector<Mesh> meshes = {make_sphere(0.5, 12), make_box(Eigen::Vector3d(1, 2, 3))};
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    Body b;
    b.name = "body-" + std::to_string(k);
    b.mesh = std::make_shared<const Mesh>(meshes[k]);
    d.model.bodies.push_back(std::move(b));
  }
  const msg::SceneDescription m = dds::to_msg(d);
  constexpr std::size_t kSmall = 200;  // a few vertices or triangles a chunk
  const auto chunks = dds::geometry_chunks(d, kSmall);
  EXPECT_EQ(chunks.size(), dds::geometry_chunk_count(d, kSmall));
  EXPECT_GT(chunks.size(), 2 * meshes.size());  // more than one chunk of each kind a body
  SessionDescription back = dds::from_msg(m);
  std::string why;
  ASSERT_TRUE(dds::assemble_geometry(m, chunks, back, why)) << why;
  ASSERT_EQ(back.model.bodies.size(), meshes.size());
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    EXPECT_EQ(back.model.bodies[k].mesh->vertices, meshes[k].vertices) << k;
    EXPECT_EQ(back.model.bodies[k].mesh->triangles, meshes[k].triangles) << k;
  }
  // One chunk missing: the body is incomplete, not quietly short.
  auto short_of_one = chunks;
  short_of_one.pop_back();
  SessionDescription partial = dds::from_msg(m);
  EXPECT_FALSE(dds::assemble_geometry(m, short_of_one, partial, why));
}

}  // namespace
}  // namespace dmu
