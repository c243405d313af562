#include "path.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>

namespace dmu::verify {

Trajectory read_trajectory(const std::filesystem::path& file, const Scenario& scenario) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw InputError(file.string() +
                     ": cannot read the trajectory (every results folder has one; is this a "
                     "results folder?)");
  std::string expected = "tick";
  std::size_t width = 0;
  for (const auto& actor : scenario.model.actors)
    for (const auto& dof : actor.dofs) {
      expected += "," + actor.name + "." + dof.name;
      ++width;
    }
  expected += ",contributors";
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != expected)
    throw InputError(file.string() + ": its columns do not fit scenario '" + scenario.name +
                     "' (expected '" + expected.substr(0, 200) +
                     (expected.size() > 200 ? "..." : "") +
                     "'): give the scenario the session ran (--scenario FILE)");
  Trajectory t;
  std::size_t number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const std::string where = file.string() + ": line " + std::to_string(number);
    const char* p = line.data();
    const char* end = line.data() + line.size();
    std::uint64_t tick = 0;
    auto r = std::from_chars(p, end, tick);
    if (r.ec != std::errc() || r.ptr == end || *r.ptr != ',')
      throw InputError(where + ": the tick is not a whole number");
    p = r.ptr + 1;
    Configuration q;
    for (const auto& actor : scenario.model.actors) {
      std::vector<double> values(actor.dofs.size());
      for (auto& v : values) {
        const auto rv = std::from_chars(p, end, v);
        if (rv.ec != std::errc() || rv.ptr == end || *rv.ptr != ',' || !std::isfinite(v))
          throw InputError(where + ": a DOF value is not a finite number (" +
                           std::to_string(width) + " are expected after the tick)");
        p = rv.ptr + 1;
      }
      q.push_back(std::move(values));
    }
    if (!t.ticks.empty() && tick <= t.ticks.back())
      throw InputError(where + ": tick " + std::to_string(tick) + " does not follow tick " +
                       std::to_string(t.ticks.back()));
    t.ticks.push_back(tick);
    t.rows.push_back(std::move(q));
  }
  return t;
}

