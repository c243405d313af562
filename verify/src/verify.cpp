#include "dmu/verify/verify.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "dmu/common/html_text.hpp"
#include "dmu/common/json_text.hpp"
#include "dmu/common/number_text.hpp"
#include "dmu/session/journal.hpp"
#include "path.hpp"
#include "scene.hpp"
#include "view.hpp"

namespace dmu::verify {

// One JSON library and one way of writing it for the whole project.
static_assert(std::is_same_v<Json, common::Json>);

namespace fs = std::filesystem;

Scenario scenario_for(const fs::path& dir, const fs::path& scenario_file) {
  if (!scenario_file.empty()) {
    try {
      return load_scenario(scenario_file);
    } catch (const std::exception& e) {
      throw InputError(scenario_file.string() + ": " + e.what());
    }
  }
  const fs::path journal = dir / "journal.db";
  if (!fs::exists(journal))
    throw InputError(journal.string() +
                     ": no session journal (did the session run with --no-journal?): give the "
                     "scenario with --scenario FILE");
  try {
    const JournalReader reader(journal);
    const JournalSession& js = reader.session();
    constexpr std::string_view kBuiltin = "<built-in ";
    if (js.scenario_source.starts_with(kBuiltin) && js.scenario_source.ends_with(">"))
      return builtin_scenario(
          std::string_view(js.scenario_source)
              .substr(kBuiltin.size(), js.scenario_source.size() - kBuiltin.size() - 1));
    return parse_scenario(js.scenario_text, js.scenario_source, js.scenario_base_dir);
  } catch (const std::exception& e) {
    throw InputError(journal.string() + ": cannot rebuild the session's scenario from it (" +
                     e.what() + "): give it with --scenario FILE");
  }
}

namespace {

// A finding that may sit within the tolerance of the line between yes and no.
enum class Tri { No, Yes, Either };

Tri tri(bool value, bool marginal = false) {
  return marginal ? Tri::Either : value ? Tri::Yes : Tri::No;
}

Tri both(std::initializer_list<Tri> all) {
  Tri out = Tri::Yes;
  for (Tri t : all) {
    if (t == Tri::No) return Tri::No;
    if (t == Tri::Either) out = Tri::Either;
  }
  return out;
}

Json to_json(Tri t) {
  if (t == Tri::Either) return "either (within the tolerance)";
  return t == Tri::Yes;
}

bool agrees(bool claimed, Tri found) {
  return found == Tri::Either || (found == Tri::Yes) == claimed;
}

using common::fixed;

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// Two names claimed for a pair of bodies, in either order.
bool names_the_pair(const std::vector<std::string>& names, const std::string& x,
                    const std::string& y) {
  return (names[0] == x && names[1] == y) || (names[0] == y && names[1] == x);
}

struct Claims {
  YAML::Node root;
  fs::path file;
  template <typename T>
  std::optional<T> get(const YAML::Node& n, const std::string& key) const {
    const YAML::Node v = n[key];
    if (!v || v.IsNull()) return std::nullopt;
    try {
      return v.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(file.string() + ": '" + key + "' is not what it should be (line " +
                       std::to_string(v.Mark().line + 1) + ")");
    }
  }
  template <typename T>
  std::optional<T> get(const std::string& key) const {
    return get<T>(root, key);
  }
};

Claims read_claims(const fs::path& file) {
  Claims c;
  c.file = file;
  if (!fs::exists(file))
    throw InputError(file.string() +
                     ": missing (a finished session writes it; is this a results folder?)");
  try {
    c.root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw InputError(file.string() + ": not YAML: " + e.what());
  }
  if (!c.root.IsMap()) throw InputError(file.string() + ": not a mapping of keys to values");
  return c;
}

// Jumps (dmu-ctl move/reset) by the journal's move and reset counters, tick by tick.
struct Jumps {
  std::set<std::uint64_t> ticks;
  std::optional<std::uint64_t> last_reset;
  bool located = true;
  std::string note;
};

Jumps find_jumps(const fs::path& dir, const Claims& claims, const Trajectory& traj) {
  Jumps j;
  const auto moves = claims.get<std::uint64_t>("moves_by_control").value_or(0);
  const auto resets = claims.get<std::uint64_t>("resets").value_or(0);
  if (moves == 0 && resets == 0) return j;
  const fs::path file = dir / "journal.db";
  try {
    if (!fs::exists(file)) throw JournalError("no journal");
    const JournalReader reader(file);
    std::optional<JournalTick> before;
    std::uint64_t seen = 0;  // moves the journal shows: before the first row, and between rows
    for (std::uint64_t tick : traj.ticks) {
      auto st = reader.state_at(tick);
      if (!st) throw JournalError("tick " + std::to_string(tick) + " is not in it");
      if (!before) {
        seen = st->moves;
      } else {
        if (st->moves > before->moves) j.ticks.insert(tick);
        if (st->resets > before->resets) j.last_reset = tick;
        seen += st->moves - std::min(st->moves, before->moves);
      }
      before = std::move(st);
    }
    if (seen != moves)
      throw JournalError("its move counters show " + std::to_string(seen) + " moves, not the " +
                         std::to_string(moves) + " of the summary");
  } catch (const std::exception& e) {
    j.ticks.clear();
    j.located = false;
    j.note = "the path was moved by a control " + std::to_string(moves) +
             " times and the journal does not say where (" + e.what() +
             "): judged at the rows only";
  }
  return j;
}

class Comparer {
 public:
  Comparer(const Scene& scene, const Claims& claims, const PathRun& path, const Options& opt,
           Verification& v)
      : scene_(scene), claims_(claims), path_(path), opt_(opt), v_(v) {}

