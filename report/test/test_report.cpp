// The comfort report: ISO 11226 classes and the RULA neck score at their band edges, the
// comfort figures of the manikin from forward kinematics, and the report's three files; the
// goal report's three files.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "dmu/report/report.hpp"
#include "dmu/scenario/scenario.hpp"
#include "manikin.hpp"

namespace dmu {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Iso11226, HeadInclinationBands) {
  EXPECT_EQ(iso11226_head_inclination(0.0), IsoClass::Acceptable);
  EXPECT_EQ(iso11226_head_inclination(25.0), IsoClass::Acceptable);
  EXPECT_EQ(iso11226_head_inclination(25.001), IsoClass::Conditional);
  EXPECT_EQ(iso11226_head_inclination(85.0), IsoClass::Conditional);
  EXPECT_EQ(iso11226_head_inclination(85.001), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_head_inclination(-0.001), IsoClass::NotAcceptable);  // head tilted back
  EXPECT_EQ(iso11226_head_inclination(kNaN), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_head_inclination(kInf), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_head_inclination(-kInf), IsoClass::NotAcceptable);
}

TEST(Iso11226, NeckFlexionAndLateralTilt) {
  EXPECT_EQ(iso11226_neck_flexion(0.0), IsoClass::Acceptable);
  EXPECT_EQ(iso11226_neck_flexion(25.0), IsoClass::Acceptable);
  EXPECT_EQ(iso11226_neck_flexion(25.001), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_neck_flexion(-0.001), IsoClass::NotAcceptable);  // extension
  EXPECT_EQ(iso11226_neck_flexion(kNaN), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_lateral_tilt(10.0), IsoClass::Acceptable);
  EXPECT_EQ(iso11226_lateral_tilt(-10.0), IsoClass::Acceptable);
  EXPECT_EQ(iso11226_lateral_tilt(10.001), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_lateral_tilt(-10.001), IsoClass::NotAcceptable);
  EXPECT_EQ(iso11226_lateral_tilt(kNaN), IsoClass::NotAcceptable);
  EXPECT_EQ(to_string(IsoClass::Acceptable), "acceptable");
  EXPECT_EQ(to_string(IsoClass::Conditional), "conditional");
  EXPECT_EQ(to_string(IsoClass::NotAcceptable), "not acceptable");
}

TEST(RulaNeck, FlexionBandsAndExtension) {
  EXPECT_EQ(rula_neck_score(0.0, 0, 0), 1);
  EXPECT_EQ(rula_neck_score(10.0, 0, 0), 1);
  EXPECT_EQ(rula_neck_score(10.001, 0, 0), 2);
  EXPECT_EQ(rula_neck_score(20.0, 0, 0), 2);
  EXPECT_EQ(rula_neck_score(20.001, 0, 0), 3);
  EXPECT_EQ(rula_neck_score(60.0, 0, 0), 3);
  EXPECT_EQ(rula_neck_score(-0.001, 0, 0), 4);
  EXPECT_EQ(rula_neck_score(kNaN, 0, 0), 4);  // unknown: the worst band
}

TEST(RulaNeck, OnePointForATwistOrASideBend) {
  EXPECT_EQ(rula_neck_score(5, 0, 5.0), 1);  // 5° is still straight
  EXPECT_EQ(rula_neck_score(5, 5.0, 0), 1);
  EXPECT_EQ(rula_neck_score(5, 0, 5.001), 2);
  EXPECT_EQ(rula_neck_score(5, 0, -5.001), 2);
  EXPECT_EQ(rula_neck_score(5, -5.001, 0), 2);
  EXPECT_EQ(rula_neck_score(5, 30, 60), 2);  // both: still one point
  EXPECT_EQ(rula_neck_score(-10, 30, 60), 5);
  EXPECT_EQ(rula_neck_score(5, kNaN, 0), 2);
}

const char* kTask = R"(targets:
  - {name: thing, position: [0.5, 1.5, 0.2]}
task: {kind: visibility, actor: manikin, target: thing, max_distance: 2,
       comfort: {head_flexion: [0, 25], head_lateral: [-10, 10], head_rotation: [-45, 45]}}
