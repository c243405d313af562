#include "dmu/planning/planner.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/ValidStateSampler.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "dmu/model/scene_clearance.hpp"
#include "dmu/model/scene_collision.hpp"
#include "planners.hpp"
#include "space.hpp"

namespace dmu {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using planning_detail::ActorSpace;
using planning_detail::Values;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string seconds_text(double s) {
  std::ostringstream os;
  os << s;
  return os.str();
}

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// The actor's planned DOFs in a whole configuration, the rest at the start: what every check
// here evaluates.
struct Scene {
  const ActorSpace& layout;
  const ActorCollision& collision;
  const Configuration& start;
  std::size_t actor;
  double resolution;
  double lever = 1.0;     // metres of motion per radian of the root's rotation (make_space)
  bool discrete = false;  // motions checked state by state (states_valid), not swept
  // PlanOptions::also_valid, or null: a further condition on every state, and on the states of a
  // motion at the resolution.
  const std::function<bool(const Configuration&)>* also = nullptr;

  // The configuration with v in the actor's planned DOFs (a per-thread copy of the start).
  const Configuration& at(const Values& v) const {
    thread_local Configuration q;
    q = start;
    layout.apply(v, q[actor]);
    return q;
  }
  // The actor's DOF values with v in the planned ones (motion_bound takes them).
  std::vector<double> actor_q(const Values& v) const {
    std::vector<double> q = start[actor];
    layout.apply(v, q);
    return q;
  }
  double bound(const Values& a, const Values& b) const {
    return collision.motion_bound(actor_q(a), actor_q(b));
  }
  bool valid(const Values& v) const {
    return layout.within_limits(v) && !collision.evaluate(at(v)).colliding() &&
           (!also || (*also)(at(v)));
  }
  // The further condition along a -> b, at states at most the resolution apart (b included):
  // the parameter of the last state before the first that fails it, or 1 when none does.
  double also_along(const Values& a, const Values& b) const {
    if (!also) return 1.0;
    const auto n = static_cast<std::size_t>(std::max(1.0, std::ceil(bound(a, b) / resolution)));
    const double steps = static_cast<double>(n);
    for (std::size_t k = 1; k <= n; ++k)
      if (!(*also)(at(k == n ? b : layout.lerp(a, b, static_cast<double>(k) / steps))))
        return static_cast<double>(k - 1) / steps;
    return 1.0;
  }

  // The straight joint-space motion a -> b swept at the resolution (b included, a not). Long
  // motions go in chunks of at most kChunk resolutions of motion: a sweep collects the triangle
  // pairs its whole motion can bring together, which for a long motion is most of the scene.
  // The chunks are swept middle first (as OMPL's discrete validator does) so that a blocked
  // motion is usually refused after a few; `in_order` sweeps them from a and returns the
  // parameter of the last valid state before the first crossing in `last_valid`.
  static constexpr double kChunk = 16.0;
  bool motion_valid(const Values& a, const Values& b, bool in_order = false,
                    double* last_valid = nullptr) const {
    if (also) {
      const double t = also_along(a, b);
      if (t < 1.0) {
        // Where a collision stops it, if before.
        if (last_valid) {
          double c = 1.0;  // left as it is by a motion that passes
          if (discrete)
            states_valid(a, b, true, &c);
          else
            swept(a, b, true, &c);
          *last_valid = std::min(c, t);
        }
        return false;
      }
    }
    return discrete ? states_valid(a, b, in_order, last_valid) : swept(a, b, in_order, last_valid);
  }

  bool swept(const Values& a, const Values& b, bool in_order, double* last_valid) const {
    const auto chunks =
        static_cast<std::size_t>(std::max(1.0, std::ceil(bound(a, b) / (kChunk * resolution))));
    std::vector<std::size_t> order;
    if (in_order) {
      for (std::size_t c = 0; c < chunks; ++c) order.push_back(c);
    } else {
      // Breadth-first over halvings of [0, chunks): the middle chunk first.
      std::vector<std::pair<std::size_t, std::size_t>> queue = {{0, chunks}};
      for (std::size_t k = 0; k < queue.size(); ++k) {
        const auto [lo, hi] = queue[k];
        if (lo >= hi) continue;
        const std::size_t mid = lo + (hi - lo) / 2;
        order.push_back(mid);
        queue.emplace_back(lo, mid);
        queue.emplace_back(mid + 1, hi);
      }
    }
    const double n = static_cast<double>(chunks);
    for (std::size_t c : order) {
      const Configuration q0 = at(c == 0 ? a : layout.lerp(a, b, static_cast<double>(c) / n));
      const Configuration q1 =
          at(c + 1 == chunks ? b : layout.lerp(a, b, static_cast<double>(c + 1) / n));
      const SweepResult r = collision.sweep(q0, q1, resolution);
      if (!r.colliding) continue;
      if (last_valid) {
        // The evaluation before the first crossing: sweep evaluates steps k / steps, k = 1..steps.
        const double steps = static_cast<double>(r.evaluations) / r.first;
        const double local = std::max(0.0, r.first - 1.0 / steps);
        *last_valid = (static_cast<double>(c) + local) / n;
      }
      return false;
    }
    return true;
  }