  void add(std::string name, Json claimed, Json found, bool agree, std::string detail) {
    v_.checks.push_back(
        Check{std::move(name), std::move(claimed), std::move(found), agree, std::move(detail)});
  }

  Tri path_tri() const {
    const auto& f = path_.findings;
    if (!f.collision_free) return Tri::No;
    return f.contact_ticks > 0 ? Tri::Either : Tri::Yes;
  }

  std::string path_text() const {
    const auto& f = path_.findings;
    std::string s;
    if (!f.collision_free)
      s = "collided on the way: " + std::to_string(f.colliding_ticks) + " ticks from tick " +
          std::to_string(*f.first_tick) + " to " + std::to_string(*f.last_tick) + ", deepest " +
          fixed(f.deepest_mm, 1) + " mm, " + join(f.bodies, " x ");
    else if (f.contact_ticks > 0)
      s = "collision-free but for contacts within " + fixed(opt_.contact_tolerance * 1000, 1) +
          " mm at " + std::to_string(f.contact_ticks) + " ticks";
    else
      s = "collision-free at every tick and sub-step";
    if (f.rows_only) s += " (rows only: " + f.note + ")";
    return s;
  }

  // A count of colliding ticks claimed against what was found: at least the ticks whose rows
  // collide for certain, at most every tick with anything; none only if nothing for certain.
  void count_check(const std::string& name, std::uint64_t claimed, const PathRun::Ticks& t,
                   const std::string& what) {
    const bool agree =
        claimed == 0 ? t.definite.empty() : claimed >= t.rows.size() && claimed <= t.any.size();
    add(name, claimed, t.definite.size(), agree,
        what + ": " + std::to_string(t.definite.size()) + " ticks collide beyond " +
            fixed(opt_.contact_tolerance * 1000, 1) + " mm (" + std::to_string(t.rows.size()) +
            " at the rows themselves), " + std::to_string(t.any.size()) +
            " with a collision or contact");
  }

