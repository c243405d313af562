#pragma once
// The whole path judged: every actor against the scene at every tick and on the way between
// two ticks (sub-steps, ActorCollision::sweep), and a manikin's stance on its supports. What a
// verdict's "path" line says comes from here; a task whose path collided or stood on air is
// never a success (unless the scenario says allow_path_collisions, for the paper's figures).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dmu/model/model.hpp"
#include "dmu/model/scene_clearance.hpp"
#include "dmu/model/scene_collision.hpp"

namespace dmu {

struct PathReport {
  std::uint64_t ticks = 0;        // ticks judged (the first one included)
  std::uint64_t evaluations = 0;  // configurations evaluated: ticks and sub-steps
  std::uint64_t jumps = 0;        // starts over (a control moved an actor): not joined
  double resolution = 0.0;        // metres a point moves at most between two evaluations

  // Ticks k at which an actor's surfaces crossed anything, at k or on the way from k - 1.
  std::uint64_t colliding_ticks = 0;
  std::optional<std::uint64_t> first_collision, last_collision;
  double deepest = 0.0;  // metres (ActorCollision::depth), over the colliding evaluations
  std::string deepest_actor, deepest_body_a, deepest_body_b;

  // The smallest distance, at a tick, between an actor's bodies and anything else (ActorClearance;
  // a support link's contact with the static bodies it stands on does not count); empty when no
  // actor has bodies or nothing else is there.
  std::optional<double> min_clearance;
  std::uint64_t min_clearance_tick = 0;
  std::string clearance_actor, clearance_body_a, clearance_body_b;

  std::uint64_t unsupported_ticks = 0;
  std::optional<std::uint64_t> first_unsupported, last_unsupported;
  std::string unsupported_actor, unsupported_link;  // at the first unsupported tick

  bool collision_free() const { return colliding_ticks == 0; }
  bool supported() const { return unsupported_ticks == 0; }
  bool valid() const { return collision_free() && supported(); }
};

class PathMonitor {
 public:
  // Judges every actor that has bodies. Throws GeometryError for a support link the actor does
  // not have, or one without a body.
  PathMonitor(const SceneModel& model, std::vector<SupportSpec> supports, double resolution);
  PathMonitor(PathMonitor&&) noexcept;
  ~PathMonitor();

  // The configuration of `tick` where the path starts (or starts over: a jump).
  void begin(std::uint64_t tick, const Configuration& q);
  // The configuration of `tick`, reached continuously from the last one.
  void advance(std::uint64_t tick, const Configuration& q);

  const PathReport& report() const { return report_; }
  // Whether every support link stands on a static body at q, as a tick is judged (true without
  // supports). Const and without a cache: several threads may ask at once.
  bool supported(const Configuration& q) const;

 private:
  struct Support;
  void judge_tick(std::uint64_t tick, const Configuration& q, bool crossed, double depth,
                  std::size_t actor, int body_a, int body_b);
  bool supported(const Support& s, const Configuration& q) const;
  void measure_clearance(std::uint64_t tick, const Configuration& q);

  std::vector<Actor> actors_;  // a copy: the model this was built from may move
  std::vector<std::string> body_names_;
  std::vector<std::pair<std::size_t, ActorCollision>> collisions_;  // per actor with bodies
  std::vector<std::pair<std::size_t, ActorClearance>> clearances_;  // per actor with bodies
  std::vector<char> support_body_;  // per body of the model: a support link's
  std::vector<char> static_body_;
  std::vector<ClearanceResult> near_;  // reused
  std::vector<Support> supports_;
  std::optional<CollisionModel> statics_;
  double resolution_;
  std::optional<Configuration> last_;
  PathReport report_;
};

}  // namespace dmu