agents:
  - {id: cone, kind: head, actor: manikin, dofs: [head_flexion, head_rotation],
     params: {target: thing, comfort: {head_flexion: [0, 25], head_rotation: [-45, 45]}}}
)";

Scenario scene() {
  return parse_scenario(
      "name: report\ndelta_pos: 0.01\ndelta_or: 1\nactors:\n" + test::manikin_actor() + kTask,
      "report.yaml");
}

struct Manikin {
  Manikin() = default;
  Manikin(const Manikin&) = delete;  // `actor` refers into `s`
  Scenario s = scene();
  const Actor& actor = s.model.actors[0];
  Configuration q = s.start;
  void set(const std::string& joint, double value) { q[0][*actor.dof_index(joint)] = value; }
  ComfortFigures figures() const { return comfort_figures(s.model, *s.visibility, q); }
};

TEST(ComfortFigures, UprightIsNeutral) {
  const Manikin m;
  const auto f = m.figures();
  EXPECT_NEAR(f.head_inclination, 0.0, 1e-9);
  EXPECT_EQ(f.inclination_class, IsoClass::Acceptable);
  EXPECT_EQ(f.rula_neck, 1);
  ASSERT_EQ(f.joints.size(), 3u);
  for (const auto& j : f.joints) EXPECT_EQ(j.zone, "comfort") << j.joint;
}

// The head's up axis leans by the sum of the trunk's and the neck's flexion: the manikin's
// lumbar and head flexion joints both turn about -x.
TEST(ComfortFigures, HeadInclinationAddsTrunkAndNeckFlexion) {
  Manikin m;
  m.set("head_flexion", 20 * kDeg);
  m.set("lumbar_flexion", 10 * kDeg);
  auto f = m.figures();
  EXPECT_NEAR(f.head_inclination, 30.0, 1e-9);
  EXPECT_NEAR(f.neck_flexion, 20.0, 1e-12);
  EXPECT_EQ(f.lateral_tilt, 0.0);
  EXPECT_EQ(f.axial_rotation, 0.0);
  EXPECT_EQ(f.inclination_class, IsoClass::Conditional);  // 30° > 25°
  EXPECT_EQ(f.neck_class, IsoClass::Acceptable);
  EXPECT_EQ(f.rula_neck, 2);

  // Forward is the actor's facing direction, wherever it faces; turning the head about its own
  // axis does not tilt it.
  m.set("theta", 2.0);
  m.set("x", 1.5);
  m.set("head_rotation", 30 * kDeg);
  f = m.figures();
  EXPECT_NEAR(f.head_inclination, 30.0, 1e-9);
  EXPECT_NEAR(f.axial_rotation, 30.0, 1e-12);
  EXPECT_EQ(f.rula_neck, 3);  // twisted

  // Looking up: negative, not acceptable.
  m.set("lumbar_flexion", 0.0);
  m.set("head_flexion", -10 * kDeg);
  f = m.figures();
  EXPECT_NEAR(f.head_inclination, -10.0, 1e-9);
  EXPECT_EQ(f.inclination_class, IsoClass::NotAcceptable);
  EXPECT_EQ(f.neck_class, IsoClass::NotAcceptable);
  EXPECT_EQ(f.rula_neck, 5);  // extension, twisted

  // A side bend alone is no inclination (ISO 11226's is sagittal), but its own class.
  m.set("head_flexion", 0.0);
  m.set("head_rotation", 0.0);
  m.set("head_lateral", 15 * kDeg);
  f = m.figures();
  EXPECT_NEAR(f.head_inclination, 0.0, 1e-9);
  EXPECT_EQ(f.lateral_class, IsoClass::NotAcceptable);
  EXPECT_EQ(f.rula_neck, 2);  // upright (1) and side-bent (+1)
}