  // The same motion checked state by state, ceil(bound / resolution) of them (b included), in
  // the order OMPL's discrete validator takes (halvings: the middle first) unless in_order.
  // What the search uses: at its coarser resolution one BVH traversal per state (margin 0,
  // few candidate pairs in free space) costs less than a sweep's, whose margin is the motion
  // of a whole chunk.
  bool states_valid(const Values& a, const Values& b, bool in_order, double* last_valid) const {
    const auto n = static_cast<std::size_t>(std::max(1.0, std::ceil(bound(a, b) / resolution)));
    const double steps = static_cast<double>(n);
    const auto colliding = [&](std::size_t k) {
      return collision.evaluate(at(k == n ? b : layout.lerp(a, b, static_cast<double>(k) / steps)))
          .colliding();
    };
    if (in_order) {
      for (std::size_t k = 1; k <= n; ++k)
        if (colliding(k)) {
          if (last_valid) *last_valid = static_cast<double>(k - 1) / steps;
          return false;
        }
      return true;
    }
    if (colliding(n)) return false;
    std::vector<std::pair<std::size_t, std::size_t>> queue = {{1, n}};  // [lo, hi) unchecked
    for (std::size_t i = 0; i < queue.size(); ++i) {
      const auto [lo, hi] = queue[i];
      if (lo >= hi) continue;
      const std::size_t mid = lo + (hi - lo) / 2;
      if (colliding(mid)) return false;
      queue.emplace_back(lo, mid);
      queue.emplace_back(mid + 1, hi);
    }
    return true;
  }
};

class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const Scene& scene)
      : ob::StateValidityChecker(si), scene_(scene) {}
  bool isValid(const ob::State* s) const override {
    if (!si_->satisfiesBounds(s)) return false;
    const auto v = scene_.layout.values(s);
    return v && scene_.valid(*v);
  }

 private:
  const Scene& scene_;
};

// Motions as the agents make them: straight in joint space (ActorCollision::sweep), not OMPL's
// interpolation (an SE3's slerp), so that every edge a planner keeps and every shortcut the
// simplifier takes is a motion the blackboard can follow as it is.
class SweepMotion : public ob::MotionValidator {
 public:
  SweepMotion(const ob::SpaceInformationPtr& si, const Scene& scene)
      : ob::MotionValidator(si), scene_(scene) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const auto ends = values(s1, s2);
    const bool ok = ends && si_->isValid(s2) && scene_.motion_valid(ends->first, ends->second);
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last) const override {
    const auto ends = values(s1, s2);
    double t = 0.0;
    if (ends) {
      const bool swept = scene_.motion_valid(ends->first, ends->second, true, &t);
      if (swept && si_->isValid(s2)) {
        ++valid_;
        return true;
      }
      // Swept clear but s2 out of bounds: valid up to just before it.
      if (swept) t = 1.0 - 1e-9;
    }
    ++invalid_;
    // The last valid state on the joint-space line (not on OMPL's interpolation).
    if (last.first) {
      if (ends)
        scene_.layout.set_state(scene_.layout.lerp(ends->first, ends->second, t), last.first);
      else
        si_->copyState(last.first, s1);
    }
    last.second = t;
    return false;
  }

 private:
  std::optional<std::pair<Values, Values>> values(const ob::State* s1, const ob::State* s2) const {
    auto a = scene_.layout.values(s1);
    if (!a) return std::nullopt;
    auto b = scene_.layout.values(s2, &*a);
    if (!b) return std::nullopt;
    return std::make_pair(std::move(*a), std::move(*b));
  }
  const Scene& scene_;
};

// Samples that concentrate where the free space is narrow: a uniform sample that collides is
// retracted out of collision along the gradient of the collision length (the repulsion agent's
// own ActorCollision::gradient), in steps of a twentieth of the actor's lever of motion, up to
// 40 of them; a free one is kept one time in four. A rod half through a tube's wall turns and
// slides into the tube, which uniform sampling finds once in millions (OMPL.app's bugtrap).
class RetractionSampler : public ob::ValidStateSampler {
 public:
  RetractionSampler(const ob::SpaceInformation* si, const Scene& scene)
      : ob::ValidStateSampler(si), scene_(scene), sampler_(si->allocStateSampler()) {
    name_ = "retraction";
    for (std::size_t d : scene.layout.dofs()) steps_.push_back(scene.collision.default_step(d));
    // How far the farthest point moves for one step of a DOF (the same for every DOF).
    const Values v = scene.layout.of(scene.start[scene.actor]);
    Values w = v;
    w[0] += steps_[0];
    unit_ = scene.bound(v, w);
    if (!(unit_ > 0.0)) unit_ = 1e-3;
  }
  bool sample(ob::State* s) override {
    for (unsigned attempt = 0; attempt < attempts_; ++attempt) {
      sampler_->sampleUniform(s);
      if (retract(s)) return true;
    }
    return false;
  }
  bool sampleNear(ob::State* s, const ob::State* near, double distance) override {
    for (unsigned attempt = 0; attempt < attempts_; ++attempt) {
      sampler_->sampleUniformNear(s, near, distance);
      if (retract(s)) return true;
    }
    return false;
  }