  void path_checks() {
    const YAML::Node p = claims_.root["path"];
    const PathRun::Ticks all = path_.ticks(scene_);
    const auto& f = path_.findings;
    // Today's claim: the goal actor collided at no tick (goal.collision_free_path).
    if (const auto n = claims_.get<std::uint64_t>("path_collision_ticks")) {
      const Goal* goal = scene_.scenario().goal ? &*scene_.scenario().goal : nullptr;
      const int actor =
          goal ? static_cast<int>(*scene_.scenario().model.actor_index(goal->actor)) : -1;
      const PathRun::Ticks t = path_.ticks(scene_, actor, last_reset_.value_or(0));
      count_check("path_collision_ticks", *n, t,
                  "the goal actor" + std::string(last_reset_ ? " since the last reset" : ""));
    }
    if (!p || !p.IsMap()) return;
    if (const auto free = claims_.get<bool>(p, "collision_free")) {
      std::string detail = path_text();
      if (const auto d = claims_.get<double>(p, "deepest_mm"))
        detail += "; deepest claimed " + fixed(*d, 1) + " mm (not compared: measured otherwise)";
      add("path.collision_free", *free, to_json(path_tri()), agrees(*free, path_tri()), detail);
    }
    if (const auto n = claims_.get<std::uint64_t>(p, "colliding_ticks"))
      count_check("path.colliding_ticks", *n, all, "every actor");
    if (const auto a = claims_.get<std::uint64_t>(p, "first_tick")) {
      const bool any = !all.any.empty();
      const std::uint64_t lo = any ? *all.any.begin() : 0;
      const std::uint64_t hi =
          all.definite.empty() ? (any ? *all.any.rbegin() : 0) : *all.definite.begin();
      add("path.first_tick", *a, all.definite.empty() ? Json() : Json(*all.definite.begin()),
          any && *a + 1 >= lo && *a <= hi + 1,
          any ? "between tick " + std::to_string(lo) + " (first contact) and " +
                    std::to_string(hi) + ", one tick either way"
              : "no collision or contact found");
    }
    if (const auto b = claims_.get<std::uint64_t>(p, "last_tick")) {
      const bool any = !all.any.empty();
      const std::uint64_t hi = any ? *all.any.rbegin() : 0;
      const std::uint64_t lo =
          all.definite.empty() ? (any ? *all.any.begin() : 0) : *all.definite.rbegin();
      add("path.last_tick", *b, all.definite.empty() ? Json() : Json(*all.definite.rbegin()),
          any && *b + 1 >= lo && *b <= hi + 1,
          any ? "between tick " + std::to_string(lo) + " and " + std::to_string(hi) +
                    " (last contact), one tick either way"
              : "no collision or contact found");
    }
    if (const auto bodies = claims_.get<std::vector<std::string>>(p, "bodies");
        bodies && bodies->size() == 2) {
      std::set<std::string> found;
      bool agree = false;
      for (const auto& e : path_.events) {
        const auto& pr = scene_.pairs()[e.pair];
        const std::string& x = scene_.bodies()[pr.a].name;
        const std::string& y = scene_.bodies()[pr.b].name;
        found.insert(x + " x " + y);
        agree = agree || names_the_pair(*bodies, x, y);
      }
      add("path.bodies", *bodies, f.bodies, agree,
          found.empty() ? "no collision or contact found"
                        : "pairs found: " + join({found.begin(), found.end()}));
    }
    if (const auto m = claims_.get<double>(p, "min_clearance")) {
      const double tol = opt_.contact_tolerance;
      const double rows = f.min_clearance.value_or(0.0);
      const double lower = f.clearance_lower_bound;
      const double digits = 1e-5 * std::abs(*m);  // the summary's 6 significant digits
      const bool agree = (*m <= tol && (path_tri() != Tri::Yes || rows <= tol)) ||
                         (*m >= lower - tol - digits && *m <= rows + tol + digits);
      add("path.min_clearance", *m, f.min_clearance ? Json(rows) : Json(), agree,
          "measured " + fixed(rows * 1000, 2) + " mm at tick " +
              std::to_string(f.min_clearance_tick) + " (" + join(f.min_clearance_bodies, " x ") +
              "); between the rows it cannot be under " + fixed(lower * 1000, 2) + " mm; +-" +
              fixed(tol * 1000, 1) + " mm");
      if (const auto names = claims_.get<std::vector<std::string>>(p, "min_clearance_bodies");
          names && names->size() == 2) {
        std::optional<double> pair_min;
        for (std::size_t k = 0; k < scene_.pairs().size(); ++k) {
          const auto& pr = scene_.pairs()[k];
          const std::string& x = scene_.bodies()[pr.a].name;
          const std::string& y = scene_.bodies()[pr.b].name;
          if (names_the_pair(*names, x, y))
            pair_min = path_.pair_min[k].value_or(std::numeric_limits<double>::infinity());
        }
        const double slack = tol + std::max(0.0, rows - lower);
        // A pair never measured exactly was pruned by one at least as near (a tie, such as
        // two shanks equally far from the floor): the minimum itself is checked above.
        const bool pruned = pair_min && std::isinf(*pair_min);
        add("path.min_clearance_bodies", *names, f.min_clearance_bodies,
            pair_min && (*pair_min <= *m + slack || (pruned && agree)),
            !pair_min ? "no such pair of bodies is checked"
            : pruned  ? "that pair was not measured exactly (another pair at least as near was); "
                        "the minimum agrees"
                      : "that pair comes within " + fixed(*pair_min * 1000, 2) +
                           " mm of each other at the least (claimed minimum " +
                           fixed(*m * 1000, 2) + " mm)");
      }
    }
  }