TEST(ComfortFigures, ZonesAgainstComfortAndLimits) {
  Manikin m;
  const Dof& rotation = m.actor.dofs[*m.actor.dof_index("head_rotation")];
  m.set("head_flexion", 20 * kDeg);
  m.set("head_lateral", 15 * kDeg);
  m.set("head_rotation", rotation.upper);  // where the blackboard's clamp leaves it
  auto f = m.figures();
  ASSERT_EQ(f.joints.size(), 3u);
  EXPECT_EQ(f.joints[0].joint, "head_flexion");  // the task's order
  EXPECT_EQ(f.joints[0].zone, "comfort");
  EXPECT_EQ(f.joints[1].zone, "beyond comfort");
  EXPECT_EQ(f.joints[2].zone, "at maximum");
  EXPECT_EQ(f.joints[2].value, rotation.upper);
  EXPECT_EQ(f.joints[2].lower, rotation.lower);
  EXPECT_EQ(f.joints[2].upper, rotation.upper);
  EXPECT_NEAR(f.joints[2].comfort_upper, 45 * kDeg, 1e-12);
  EXPECT_EQ(f.lateral_class, IsoClass::NotAcceptable);

  m.set("head_rotation", rotation.upper - 5e-7);
  EXPECT_EQ(m.figures().joints[2].zone, "at maximum");
  m.set("head_rotation", rotation.upper - 1e-5);
  EXPECT_EQ(m.figures().joints[2].zone, "beyond comfort");
  m.set("head_rotation", rotation.lower);
  EXPECT_EQ(m.figures().joints[2].zone, "at maximum");
}

TEST(ComfortFigures, MissingHeadJointsCountZeroAndAMissingEyeIsNotAcceptable) {
  Manikin m;
  m.set("head_lateral", 30 * kDeg);
  m.set("head_rotation", 30 * kDeg);
  VisibilityTask task = *m.s.visibility;
  task.head.lateral.clear();
  task.head.rotation = "no_such_joint";
  auto f = comfort_figures(m.s.model, task, m.q);
  EXPECT_EQ(f.lateral_tilt, 0.0);
  EXPECT_EQ(f.axial_rotation, 0.0);
  EXPECT_EQ(f.rula_neck, 1);
  task.eye = "nose";
  f = comfort_figures(m.s.model, task, m.q);
  EXPECT_TRUE(std::isnan(f.head_inclination));
  EXPECT_EQ(f.inclination_class, IsoClass::NotAcceptable);
  EXPECT_THROW(comfort_figures(m.s.model, task, Configuration{}), std::invalid_argument);
}

// --- the files ---------------------------------------------------------------------------

std::string read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

using Json = nlohmann::ordered_json;

// The file read by a JSON library, strictly (RFC 8259: no NaN, no trailing comma, nothing after
// the document): null, and a failure, when it is not JSON.
Json read_json(const std::filesystem::path& file) {
  const std::string text = read(file);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    ADD_FAILURE() << file << " is not JSON: " << e.what() << "\n" << text;
    return nullptr;
  }
}

// The value at a JSON pointer ("/verdict/visible"); a failure naming the pointer when the
// document has none there.
Json at(const Json& j, const std::string& pointer) {
  const Json::json_pointer p(pointer);
  if (!j.contains(p)) {
    ADD_FAILURE() << "no " << pointer << " in\n" << j.dump(2);
    return Json();
  }
  return j.at(p);
}

// A fresh folder per test, named after it.
class ReportFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("dmu-" + std::string(test->test_suite_name()) + "-" + test->name() + "-" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
  }
  // DMU_KEEP_REPORTS=1 keeps the folders, to look at the report in a browser.
  void TearDown() override {
    if (std::getenv("DMU_KEEP_REPORTS"))
      std::cout << "report kept in " << dir_.string() << "\n";
    else
      std::filesystem::remove_all(dir_);
  }

  std::filesystem::path dir_;
};

class Report : public ReportFolder {
 protected:
  // A run of n ticks walking the manikin toward the target, the cone widening from tick 2.
  static std::vector<ViewSample> samples(std::size_t n) {
    std::vector<ViewSample> out(n);
    for (std::size_t k = 0; k < n; ++k) {
      ViewSample& v = out[k];
      const double t =
          static_cast<double>(k) / static_cast<double>(std::max<std::size_t>(n, 2) - 1);
      v.tick = k;
      v.segment_free = v.cone_free = v.in_view = k > n / 2;
      v.collision_free = k != 1;
      v.collision_length = k == 1 ? 0.25 : 0.0;
      v.cone_length = (1 - t) * 0.4 + 0.01 * (1 + std::sin(static_cast<double>(k)));
      v.gaze_angle = (1 - t) * 80 * kDeg;
      v.eye_distance = 3 - 2 * t;
      if (k >= 2) v.cone_radius = std::min(0.02 * std::pow(1.1, static_cast<double>(k - 2)), 0.08);
      v.x = 1.2 - 0.7 * t;
      v.y = -0.8 + 2.0 * t;
    }
    return out;
  }