 private:
  bool retract(ob::State* s) {
    auto v = scene_.layout.values(s);
    if (!v || !si_->satisfiesBounds(s)) return false;
    if (scene_.valid(*v)) return rng_.uniform01() < 0.25;
    const auto& dofs = scene_.layout.dofs();
    for (int k = 0; k < 40; ++k) {
      const CollisionGradient g = scene_.collision.gradient(scene_.at(*v), dofs, steps_, ws_);
      if (g.length <= 0.0) break;
      // Down the gradient, each DOF in units of its finite-difference step (one unit: the same
      // motion for every DOF), by a twentieth of the lever of motion.
      double norm = 0.0;
      for (std::size_t j = 0; j < dofs.size(); ++j) norm += std::pow(g.gradient[j] * steps_[j], 2);
      norm = std::sqrt(norm);
      if (!(norm > 0.0)) return false;
      const double units = 0.05 * scene_.lever / unit_;
      Values w = *v;
      for (std::size_t j = 0; j < dofs.size(); ++j)
        w[j] -= units * steps_[j] * g.gradient[j] * steps_[j] / norm;
      *v = scene_.layout.lerp(w, w, 0.0);
      if (!scene_.layout.within_limits(*v)) return false;
    }
    if (!scene_.valid(*v)) return false;
    scene_.layout.set_state(*v, s);
    return si_->satisfiesBounds(s);
  }

  const Scene& scene_;
  ob::StateSamplerPtr sampler_;
  std::vector<double> steps_;
  double unit_ = 1e-3;  // metres of motion per step of a DOF
  CollisionWorkspace ws_;
  ompl::RNG rng_;
};

// A region goal: the root position within `radius` of the point (over the position DOFs the
// plan has), facing it when asked. Sampleable, for the bidirectional planners (RRTConnect grows
// a tree from sampled goals).
class RegionGoal : public ob::GoalSampleableRegion {
 public:
  RegionGoal(const ob::SpaceInformationPtr& si, const Scene& scene, const PlanGoal& goal)
      : ob::GoalSampleableRegion(si), scene_(scene), goal_(goal) {
    for (int k = 0; k < 3; ++k)
      if (scene.layout.position(k) >= 0) axes_.push_back(k);
    face_ = goal.face && scene.layout.yaw() >= 0 && scene.layout.position(0) >= 0 &&
            scene.layout.position(1) >= 0;
  }

  double distanceGoal(const ob::State* s) const override {
    const auto v = scene_.layout.values(s);
    if (!v) return std::numeric_limits<double>::infinity();
    double d2 = 0.0;
    for (int k : axes_) {
      const double e = (*v)[static_cast<std::size_t>(scene_.layout.position(k))] - goal_.point[k];
      d2 += e * e;
    }
    double out = std::max(0.0, std::sqrt(d2) - goal_.radius);
    // Radians of heading beyond the tolerance count as that many radii of distance.
    if (face_) out += std::max(0.0, facing_error(*v) - goal_.face_tolerance) * goal_.radius;
    return out;
  }

  void sampleGoal(ob::State* s) const override {
    if (!sampler_) sampler_ = si_->allocStateSampler();
    for (int attempt = 0; attempt < 100; ++attempt) {
      sampler_->sampleUniform(s);
      auto v = scene_.layout.values(s);
      if (!v) continue;
      // Uniform in the ball (disc, segment) of the position axes: a Gaussian direction, the
      // radius as r u^(1/d).
      Eigen::Vector3d dir = Eigen::Vector3d::Zero();
      for (int k : axes_) dir[k] = rng_.gaussian01();
      if (dir.norm() < 1e-12) continue;
      const double r =
          goal_.radius * std::pow(rng_.uniform01(), 1.0 / static_cast<double>(axes_.size()));
      for (int k : axes_)
        (*v)[static_cast<std::size_t>(scene_.layout.position(k))] =
            goal_.point[k] + r * dir[k] / dir.norm();
      if (face_) {
        const double desired = heading_to_point(*v);
        (*v)[static_cast<std::size_t>(scene_.layout.yaw())] =
            wrap_angle(desired + 0.999 * goal_.face_tolerance * (2.0 * rng_.uniform01() - 1.0));
      }
      scene_.layout.set_state(*v, s);
      // Kept only when valid (the planners would drop it anyway, after a wasted draw).
      if (si_->satisfiesBounds(s) && scene_.valid(*v)) return;
    }
  }