PathRun::Ticks PathRun::ticks(const Scene& scene, int actor, std::uint64_t from) const {
  Ticks out;
  for (const auto& e : events) {
    if (e.tick < from) continue;
    const BodyPair& p = scene.pairs()[e.pair];
    if (actor >= 0 && scene.bodies()[p.a].actor != actor && scene.bodies()[p.b].actor != actor)
      continue;
    out.any.insert(e.tick);
    if (!e.definite) continue;
    out.definite.insert(e.tick);
    if (e.t == 0.0) out.rows.insert(e.tick);
  }
  return out;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Where on the way from a row to the next a collision found at the first row lies.
constexpr double kJustAfter = 1e-12;

struct RowState {
  std::vector<Eigen::Isometry3d> poses;
  std::vector<Eigen::AlignedBox3d> boxes;
  std::vector<double> lb, exact;  // per pair; exact < 0: not measured
  std::vector<char> crossing;
  std::vector<double> depth;  // of a crossing, else 0
};

class PathChecker {
 public:
  PathChecker(const Scene& scene, const Trajectory& trajectory, const PathOptions& options)
      : scene_(scene),
        bodies_(scene.bodies()),
        pairs_(scene.pairs()),
        traj_(trajectory),
        opt_(options) {
    run_.pair_min.resize(pairs_.size());
  }

  PathRun run() {
    PathFindings& f = run_.findings;
    f.rows = traj_.rows.size();
    f.rows_only = opt_.rows_only;
    f.jumps.assign(opt_.jumps.begin(), opt_.jumps.end());
    auto last_progress = opt_.started;
    for (std::size_t k = 0; k < traj_.rows.size(); ++k) {
      check_row(k);
      if (k > 0 && !opt_.rows_only && !opt_.jumps.count(traj_.ticks[k])) check_interval(k);
      std::swap(prev_, cur_);
      const auto now = std::chrono::steady_clock::now();
      if (opt_.progress && now - opt_.started > std::chrono::seconds(1) &&
          now - last_progress >= std::chrono::seconds(1)) {
        last_progress = now;
        *opt_.progress << "dmu-verify: path: row " << k + 1 << " of " << traj_.rows.size() << ", "
                       << f.sub_steps << " sub-steps so far" << std::endl;
      }
    }
    summarise();
    return std::move(run_);
  }

 private:
  double exact_at(RowState& s, std::size_t p) {
    if (s.crossing[p]) return 0.0;
    if (s.exact[p] < 0) {
      const BodyPair& bp = pairs_[p];
      s.exact[p] = bodies_distance(bodies_[bp.a], s.poses[bp.a], bodies_[bp.b], s.poses[bp.b]);
      note_distance(p, s.exact[p]);
    }
    return s.exact[p];
  }

  void note_distance(std::size_t p, double d) {
    auto& m = run_.pair_min[p];
    if (!m || d < *m) m = d;
  }

  void event(std::uint64_t tick, double t, std::size_t p, double depth, bool crossing) {
    run_.events.push_back(PathEvent{tick, t, p, depth, crossing && depth > opt_.tolerance});
  }

  void check_row(std::size_t k) {
    RowState& s = cur_;
    const std::uint64_t tick = traj_.ticks[k];
    scene_.pose(traj_.rows[k], s.poses);
    s.boxes.resize(bodies_.size());
    for (std::size_t b = 0; b < bodies_.size(); ++b)
      if (bodies_[b].actor >= 0 || k == 0)
        s.boxes[b] = world_box(bodies_[b], s.poses[b]);
      else
        s.boxes[b] = prev_.boxes[b];  // static: where it always is
    const std::size_t n = pairs_.size();
    s.lb.assign(n, 0.0);
    s.exact.assign(n, -1.0);
    s.crossing.assign(n, 0);
    s.depth.assign(n, 0.0);
    for (std::size_t p = 0; p < n; ++p) {
      const BodyPair& bp = pairs_[p];
      s.lb[p] = box_distance(s.boxes[bp.a], s.boxes[bp.b]);
      if (s.lb[p] > 0.0) continue;
      const SceneBody& a = bodies_[bp.a];
      const SceneBody& b = bodies_[bp.b];
      if (bodies_collide(a, s.poses[bp.a], b, s.poses[bp.b])) {
        s.crossing[p] = 1;
        note_distance(p, 0.0);
        s.depth[p] = crossing_depth(a, s.poses[bp.a], b, s.poses[bp.b]);
        event(tick, 0.0, p, s.depth[p], true);
        continue;
      }
      const double d = exact_at(s, p);
      if (contained(a, s.poses[bp.a], b, s.poses[bp.b])) {
        // Wholly inside: at least as deep as the gap between the surfaces.
        s.crossing[p] = 1;
        s.depth[p] = std::max(d, 2.0 * opt_.tolerance);
        event(tick, 0.0, p, s.depth[p], true);
      }
    }
    // The clearance at this row: exact distances only where the boxes leave room for a new
    // minimum, or for a contact.
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), std::size_t{0});
    std::sort(order_.begin(), order_.end(),
              [&](std::size_t x, std::size_t y) { return s.lb[x] < s.lb[y]; });
    for (std::size_t p : order_) {
      if (s.lb[p] >= best_ && s.lb[p] > opt_.tolerance) break;
      const double d = exact_at(s, p);
      const BodyPair& bp = pairs_[p];
      const bool standing = bodies_[bp.a].support && bodies_[bp.b].actor < 0;
      if (d < best_ && !standing) {
        best_ = d;
        best_tick_ = tick;
        best_pair_ = p;
      }
      if (!s.crossing[p] && d <= opt_.tolerance) event(tick, 0.0, p, 0.0, false);
    }
  }

  void check_interval(std::size_t k) {
    PathFindings& f = run_.findings;
    ++f.intervals;
    const Configuration& q0 = traj_.rows[k - 1];
    const Configuration& q1 = traj_.rows[k];
    const std::uint64_t tick = traj_.ticks[k];
    motion_.assign(bodies_.size(), 0.0);
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      const SceneBody& body = bodies_[b];
      if (body.actor < 0) continue;
      const auto a = static_cast<std::size_t>(body.actor);
      motion_[b] = scene_.frames()[a].motion_bound(body.frame, body.radius, q0[a], q1[a],
                                                   prev_.poses[b], cur_.poses[b]);
    }
    struct Open {
      std::size_t pair;
      double motion, d0, d1;
      double last;  // the lower bound of the distance at the last state looked at
    };
    std::vector<Open> open;
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const BodyPair& bp = pairs_[p];
      const double m = motion_[bp.a] + motion_[bp.b];
      if (!(m > 0.0)) continue;  // nothing of the pair moves: the rows say it all
      // A collision at either row decides the tick already: at its row, or (leaving it) just
      // after the row before. The sub-steps could only find it again.
      if (cur_.depth[p] > opt_.tolerance) continue;
      if (prev_.depth[p] > opt_.tolerance) {
        event(tick, kJustAfter, p, prev_.depth[p], true);
        continue;
      }
      // Lower bounds of the distance at both rows: the boxes', or the measured one less the
      // slack it may be above the truth.
      auto bound = [&](RowState& s) {
        return s.crossing[p]     ? 0.0
               : s.exact[p] >= 0 ? std::max(0.0, s.exact[p] - kDistanceSlack)
                                 : s.lb[p];
      };
      double d0 = bound(prev_), d1 = bound(cur_);
      if (d0 + d1 <= m) {
        exact_at(prev_, p);
        exact_at(cur_, p);
        d0 = bound(prev_);
        d1 = bound(cur_);
      }
      if (d0 + d1 > m) {
        lower_ = std::min(lower_, 0.5 * (d0 + d1 - m));
        continue;
      }
      open.push_back(Open{p, m, d0, d1, d0});
    }
    if (open.empty()) {
      ++f.intervals_cleared;
      return;
    }
    double largest = 0.0;
    for (const auto& o : open) largest = std::max(largest, o.motion);
    const auto steps = static_cast<std::uint64_t>(std::ceil(largest / opt_.step));
    if (steps < 2) {
      // The step is no finer than the rows: the clearance at the rows bounds the way between.
      for (const auto& o : open)
        lower_ = std::min(lower_, std::max(0.0, 0.5 * (o.d0 + o.d1 - o.motion)));
      return;
    }
    f.sub_steps += steps - 1;
    const std::size_t actors = scene_.frames().size();
    for (std::uint64_t i = 1; i < steps; ++i) {
      const double t = static_cast<double>(i) / static_cast<double>(steps);
      posed_.assign(actors, 0);
      bool asked = false;
      for (auto& o : open) {
        // Ruled out by a row's clearance: the pair cannot have closed the gap by now.
        const double bound = std::max(o.d0 - o.motion * t, o.d1 - o.motion * (1.0 - t));
        double value = bound;
        if (bound <= 0.0) {
          asked = true;
          const BodyPair& bp = pairs_[o.pair];
          const Eigen::Isometry3d ta = body_pose(bp.a, q0, q1, t);
          const Eigen::Isometry3d tb = body_pose(bp.b, q0, q1, t);
          const SceneBody& a = bodies_[bp.a];
          const SceneBody& b = bodies_[bp.b];
          const double d = bodies_distance(a, ta, b, tb);
          note_distance(o.pair, d);
          value = std::max(0.0, d - kDistanceSlack);
          // Farther than the slack: the surfaces do not cross (at most a contact).
          if (d <= kDistanceSlack && bodies_collide(a, ta, b, tb)) {
            value = 0.0;
            event(tick, t, o.pair, crossing_depth(a, ta, b, tb), true);
          } else if (d <= opt_.tolerance) {
            event(tick, t, o.pair, 0.0, false);
          }
          measured_ = std::min(measured_, d);
        }
        const double dt = 1.0 / static_cast<double>(steps);
        lower_ = std::min(lower_, std::max(0.0, 0.5 * (o.last + value - o.motion * dt)));
        o.last = value;
      }
      if (asked) ++f.sub_steps_checked;
    }
    const double dt = 1.0 / static_cast<double>(steps);
    for (const auto& o : open)
      lower_ = std::min(lower_, std::max(0.0, 0.5 * (o.last + o.d1 - o.motion * dt)));
  }

  // A body's pose at q0 + t (q1 - q0): its actor posed once per sub-step.
  Eigen::Isometry3d body_pose(std::size_t b, const Configuration& q0, const Configuration& q1,
                              double t) {
    const SceneBody& body = bodies_[b];
    if (body.actor < 0) return Eigen::Isometry3d::Identity();
    const auto a = static_cast<std::size_t>(body.actor);
    if (frames_.size() < posed_.size()) frames_.resize(posed_.size());
    if (!posed_[a]) {
      scene_.frames()[a].interpolate(q0[a], q1[a], t, q_);
      scene_.frames()[a].pose(q_, frames_[a]);
      posed_[a] = 1;
    }
    return frames_[a][body.frame];
  }

  void summarise() {
    PathFindings& f = run_.findings;
    if (best_ < kInf) {
      f.min_clearance = best_;
      f.min_clearance_tick = best_tick_;
      f.min_clearance_bodies = names(best_pair_);
    }
    f.clearance_lower_bound = std::max(0.0, std::min({lower_, best_, measured_}));
    if (!f.min_clearance) f.clearance_lower_bound = 0.0;
    const PathRun::Ticks all = run_.ticks(scene_);
    f.collision_free = all.definite.empty();
    f.colliding_ticks = all.definite.size();
    f.contact_ticks = 0;
    for (auto t : all.any)
      if (!all.definite.count(t)) ++f.contact_ticks;
    if (!all.definite.empty()) {
      f.first_tick = *all.definite.begin();
      f.last_tick = *all.definite.rbegin();
    }
    // The deepest event, and spans of consecutive colliding ticks.
    const PathEvent* deepest = nullptr;
    for (const auto& e : run_.events)
      if (e.definite && (!deepest || e.depth > deepest->depth)) deepest = &e;
    if (deepest) {
      f.deepest_mm = deepest->depth * 1000.0;
      f.bodies = names(deepest->pair);
    }
    std::vector<const PathEvent*> definite;
    for (const auto& e : run_.events)
      if (e.definite) definite.push_back(&e);
    std::sort(definite.begin(), definite.end(),
              [](const PathEvent* a, const PathEvent* b) { return a->tick < b->tick; });
    // Consecutive rows of the trajectory, not consecutive numbers: a tick follows the row
    // before it.
    auto next_row = [&](std::uint64_t tick) {
      const auto it = std::upper_bound(traj_.ticks.begin(), traj_.ticks.end(), tick);
      return it == traj_.ticks.end() ? tick + 1 : *it;
    };
    for (const PathEvent* e : definite) {
      if (!f.spans.empty() &&
          (f.spans.back().last_tick == e->tick || next_row(f.spans.back().last_tick) == e->tick)) {
        CollisionSpan& s = f.spans.back();
        s.last_tick = e->tick;
        if (e->depth * 1000.0 > s.deepest_mm) {
          s.deepest_mm = e->depth * 1000.0;
          s.bodies = names(e->pair);
        }
        continue;
      }
      if (f.spans.size() == 50) {
        f.note += (f.note.empty() ? "" : "; ") +
                  std::string("more than 50 colliding spans: the first 50 listed");
        break;
      }
      f.spans.push_back(CollisionSpan{e->tick, e->tick, e->depth * 1000.0, names(e->pair)});
    }
  }

  std::vector<std::string> names(std::size_t p) const {
    return {bodies_[pairs_[p].a].name, bodies_[pairs_[p].b].name};
  }

  const Scene& scene_;
  const std::vector<SceneBody>& bodies_;
  const std::vector<BodyPair>& pairs_;
  const Trajectory& traj_;
  const PathOptions& opt_;
  PathRun run_;
  RowState prev_, cur_;
  std::vector<std::size_t> order_;
  std::vector<double> motion_;
  std::vector<char> posed_;
  std::vector<std::vector<Eigen::Isometry3d>> frames_;
  std::vector<double> q_;
  double best_ = kInf;  // the smallest clearance at a row
  std::uint64_t best_tick_ = 0;
  std::size_t best_pair_ = 0;
  double lower_ = kInf;     // what the motion between rows allows at the least
  double measured_ = kInf;  // the smallest clearance at a sub-step
};

}  // namespace

PathRun check_path(const Scene& scene, const Trajectory& trajectory, const PathOptions& options) {
  return PathChecker(scene, trajectory, options).run();
}

}  // namespace dmu::verify
