// The sight line at the end: to the target itself (an obstacle 5 mm above it is seen), the
// actor's own bodies blocking but the eye's, the field of view, against claims.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dmu/verify/verify.hpp"
#include "results.hpp"

namespace dmu::verify {
namespace {

using test::fresh_dir;
using test::write_file;
using test::write_trajectory;

// A camera on a stand: the base box, a head sphere 1 m up around the eye, which tilts about x.
const char* kCamera = R"(<robot name="cam">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><box size="0.3 0.3 0.1"/></geometry></collision></link>
  <link name="head"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="eye"/>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="head"/>
    <origin xyz="0 0 1.0"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="tilt" type="revolute"><parent link="head"/><child link="eye"/>
    <axis xyz="1 0 0"/><limit lower="-1.6" upper="1.6" effort="1" velocity="1"/></joint>
</robot>)";

std::string scenario_text(const std::string& environment, double target_z) {
  return "name: look\ndelta_pos: 0.01\ndelta_or: 1\nangle_unit: rad\n"
         "environment:\n" +
         (environment.empty()
              ? std::string(
                    "  - {name: far, box: {size: [0.1, 0.1, 0.1]}, pose: {xyz: [5, 5, 0]}}\n")
              : environment) +
         "actors:\n  - name: cam\n    urdf: cam.urdf\n    dofs:\n"
         "      - {name: x, type: translational, lower: -2, upper: 2}\n"
         "      - {name: y, type: translational, lower: -2, upper: 2}\n"
         "targets: [{name: spot, position: [0, 0, " +
         std::to_string(target_z) +
         "]}]\n"
         "task: {kind: visibility, actor: cam, target: spot, cone_min: 0.02, field_of_view: 0.6}\n"
         "agents: [{id: v, kind: visibility, actor: cam, dofs: [x, y]}]\n";
}

// What a session that sees the target claims.
const char* kVisibleClaims =
    "result: \"target reached\"\nexit_code: 0\nticks: 0\nvisible: true\nsegment_free: true\n"
    "cone_free: true\nin_view: true\nwithin_reach: true\nblocked_by: []\nmoves_by_control: 0\n"
    "resets: 0\n";

struct Folder {
  std::filesystem::path dir;
  Scenario scenario;
};

// The camera above the target, looking straight down at it (tilt -90 deg: y to -z).
Folder look_down(const std::string& name, const std::string& environment, double target_z,
                 double tilt = -std::acos(0.0), const char* claims = kVisibleClaims) {
  Folder s;
  s.dir = fresh_dir(name);
  write_file(s.dir / "cam.urdf", kCamera);
  s.scenario = parse_scenario(scenario_text(environment, target_z), "look.yaml", s.dir);
  const Actor& cam = s.scenario.model.actors[0];
  std::vector<double> q(cam.dofs.size(), 0.0);
  q[*cam.dof_index("tilt")] = tilt;
  write_trajectory(s.dir, s.scenario, {{q}});
  write_file(s.dir / "summary.yaml", claims);
  return s;
}

const Check* find(const Verification& v, const std::string& name) {
  for (const auto& c : v.checks)
    if (c.name == name) return &c;
  return nullptr;
}

TEST(VerifyView, ANothingInTheWayRunVerifies) {
  const Folder s = look_down("clear", "", 0.3);
  const Verification v = verify(s.dir, s.scenario);
  ASSERT_TRUE(v.view);
  EXPECT_TRUE(v.view->segment_free);
  EXPECT_TRUE(v.view->cone_free);
  EXPECT_EQ(v.view->blocked_rays, 0);
  EXPECT_GT(v.view->rays, 200);
  EXPECT_NEAR(v.view->gaze_angle_deg, 0.0, 1e-9);
  EXPECT_EQ(v.view->excluded, std::vector<std::string>{"cam.head"});  // the eye's own body
  for (const auto& c : v.checks) EXPECT_TRUE(c.agree) << c.name << ": " << c.detail;
  EXPECT_TRUE(v.verified);
}

TEST(VerifyView, ASmallBoxFiveMillimetresAboveTheTargetIsSeen) {
  // A 1 cm box whose underside is 5 mm above the target, on the sight line.
  const Folder s = look_down(
      "speck", "  - {name: speck, box: {size: [0.01, 0.01, 0.01]}, pose: {xyz: [0, 0, 0.31]}}\n",
      0.3);
  const Verification v = verify(s.dir, s.scenario);
  ASSERT_TRUE(v.view);
  EXPECT_FALSE(v.view->segment_free);
  EXPECT_FALSE(v.view->cone_free);
  EXPECT_EQ(v.view->blocked_by, std::vector<std::string>{"speck"});
  EXPECT_FALSE(v.verified);
  for (const char* name :
       {"segment_free", "cone_free", "visible", "blocked_by", "result", "success"}) {
    ASSERT_TRUE(find(v, name)) << name;
    EXPECT_FALSE(find(v, name)->agree) << name;
  }
  EXPECT_TRUE(find(v, "in_view")->agree);
}

TEST(VerifyView, OnlyWhatLiesWithinAMillimetreOfTheTargetIsLeftOut) {
  // A pad 0.4 mm thick from 0.1 mm above the target: the surface the target sits on, not in
  // the way. 1.5 mm thick, it reaches into the sight line's last millimetre and blocks.
  const Folder s = look_down(
      "touching",
      "  - {name: pad, box: {size: [0.01, 0.01, 0.0004]}, pose: {xyz: [0, 0, 0.3003]}}\n", 0.3);
  const Verification v = verify(s.dir, s.scenario);
  EXPECT_TRUE(v.view->segment_free);
  EXPECT_TRUE(v.verified) << summary_text(v);
  const Folder thick = look_down(
      "thick", "  - {name: pad, box: {size: [0.01, 0.01, 0.0015]}, pose: {xyz: [0, 0, 0.30085]}}\n",
      0.3);
  EXPECT_FALSE(verify(thick.dir, thick.scenario).view->segment_free);
}

TEST(VerifyView, ASightLineWithinTheMarginOfAnEdgeAgreesEitherWay) {
  // A box whose face lies 0.05 mm beside the segment (half the margin): the segment counts
  // as blocked or free; the cone's rays go through the box for certain.
  const char* claims =
      "result: \"local minimum: operator help needed\"\nexit_code: 2\nticks: 0\n"
      "visible: false\nsegment_free: %s\ncone_free: false\nin_view: true\n";
  for (const char* segment : {"true", "false"}) {
    char text[256];
    std::snprintf(text, sizeof text, claims, segment);
    const Folder s = look_down(
        std::string("edge-") + segment,
        "  - {name: edge, box: {size: [0.01, 0.01, 0.01]}, pose: {xyz: [0.00505, 0, 0.5]}}\n", 0.3,
        -std::acos(0.0), text);
    const Verification v = verify(s.dir, s.scenario);
    EXPECT_TRUE(v.view->segment_marginal) << segment;
    EXPECT_FALSE(v.view->cone_free);
    EXPECT_TRUE(v.verified) << segment << ": " << summary_text(v);
  }
  // 0.5 mm beside it: free for certain, and a claim of "blocked" disagrees.
  const Folder far = look_down(
      "edge-far",
      "  - {name: edge, box: {size: [0.01, 0.01, 0.01]}, pose: {xyz: [0.0055, 0, 0.5]}}\n", 0.3,
      -std::acos(0.0),
      "result: \"local minimum: operator help needed\"\nexit_code: 2\nticks: 0\n"
      "segment_free: false\n");
  const Verification v = verify(far.dir, far.scenario);
  EXPECT_TRUE(v.view->segment_free);
  EXPECT_FALSE(v.view->segment_marginal);
  EXPECT_FALSE(find(v, "segment_free")->agree);
}

TEST(VerifyView, TheActorsOwnBodiesBlockButNotTheEyes) {
  // The target under the camera's own base: the base is in the way, the head around the eye
  // is not.
  const Folder s = look_down("own-body", "", -0.2);
  const Verification v = verify(s.dir, s.scenario);
  EXPECT_FALSE(v.view->segment_free);
  EXPECT_EQ(v.view->blocked_by, std::vector<std::string>{"cam.base"});
  EXPECT_FALSE(find(v, "segment_free")->agree);
}

TEST(VerifyView, TheFieldOfViewIsTheEyesYAxis) {
  // Looking ahead (tilt 0) at a target below: 90 deg off the vision axis.
  const Folder s = look_down("ahead", "", 0.3, 0.0);
  const Verification v = verify(s.dir, s.scenario);
  EXPECT_NEAR(v.view->gaze_angle_deg, 90.0, 1e-9);
  EXPECT_FALSE(v.view->in_view);
  EXPECT_FALSE(find(v, "in_view")->agree);
  EXPECT_FALSE(find(v, "visible")->agree);
  // An honest "not in view" claim agrees.
  write_file(s.dir / "summary.yaml",
             "result: \"local minimum: operator help needed\"\nexit_code: 2\nticks: 0\n"
             "visible: false\nsegment_free: true\ncone_free: true\nin_view: false\n");
  const Verification honest = verify(s.dir, s.scenario);
  EXPECT_TRUE(honest.verified) << summary_text(honest);
}

}  // namespace
}  // namespace dmu::verify