  void view_checks(const ViewFindings& w, const VisibilityTask& task) {
    const Tri segment = w.segment_free ? tri(true, w.segment_marginal) : Tri::No;
    const Tri cone =
        w.cone_free ? tri(true, w.cone_marginal || !w.maybe_blocked_by.empty()) : Tri::No;
    const double gaze = w.gaze_angle_deg * std::numbers::pi / 180.0;
    const Tri in_view = tri(w.in_view, std::abs(gaze - task.field_of_view) <= opt_.angle_tolerance);
    const Tri reach = !task.max_distance
                          ? Tri::Yes
                          : tri(*w.within_reach, std::abs(w.eye_distance - *task.max_distance) <=
                                                     opt_.contact_tolerance);
    const Tri collision = w.collision_free ? tri(true, w.collision_contact) : Tri::No;
    visible_ = both({segment, cone, in_view, reach, collision});
    success_ = visible_;
    std::string blockers = w.blocked_by.empty() ? "nothing" : join(w.blocked_by);
    if (!w.maybe_blocked_by.empty()) blockers += "; within the margin: " + join(w.maybe_blocked_by);
    std::string per_body;
    for (const auto& [name, n] : w.rays_blocked_by)
      per_body += (per_body.empty() ? "" : ", ") + name + " " + std::to_string(n);
    const std::string rays = std::to_string(w.blocked_rays) + " of " + std::to_string(w.rays) +
                             " rays blocked (" + std::to_string(w.marginal_rays) +
                             " within the margin)" +
                             (per_body.empty() ? std::string() : " - by " + per_body);
    if (const auto c = claims_.get<bool>("segment_free"))
      add("segment_free", *c, to_json(segment), agrees(*c, segment),
          "the eye -> target segment, to " + fixed(opt_.target_gap * 1000, 1) +
              " mm before the target: " +
              (w.segment_blocked_by.empty() ? std::string("nothing in the way")
                                            : "blocked by " + join(w.segment_blocked_by)));
    if (const auto c = claims_.get<bool>("cone_free"))
      add("cone_free", *c, to_json(cone), agrees(*c, cone),
          "the cone of " + fixed(task.cone_min * 1000, 1) + " mm around the target: " + rays +
              "; within the margin or between the rays: " +
              (w.maybe_blocked_by.empty() ? std::string("none") : join(w.maybe_blocked_by)));
    if (const auto c = claims_.get<bool>("in_view"))
      add("in_view", *c, to_json(in_view), agrees(*c, in_view),
          "gaze " + fixed(w.gaze_angle_deg, 2) + " deg off the eye's y axis (field of view " +
              fixed(task.field_of_view * 180 / std::numbers::pi, 2) + " deg, +-" +
              fixed(opt_.angle_tolerance * 180 / std::numbers::pi, 2) + ")");
    if (const auto c = claims_.get<bool>("within_reach"))
      add("within_reach", *c, to_json(reach), agrees(*c, reach),
          "eye " + fixed(w.eye_distance, 4) + " m from the target across the floor" +
              (task.max_distance ? " (working distance " + fixed(*task.max_distance, 4) + " m)"
                                 : std::string(" (no working distance)")));
    if (task.reach && w.reached) {
      const ReachTask& r = *task.reach;
      const Tri reached = tri(
          *w.reached, std::abs(*w.reach_position_error - r.tolerance) <= opt_.contact_tolerance ||
                          std::abs(*w.reach_orientation_error_deg * std::numbers::pi / 180 -
                                   r.orientation_tolerance) <= opt_.angle_tolerance);
      success_ = both({visible_, reached});
      if (const auto c = claims_.get<bool>("reached"))
        add("reached", *c, to_json(reached), agrees(*c, reached),
            r.link + " " + fixed(*w.reach_position_error * 1000, 2) + " mm and " +
                fixed(*w.reach_orientation_error_deg, 2) + " deg from '" + r.target +
                "' (tolerance " + fixed(r.tolerance * 1000, 1) + " mm, " +
                fixed(r.orientation_tolerance * 180 / std::numbers::pi, 2) + " deg)");
    }
    if (const auto c = claims_.get<bool>("visible"))
      add("visible", *c, to_json(visible_), agrees(*c, visible_),
          "segment " + std::string(segment == Tri::No ? "blocked" : "free") + ", cone " +
              (cone == Tri::No ? "blocked" : "free") + ", " +
              (in_view == Tri::No ? "outside" : "in") + " the field of view, " +
              (reach == Tri::No ? "too far" : "within the working distance") + ", actor " +
              (collision == Tri::No ? "colliding" : "collision-free") + " at the end");
    if (const auto c = claims_.get<std::vector<std::string>>("blocked_by")) {
      const std::set<std::string> claimed(c->begin(), c->end());
      std::set<std::string> allowed(w.blocked_by.begin(), w.blocked_by.end());
      bool agree = std::includes(claimed.begin(), claimed.end(), allowed.begin(), allowed.end());
      allowed.insert(w.maybe_blocked_by.begin(), w.maybe_blocked_by.end());
      agree =
          agree && std::includes(allowed.begin(), allowed.end(), claimed.begin(), claimed.end());
      add("blocked_by", *c, w.blocked_by, agree,
          w.maybe_blocked_by.empty()
              ? "the bodies a sight line crosses for certain"
              : "within the margin or between the rays, either way: " + join(w.maybe_blocked_by));
    }
  }