  unsigned int maxSampleCount() const override { return std::numeric_limits<unsigned>::max(); }

 private:
  double heading_to_point(const Values& v) const {
    const double x = v[static_cast<std::size_t>(scene_.layout.position(0))];
    const double y = v[static_cast<std::size_t>(scene_.layout.position(1))];
    return std::atan2(goal_.point.y() - y, goal_.point.x() - x);
  }
  double facing_error(const Values& v) const {
    return std::abs(
        wrap_angle(v[static_cast<std::size_t>(scene_.layout.yaw())] - heading_to_point(v)));
  }

  const Scene& scene_;
  PlanGoal goal_;
  std::vector<int> axes_;
  bool face_ = false;
  mutable ob::StateSamplerPtr sampler_;
  mutable ompl::RNG rng_;
};

// One planner's OMPL set-up, on the shared collision model.
struct Attempt {
  std::string spec;
  std::shared_ptr<og::SimpleSetup> setup;
  std::optional<og::PathGeometric> path;  // its exact solution
  std::string error;                      // what OMPL threw
};

std::shared_ptr<og::SimpleSetup> make_setup(const Scene& scene, const PlanGoal& goal,
                                            const planning_detail::PlannerSpec& spec,
                                            const Values& start) {
  auto setup = std::make_shared<og::SimpleSetup>(scene.layout.make_space(scene.lever));
  const ob::SpaceInformationPtr si = setup->getSpaceInformation();
  si->setStateValidityChecker(std::make_shared<Validity>(si, scene));
  si->setMotionValidator(std::make_shared<SweepMotion>(si, scene));
  ob::ScopedState<> s(si);
  scene.layout.set_state(start, s.get());
  setup->addStartState(s);
  if (goal.state) {
    ob::ScopedState<> g(si);
    scene.layout.set_state(*goal.state, g.get());
    setup->setGoalState(g);
  } else {
    setup->setGoal(std::make_shared<RegionGoal>(si, scene, goal));
  }
  // The first solution is enough (the simplifier and the clearance push come after): the
  // asymptotically optimal planners stop at it instead of refining until the budget ends.
  auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
  objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
  setup->setOptimizationObjective(objective);
  if (spec.sampler == "retract")
    si->setValidStateSamplerAllocator([&scene](const ob::SpaceInformation* i) {
      return std::make_shared<RetractionSampler>(i, scene);
    });
  setup->setPlanner(planning_detail::make_planner(spec, si));
  return setup;
}

// ompl::RNG::setSeed reseeds the generator the seeds of new RNGs come from; RNGs made before
// (OMPL keeps a few of its own) go on. Every plan makes its samplers after the call, so one
// planner planning alone repeats its plan for a seed; a portfolio's threads draw their seeds
// in the order they happen to start, and is not repeatable.
void seed(std::uint32_t s) {
  static std::mutex m;
  std::lock_guard lock(m);
  // OMPL informs about every plan on stderr ("Info: RRTConnect: Created 14 states"); an agent's
  // log is no place for it. Lowered once, to warnings: a program that wants more sets it after.
  static const bool quiet = (ompl::msg::setLogLevel(ompl::msg::LOG_WARN), true);
  (void)quiet;
  const auto level = ompl::msg::getLogLevel();
  // OMPL logs an error for a seed set after the first draw; here that is expected.
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(s == 0 ? 1 : s);
  ompl::msg::setLogLevel(level);
}

std::vector<Values> chain_values(const ActorSpace& layout, const og::PathGeometric& path,
                                 const Values& start) {
  std::vector<Values> out;
  out.reserve(path.getStateCount());
  for (std::size_t i = 0; i < path.getStateCount(); ++i) {
    if (i == 0) {
      out.push_back(start);
      continue;
    }
    auto v = layout.values(path.getState(i), &out.back());
    // Every state of a solution passed the validity checker, which needs a representation.
    if (!v)
      throw PlanError(
          "internal: a state of the planned path has no roll/pitch/yaw within the limits");
    out.push_back(std::move(*v));
  }
  return out;
}

