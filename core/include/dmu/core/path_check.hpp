#pragma once
// The whole path judged: every actor against the scene at every tick and on the way between
// two ticks (sub-steps, ActorCollision::sweep), and a manikin's stance on its supports. What a
// verdict's "path" line says comes from here; a task whose path collided or stood on air is
// never a success (unless the scenario says allow_path_collisions, for the paper's figures).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dmu/core/model.hpp"
#include "dmu/core/scene_collision.hpp"

namespace dmu {

// Links of an actor that must stand on something at every tick (a manikin's feet, or knees
// when kneeling): below the centre of each link's sole — its bodies' lowest vertices — a
// static body within `tolerance`.
struct SupportSpec {
  std::string actor;
  std::vector<std::string> links;
  double tolerance = 0.01;  // metres
};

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

 private:
  struct Support;
  void judge_tick(std::uint64_t tick, const Configuration& q, bool crossed, double depth,
                  std::size_t actor, int body_a, int body_b);
  bool supported(const Support& s, const Configuration& q) const;

  std::vector<Actor> actors_;  // a copy: the model this was built from may move
  std::vector<std::string> body_names_;
  std::vector<std::pair<std::size_t, ActorCollision>> collisions_;  // per actor with bodies
  std::vector<Support> supports_;
  std::optional<CollisionModel> statics_;
  double resolution_;
  std::optional<Configuration> last_;
  PathReport report_;
};

}  // namespace dmu