  void goal_checks(const Goal& goal, const Configuration& q) {
    const SceneModel& model = scene_.scenario().model;
    const auto ai = model.actor_index(goal.actor);
    const auto ti = model.target_index(goal.target);
    if (!ai || !ti)
      throw InputError("the scenario's goal names an actor or target it does not have");
    const Actor& actor = model.actors[*ai];
    const Target& t = model.targets[*ti];
    // Its x, y, z DOFs (those it has) to the target.
    const double want[3] = {t.x, t.y, t.z};
    const char* names[3] = {"x", "y", "z"};
    double sum = 0.0;
    for (int k = 0; k < 3; ++k)
      for (std::size_t d = 0; d < actor.dofs.size(); ++d)
        if (actor.dofs[d].name == names[k]) sum += std::pow(q[*ai][d] - want[k], 2);
    const double distance = std::sqrt(sum);
    v_.goal_distance = distance;
    if (const auto c = claims_.get<double>("goal_distance"))
      add("goal_distance", *c, distance, std::abs(*c - distance) <= 1e-6 + 1e-5 * distance,
          "the goal actor's x, y, z DOFs to '" + goal.target +
              "' at the final row, +-1e-6 m and the summary's 6 digits");
    const Tri near = tri(distance <= goal.tolerance, std::abs(distance - goal.tolerance) <= 1e-9);
    const Tri free = end_collision(static_cast<int>(*ai));
    bool has_geometry = false;
    for (const auto& b : scene_.bodies())
      has_geometry = has_geometry || b.actor == static_cast<int>(*ai);
    success_ = has_geometry ? both({near, free}) : near;
  }

  // The actor at the final row: collision-free, colliding, or touching within the tolerance.
  Tri end_collision(int actor) const {
    Tri out = Tri::Yes;
    for (const auto& e : path_.events) {
      if (e.tick != final_tick_ || e.t != 0.0) continue;
      const auto& p = scene_.pairs()[e.pair];
      if (scene_.bodies()[p.a].actor != actor && scene_.bodies()[p.b].actor != actor) continue;
      if (e.definite) return Tri::No;
      out = Tri::Either;
    }
    return out;
  }

  void end_collision_check() {
    const auto pairs = claims_.get<std::uint64_t>("crossing_pairs");
    if (!pairs) return;
    // The actor whose collision the session reports: the goal's, else the first with a body.
    const Scenario& sc = scene_.scenario();
    int actor = -1;
    for (std::size_t a = 0; a < sc.model.actors.size() && actor < 0; ++a) {
      if (sc.goal && sc.model.actors[a].name != sc.goal->actor) continue;
      for (const auto& b : scene_.bodies())
        if (b.actor == static_cast<int>(a)) actor = static_cast<int>(a);
    }
    if (actor < 0) return;
    const Tri free = end_collision(actor);
    add("collision_at_end", *pairs == 0, to_json(free), agrees(*pairs == 0, free),
        "'" + sc.model.actors[static_cast<std::size_t>(actor)].name +
            "' against the scene at the final row (claimed " + std::to_string(*pairs) +
            " crossing triangle pairs)");
  }