// Clearance along a path: at its states and at points of the straight motions between them at
// most `spacing` metres of motion apart. `cutoff` lets far pairs be skipped.
double clearance_along(const Scene& scene, const ActorClearance& clearance,
                       const std::vector<Values>& path, double spacing) {
  double low = std::numeric_limits<double>::infinity();
  const auto at = [&](const Values& v) {
    const ClearanceResult r = clearance.evaluate(scene.at(v), low);
    low = std::min(low, r.colliding ? 0.0 : r.distance);
  };
  for (std::size_t i = 0; i < path.size(); ++i) {
    at(path[i]);
    if (i + 1 == path.size()) break;
    const auto n = static_cast<std::size_t>(std::ceil(scene.bound(path[i], path[i + 1]) / spacing));
    for (std::size_t k = 1; k < n; ++k)
      at(scene.layout.lerp(path[i], path[i + 1], static_cast<double>(k) / static_cast<double>(n)));
  }
  return low;
}

double path_bound(const Scene& scene, const std::vector<Values>& path) {
  double b = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) b += scene.bound(path[i], path[i + 1]);
  return b;
}

// Each segment cut into pieces of at most `length` metres of motion (the new states lie on the
// validated straight motions, so the path stays valid).
std::vector<Values> subdivide(const Scene& scene, const std::vector<Values>& path, double length) {
  std::vector<Values> out;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    out.push_back(path[i]);
    const auto n = static_cast<std::size_t>(std::ceil(scene.bound(path[i], path[i + 1]) / length));
    for (std::size_t k = 1; k < n; ++k)
      out.push_back(
          scene.layout.lerp(path[i], path[i + 1], static_cast<double>(k) / static_cast<double>(n)));
  }
  out.push_back(path.back());
  return out;
}

// The clearance push: each interior state near the path's narrowest place moves up the
// clearance gradient (finite differences, steps of ~1 % of the actor's size) while its
// clearance grows, the smallest clearance sampled along its two motions does not fall, and both
// motions stay valid. Ends when a pass moves nothing, after 12 passes, or at the deadline.
void push_away(const Scene& scene, const ActorClearance& clearance, std::vector<Values>& path,
               Clock::time_point deadline) {
  const std::size_t n = path.size();
  if (n < 3) return;
  const auto clear = [&](const Values& v) {
    const ClearanceResult r = clearance.evaluate(scene.at(v));
    return r.colliding ? 0.0 : r.distance;
  };
  // The smallest clearance at three points inside a motion and at its ends.
  constexpr int kSamples = 3;
  std::vector<double> at(n);
  for (std::size_t i = 0; i < n; ++i) at[i] = clear(path[i]);
  const auto segment = [&](const Values& a, double ca, const Values& b, double cb) {
    double low = std::min(ca, cb);
    for (int k = 1; k <= kSamples; ++k)
      low = std::min(low, clear(scene.layout.lerp(a, b, k / (kSamples + 1.0))));
    return low;
  };
  std::vector<double> seg(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) seg[i] = segment(path[i], at[i], path[i + 1], at[i + 1]);

  const auto& dofs = scene.layout.dofs();
  std::vector<double> h(dofs.size());
  for (std::size_t j = 0; j < dofs.size(); ++j) h[j] = 10.0 * scene.collision.default_step(dofs[j]);
  for (int pass = 0; pass < 12; ++pass) {
    bool moved = false;
    // Where the path runs nearest the obstacles: the states next to motions within twice the
    // smallest clearance. The others are far enough for the agents' repulsion, and pushing them
    // would take most of the time for nothing the minimum shows.
    const double near = 2.0 * *std::min_element(seg.begin(), seg.end());
    for (std::size_t i = 1; i + 1 < n; ++i) {
      if (Clock::now() >= deadline) return;
      if (std::min(seg[i - 1], seg[i]) > near) continue;
      const Values& v = path[i];
      // The gradient in units of one step per DOF: every component ~ the same motion.
      std::vector<double> g(dofs.size());
      double norm = 0.0;
      for (std::size_t j = 0; j < dofs.size(); ++j) {
        Values p = v;
        p[j] += h[j];
        g[j] = scene.layout.within_limits(p) ? clear(p) - at[i] : 0.0;
        norm += g[j] * g[j];
      }
      norm = std::sqrt(norm);
      if (!(norm > 0.0) || !std::isfinite(norm)) continue;
      const double before = std::min(seg[i - 1], seg[i]);
      // First try a motion of half the clearance, then less.
      Values unit = v;
      for (std::size_t j = 0; j < dofs.size(); ++j) unit[j] += h[j] * g[j] / norm;
      const double unit_motion = scene.bound(v, unit);
      if (!(unit_motion > 0.0)) continue;
      double steps = std::max(1.0, 0.5 * at[i] / unit_motion);
      for (int attempt = 0; attempt < 5; ++attempt, steps *= 0.35) {
        Values w = v;
        for (std::size_t j = 0; j < dofs.size(); ++j) w[j] += steps * h[j] * g[j] / norm;
        w = scene.layout.lerp(w, w, 0.0);  // (wraps the continuous angles)
        if (!scene.layout.within_limits(w)) continue;
        const double c = clear(w);
        if (!(c > at[i])) continue;
        const double s0 = segment(path[i - 1], at[i - 1], w, c);
        const double s1 = segment(w, c, path[i + 1], at[i + 1]);
        if (std::min(s0, s1) < before) continue;
        if (!scene.valid(w) || !scene.motion_valid(path[i - 1], w) ||
            !scene.motion_valid(w, path[i + 1]))
          continue;
        path[i] = w;
        at[i] = c;
        seg[i - 1] = s0;
        seg[i] = s1;
        moved = true;
        break;
      }
    }
    if (!moved) return;
  }
}

