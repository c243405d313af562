#pragma once
// dmu-verify: an independent re-check of a finished session. It reads the results folder
// (summary.yaml, trajectory.csv) and the scenario, re-poses every actor with its own forward
// kinematics (frames.hpp), re-judges collision along the whole path with FCL at a finer step
// than the ticks, the sight line, the cone, the field of view and the distance at the end with
// its own ray casting (raycast.hpp), and compares what it finds with what the session claimed.
// It uses core's scenario parser and journal reader, never core's collision, kinematics or
// visibility code.
//
// Tolerances (what "agree" means):
// - contact: surfaces within contact_tolerance (0.1 mm) of each other, or crossing by no more
//   than that (crossing_depth), count as either side of a collision claim;
// - sight lines: a ray that passes within sight_margin (0.1 mm) of a triangle edge, or ends
//   within it of an obstacle, counts as either blocked or free; rays end target_gap (1 mm)
//   before the target (what lies closer is the surface it sits on);
// - the cone is sampled with rays; a claim "blocked" is also accepted when the solid cone
//   (grown by the margin) meets the body between the rays;
// - angles within angle_tolerance (0.05 deg) of a limit, lengths within 0.1 mm, count as either;
// - goal_distance within 1e-6 m (both come from the same trajectory numbers) plus the
//   summary's six significant digits;
// - counts and ticks of a path collision: between what dmu-verify finds for certain at the
//   rows and everything it finds (contacts included, one tick either way); the minimum
//   clearance: between the lower bound the motion between rows allows and what it measures at
//   the rows, +- the contact tolerance.

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "dmu/scenario/scenario.hpp"
#include "dmu/verify/frames.hpp"

namespace dmu::verify {

// Keys in the order written.
using Json = nlohmann::ordered_json;

struct Options {
  // Metres: the most any point moves from one checked state to the next. Default: 1 mm, or a
  // tenth of the scenario's delta_pos when that is more (OMPL.app's scenes come in their own
  // units, hundreds of them across).
  std::optional<double> step;
  double contact_tolerance = 1e-4;  // metres
  double sight_margin = 1e-4;       // metres
  double target_gap = 1e-3;         // metres
  int rim_rays = 64;                // cone rays to the rim of the disc around the target
  int interior_rays = 192;          // ... and to its inside (a sunflower pattern)
  double angle_tolerance = 0.05 * 3.14159265358979323846 / 180.0;  // radians
  std::ostream* progress = nullptr;  // progress lines, once the check has taken a second
};

struct Check {
  std::string name;
  Json claimed;
  Json found;
  bool agree = true;
  std::string detail;
};

// Consecutive ticks with a collision beyond the contact tolerance (at the row or on the way
// to it from the row before).
struct CollisionSpan {
  std::uint64_t first_tick = 0, last_tick = 0;
  double deepest_mm = 0.0;
  std::vector<std::string> bodies;  // the deepest pair
};

struct PathFindings {
  std::uint64_t rows = 0;
  std::uint64_t intervals = 0;          // between consecutive rows, jumps left out
  std::uint64_t intervals_cleared = 0;  // shown free by the clearance at both ends alone
  std::uint64_t sub_steps = 0;          // states between rows at the step, where needed
  std::uint64_t sub_steps_checked = 0;  // of those, the ones FCL was asked about
  bool rows_only = false;               // the jumps could not be located: rows judged only
  std::string note;                     // why, or what else limits the finding
  std::vector<std::uint64_t> jumps;     // ticks reached by a move or reset, not continuously
  bool collision_free = true;           // no collision beyond the contact tolerance
  std::uint64_t colliding_ticks = 0;
  std::optional<std::uint64_t> first_tick, last_tick;
  double deepest_mm = 0.0;
  std::vector<std::string> bodies;      // the deepest pair
  std::uint64_t contact_ticks = 0;      // ticks with only a contact within the tolerance
  std::vector<CollisionSpan> spans;     // up to 50
  std::optional<double> min_clearance;  // metres, at the rows (0 when colliding)
  std::uint64_t min_clearance_tick = 0;
  std::vector<std::string> min_clearance_bodies;
  double clearance_lower_bound = 0.0;  // what the motion between rows allows at the least
};

struct ViewFindings {
  std::string actor, eye, target;
  std::vector<double> eye_position, target_position;
  std::vector<std::string> excluded;  // bodies that do not block: the eye's, the target's
  int rays = 0, blocked_rays = 0, marginal_rays = 0;
  bool segment_free = true, segment_marginal = false;
  std::vector<std::string> segment_blocked_by;  // "body 26.0 mm before the target"
  bool cone_free = true, cone_marginal = false;
  std::vector<std::string> blocked_by;         // a ray blocked for certain
  std::map<std::string, int> rays_blocked_by;  // how many rays each of them blocks
  std::vector<std::string> maybe_blocked_by;   // within the margin, or between the rays
  double gaze_angle_deg = 0.0;
  bool in_view = false;
  double eye_distance = 0.0;  // metres, across the floor
  std::optional<bool> within_reach;
  bool collision_free = true;  // the actor at the final row
  bool collision_contact = false;
  std::optional<bool> reached;
  std::optional<double> reach_position_error, reach_orientation_error_deg;
};

struct Verification {
  bool verified = true;
  std::vector<Check> checks;
  PathFindings path;
  std::optional<ViewFindings> view;
  std::optional<double> goal_distance;
  double seconds = 0.0;
  double step = 0.0;
  double contact_tolerance = 0.0;
};

// The scenario of a results folder: `scenario_file` when given, else the one its session
// journal (dir/journal.db) keeps. InputError naming the file when neither can be read.
Scenario scenario_for(const std::filesystem::path& dir,
                      const std::filesystem::path& scenario_file = {});

// Re-checks the session in `dir` (summary.yaml, trajectory.csv, journal.db for jumps) against
// `scenario`. InputError for files that are missing, malformed or do not fit the scenario.
Verification verify(const std::filesystem::path& dir, const Scenario& scenario,
                    const Options& options = {});

Json to_json(const Verification& v);
// dir/verification.json. std::runtime_error naming the file when it cannot be written.
void write_verification(const std::filesystem::path& dir, const Verification& v);
// Adds the verification to dir/report.html (a section after the title, red when it does not
// hold) and dir/report.json ("verification"), where they exist.
void annotate_report(const std::filesystem::path& dir, const Verification& v);

// The exit code of a session whose verdict the re-check contradicts (dmu-blackboard).
inline constexpr int kDisagreementExitCode = 7;

// What a session runs at its end (dmu-blackboard): verify(), verification.json, the report
// annotated, one line on `out` ("verified: ..." or the disagreements). Returns session_code
// when the verdict holds, kDisagreementExitCode when it does not, and 1 (the message on `err`)
// when the re-check could not run.
int verify_session(const std::filesystem::path& dir, const Scenario& scenario, int session_code,
                   std::ostream& out, std::ostream& err, const Options& options = {});

// "verified: the verdict holds (re-checked N ticks, M sub-steps, in X s)", or the
// disagreements, one per line.
std::string summary_text(const Verification& v);

}  // namespace dmu::verify