  void result_checks() {
    const Scenario& sc = scene_.scenario();
    if (!sc.goal && !sc.visibility) return;
    const auto result = claims_.get<std::string>("result");
    const auto code = claims_.get<int>("exit_code");
    if (!result) return;
    const bool reached = *result == "target reached";
    const bool judged = reached || *result == "max ticks" || result->starts_with("local minimum");
    if (judged)
      add("result", *result, to_json(success_), agrees(reached, success_),
          "the task's criterion at the final row (tick " + std::to_string(final_tick_) + ")");
    if (reached && code && *code == 0) {
      // allow_path_collisions: the paper's own criterion, collisions on the way do not count.
      const Tri found = sc.allow_path_collisions ? success_ : both({success_, path_tri()});
      add("success", "exit code 0, target reached", to_json(found), agrees(true, found),
          sc.allow_path_collisions
              ? "allow_path_collisions: only the criterion at the end counts (" + path_text() + ")"
              : "a success needs the criterion at the end and a collision-free path: " +
                    path_text());
    }
  }

  std::uint64_t final_tick_ = 0;
  std::optional<std::uint64_t> last_reset_;

 private:
  const Scene& scene_;
  const Claims& claims_;
  const PathRun& path_;
  const Options& opt_;
  Verification& v_;
  Tri visible_ = Tri::Yes;
  Tri success_ = Tri::Yes;
};

}  // namespace

Verification verify(const fs::path& dir, const Scenario& scenario, const Options& options) {
  const auto started = std::chrono::steady_clock::now();
  const double step = options.step.value_or(std::max(0.001, 0.1 * scenario.delta_pos));
  if (!(step > 0.0) || !std::isfinite(step))
    throw InputError("the step must be a positive length in metres");
  const Claims claims = read_claims(dir / "summary.yaml");
  Trajectory traj = read_trajectory(dir / "trajectory.csv", scenario);
  std::string start_note;
  if (traj.rows.empty()) {
    // Ended before its first tick: where everything stands is the start, unless a control
    // moved it meanwhile (a held session), which the summary would count.
    if (claims.get<std::uint64_t>("moves_by_control").value_or(0) > 0) {
      Verification v;
      v.step = options.step.value_or(0.001);
      v.contact_tolerance = options.contact_tolerance;
      v.path.rows_only = true;
      v.path.note =
          "no trajectory rows, and a control moved the actors before the first tick: "
          "nothing to re-check";
      v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      return v;
    }
    traj.ticks.push_back(0);
    traj.rows.push_back(scenario.start);
    start_note =
        "no trajectory rows (the session ended before its first tick): judged at the "
        "start configuration";
  }
  const Scene scene(scenario);
  const Jumps jumps = find_jumps(dir, claims, traj);

  PathOptions po;
  po.step = step;
  po.tolerance = options.contact_tolerance;
  po.jumps = jumps.ticks;
  po.rows_only = !jumps.located;
  po.progress = options.progress;
  po.started = started;
  const PathRun path = check_path(scene, traj, po);

  Verification v;
  v.step = step;
  v.contact_tolerance = options.contact_tolerance;
  v.path = path.findings;
  for (const std::string* note : {&jumps.note, static_cast<const std::string*>(&start_note)})
    if (!note->empty()) v.path.note = *note + (v.path.note.empty() ? "" : "; " + v.path.note);
  Comparer cmp(scene, claims, path, options, v);
  cmp.final_tick_ = traj.ticks.back();
  cmp.last_reset_ = jumps.last_reset;
  if (const auto ticks = claims.get<std::uint64_t>("ticks"))
    cmp.add("ticks", *ticks, traj.ticks.back(), *ticks == traj.ticks.back(),
            "the last row of trajectory.csv");
  if (scenario.visibility) {
    v.view =
        check_view(scene, traj.rows.back(), traj.ticks.back(), *scenario.visibility, path, options);
    cmp.view_checks(*v.view, *scenario.visibility);
  } else if (scenario.goal) {
    cmp.goal_checks(*scenario.goal, traj.rows.back());
  }
  cmp.end_collision_check();
  cmp.path_checks();
  cmp.result_checks();
  for (const auto& c : v.checks) v.verified = v.verified && c.agree;
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return v;
}

Json to_json(const Verification& v) {
  using json = Json;
  json checks = json::array();
  for (const auto& c : v.checks)
    checks.push_back({{"name", c.name},
                      {"claimed", c.claimed},
                      {"found", c.found},
                      {"agree", c.agree},
                      {"detail", c.detail}});
  const PathFindings& p = v.path;
  json path = {{"rows", p.rows},
               {"intervals", p.intervals},
               {"intervals_cleared_by_clearance", p.intervals_cleared},
               {"sub_steps", p.sub_steps},
               {"sub_steps_checked", p.sub_steps_checked},
               {"rows_only", p.rows_only},
               {"jumps", p.jumps},
               {"collision_free", p.collision_free},
               {"colliding_ticks", p.colliding_ticks},
               {"contact_ticks", p.contact_ticks},
               {"deepest_mm", p.deepest_mm},
               {"bodies", p.bodies},
               {"clearance_lower_bound", p.clearance_lower_bound}};
  if (p.first_tick) path["first_tick"] = *p.first_tick;
  if (p.last_tick) path["last_tick"] = *p.last_tick;
  if (p.min_clearance) {
    path["min_clearance"] = *p.min_clearance;
    path["min_clearance_tick"] = p.min_clearance_tick;
    path["min_clearance_bodies"] = p.min_clearance_bodies;
  }
  if (!p.note.empty()) path["note"] = p.note;
  json spans = json::array();
  for (const auto& s : p.spans)
    spans.push_back({{"first_tick", s.first_tick},
                     {"last_tick", s.last_tick},
                     {"deepest_mm", s.deepest_mm},
                     {"bodies", s.bodies}});
  path["spans"] = spans;
  json out = {{"verified", v.verified},
              {"checks", checks},
              {"path", path},
              {"seconds", v.seconds},
              {"step", v.step}};
  if (v.goal_distance) out["goal_distance"] = *v.goal_distance;
  if (v.view) {
    const ViewFindings& w = *v.view;
    json view = {{"actor", w.actor},
                 {"eye", w.eye},
                 {"target", w.target},
                 {"eye_position", w.eye_position},
                 {"target_position", w.target_position},
                 {"excluded", w.excluded},
                 {"rays", w.rays},
                 {"blocked_rays", w.blocked_rays},
                 {"marginal_rays", w.marginal_rays},
                 {"segment_free", w.segment_free},
                 {"segment_marginal", w.segment_marginal},
                 {"segment_blocked_by", w.segment_blocked_by},
                 {"cone_free", w.cone_free},
                 {"cone_marginal", w.cone_marginal},
                 {"blocked_by", w.blocked_by},
                 {"rays_blocked_by", w.rays_blocked_by},
                 {"maybe_blocked_by", w.maybe_blocked_by},
                 {"gaze_angle_deg", w.gaze_angle_deg},
                 {"in_view", w.in_view},
                 {"eye_distance", w.eye_distance},
                 {"collision_free", w.collision_free},
                 {"collision_contact", w.collision_contact}};
    if (w.within_reach) view["within_reach"] = *w.within_reach;
    if (w.reached) {
      view["reached"] = *w.reached;
      view["reach_position_error"] = *w.reach_position_error;
      view["reach_orientation_error_deg"] = *w.reach_orientation_error_deg;
    }
    out["view"] = view;
  }
  return out;
}

void write_verification(const fs::path& dir, const Verification& v) {
  const fs::path file = dir / "verification.json";
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << common::json_text(to_json(v));
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

std::string summary_text(const Verification& v) {
  std::ostringstream os;
  if (v.verified) {
    os << "verified: the verdict holds (re-checked " << v.path.rows << " ticks, "
       << v.path.sub_steps << " sub-steps, in " << fixed(v.seconds, 2) << " s)";
    if (v.path.rows_only) os << "; " << v.path.note;
    return os.str();
  }
  std::size_t n = 0;
  for (const auto& c : v.checks) n += !c.agree;
  os << "NOT verified: " << n << (n == 1 ? " disagreement" : " disagreements") << " (re-checked "
     << v.path.rows << " ticks, " << v.path.sub_steps << " sub-steps, in " << fixed(v.seconds, 2)
     << " s)";
  for (const auto& c : v.checks)
    if (!c.agree)
      os << "\n  " << c.name << ": claimed " << c.claimed.dump() << ", found " << c.found.dump()
         << " (" << c.detail << ")";
  return os.str();
}

namespace {

using common::html_escape;
// Names escaped one by one, joined by a separator that is HTML already (an entity).
std::string escaped_join(const std::vector<std::string>& names, const char* separator) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : separator) + html_escape(n);
  return out;
}

}  // namespace