  SessionResult result(bool visible) const {
    SessionResult r;
    r.reason = visible ? StopReason::TargetReached : StopReason::Stall;
    r.ticks = 5;
    r.wall_seconds = 1.5;
    r.final_configuration = m_.q;
    r.final_configuration[0][*m_.actor.dof_index("head_flexion")] = 20 * kDeg;
    VisibilityVerdict v;
    v.segment_free = v.cone_free = v.collision_free = v.in_view = v.within_reach = visible;
    v.collision_length = visible ? 0.0 : 0.125;
    v.cone_length = visible ? 0.0 : 0.5;
    v.gaze_angle = visible ? 12 * kDeg : kNaN;  // non-finite: null in the JSON
    v.eye_distance = 1.25;
    if (!visible) v.blockers = {"floor-right", "lid"};
    r.visibility = v;
    return r;
  }

  Manikin m_;
};

TEST_F(Report, WritesTheThreeFiles) {
  const auto run = samples(5);
  write_visibility_report(dir_, m_.s, result(true), run);
  for (const char* name : {"view.csv", "report.json", "report.html"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir_ / name)) << name;

  const std::string csv = read(dir_ / "view.csv");
  EXPECT_EQ(count(csv, "\n"), 1 + run.size());
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "tick,segment_free,cone_free,collision_free,in_view,cone_length,collision_length,"
            "gaze_angle_deg,eye_distance,cone_radius");
  // Tick 1: blocked and colliding, no cone width yet (the last field empty).
  const auto row1 = csv.find("\n1,0,0,0,0,");
  ASSERT_NE(row1, std::string::npos) << csv;
  const std::string tick1 = csv.substr(row1 + 1, csv.find('\n', row1 + 1) - row1 - 1);
  EXPECT_NE(tick1.find(",0.25,"), std::string::npos) << tick1;
  EXPECT_NE(tick1.find(",2.5,"), std::string::npos) << tick1;  // eye distance
  EXPECT_EQ(tick1.back(), ',') << tick1;
  EXPECT_NE(csv.find(",0.02\n"), std::string::npos);  // tick 2: the cone's start width

  const Json json = read_json(dir_ / "report.json");
  const std::vector<std::pair<std::string, Json>> expected = {
      {"/scenario", "report"},
      {"/result", "target reached"},
      {"/exit_code", 0},
      {"/ticks", 5},
      {"/verdict/visible", true},
      {"/verdict/blocked_by", Json::array()},
      {"/verdict/eye_distance_m", 1.25},
      {"/final_configuration/x_m", 0},
      {"/final_configuration/theta_deg", 0},
      {"/comfort/iso11226/head_inclination", "acceptable"},
      {"/comfort/rula_neck_score", 2},
      {"/cone_width/start_m", 0.02},
      {"/collision_length/final_m", 0},
      {"/collision_length/max_m", 0.25}};
  for (const auto& [pointer, value] : expected) EXPECT_EQ(at(json, pointer), value) << pointer;
  ASSERT_FALSE(at(json, "/comfort/joints").empty());
  for (const auto& joint : at(json, "/comfort/joints")) EXPECT_EQ(joint["zone"], "comfort");
  // 0.02 widened by 1.1 twice, and degrees from radians: equal to rounding.
  EXPECT_NEAR(at(json, "/cone_width/reached_m").get<double>(), 0.0242, 1e-15);
  EXPECT_NEAR(at(json, "/cone_width/max_m").get<double>(), 0.0242, 1e-15);
  EXPECT_NEAR(at(json, "/verdict/gaze_angle_deg").get<double>(), 12.0, 1e-9);
  EXPECT_NEAR(at(json, "/final_configuration/head_flexion_deg").get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(at(json, "/comfort/neck_flexion_deg").get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(at(json, "/comfort/head_inclination_deg").get<double>(), 20.0, 1e-9);
  // The keys in the order the report writes them.
  std::vector<std::string> keys;
  for (const auto& [key, _] : json.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"scenario", "result", "exit_code", "success", "ticks",
                                            "wall_seconds", "samples", "path", "task", "verdict",
                                            "final_configuration", "comfort", "cone_width",
                                            "collision_length", "cone_length"}));

  const std::string html = read(dir_ / "report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("target visible"), std::string::npos);
  EXPECT_EQ(html.find("NOT visible"), std::string::npos);
  EXPECT_EQ(count(html, "<svg"), 6u);  // five plots and the top view
  EXPECT_NE(html.find("RULA neck score: 2"), std::string::npos);
  EXPECT_NE(html.find("field of view"), std::string::npos);
  // Self-contained: nothing fetched from anywhere.
  for (const char* outside : {"<script", "<link", "src=", "@import", "url("})
    EXPECT_EQ(html.find(outside), std::string::npos) << outside;
}

