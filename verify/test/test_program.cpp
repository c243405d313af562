// The dmu-verify program: exit 0 when the verdict holds, 1 on a disagreement (printed), 2 on
// bad input (the file named), --help; the report marked.

#include <gtest/gtest.h>

#include "dmu/verify/verify.hpp"
#include "process.hpp"
#include "results.hpp"

namespace dmu::verify {
namespace {

using namespace std::chrono_literals;
using test::fresh_dir;
using test::read_text;
using test::write_file;
using test::write_trajectory;

const char* kPlate = R"(name: plate
delta_pos: 0.01
delta_or: 1
environment:
  - {name: plate, box: {size: [0.02, 2.0, 2.0]}, pose: {xyz: [0, 0, 1]}}
actors:
  - name: cube
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: z, type: translational, lower: -5, upper: 5}
    geometry: [{name: cube-body, box: {size: [0.1, 0.1, 0.1]}}]
targets: [{name: goal, position: [0.3, 0, 1]}]
goal: {actor: cube, target: goal, tolerance: 0.05}
agents: [{id: a, kind: attraction, actor: cube, dofs: [x]}]
)";

int run(const std::vector<std::string>& args, const std::filesystem::path& out) {
  std::vector<std::string> argv{DMU_VERIFY_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  ::dmu::test::Process p(argv, out);
  const auto code = p.wait_exit(60s);
  return code ? *code : -1;
}

TEST(VerifyProgram, AClaimedCollisionFreePathThatCollidesIsExitOne) {
  const auto dir = fresh_dir("program-collides");
  write_file(dir / "plate.yaml", kPlate);
  const Scenario s = load_scenario(dir / "plate.yaml");
  // Through the plate at tick 2, out by tick 4.
  write_trajectory(dir, s, {{{-0.3, 1}}, {{-0.1, 1}}, {{0.0, 1}}, {{0.1, 1}}, {{0.3, 1}}});
  write_file(dir / "summary.yaml",
             "result: \"target reached\"\nexit_code: 0\nticks: 4\ngoal_distance: 0\n"
             "crossing_pairs: 0\nmoves_by_control: 0\nresets: 0\n"
             "path: {collision_free: true, colliding_ticks: 0}\n");
  write_file(dir / "report.html",
             "<html><body><h1>Goal check</h1>\n<h2>Verdict</h2></body></html>\n");
  write_file(dir / "report.json", "{\"scenario\": \"plate\", \"verdict\": {\"reached\": true}}\n");
  const auto out = dir / "out.txt";
  EXPECT_EQ(run({dir.string(), "--scenario", (dir / "plate.yaml").string()}, out), 1)
      << read_text(out);
  const std::string text = read_text(out);
  EXPECT_NE(text.find("NOT verified"), std::string::npos) << text;
  EXPECT_NE(text.find("path.collision_free: claimed true, found false"), std::string::npos) << text;
  const std::string json = read_text(dir / "verification.json");
  EXPECT_NE(json.find("\"verified\": false"), std::string::npos) << json;
  // The report says so, in red, and keeps what it had.
  const std::string html = read_text(dir / "report.html");
  EXPECT_NE(html.find("NOT verified"), std::string::npos) << html;
  EXPECT_NE(html.find("#c62828"), std::string::npos);
  EXPECT_NE(html.find("<h2>Verdict</h2>"), std::string::npos);
  // The colliding bodies joined by a times sign, the names escaped and the sign not.
  EXPECT_NE(html.find(" &times; "), std::string::npos) << html;
  EXPECT_EQ(html.find("&amp;times;"), std::string::npos) << html;
  const auto report = nlohmann::json::parse(read_text(dir / "report.json"));
  EXPECT_EQ(report["verification"]["verified"], false);
  EXPECT_EQ(report["scenario"], "plate");
  // Run again: the section is replaced, not added.
  EXPECT_EQ(run({dir.string(), "--scenario", (dir / "plate.yaml").string()}, out), 1);
  const std::string again = read_text(dir / "report.html");
  EXPECT_EQ(again.find("<!-- dmu-verify -->"), again.rfind("<!-- dmu-verify -->"));
  // An honest claim of the same path verifies, exit 0; --json-only leaves the report alone.
  write_file(dir / "summary.yaml",
             "result: \"target reached\"\nexit_code: 6\nticks: 4\ngoal_distance: 0\n"
             "path_collision_ticks: 1\npath: {collision_free: false}\n");
  const std::string before = read_text(dir / "report.html");
  EXPECT_EQ(run({dir.string(), "--scenario", (dir / "plate.yaml").string(), "--json-only"}, out), 0)
      << read_text(out);
  EXPECT_NE(read_text(out).find("verified: the verdict holds"), std::string::npos)
      << read_text(out);
  EXPECT_EQ(read_text(dir / "report.html"), before);
}

TEST(VerifyProgram, BadInputIsExitTwoNamingTheFile) {
  const auto dir = fresh_dir("program-bad");
  const auto out = dir / "out.txt";
  EXPECT_EQ(run({dir.string()}, out), 2);
  EXPECT_NE(read_text(out).find("journal.db"), std::string::npos) << read_text(out);
  write_file(dir / "plate.yaml", "name: [broken\n");
  EXPECT_EQ(run({dir.string(), "--scenario", (dir / "plate.yaml").string()}, out), 2);
  EXPECT_NE(read_text(out).find("plate.yaml"), std::string::npos) << read_text(out);
  write_file(dir / "plate.yaml", kPlate);
  EXPECT_EQ(run({dir.string(), "--scenario", (dir / "plate.yaml").string()}, out), 2);
  EXPECT_NE(read_text(out).find("summary.yaml"), std::string::npos) << read_text(out);
  EXPECT_EQ(run({"--help"}, out), 0);
  EXPECT_NE(read_text(out).find("Exit codes"), std::string::npos) << read_text(out);
}

}  // namespace
}  // namespace dmu::verify