void annotate_report(const fs::path& dir, const Verification& v) {
  constexpr std::string_view kBegin = "<!-- dmu-verify -->", kEnd = "<!-- /dmu-verify -->\n";
  const fs::path html_file = dir / "report.html";
  if (fs::exists(html_file)) {
    std::ifstream in(html_file, std::ios::binary);
    std::string page((std::istreambuf_iterator<char>(in)), {});
    in.close();
    std::string s(kBegin);
    s += "<section id=\"verification\"><h2>Independent re-check (dmu-verify)</h2>\n<p>";
    const PathFindings& p = v.path;
    const std::string figures = "re-checked " + std::to_string(p.rows) + " ticks and " +
                                std::to_string(p.sub_steps) + " sub-steps (step " +
                                fixed(v.step * 1000, 1) + " mm) in " + fixed(v.seconds, 2) + " s";
    if (v.verified) {
      s += "<span class=\"verdict ok\">verified</span> the verdict holds: " + figures + ".</p>\n";
    } else {
      s += "<span class=\"verdict bad\">NOT verified</span> <span style=\"color:#c62828\">the "
           "re-check disagrees with the verdict</span> (" +
           figures + "):</p>\n<ul style=\"color:#c62828\">\n";
      for (const auto& c : v.checks)
        if (!c.agree)
          s += "<li><b>" + html_escape(c.name) + "</b>: claimed " + html_escape(c.claimed.dump()) +
               ", found " + html_escape(c.found.dump()) + " &mdash; " + html_escape(c.detail) +
               "</li>\n";
      s += "</ul>\n";
    }
    s += "<p class=\"note\">Path: ";
    if (!p.collision_free)
      s += "collided on the way: " + std::to_string(p.colliding_ticks) + " ticks from tick " +
           std::to_string(*p.first_tick) + " to " + std::to_string(*p.last_tick) + ", deepest " +
           fixed(p.deepest_mm, 1) + " mm, " + escaped_join(p.bodies, " &times; ");
    else if (p.contact_ticks > 0)
      s += "collision-free, with contacts within " + fixed(v.contact_tolerance * 1000, 2) +
           " mm at " + std::to_string(p.contact_ticks) + " ticks";
    else
      s += "collision-free at every tick and sub-step";
    if (p.min_clearance)
      s += "; minimum clearance " + fixed(*p.min_clearance * 1000, 2) + " mm at tick " +
           std::to_string(p.min_clearance_tick) + " (" +
           escaped_join(p.min_clearance_bodies, " / ") + ")";
    if (!p.note.empty()) s += "; " + html_escape(p.note);
    s += ". Details: verification.json.</p></section>\n";
    s += kEnd;
    if (const auto b = page.find(kBegin); b != std::string::npos) {
      const auto e = page.find(kEnd, b);
      page.replace(b, e == std::string::npos ? std::string::npos : e + kEnd.size() - b, s);
    } else if (const auto h = page.find("</h1>\n"); h != std::string::npos) {
      page.insert(h + 6, s);
    } else if (const auto body = page.find("</body>"); body != std::string::npos) {
      page.insert(body, s);
    } else {
      page += s;
    }
    std::ofstream out(html_file, std::ios::binary | std::ios::trunc);
    out << page;
    if (!out) throw std::runtime_error("cannot write " + html_file.string());
  }
  const fs::path json_file = dir / "report.json";
  if (fs::exists(json_file)) {
    std::ifstream in(json_file, std::ios::binary);
    Json j;
    try {
      j = Json::parse(in);
    } catch (const Json::exception& e) {
      throw std::runtime_error(json_file.string() + ": not JSON: " + e.what());
    }
    in.close();
    Json disagreements = Json::array();
    for (const auto& c : v.checks)
      if (!c.agree)
        disagreements.push_back(
            {{"name", c.name}, {"claimed", c.claimed}, {"found", c.found}, {"detail", c.detail}});
    j["verification"] = {{"verified", v.verified},
                         {"disagreements", disagreements},
                         {"path_collision_free", v.path.collision_free},
                         {"rows", v.path.rows},
                         {"sub_steps", v.path.sub_steps},
                         {"seconds", v.seconds},
                         {"file", "verification.json"}};
    if (v.path.min_clearance) j["verification"]["min_clearance"] = *v.path.min_clearance;
    std::ofstream out(json_file, std::ios::binary | std::ios::trunc);
    out << common::json_text(j);
    if (!out) throw std::runtime_error("cannot write " + json_file.string());
  }
}

int verify_session(const fs::path& dir, const Scenario& scenario, int session_code,
                   std::ostream& out, std::ostream& err, const Options& options) {
  try {
    const Verification v = verify(dir, scenario, options);
    write_verification(dir, v);
    annotate_report(dir, v);
    out << summary_text(v) << "\n";
    return v.verified ? session_code : kDisagreementExitCode;
  } catch (const std::exception& e) {
    err << "verify: could not re-check the session in " << dir.string() << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace dmu::verify