TEST_F(Report, ANonVisibleResultNamesTheBlockers) {
  Scenario s = m_.s;
  s.name = "odd \"name\" <b>";  // escaped in both files
  write_visibility_report(dir_, s, result(false), samples(3));
  const std::string text = read(dir_ / "report.json");
  EXPECT_NE(text.find(R"("scenario": "odd \"name\" <b>")"), std::string::npos) << text;
  const Json json = read_json(dir_ / "report.json");
  EXPECT_EQ(at(json, "/scenario"), "odd \"name\" <b>");
  EXPECT_EQ(at(json, "/verdict/visible"), false);
  EXPECT_EQ(at(json, "/verdict/blocked_by"), Json::array({"floor-right", "lid"}));
  EXPECT_EQ(at(json, "/verdict/gaze_angle_deg"), nullptr);  // NaN: JSON has none
  EXPECT_EQ(at(json, "/exit_code"), 2);
  const std::string html = read(dir_ / "report.html");
  EXPECT_NE(html.find("target NOT visible"), std::string::npos);
  EXPECT_NE(html.find("floor-right, lid"), std::string::npos);
  EXPECT_NE(html.find("odd &quot;name&quot; &lt;b&gt;"), std::string::npos);
  EXPECT_EQ(html.find("\"name\" <b>"), std::string::npos);
}

TEST_F(Report, ALongRunStaysSmall) {
  const auto run = samples(100000);
  write_visibility_report(dir_, m_.s, result(true), run);
  EXPECT_EQ(count(read(dir_ / "view.csv"), "\n"), 1 + run.size());
  const std::string html = read(dir_ / "report.html");
  EXPECT_LT(html.size(), 400000u);  // at most two points per pixel column
  EXPECT_EQ(count(html, "<svg"), 6u);
  EXPECT_TRUE(read_json(dir_ / "report.json").is_object());
}

TEST_F(Report, NoSamplesStillGivesAReport) {
  write_visibility_report(dir_, m_.s, result(true), {});
  EXPECT_EQ(read(dir_ / "view.csv").find('\n') + 1, read(dir_ / "view.csv").size());
  EXPECT_EQ(at(read_json(dir_ / "report.json"), "/cone_width/reached_m"), nullptr);
  EXPECT_NE(read(dir_ / "report.html").find("no values reported"), std::string::npos);
}

TEST_F(Report, AFolderThatCannotBeWrittenThrows) {
  std::filesystem::create_directories(dir_);
  const auto file = dir_ / "a-file";
  std::ofstream(file) << "not a folder";
  // Root may write anywhere; nobody can make a folder inside a regular file.
  try {
    write_visibility_report(file / "report", m_.s, result(true), samples(3));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((file / "report").string()), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(write_visibility_report(file, m_.s, result(true), samples(3)), std::runtime_error);
}

TEST_F(Report, NeedsAVisibilityTaskAndAFittingConfiguration) {
  Scenario s = m_.s;
  s.visibility.reset();
  EXPECT_THROW(write_visibility_report(dir_, s, result(true), {}), std::invalid_argument);
  SessionResult r = result(true);
  r.final_configuration.clear();
  EXPECT_THROW(write_visibility_report(dir_, m_.s, r, {}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir_));  // nothing half-written
}

// --- the goal report ----------------------------------------------------------------------

// A part carried to a slot (the goal, its path checked) and an arm whose elbow the cases put at
// or over its limit.
const char* kGoalScene = R"(name: goal-report
angle_unit: deg
delta_pos: 0.01
delta_or: 1
actors:
  - name: part
    dofs:
      - {name: x, type: translational, lower: -2, upper: 2}
      - {name: y, type: translational, lower: -2, upper: 2}
      - {name: z, type: translational, lower: 0, upper: 1}
      - {name: theta, type: rotational, continuous: true}
    start: {x: -1, y: 0.5, z: 0.5}
    geometry:
      - {name: part-body, box: {size: [0.1, 0.1, 0.1]}}
  - name: arm
    dofs:
      - {name: elbow, type: rotational, lower: -90, upper: 90}
      - {name: slide, type: translational, lower: 0, upper: 0.5}
    start: {slide: 0.25}
targets:
  - {name: slot, position: [1, 1, 0.2]}
goal: {actor: part, target: slot, tolerance: 0.05}
agents:
  - {id: pull, kind: attraction, actor: part, dofs: [x, y]}
)";

class GoalReport : public ReportFolder {
 protected:
  // n ticks of the part going straight from its start to the slot, further along x than along
  // y; with the path checked, colliding at the given ticks.
  std::vector<GoalSample> samples(std::size_t n, bool checked,
                                  const std::vector<std::uint64_t>& colliding = {}) const {
    std::vector<GoalSample> out(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double t =
          static_cast<double>(k) / static_cast<double>(std::max<std::size_t>(n, 2) - 1);
      GoalSample& g = out[k];
      g.tick = k;
      g.x = -1 + 2 * t;
      g.y = 0.5 + 0.5 * t;
      g.z = 0.5 - 0.3 * t;
      g.distance = std::hypot(1 - g.x, 1 - g.y, 0.2 - g.z);
      if (checked)
        g.collision_length =
            std::find(colliding.begin(), colliding.end(), k) != colliding.end() ? 0.125 : 0.0;
    }
    return out;
  }

  // The part at the slot; the elbow at elbow_deg.
  SessionResult result(StopReason reason, double elbow_deg, std::uint64_t path_collisions) const {
    SessionResult r;
    r.reason = reason;
    r.ticks = 4;
    r.wall_seconds = 0.75;
    r.goal_distance = reason == StopReason::TargetReached ? 0.01 : 0.5;
    r.collision_length = 0.0;
    r.collision_actor = "part";
    r.final_configuration = s_.start;
    r.final_configuration[0] = {1, 0.99, 0.2, 0.0};
    r.final_configuration[1][0] = elbow_deg * kDeg;
    r.path.ticks = 5;
    r.path.evaluations = 40;
    r.path.resolution = 0.0025;
    r.path.colliding_ticks = path_collisions;
    if (path_collisions > 0) {
      r.path.first_collision = 2;
      r.path.last_collision = 1 + path_collisions;
      r.path.deepest = 0.012;
      r.path.deepest_actor = "part";
      r.path.deepest_body_a = "part-body";
      r.path.deepest_body_b = "wall";
    }
    return r;
  }

  Scenario s_ = parse_scenario(kGoalScene, "goal-report.yaml");
};

TEST_F(GoalReport, AReachedCleanRunWritesTheThreeFiles) {
  const auto run = samples(5, true);
  // The blackboard clamps to a limit exactly: at it is still within it.
  write_goal_report(dir_, s_, result(StopReason::TargetReached, 90, 0), run);
  for (const char* name : {"goal.csv", "report.json", "report.html"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir_ / name)) << name;

  const std::string csv = read(dir_ / "goal.csv");
  EXPECT_EQ(count(csv, "\n"), 1 + run.size());
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "tick,distance,collision_length,x,y,z");
  EXPECT_NE(csv.find("\n0,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",0,-1,0.5,0.5\n"), std::string::npos) << csv;  // tick 0: no collision
  EXPECT_NE(csv.find("\n4,0,0,1,1,0.2"), std::string::npos) << csv;  // at the slot

  const Json json = read_json(dir_ / "report.json");
  const std::vector<std::pair<std::string, Json>> expected = {
      {"/scenario", "goal-report"},
      {"/result", "target reached"},
      {"/exit_code", 0},
      {"/ticks", 4},
      {"/wall_seconds", 0.75},
      {"/goal/actor", "part"},
      {"/goal/target", "slot"},
      {"/goal/tolerance_m", 0.05},
      {"/goal/distance_m", 0.01},
      {"/goal/reached", true},
      {"/success", true},
      {"/path/collision_free", true},
      {"/path/colliding_ticks", 0},
      {"/path/first_collision_tick", nullptr},
      {"/path/evaluations", 40},
      {"/final_collision/colliding", false},
      {"/final_collision/crossing_pairs", 0},
      {"/joints_within_limits", true},
      {"/joints_beyond_limits", Json::array()},
      {"/joints_at_limit/0/dof", "elbow"},
      {"/final_configuration/part/x_m", 1},
      {"/final_configuration/part/theta_deg", 0},
      {"/final_configuration/arm/slide_m", 0.25}};
  for (const auto& [pointer, value] : expected) EXPECT_EQ(at(json, pointer), value) << pointer;
  EXPECT_NEAR(at(json, "/final_configuration/arm/elbow_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(at(json, "/joints_at_limit/0/limits_deg/0").get<double>(), -90.0, 1e-9);
  EXPECT_NEAR(at(json, "/joints_at_limit/0/limits_deg/1").get<double>(), 90.0, 1e-9);
  EXPECT_FALSE(json.contains("aspect_held_ticks"));  // no aspect guards

  const std::string html = read(dir_ / "report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("verdict ok\">target reached along a collision-free path"),
            std::string::npos);
  EXPECT_EQ(html.find("NOT reached"), std::string::npos);
  EXPECT_EQ(html.find("verdict bad"), std::string::npos);
  // Distance, collision length, from above, from the side (x moved more than y).
  EXPECT_EQ(count(html, "<svg"), 4u);
  EXPECT_NE(html.find("Path seen from the side (x, z)"), std::string::npos);
  EXPECT_EQ(count(html, ">slot</text>"), 2u);  // the target in both views
  EXPECT_NE(html.find(">tolerance</text>"), std::string::npos);
  EXPECT_NE(html.find("at a limit"), std::string::npos);
  EXPECT_EQ(html.find("beyond a limit"), std::string::npos);
  for (const char* outside : {"<script", "<link", "src=", "@import", "url("})
    EXPECT_EQ(html.find(outside), std::string::npos) << outside;
}

TEST_F(GoalReport, ACollidedPathAndAJointOverItsLimitAreFailures) {
  s_.aspect_guards.emplace_back();
  SessionResult r = result(StopReason::TargetReached, 95, 2);
  r.aspect_held_ticks = 7;
  write_goal_report(dir_, s_, r, samples(5, true, {2, 3}));

  const std::string csv = read(dir_ / "goal.csv");
  EXPECT_NE(csv.find("\n2,"), std::string::npos);
  EXPECT_NE(csv.find(",0.125,"), std::string::npos) << csv;

  const Json json = read_json(dir_ / "report.json");
  const std::vector<std::pair<std::string, Json>> expected = {
      {"/exit_code", 6},
      {"/success", false},
      {"/goal/reached", true},
      {"/path/collision_free", false},
      {"/path/colliding_ticks", 2},
      {"/path/first_collision_tick", 2},
      {"/path/last_collision_tick", 3},
      {"/path/deepest_m", 0.012},
      {"/path/bodies", Json::array({"part-body", "wall"})},
      {"/goal/max_collision_length_m", 0.125},
      {"/joints_within_limits", false},
      {"/joints_at_limit", Json::array()},
      {"/joints_beyond_limits/0/dof", "elbow"},
      {"/aspect_held_ticks", 7}};
  for (const auto& [pointer, value] : expected) EXPECT_EQ(at(json, pointer), value) << pointer;
  EXPECT_EQ(at(json, "/joints_beyond_limits").size(), 1u);
  EXPECT_NEAR(at(json, "/joints_beyond_limits/0/value_deg").get<double>(), 95.0, 1e-9);
  EXPECT_NEAR(at(json, "/final_configuration/arm/elbow_deg").get<double>(), 95.0, 1e-9);

  const std::string html = read(dir_ / "report.html");
  EXPECT_NE(html.find("verdict bad\">target reached, but the path collided on the way: 2 ticks "
                      "from tick 2 to 3, deepest 12.0 mm, bodies part-body x wall"),
            std::string::npos)
      << html;
  EXPECT_EQ(html.find("collision-free path"), std::string::npos);
  EXPECT_NE(html.find("beyond a limit"), std::string::npos);
  EXPECT_NE(html.find("arm.elbow"), std::string::npos);
  EXPECT_NE(html.find("7 ticks held"), std::string::npos);
  EXPECT_EQ(count(html, "<svg"), 4u);
}

TEST_F(GoalReport, AnUnreachedGoalWithoutCollisionSamples) {
  write_goal_report(dir_, s_, result(StopReason::MaxTicks, 0, 0), samples(3, false));

  // Every row: tick, distance, an empty collision length, x, y, z.
  const std::string csv = read(dir_ / "goal.csv");
  EXPECT_EQ(count(csv, "\n"), 4u);
  std::istringstream rows(csv.substr(csv.find('\n') + 1));
  for (std::string row; std::getline(rows, row);) {
    EXPECT_EQ(count(row, ","), 5u) << row;
    const auto second = row.find(',', row.find(',') + 1);
    EXPECT_EQ(row[second + 1], ',') << row;
  }

  const Json json = read_json(dir_ / "report.json");
  const std::vector<std::pair<std::string, Json>> expected = {
      {"/exit_code", 3},
      {"/goal/reached", false},
      {"/success", false},
      {"/path/collision_free", true},
      {"/goal/max_collision_length_m", nullptr},
      {"/joints_within_limits", true}};
  for (const auto& [pointer, value] : expected) EXPECT_EQ(at(json, pointer), value) << pointer;

  const std::string html = read(dir_ / "report.html");
  EXPECT_NE(html.find("verdict bad\">target NOT reached<"), std::string::npos);
  EXPECT_NE(html.find("collision-free at every tick and between ticks"), std::string::npos);
  EXPECT_EQ(count(html, "<svg"), 3u);  // no collision length measured: no plot of it
}

TEST_F(GoalReport, ALongRunStaysSmall) {
  const auto run = samples(100000, true, {500, 501});
  write_goal_report(dir_, s_, result(StopReason::TargetReached, 0, 2), run);
  EXPECT_EQ(count(read(dir_ / "goal.csv"), "\n"), 1 + run.size());
  EXPECT_LT(read(dir_ / "report.html").size(), 400000u);
  EXPECT_TRUE(read_json(dir_ / "report.json").is_object());
}

TEST_F(GoalReport, NoSamplesStillGivesAReport) {
  write_goal_report(dir_, s_, result(StopReason::NoAgents, 0, 0), {});
  EXPECT_EQ(read(dir_ / "goal.csv"), "tick,distance,collision_length,x,y,z\n");
  EXPECT_TRUE(read_json(dir_ / "report.json").is_object());
  EXPECT_NE(read(dir_ / "report.html").find("no values reported"), std::string::npos);
}

TEST_F(GoalReport, NeedsAGoalAndAFittingConfiguration) {
  Scenario s = s_;
  s.goal.reset();
  EXPECT_THROW(write_goal_report(dir_, s, result(StopReason::TargetReached, 0, 0), {}),
               std::invalid_argument);
  SessionResult r = result(StopReason::TargetReached, 0, 0);
  r.final_configuration[1].pop_back();
  EXPECT_THROW(write_goal_report(dir_, s_, r, {}), std::invalid_argument);
  r.final_configuration.clear();
  EXPECT_THROW(write_goal_report(dir_, s_, r, {}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir_));  // nothing half-written
}

TEST_F(GoalReport, AFolderThatCannotBeWrittenThrows) {
  std::filesystem::create_directories(dir_);
  const auto file = dir_ / "a-file";
  std::ofstream(file) << "not a folder";
  const SessionResult r = result(StopReason::TargetReached, 0, 0);
  try {
    write_goal_report(file / "report", s_, r, samples(3, true));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((file / "report").string()), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(write_goal_report(file, s_, r, samples(3, true)), std::runtime_error);
}

}  // namespace
}  // namespace dmu