// Every consecutive pair swept; the index of the first motion that fails, or empty.
std::optional<std::size_t> first_invalid_motion(const Scene& scene,
                                                const std::vector<Values>& path) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    if (!scene.motion_valid(path[i], path[i + 1])) return i;
  return std::nullopt;
}

}  // namespace

double path_min_clearance(const SceneModel& model, std::size_t actor,
                          const std::vector<std::size_t>& dofs, const Configuration& start,
                          const std::vector<std::vector<double>>& path, double spacing) {
  if (!(std::isfinite(spacing) && spacing > 0.0))
    throw PlanError("path_min_clearance: the spacing must be a positive number of metres");
  const ActorSpace layout(model.actors.at(actor), dofs);
  const ActorCollision collision(model, actor);
  const ActorClearance clearance(model, actor);
  const Scene scene{layout, collision, start, actor, spacing};
  return clearance_along(scene, clearance, path, spacing);
}

PlanResult plan_path(const SceneModel& model, std::size_t actor,
                     const std::vector<std::size_t>& dofs, const Configuration& start,
                     const PlanGoal& goal, const PlanOptions& options) {
  const auto t0 = Clock::now();
  if (actor >= model.actors.size())
    throw PlanError("plan_path: no actor " + std::to_string(actor) + " (the scene has " +
                    std::to_string(model.actors.size()) + ")");
  const Actor& a = model.actors[actor];
  if (start.size() != model.actors.size())
    throw PlanError("plan_path: the start configuration has " + std::to_string(start.size()) +
                    " actors, the scene " + std::to_string(model.actors.size()));
  for (std::size_t k = 0; k < start.size(); ++k)
    if (start[k].size() != model.actors[k].dofs.size())
      throw PlanError("plan_path: the start gives actor '" + model.actors[k].name + "' " +
                      std::to_string(start[k].size()) + " values for its " +
                      std::to_string(model.actors[k].dofs.size()) + " DOFs");
  if (!(std::isfinite(options.time_budget) && options.time_budget > 0.0))
    throw PlanError("plan_path: the time budget must be a positive number of seconds");
  if (!(std::isfinite(options.resolution) && options.resolution > 0.0))
    throw PlanError("plan_path: the resolution must be a positive number of metres");
  if (!std::isfinite(options.search_resolution))
    throw PlanError("plan_path: the search resolution must be a number of metres (0: automatic)");
  const std::vector<std::string> names =
      options.planners.empty() ? default_planners() : options.planners;
  std::vector<planning_detail::PlannerSpec> specs;
  for (const auto& n : names) specs.push_back(planning_detail::parse_planner(n));

  const ActorSpace layout(a, dofs);
  const ActorCollision collision(model, actor);
  const double search_resolution =
      options.search_resolution > 0.0 ? options.search_resolution : 8.0 * options.resolution;
  // The planners search with motions checked at the coarser resolution; what they find is
  // checked at the resolution (and mended where needed) afterwards.
  // How far the actor's farthest point moves per radian of a root rotation (the largest over
  // its planned root angles).
  double lever = 0.0;
  {
    const Values v = layout.of(start[actor]);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (a.dofs[dofs[i]].kind != DofKind::Rotational || dofs[i] >= a.root_dof_count()) continue;
      Values w = v;
      w[i] += 1.0;
      lever = std::max(lever, collision.motion_bound(start[actor], [&] {
        std::vector<double> q = start[actor];
        layout.apply(w, q);
        return q;
      }()));
    }
  }
  if (!(lever > 0.0)) lever = 1.0;
  const auto* also = options.also_valid ? &options.also_valid : nullptr;
  const Scene search{layout, collision, start, actor, search_resolution, lever, true, also};
  const Scene scene{layout, collision, start, actor, options.resolution, lever, false, also};
  std::size_t repairs = 0;
  PlanResult out;
  out.space = layout.kind();
  out.dofs = dofs;
  const auto body = [&](int b) {
    return b >= 0 && static_cast<std::size_t>(b) < model.bodies.size()
               ? "'" + model.bodies[static_cast<std::size_t>(b)].name + "'"
               : std::string("?");
  };
  const auto check_state = [&](const Values& v, const std::string& what) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Dof& d = a.dofs[dofs[i]];
      if (!std::isfinite(v[i]) || (!d.continuous && (v[i] < d.lower || v[i] > d.upper))) {
        std::ostringstream os;
        os << "plan_path: the " << what << " of actor '" << a.name << "' has " << d.name << " = "
           << v[i] << ", outside its limits [" << d.lower << ", " << d.upper << "]";
        throw PlanError(os.str());
      }
    }
    if (collision.evaluate(scene.at(v)).colliding()) {
      int ba = -1, bb = -1;
      collision.depth(scene.at(v), &ba, &bb);
      throw PlanError("plan_path: the " + what + " of actor '" + a.name + "' collides (" +
                      body(ba) + " crosses " + body(bb) + "): no path can start or end there");
    }
  };
  const Values v_start = layout.of(start[actor]);
  check_state(v_start, "start");
  if (goal.state) {
    if (goal.state->size() != dofs.size())
      throw PlanError("plan_path: the goal state has " + std::to_string(goal.state->size()) +
                      " values for the " + std::to_string(dofs.size()) + " planned DOFs");
    check_state(*goal.state, "goal");
  } else {
    if (!(std::isfinite(goal.radius) && goal.radius > 0.0) || !goal.point.allFinite())
      throw PlanError(
          "plan_path: a region goal needs a finite point and a radius > 0 (or give a goal state)");
    if (layout.position(0) < 0 && layout.position(1) < 0 && layout.position(2) < 0)
      throw PlanError(
          "plan_path: a region goal needs a position DOF (x, y or z) among the planned DOFs "
          "of actor '" +
          a.name + "'; give a goal state instead");
  }

  seed(options.seed);
  // The portfolio: one thread per planner, the first exact solution taken; the others stop at
  // their next check of the termination condition.
  std::vector<Attempt> attempts(specs.size());
  std::atomic<bool> solved{false};
  std::mutex m;
  std::condition_variable cv;
  std::size_t finished = 0;
  std::optional<std::size_t> winner;
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.time_budget));
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    attempts[k].spec = names[k];
    threads.emplace_back([&, k] {
      Attempt& at = attempts[k];
      try {
        at.setup = make_setup(search, goal, specs[k], v_start);
        const ob::PlannerTerminationCondition ptc(
            [&] { return solved.load(std::memory_order_relaxed) || Clock::now() >= deadline; });
        at.setup->setup();
        const ob::PlannerStatus status = at.setup->solve(ptc);

        if (status == ob::PlannerStatus::EXACT_SOLUTION) {
          std::lock_guard lock(m);
          if (!winner) {
            winner = k;
            at.path = at.setup->getSolutionPath();
          }
          solved = true;
        }
      } catch (const std::exception& e) {
        at.error = e.what();
      }
      std::lock_guard lock(m);
      ++finished;
      cv.notify_all();
    });
  }
  {
    std::unique_lock lock(m);
    while (finished < threads.size()) {
      cv.wait_for(lock, std::chrono::milliseconds(100));
      if (options.progress && finished < threads.size()) {
        lock.unlock();
        options.progress(since(t0));
        lock.lock();
      }
    }
  }
  for (auto& t : threads) t.join();
  out.planning_seconds = since(t0);

  out.planner = join(names);
  if (!winner) {
    std::vector<std::string> errors;
    for (const auto& at : attempts)
      if (!at.error.empty()) errors.push_back(at.spec + ": " + at.error);
    if (errors.size() == attempts.size())
      throw PlanError("plan_path: OMPL failed: " + join(errors, "; "));
    out.seconds = since(t0);
    out.message = "not reached within " + seconds_text(options.time_budget) + " s (planner" +
                  (names.size() > 1 ? "s " : " ") + join(names) + ")";
    if (!errors.empty()) out.message += "; " + join(errors, "; ");
    return out;
  }
  Attempt& won = attempts[*winner];
  out.planner = won.spec;
  og::PathGeometric path = *won.path;
  out.raw_path = chain_values(layout, path, v_start);

  // After planning: the check at the resolution, simplification and the clearance push, in
  // their own budget.
  const double polish = options.polish_budget >= 0.0
                            ? options.polish_budget
                            : std::clamp(0.1 * options.time_budget, 1.0, 5.0);
  // With fixed_work the polish runs to its end whatever the time (its passes are bounded).
  const auto polish_end = options.fixed_work
                              ? Clock::time_point::max() - std::chrono::hours(1)
                              : Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                   std::chrono::duration<double>(polish));
  // A motion the search passed at its coarser resolution but the sweep at the resolution does
  // not: planned again between its ends at the resolution (RRTConnect, a few seconds).
  const auto repair = [&](const Values& a, const Values& b) -> std::optional<std::vector<Values>> {
    PlanGoal g;
    g.state = b;
    auto setup = make_setup(scene, g, planning_detail::parse_planner("RRTConnect"), a);
    const double left = options.fixed_work
                            ? polish
                            : std::chrono::duration<double>(polish_end - Clock::now()).count();
    setup->setup();
    if (setup->solve(std::clamp(left, 0.5, 3.0)) != ob::PlannerStatus::EXACT_SOLUTION)
      return std::nullopt;
    return chain_values(layout, setup->getSolutionPath(), a);
  };
  const auto at_resolution = [&](std::vector<Values> p) -> std::optional<std::vector<Values>> {
    std::vector<Values> out{p.front()};
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      if (scene.motion_valid(p[i], p[i + 1])) {
        out.push_back(p[i + 1]);
        continue;
      }
      ++repairs;
      auto piece = repair(p[i], p[i + 1]);
      if (!piece) return std::nullopt;
      out.insert(out.end(), piece->begin() + 1, piece->end());
    }
    return out;
  };
  std::optional<std::vector<Values>> raw_checked;  // the raw path at the resolution, when needed
  const auto raw_at_resolution = [&]() -> const std::optional<std::vector<Values>>& {
    if (!raw_checked) raw_checked = at_resolution(out.raw_path);
    return raw_checked;
  };
  std::optional<std::vector<Values>> best;
  if (options.simplify) {
    const ob::SpaceInformationPtr si = won.setup->getSpaceInformation();
    og::PathSimplifier simplifier(si, won.setup->getProblemDefinition()->getGoal());
    const ob::PlannerTerminationCondition ptc([&] { return Clock::now() >= polish_end; });
    og::PathGeometric simple = path;
    if (options.fixed_work)
      simplifier.simplifyMax(simple);  // a fixed sequence of passes: no clock in it
    else
      simplifier.simplify(simple, ptc);
    best = at_resolution(chain_values(layout, simple, v_start));
  }
  if (!best) best = raw_at_resolution();
  if (!best) {
    out.seconds = since(t0);
    out.message = "the path " + out.planner + " found at the search resolution " +
                  seconds_text(search.resolution) + " m is not collision-free at " +
                  seconds_text(options.resolution) +
                  " m, and a motion that fails there could not be planned again in time";
    return out;
  }
  if (goal.state) {
    // End on the goal's values as given when they are the same joint-space point as the
    // path's last state (continuous angles up to turns). Another roll/pitch/yaw chart of the
    // same rotation would change the last motion the agents make, so that one stays.
    bool same = true;
    for (std::size_t i = 0; i < dofs.size(); ++i) {
      const double d = best->back()[i] - (*goal.state)[i];
      same = same && std::abs(a.dofs[dofs[i]].continuous ? wrap_angle(d) : d) < 1e-9;
    }
    if (same) best->back() = *goal.state;
  }

  const double total = path_bound(scene, out.raw_path);
  const double spacing = std::max(options.resolution, total / 256.0);
  const ActorClearance clearance(model, actor);
  out.raw_min_clearance = clearance_along(scene, clearance, out.raw_path, spacing);
  if (options.clearance) {
    // Pushing needs states where the path runs near obstacles: some 32 pieces of motion.
    std::vector<Values> pushed =
        subdivide(scene, *best, std::max(options.resolution, path_bound(scene, *best) / 32.0));
    push_away(scene, clearance, pushed, polish_end);
    double c = clearance_along(scene, clearance, pushed, spacing);
    if (c < out.raw_min_clearance && raw_at_resolution()) {
      // The shortcut went nearer the obstacles than the planner's path did: push that instead,
      // or, should that not do either, keep the planner's path as it was.
      std::vector<Values> raw = *raw_at_resolution();
      const double unpushed = clearance_along(scene, clearance, raw, spacing);
      std::vector<Values> raw_pushed = raw;
      push_away(scene, clearance, raw_pushed, polish_end + std::chrono::seconds(1));
      const double cr = clearance_along(scene, clearance, raw_pushed, spacing);
      if (cr > c) {
        pushed = std::move(raw_pushed);
        c = cr;
      }
      if (unpushed > c) {
        pushed = std::move(raw);
        c = unpushed;
      }
    }
    best = std::move(pushed);
  }
  // The path handed out, checked once more motion by motion.
  if (const auto bad = first_invalid_motion(scene, *best)) {
    out.seconds = since(t0);
    out.message = "the planned path failed the final sweep between states " + std::to_string(*bad) +
                  " and " + std::to_string(*bad + 1) + " (planner " + out.planner + ")";
    return out;
  }
  out.path = std::move(*best);
  out.repairs = repairs;
  out.min_clearance = clearance_along(scene, clearance, out.path, spacing);
  out.solved = true;
  out.seconds = since(t0);
  return out;
}

}  // namespace dmu
